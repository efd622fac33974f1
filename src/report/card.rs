//! The crossing card of a capacity study as a page: per condition and current the heaviest
//! tracked and wheeled class permitted (the posted-sign convention), then every class's
//! permitted speed, governing utilisation, DAF and its best column (spacing and speed), and each
//! class's utilisation and deflection DAF against speed as plots (`ClassResult::speeds`: every
//! speed the line's last assessment solved, grid and refined); where a convoy study ran, the
//! columns' vehicles per hour against spacing per class (a plot) with the table of every
//! (spacing, speed) beside it.
//!
//! Rendered from the study's own result type (the issue-11 contract: `classes[…]`, `card[…]`),
//! the one definition of those names.

use std::fmt::Write;

use super::html::{esc, figure, num, page, table};
use super::plot::{Chart, Series, line_chart};

use crate::input::catalogue::Kind;
pub use crate::study::{CardClass, CardEntry, ClassResult, SpeedPoint, StudyResult};

fn heaviest(h: &Option<CardClass>) -> String {
    match h {
        Some(h) => format!("{} at up to {:.1} km/h", h.vehicle_class, h.max_speed_kmh),
        None => "none permitted".into(),
    }
}

/// The QR code at a printed size a phone scans (42 mm: about 0.5 mm a module at version 20).
const QR_STYLE: &str = ".qr{display:flex;gap:1em;align-items:flex-start;break-inside:avoid}.qr svg{width:42mm;height:42mm;flex:none}";

/// The QR code of the card reference, with its size and how to check it.
fn qr_block(text: &str) -> String {
    match super::qr::render(text) {
        Ok(q) => format!(
            "<div class=\"qr\" id=\"card-qr\">{}<p class=\"muted\">The code holds a signed reference to this card's signed document ({} bytes; QR version {}, error correction {}): the bridge, the study, the document's SHA-256 and its validity. <code>pontoon card verify - --key KEY</code> checks the scanned text offline, and <code>pontoon card verify CARD.json --key KEY</code> the document (<code>GET /v1/bridges/{{id}}/card/document</code>), printing the SHA-256 both must show.</p></div>",
            q.svg, q.bytes, q.version, q.ecc
        ),
        Err(e) => format!("<p>No QR code: {}</p>", esc(&e)),
    }
}

/// Classes per chart: one colour each ([`super::plot::PALETTE`]).
const CLASSES_PER_CHART: usize = super::plot::PALETTE.len();

/// One chart of the card: a quantity of each class's [`SpeedPoint`]s against speed.
struct Plot<'p> {
    what: &'static str,
    y_label: &'static str,
    pick: &'p dyn Fn(&SpeedPoint) -> Option<f64>,
    hlines: Vec<(f64, String)>,
    caption: &'static str,
}

/// Utilisation and DAF against speed for the classes of one condition and current, tracked and
/// wheeled apart, at most [`CLASSES_PER_CHART`] classes per chart.
fn curves(condition: &str, current: f64, classes: &[&ClassResult]) -> String {
    let mut out = String::new();
    for kind in [Kind::Tracked, Kind::Wheeled] {
        let these: Vec<&ClassResult> = classes
            .iter()
            .copied()
            .filter(|c| c.kind == kind && !c.speeds.is_empty())
            .collect();
        let kind = match kind {
            Kind::Tracked => "tracked",
            Kind::Wheeled => "wheeled",
        };
        for chunk in these.chunks(CLASSES_PER_CHART) {
            let xs: Vec<Vec<f64>> = chunk
                .iter()
                .map(|c| c.speeds.iter().map(|p| p.speed_kmh).collect())
                .collect();
            let names: Vec<&str> = chunk.iter().map(|c| c.vehicle_class.as_str()).collect();
            let series = |pick: &dyn Fn(&SpeedPoint) -> Option<f64>| -> Vec<Series<'_>> {
                chunk
                    .iter()
                    .zip(&xs)
                    .map(|(c, x)| {
                        Series::new(
                            c.vehicle_class.clone(),
                            x,
                            c.speeds
                                .iter()
                                .map(|p| pick(p).unwrap_or(f64::NAN))
                                .collect(),
                        )
                    })
                    .collect()
            };
            let limit: Vec<(f64, String)> = chunk
                .iter()
                .find_map(|c| c.freeboard_limit)
                .map(|l| (l, format!("freeboard limit {l:.2}")))
                .into_iter()
                .collect();
            let title = format!(
                "{condition}, {current:.2} m/s, {kind}: {}",
                names.join(", ")
            );
            let plots = [
                Plot {
                    what: "utilisation",
                    y_label: "freeboard utilisation",
                    pick: &|p| p.utilisation,
                    hlines: limit,
                    caption: "Governing freeboard utilisation at each speed solved (grid and refined peaks), worst of the cases at that speed",
                },
                Plot {
                    what: "deflection DAF",
                    y_label: "DAF (deflection)",
                    pick: &|p| p.daf_deflection,
                    hlines: Vec::new(),
                    caption: "Dynamic amplification of the deflection at each speed solved",
                },
            ];
            for Plot {
                what,
                y_label,
                pick,
                hlines,
                caption,
            } in plots
            {
                let chart = Chart {
                    title: format!("{what} against speed ({title})"),
                    x_label: "speed [km/h]".into(),
                    y_label: y_label.into(),
                    series: series(pick),
                    hlines,
                    ..Default::default()
                };
                out.push_str(&figure(
                    line_chart(&chart),
                    &format!("{caption}: {}.", names.join(", ")),
                ));
            }
        }
    }
    out
}

/// The columns of the classes of one condition and current: vehicles per hour against
/// spacing per class (at each spacing's highest permitted speed), and the table of every
/// (spacing, speed) beside it. Empty without a convoy study.
fn columns(condition: &str, current: f64, classes: &[&ClassResult]) -> String {
    let with: Vec<&ClassResult> = classes
        .iter()
        .copied()
        .filter(|c| !c.columns.is_empty())
        .collect();
    if with.is_empty() {
        return String::new();
    }
    let mut out = String::new();
    for chunk in with.chunks(CLASSES_PER_CHART) {
        let xs: Vec<Vec<f64>> = chunk
            .iter()
            .map(|c| c.columns.iter().map(|x| x.spacing_m).collect())
            .collect();
        let series: Vec<Series<'_>> = chunk
            .iter()
            .zip(&xs)
            .map(|(c, x)| {
                Series::new(
                    c.vehicle_class.clone(),
                    x,
                    c.columns
                        .iter()
                        .map(|k| k.vehicles_per_hour.unwrap_or(f64::NAN))
                        .collect(),
                )
            })
            .collect();
        let names: Vec<&str> = chunk.iter().map(|c| c.vehicle_class.as_str()).collect();
        let chart = Chart {
            title: format!(
                "columns: vehicles per hour against spacing ({condition}, {current:.2} m/s): {}",
                names.join(", ")
            ),
            x_label: "clear gap [m]".into(),
            y_label: "vehicles per hour".into(),
            series,
            ..Default::default()
        };
        out.push_str(&figure(
            line_chart(&chart),
            &format!(
                "Vehicles per hour of each column at its highest permitted speed, against the clear gap: {}.",
                names.join(", ")
            ),
        ));
    }
    let rows: Vec<(bool, Vec<String>)> = with
        .iter()
        .flat_map(|c| {
            c.columns.iter().map(move |x| {
                let best = c
                    .column
                    .as_ref()
                    .is_some_and(|b| b.spacing_m == x.spacing_m);
                (
                    best,
                    vec![
                        c.vehicle_class.clone(),
                        format!("{}", x.spacing_m),
                        x.vehicles.to_string(),
                        x.max_speed_kmh
                            .map_or("not permitted".into(), |v| format!("{v:.1}")),
                        num(x.utilisation, 4),
                        num(x.vehicles_per_hour, 0),
                        x.reason.clone(),
                    ],
                )
            })
        })
        .collect();
    out.push_str(&table(
        &[
            "class",
            "#gap m",
            "#vehicles",
            "#max speed km/h",
            "#utilisation",
            "#vehicles/h",
            "reason",
        ],
        &rows,
    ));
    out
}

/// The card page of study `id` on `bridge`.
pub fn render(id: &str, bridge: &str, r: &StudyResult) -> String {
    render_with_reference(id, bridge, r, None)
}

/// The card page with a QR code of `reference`, the signed reference to the card document
/// (`crate::offline::card_reference`), under the card's table.
pub fn render_with_reference(
    id: &str,
    bridge: &str,
    r: &StudyResult,
    reference: Option<&str>,
) -> String {
    let mut body = String::new();
    let _ = write!(
        body,
        "<h1>Crossing card</h1><p class=\"muted\">Bridge <b>{}</b> · study <span class=\"mono\">{}</span></p>",
        esc(bridge),
        esc(id)
    );
    body.push_str("<h2>The card</h2>");
    let rows: Vec<(bool, Vec<String>)> = r
        .card
        .iter()
        .map(|c| {
            (
                false,
                vec![
                    c.condition.as_str().to_string(),
                    format!("{:.2}", c.current_ms),
                    heaviest(&c.heaviest_tracked),
                    heaviest(&c.heaviest_wheeled),
                ],
            )
        })
        .collect();
    body.push_str(&table(
        &[
            "condition",
            "#current m/s",
            "heaviest tracked",
            "heaviest wheeled",
        ],
        &rows,
    ));
    if let Some(text) = reference {
        body.push_str(&qr_block(text));
    }
    // Conditions and currents in the order the card lists them.
    let mut groups: Vec<(crate::input::conditions::Condition, f64)> = Vec::new();
    for c in &r.classes {
        let key = (c.condition, c.current_ms);
        if !groups.contains(&key) {
            groups.push(key);
        }
    }
    for (cond, current) in &groups {
        let these: Vec<&ClassResult> = r
            .classes
            .iter()
            .filter(|c| &c.condition == cond && c.current_ms == *current)
            .collect();
        let _ = write!(
            body,
            "<h2>{} crossing, current {current:.2} m/s</h2>",
            esc(cond.as_str())
        );
        let rows: Vec<(bool, Vec<String>)> = these
            .iter()
            .map(|c| {
                (
                    false,
                    vec![
                        c.vehicle_class.clone(),
                        c.max_speed_kmh
                            .map_or("not permitted".into(), |v| format!("{v:.1}")),
                        num(c.utilisation, 4),
                        num(c.daf_deflection, 3),
                        c.column.as_ref().map_or("-".into(), |x| {
                            format!("{} m at {} km/h", x.spacing_m, num(x.max_speed_kmh, 1))
                        }),
                        num(c.column.as_ref().and_then(|x| x.vehicles_per_hour), 0),
                        c.governing_case.clone(),
                        c.reason.clone(),
                    ],
                )
            })
            .collect();
        body.push_str(&table(
            &[
                "class",
                "#max speed km/h",
                "#utilisation",
                "#DAF defl.",
                "column",
                "#vehicles/h",
                "governing case",
                "reason",
            ],
            &rows,
        ));
        body.push_str(&curves(cond.as_str(), *current, &these));
        body.push_str(&columns(cond.as_str(), *current, &these));
        // Lines cut by robustness: GO at the nominal inputs at their first NO-GO speed, NO-GO
        // across the box; the tornado of that assessment's governing case.
        for c in these.iter().filter(|c| c.cut_by_robustness.is_some()) {
            let rb = c.cut_by_robustness.as_ref().expect("filtered");
            let _ = write!(
                body,
                "<h3 class=\"robust-cut\">{} cut by robustness at {} km/h</h3><p>{}</p>",
                esc(&c.vehicle_class),
                num(c.nogo_speed_kmh, 1),
                esc(&rb.reason)
            );
            body.push_str(&super::assessment::tornado_figure(rb));
        }
    }
    let _ = write!(
        body,
        "<p class=\"muted\">{} crossings solved, {} reused, {} s.</p>",
        r.cases_solved,
        r.cases_reused,
        num(Some(r.wall_s), 1)
    );
    page(&format!("Crossing card {bridge}"), "card", QR_STYLE, &body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_card_reads_the_issue_11_contract() {
        // The contract's field names, as issue 11 fixes them.
        let v = serde_json::json!({
            "classes": [
                {"vehicle_class": "MLC40T", "kind": "tracked", "mlc": 40,
                 "condition": "normal", "current_ms": 0.0, "max_speed_kmh": 20.0,
                 "nogo_speed_kmh": 22.5, "nogo_utilisation": 0.81, "assessments": 9, "utilisation": 0.61, "daf_deflection": 1.12,
                 "governing_case": "speed 20 km/h", "reason": "GO",
                 "column": {"spacing_m": 30.5, "vehicles": 4, "max_speed_kmh": 10.0, "utilisation": 0.7,
                            "vehicles_per_hour": 120.0, "nogo_speed_kmh": 12.5, "reason": "GO"},
                 "columns": [{"spacing_m": 30.5, "vehicles": 4, "max_speed_kmh": 10.0, "utilisation": 0.7,
                              "vehicles_per_hour": 120.0, "nogo_speed_kmh": 12.5, "reason": "GO"},
                             {"spacing_m": 100.0, "vehicles": 2, "max_speed_kmh": 20.0, "utilisation": 0.6,
                              "vehicles_per_hour": 99.0, "nogo_speed_kmh": null, "reason": "GO"}],
                 "freeboard_limit": 0.8,
                 "speeds": [
                    {"speed_kmh": 2.5, "go": true, "utilisation": 0.55, "daf_deflection": 1.01, "refined": false},
                    {"speed_kmh": 8.4, "go": true, "utilisation": 0.66, "daf_deflection": 1.2, "refined": true},
                    {"speed_kmh": 20.0, "go": true, "utilisation": 0.61, "daf_deflection": 1.12, "refined": false}]},
                {"vehicle_class": "MLC70T", "kind": "tracked", "mlc": 70,
                 "condition": "normal", "current_ms": 0.0, "max_speed_kmh": null,
                 "nogo_speed_kmh": 2.5, "nogo_utilisation": 0.93, "assessments": 1, "utilisation": 0.93, "daf_deflection": null,
                 "governing_case": "speed 5 km/h", "reason": "freeboard", "column": null}
            ],
            "card": [{"condition": "normal", "current_ms": 0.0,
                      "heaviest_tracked": {"vehicle_class": "MLC40T", "mlc": 40, "max_speed_kmh": 20.0},
                      "heaviest_wheeled": null}],
            "cases_solved": 40, "cases_reused": 2, "wall_s": 3.5
        });
        let r: StudyResult = serde_json::from_value(v).unwrap();
        let html = render("s1", "ribbon-84-hinged-steel", &r);
        assert!(html.contains("MLC40T at up to 20.0 km/h"));
        assert!(html.contains("none permitted"));
        assert!(html.contains("not permitted"));
        assert!(html.contains("<svg"));
        // The class with a curve gets its two charts (with the limit line); the one without none.
        assert_eq!(html.matches("utilisation against speed (").count(), 1);
        assert_eq!(html.matches("deflection DAF against speed (").count(), 1);
        assert!(html.contains("freeboard limit 0.80"));
        assert!(!html.contains("tracked: MLC40T, MLC70T"));
        // The columns: the plot of vehicles per hour against spacing and every (gap, speed).
        assert_eq!(
            html.matches("columns: vehicles per hour against spacing")
                .count(),
            1
        );
        assert!(html.contains("30.5 m at 10.0 km/h"));
        assert!(html.contains("<td class=\"num\">100</td>") || html.contains(">100<"));
    }
}
