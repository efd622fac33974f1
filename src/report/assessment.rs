//! The report of one assessment: the verdict in words, the governing case, its envelopes
//! against the freeboard budget, its histories, where the hull lifted out of the water, and
//! every case the planner solved. Built from the stored summary and the governing case's
//! outcome (the same two things `GET /v1/assessments/{id}` and `…/result` return).

use std::fmt::Write;

use super::html::{esc, facts, figure, num, page, table};
use super::plot::{Bar, Chart, Series, line_chart, tornado_chart};
use crate::fem::{Outcome, Verdict};
use crate::plan::robust::{Robust, RobustVerdict};
use crate::plan::summary::{CaseSummary, Summary};

/// What the page is about.
#[derive(Debug, Clone, Copy)]
pub struct Assessment<'a> {
    /// The service's id (`None` for `pontoon assess --report`).
    pub id: Option<&'a str>,
    pub summary: &'a Summary,
    /// The governing case's full result.
    pub governing: &'a Outcome,
}

/// The deck-edge deflection the freeboard rule allows [m]: limit × depth − self-weight draft.
/// Utilisation = (draft + edge deflection) / depth (fem verdict), so an edge deflection on
/// this line is a utilisation equal to the limit.
pub fn deflection_budget_m(o: &Outcome) -> f64 {
    o.freeboard_limit * o.depth_m - o.self_weight_draft_m
}

/// The verdict in words (the sentence the page leads with).
pub fn verdict_words(s: &Summary) -> String {
    let pct = |v: f64| format!("{:.1} %", v * 100.0);
    if let Some(r) = &s.robust {
        return match r.verdict {
            RobustVerdict::Go => format!(
                "GO: the crossing may proceed as assessed, across the uncertain inputs' box. Its worst point uses {} of the depth against a limit of {}{} (nominal inputs: {}).",
                pct(r.freeboard_utilisation),
                pct(r.freeboard_limit),
                if r.screened {
                    ", a bound from the screen"
                } else {
                    ""
                },
                pct(r.nominal_utilisation)
            ),
            RobustVerdict::NoGoNotRobust => format!(
                "NO-GO (not robust): the crossing passes at the nominal inputs ({}) but not across what nobody measured: {} uses {} of the depth against a limit of {}.",
                pct(r.nominal_utilisation),
                crate::plan::robust::describe_point(&r.worst),
                pct(r.freeboard_utilisation),
                pct(r.freeboard_limit)
            ),
            RobustVerdict::NoGo => format!(
                "NO-GO: the crossing must not proceed as assessed. The worst case uses {} of the depth against a limit of {}.",
                pct(s.freeboard_utilisation),
                pct(s.freeboard_limit)
            ),
        };
    }
    match s.verdict {
        Verdict::Go => format!(
            "GO: the crossing may proceed as assessed. The worst case uses {} of the depth against a limit of {} (margin {}).",
            pct(s.freeboard_utilisation),
            pct(s.freeboard_limit),
            pct(s.freeboard_margin)
        ),
        Verdict::NoGo => format!(
            "NO-GO: the crossing must not proceed as assessed. The worst case uses {} of the depth against a limit of {}.",
            pct(s.freeboard_utilisation),
            pct(s.freeboard_limit)
        ),
    }
}

fn neg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| -x).collect()
}

fn case_row(c: &CaseSummary, governing: usize) -> (bool, Vec<String>) {
    (
        c.index == governing,
        vec![
            c.index.to_string(),
            match c.mirror_of {
                Some(j) => format!("{} (mirror image of case {j})", c.label),
                None => c.label.clone(),
            },
            num(c.speed_kmh, 1),
            format!("{:.2}", c.eccentricity_m),
            c.convoy_count.to_string(),
            if c.with_current { "yes" } else { "no" }.into(),
            c.verdict.as_str().into(),
            format!("{:.4}", c.freeboard_utilisation),
            format!("{:.4}", c.max_deflection_m),
            num(c.daf_deflection, 3),
            num(c.daf_moment, 3),
            format!("{:.0}", c.max_moment_knm),
        ],
    )
}

/// The tornado of a robust verdict as a chart (one bar per input, largest swing first).
pub fn tornado_figure(r: &Robust) -> String {
    let bars: Vec<Bar> = r
        .tornado
        .iter()
        .map(|b| {
            let range = r.uncertainty.iter().find(|x| x.input == b.input);
            Bar {
                label: match range {
                    Some(x) => format!(
                        "{} {}–{}",
                        b.input.name(),
                        crate::input::resolve::fmt_num(x.min),
                        crate::input::resolve::fmt_num(x.max)
                    ),
                    None => b.input.name().to_string(),
                },
                low: b.low.map(|e| e.freeboard_utilisation),
                high: b.high.map(|e| e.freeboard_utilisation),
            }
        })
        .collect();
    figure(
        tornado_chart(
            "Sensitivities: each input alone at its range ends",
            &bars,
            r.nominal_utilisation,
            r.freeboard_limit,
        ),
        "Tornado of the governing case: the utilisation with one input at each end of its range, the others nominal",
    )
}

/// The robust verdict's section: the verdict over the box, its worst point, the box, the
/// tornado.
fn robust_section(r: &Robust) -> String {
    let mut out = String::from("<h2 id=\"robust\">Robust verdict</h2>");
    out.push_str(&facts(&[
        ("Robust verdict", r.verdict.as_str().into()),
        (
            "Robust utilisation",
            format!(
                "{:.4}{}",
                r.freeboard_utilisation,
                if r.screened {
                    " (the screen's bound)"
                } else {
                    ""
                }
            ),
        ),
        (
            "Nominal utilisation",
            format!("{:.4}", r.nominal_utilisation),
        ),
        ("Worst point", crate::plan::robust::describe_point(&r.worst)),
        (
            "Search",
            match &r.search {
                None if r.screened => format!("screened, {} solves", r.solves),
                None => "not searched".into(),
                Some(x) => format!(
                    "{} round(s), {}, {} solves; interaction {:.4}, miss bound {:.4}",
                    x.rounds,
                    if x.converged {
                        "settled"
                    } else {
                        "not settled"
                    },
                    r.solves,
                    x.interaction,
                    x.miss_bound
                ),
            },
        ),
    ]));
    let rows: Vec<(bool, Vec<String>)> = r
        .uncertainty
        .iter()
        .map(|x| {
            (
                false,
                vec![
                    x.input.name().to_string(),
                    crate::input::resolve::fmt_num(x.min),
                    crate::input::resolve::fmt_num(x.nominal),
                    crate::input::resolve::fmt_num(x.max),
                    format!("{:?}", x.from).to_lowercase(),
                ],
            )
        })
        .collect();
    out.push_str(&table(
        &["input", "#min", "#nominal", "#max", "range from"],
        &rows,
    ));
    if !r.tornado.is_empty() {
        out.push_str(&tornado_figure(r));
    }
    out
}

/// The whole page.
pub fn render(a: &Assessment) -> String {
    let (s, o) = (a.summary, a.governing);
    let g = &s.governing_case;
    let title = match a.id {
        Some(id) => format!("Assessment {id}"),
        None => "Assessment".to_string(),
    };
    let vehicles: Vec<String> = o
        .vehicles
        .iter()
        .map(|v| {
            // A moving force has no mass: its weight is its axles' static load.
            let load_kn: f64 = v.axles.iter().map(|a| a.static_load_kn).sum();
            let class = v
                .vehicle_class
                .as_ref()
                .map_or(String::new(), |c| format!("{c}, "));
            format!(
                "{} ({class}{load_kn:.0} kN on {} axles)",
                v.name,
                v.axles.len()
            )
        })
        .collect();
    let mut body = String::new();
    let _ = write!(
        body,
        "<header><h1>{}</h1><p class=\"muted\">Bridge <b>{}</b> · {}</p></header>",
        esc(&title),
        esc(&o.bridge),
        esc(&vehicles.join(", "))
    );
    let class = if s.verdict == Verdict::Go {
        "go"
    } else {
        "nogo"
    };
    let _ = write!(
        body,
        "<p class=\"verdict {class}\" id=\"verdict\" data-verdict=\"{}\">{}</p><p id=\"reason\">{}</p>",
        s.verdict.as_str(),
        esc(&verdict_words(s)),
        esc(&s.verdict_reason)
    );
    let permit = match (&s.permit_id, &s.no_permit_reason) {
        (Some(p), _) => format!("issued: {p}"),
        (None, Some(r)) => format!("none: {r}"),
        (None, None) => "not applicable (assessed outside the service)".into(),
    };
    body.push_str("<h2>Verdict</h2>");
    body.push_str(&facts(&[
        ("Verdict", s.verdict.as_str().into()),
        (
            "Freeboard utilisation",
            format!("{:.4}", s.freeboard_utilisation),
        ),
        ("Limit", format!("{:.4}", s.freeboard_limit)),
        ("Margin", format!("{:.4}", s.freeboard_margin)),
        (
            "Condition",
            s.condition.clone().unwrap_or_else(|| "none".into()),
        ),
        ("Permit", permit),
    ]));
    if let Some(r) = &s.robust {
        body.push_str(&robust_section(r));
    }
    body.push_str("<h2>Governing case</h2>");
    body.push_str(&facts(&[
        ("Case", format!("{} (#{})", g.label, g.index)),
        ("Speed", format!("{} km/h", num(g.speed_kmh, 1))),
        ("Eccentricity", format!("{:.2} m", g.eccentricity_m)),
        (
            "Convoy",
            format!("{} × at {:.1} m clear gap", g.convoy_count, o.spacing_m),
        ),
        (
            "Current",
            o.current.as_ref().map_or("none".into(), |c| {
                format!("{:.2} m/s ({})", c.velocity_ms, c.profile)
            }),
        ),
        (
            "Governs at",
            format!(
                "x = {:.1} m, t = {} s",
                s.governing_position_m,
                num(s.governing_time_s, 2)
            ),
        ),
        (
            "Max deflection",
            format!(
                "{:.4} m dynamic, {:.4} m static, DAF {}",
                s.max_deflection_m,
                s.static_max_deflection_m,
                num(s.daf_deflection, 3)
            ),
        ),
        (
            "Max deck-edge deflection",
            format!("{:.4} m", s.max_edge_deflection_m),
        ),
        (
            "Max moment",
            format!(
                "{:.0} kN·m dynamic, {:.0} kN·m static, DAF {}",
                s.max_moment_knm,
                s.static_max_moment_knm,
                num(s.daf_moment, 3)
            ),
        ),
        (
            "Self-weight draft / depth",
            format!("{:.3} m / {:.3} m", o.self_weight_draft_m, o.depth_m),
        ),
        (
            "Time step, steps",
            format!("{} s, {}", num(o.time_step_s, 4), o.steps),
        ),
    ]));

    // Plots.
    body.push_str("<h2>Envelopes of the governing case</h2>");
    let (e, st) = (&o.envelope, &o.static_envelope);
    let budget = deflection_budget_m(o);
    let lifted: Vec<(f64, f64, String)> = o
        .hull_lifted_out
        .iter()
        .map(|w| (w.from_m, w.to_m, "hull out of the water".to_string()))
        .collect();
    let defl = Chart {
        title: "Downward deflection and the freeboard budget".into(),
        x_label: "position along the bridge [m]".into(),
        y_label: "downward deflection [m]".into(),
        series: vec![
            Series::new("dynamic, centreline", &e.x_m, neg(&e.deflection_min_m)),
            Series::new(
                "dynamic, deck edge",
                &e.x_m,
                e.edge_deflection_max_m.clone(),
            ),
            Series::new(
                "static, deck edge",
                &st.x_m,
                st.edge_deflection_max_m.clone(),
            )
            .dashed(),
        ],
        hlines: vec![(
            budget,
            format!("budget {:.3} m (limit × depth − draft)", budget),
        )],
        regions: lifted.clone(),
    };
    body.push_str(&figure(
        line_chart(&defl),
        "Deflection envelopes (largest downward value at each node over the crossing) against the deck-edge deflection the freeboard limit allows.",
    ));
    let moment = Chart {
        title: "Bending moment envelope".into(),
        x_label: "position along the bridge [m]".into(),
        y_label: "moment [kN·m] (sagging +)".into(),
        series: vec![
            Series::new("dynamic max", &e.x_m, e.moment_max_knm.clone()),
            Series::new("dynamic min", &e.x_m, e.moment_min_knm.clone()),
            Series::new("static max", &st.x_m, st.moment_max_knm.clone()).dashed(),
            Series::new("static min", &st.x_m, st.moment_min_knm.clone()).dashed(),
        ],
        regions: lifted,
        ..Default::default()
    };
    body.push_str(&figure(line_chart(&moment), "Moment envelopes."));
    match &o.hull_lifted_out {
        Some(w) => {
            let _ = write!(
                body,
                "<p id=\"lift-off\">The hull rose out of the water between {:.1} m and {:.1} m (shaded): at most {:.3} m at {:.1} m{}{}.</p>",
                w.from_m,
                w.to_m,
                w.max_m,
                w.position_m,
                w.time_s
                    .map_or(String::new(), |t| format!(", t = {t:.2} s")),
                if w.outside_validity {
                    "; beyond the model's validity, so the verdict is NO-GO"
                } else {
                    ""
                }
            );
        }
        None => body.push_str("<p id=\"lift-off\">The hull stayed in the water everywhere.</p>"),
    }
    if let Some(w) = &o.deck_submerged {
        let _ = write!(
            body,
            "<p>The deck went under water between {:.1} m and {:.1} m (at most {:.3} m): outside the model's validity.</p>",
            w.from_m, w.to_m, w.max_m
        );
    }

    body.push_str("<h2>Histories of the governing case</h2>");
    let h = &o.histories;
    let mid = Chart {
        title: "Mid-span deflection".into(),
        x_label: "time [s]".into(),
        y_label: "deflection [m] (upward +)".into(),
        series: vec![Series::new(
            "mid-span",
            &h.t_s,
            h.midspan_deflection_m.clone(),
        )],
        ..Default::default()
    };
    body.push_str(&figure(line_chart(&mid), "Mid-span deflection history"));
    let acc = Chart {
        title: "Vehicle and mid-span acceleration".into(),
        x_label: "time [s]".into(),
        y_label: "acceleration [m/s²]".into(),
        // A moving force or unsprung-only vehicle has no body to accelerate.
        series: o
            .max_vehicle_acceleration_ms2
            .map(|_| {
                Series::new(
                    "vehicle body, largest |a|",
                    &h.t_s,
                    h.vehicle_acceleration_ms2.clone(),
                )
            })
            .into_iter()
            .chain([Series::new(
                "bridge mid-span",
                &h.t_s,
                h.midspan_acceleration_ms2.clone(),
            )])
            .collect(),
        ..Default::default()
    };
    body.push_str(&figure(
        line_chart(&acc),
        &format!(
            "Vehicle acceleration history (peak {} m/s²)",
            num(o.max_vehicle_acceleration_ms2, 3)
        ),
    ));

    body.push_str("<h2>Every case solved</h2>");
    let head = [
        "#",
        "case",
        "#speed km/h",
        "#ecc. m",
        "#vehicles",
        "current",
        "verdict",
        "#utilisation",
        "#max defl. m",
        "#DAF defl.",
        "#DAF moment",
        "#max moment kN·m",
    ];
    let rows: Vec<(bool, Vec<String>)> = s
        .cases
        .iter()
        .chain(&s.refined_cases)
        .map(|c| case_row(c, g.index))
        .collect();
    body.push_str(&table(&head, &rows));
    if let Some(r) = &s.refinement {
        let _ = write!(
            body,
            "<p class=\"muted\">{} of at most {} refinement solves between grid speeds (to {:.1} km/h).</p>",
            r.solves, r.max_solves, r.tolerance_kmh
        );
    }
    if !s.warnings.is_empty() {
        body.push_str("<h2>Warnings</h2><ul>");
        for w in &s.warnings {
            let _ = write!(body, "<li>{}</li>", esc(w));
        }
        body.push_str("</ul>");
    }
    let _ = write!(
        body,
        "<footer class=\"muted\"><p>Pontoon {}. Utilisation = (self-weight draft + deck-edge deflection) / depth; the verdict takes the worst bounding case.</p></footer>",
        esc(env!("CARGO_PKG_VERSION"))
    );
    page(
        &format!("{title}: {}", s.verdict.as_str()),
        "report",
        "",
        &body,
    )
}
