//! The validation report: every crossing of thesis Chapter 4 (Tables 4.2–4.39) and the
//! current-only studies of Appendix A (Tables A.1 and A.3) solved twice —
//! with the thesis' water (linear buoyancy) and with Pontoon's default (lift-off) — beside the
//! thesis' printed value, as `docs/validation/README.md` with one table per thesis table and
//! an SVG plot of each. `pontoon validate --out DIR [--subset]` runs it; the thesis' numbers
//! come from `docs/validation/thesis-tables.json` (extracted once from the reference text by
//! `scripts/thesis-tables.py`), so the run needs nothing outside the repository.
//!
//! Each crossing is one solve of the solver (no planner: no bounding cases, no refinement), with
//! the request the thesis describes; what the thesis leaves open is listed in [`ASSUMPTIONS`].

use std::fmt::Write;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use crate::fem::{self, Outcome};
use crate::report::plot::{Chart, Series, line_chart};

/// The thesis' tables as extracted (`{"4.2": {"caption", "rows": [[…], …]}, …}`).
pub const THESIS_TABLES: &str = include_str!("../docs/validation/thesis-tables.json");

/// What the thesis leaves open, how Pontoon fills it, and the effect (the reference README's
/// errata items named in brackets).
pub const ASSUMPTIONS: &[&str] = &[
    "Added mass: the thesis never states c_m or c_I. Pontoon uses c_m = 1.2 (the rectangular-section value for b/d ≈ 7, DNV-RP-C205); with c_m = 0 the first vertical frequency is ~1.6 Hz and the amplification stays near 1.0, while c_m = 1.2 reproduces Tables 4.2 and 4.5 within about 1 % (first vertical frequency ≈ 0.19 Hz) [item 4].",
    "Vehicle suspension: the thesis gives only 90 % sprung / 10 % unsprung mass. Pontoon's default vehicle bounces at 2 Hz; the loaded bridge is an order of magnitude slower, so 1.5–3 Hz hardly changes the bridge response [item 4].",
    "Time step: the thesis does not state it. Pontoon picks 40 steps per period of the fastest motion it must resolve (the vehicle's bounce) by default; the rows here use that automatic step.",
    "Drag and friction coefficients (Tables 4.36–4.39): the thesis never states C_D or C_F. Its lateral results imply C_D ≈ 0.5 with C_F ≈ 0.0055 (friction with ρ_w); Pontoon's default C_D = 1.0 is conservative, about 1.5–2× on lateral moments, and is what these tables use [item 13].",
    "Internal-force recovery: torsion from k·d alone reads 6–26 % above the thesis on eccentric runs (the stiffness-proportional Rayleigh term acts on the stiff torsion DOFs); with the damping force β·K·v included it agrees [item 14].",
    "Water: the thesis' buoyancy is linear about the waterline (a hull that rose out of the water is pulled back down). The 'linear' columns use it; the 'default' columns use Pontoon's one-sided water (no buoyancy where the hull is dry; the added mass of dry hull leaves with the water and is brought up to speed on re-entry, the model the evidence supports: docs/scenario.md, Water contact). Where they differ the hull lifted out, and the default is the one a verdict uses. For the hinged convoy tables (4.27–4.35) the 'kept' columns add the excluded model — lift-off with the added mass kept on the dry hull, the worse of the two that verdicts took before — for comparison.",
    "Tyres: the thesis' unsprung mass rides the deck (a rigid tyre); Pontoon's default puts a tyre spring under it (25 mm static deflection, 5 % damping: docs/scenario.md, Wheels that leave the deck). The bridge response moves by well under 1 % (the loaded bridge is far slower than a wheel on its tyre).",
    "Static columns: the thesis' 'static' values are for one load position, not an envelope, and its DAF divides by it (inflating the rigid bridge's moment DAF); Pontoon's DAF is max dynamic / max static over the same crossing, so only the dynamic maxima are compared [item 9].",
    "Convoys (Tables 4.18–4.35): the thesis' separation is front axle to front axle; Pontoon's spacing is the clear gap, so the gap used is the separation minus the 6 m axle spacing [item 11].",
    "Aluminium (Tables 4.16–4.17): mass per metre ρ·A ≈ 278 kg/m, not the steel bridge's 812 kg/m [item 12].",
    "Signs: the thesis prints downward deflection and sagging moment as negative; the tables compare magnitudes.",
    "Appendix A: the 84 m rigid bridge in a current alone (static). Table A.2 (two and three boats) is left out: the thesis does not give the boats' positions. Table A.3 puts its one boat at mid-span (as §A.3 describes) and prints 10 kN twice; its last row continues the 2 kN steps (12 kN) but is solved as printed, so that row disagrees. Here Pontoon's defaults (C_D = 1.0, turbulent profile) give about 0.4× the thesis' lateral values (a uniform profile 0.46×), although the same defaults give 1.5× the thesis' lateral moment with a vehicle on the bridge at the same 1 m/s (Table 4.36): the thesis prints 116 kN·m for the current alone (A.1) but 60 kN·m with the vehicle (4.36), so its two parts imply different drag. Not resolved here; the lateral response enters a verdict only through the roll it adds to the deck-edge deflection.",
];

/// One thesis table as extracted.
#[derive(Debug, Clone, Deserialize)]
struct ThesisTable {
    caption: String,
    rows: Vec<Vec<f64>>,
}

/// A response quantity of a crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantity {
    DeflectionM,
    MomentKnm,
    TorsionKnm,
    LateralDeflectionM,
    LateralMomentKnm,
    LateralShearKn,
}

impl Quantity {
    pub fn label(self) -> &'static str {
        match self {
            Quantity::DeflectionM => "max defl. [m]",
            Quantity::MomentKnm => "max B.M. [kN·m]",
            Quantity::TorsionKnm => "max torsion [kN·m]",
            Quantity::LateralDeflectionM => "max lat. defl. [m]",
            Quantity::LateralMomentKnm => "max lat. B.M. [kN·m]",
            Quantity::LateralShearKn => "max lat. S.F. [kN]",
        }
    }

    fn of(self, o: &Outcome) -> f64 {
        match self {
            Quantity::DeflectionM => o.max_deflection_m,
            Quantity::MomentKnm => o.max_moment_knm.abs(),
            Quantity::TorsionKnm => o.max_torsion_knm.abs(),
            Quantity::LateralDeflectionM => o.max_lateral_deflection_m.abs(),
            Quantity::LateralMomentKnm => o.max_lateral_moment_knm.abs(),
            Quantity::LateralShearKn => o.max_lateral_shear_kn.abs(),
        }
    }

    fn digits(self) -> usize {
        match self {
            Quantity::DeflectionM => 3,
            Quantity::LateralDeflectionM => 5,
            Quantity::TorsionKnm | Quantity::LateralMomentKnm | Quantity::LateralShearKn => 1,
            Quantity::MomentKnm => 0,
        }
    }
}

/// How one thesis table maps to crossings: the bridge, the vehicle, and where in a row the
/// speed, eccentricity, current, convoy separation and each compared quantity are.
#[derive(Debug, Clone)]
struct Layout {
    bridge: &'static str,
    two_axle: bool,
    /// Column of the vehicle mass [t]; `None`: the current alone (static, no vehicle).
    mass: Option<usize>,
    /// Column of the speed; `None` for the static current-only studies of Appendix A.
    speed: Option<usize>,
    /// Column of the one supporting boat's force at mid-span (Table A.3).
    boat_force: Option<usize>,
    eccentricity: Option<usize>,
    /// Eccentricity the caption states when no column holds it.
    fixed_eccentricity_m: f64,
    current: Option<usize>,
    /// Column of the front-to-front separation of two successive vehicles [m].
    separation: Option<usize>,
    quantities: Vec<(Quantity, usize)>,
}

/// Axle spacing of the thesis' two-axle vehicle [m] (reference README item 9).
const AXLE_SPACING_M: f64 = 6.0;

fn layout(id: &str) -> Option<Layout> {
    use Quantity::*;
    // Appendix A: the 84 m rigid bridge in a current alone, static (stage 1: no boats; stage 3:
    // one boat at mid-span with the force of column 3). Stage 2 (two and three boats) is left
    // out: the thesis does not give their positions.
    if id == "A.1" || id == "A.3" {
        let lateral = vec![
            (LateralDeflectionM, if id == "A.1" { 2 } else { 4 }),
            (LateralMomentKnm, if id == "A.1" { 3 } else { 5 }),
            (TorsionKnm, if id == "A.1" { 4 } else { 6 }),
            (LateralShearKn, if id == "A.1" { 5 } else { 7 }),
        ];
        return Some(Layout {
            bridge: "ribbon-84-rigid-steel",
            two_axle: false,
            mass: None,
            speed: None,
            boat_force: (id == "A.3").then_some(3),
            eccentricity: None,
            fixed_eccentricity_m: 0.0,
            current: Some(1),
            separation: None,
            quantities: lateral,
        });
    }
    let n: u32 = id.strip_prefix("4.")?.parse().ok()?;
    let plain = |bridge, two_axle| Layout {
        bridge,
        two_axle,
        mass: Some(1),
        speed: Some(2),
        boat_force: None,
        eccentricity: None,
        fixed_eccentricity_m: 0.0,
        current: None,
        separation: None,
        quantities: vec![(DeflectionM, 3), (MomentKnm, 6)],
    };
    let (rigid, hinged) = ("ribbon-84-rigid-steel", "ribbon-84-hinged-steel");
    Some(match n {
        2..=4 => plain(rigid, false),
        5..=7 => plain(hinged, false),
        8..=10 => plain(rigid, true),
        11..=13 => plain(hinged, true),
        14 | 15 => Layout {
            eccentricity: Some(3),
            quantities: vec![(DeflectionM, 4), (TorsionKnm, 5), (MomentKnm, 6)],
            ..plain(if n == 14 { rigid } else { hinged }, true)
        },
        16 | 17 => Layout {
            quantities: vec![(DeflectionM, 3), (MomentKnm, 4)],
            ..plain(
                if n == 16 {
                    "ribbon-84-rigid-aluminium"
                } else {
                    "ribbon-84-hinged-aluminium"
                },
                true,
            )
        },
        18..=35 => Layout {
            separation: Some(0),
            ..plain(if n <= 26 { rigid } else { hinged }, true)
        },
        36 | 37 => Layout {
            eccentricity: Some(1),
            current: Some(3),
            quantities: vec![
                (DeflectionM, 4),
                (LateralDeflectionM, 5),
                (MomentKnm, 6),
                (LateralMomentKnm, 7),
                (TorsionKnm, 8),
            ],
            mass: Some(0),
            ..plain(rigid, true)
        },
        // Span, mass, speed, current; the caption's eccentricity (0.3 m, as Tables 4.14–4.15).
        38 | 39 => Layout {
            fixed_eccentricity_m: 0.3,
            current: Some(3),
            quantities: vec![
                (DeflectionM, 4),
                (LateralDeflectionM, 5),
                (MomentKnm, 6),
                (LateralMomentKnm, 7),
                (TorsionKnm, 8),
            ],
            ..plain(hinged, true)
        },
        _ => return None,
    })
}

/// The request for one row, with the water of `water`.
fn request(l: &Layout, row: &[f64], water: Water) -> Value {
    let analysis = match water {
        Water::Linear => json!({"buoyancy": "linear"}),
        Water::Default => json!({"buoyancy": "lift-off"}),
        Water::Kept => json!({"buoyancy": "lift-off", "added_mass_when_dry": "kept"}),
    };
    let mut r = json!({
        "bridge": l.bridge,
        "eccentricity_m": l.eccentricity.map_or(l.fixed_eccentricity_m, |c| row[c]),
        "analysis": analysis,
    });
    match (l.mass, l.speed) {
        (Some(m), Some(v)) => {
            let mass = row[m];
            r["vehicles"] = json!([if l.two_axle {
                json!({"mass_t": mass, "axle_count": 2, "axle_spacing_m": AXLE_SPACING_M})
            } else {
                json!({"mass_t": mass, "axle_count": 1})
            }]);
            r["speed_kmh"] = json!(row[v]);
        }
        _ => {
            r["vehicles"] = json!([]);
            r["mode"] = json!("static");
        }
    }
    if let Some(c) = l.boat_force
        && row[c] > 0.0
    {
        r["boats"] = json!([{"position_m": 42.0, "force_kn": row[c]}]);
    }
    if let Some(c) = l.current {
        r["current"] = json!({"velocity_ms": row[c]});
    }
    if let Some(c) = l.separation {
        r["convoy"] = json!({"count": 2, "spacing_m": row[c] - AXLE_SPACING_M});
    }
    r
}

/// One row: its conditions, the thesis' values and Pontoon's two.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// The table's varied parameter (its plot's x): speed [km/h], or for Appendix A the current
    /// [m/s] (A.1) or the boat's force [kN] (A.3).
    pub x: f64,
    pub speed_kmh: f64,
    pub eccentricity_m: f64,
    pub current_ms: f64,
    /// Front-to-front separation of two vehicles (convoy tables) [m].
    pub separation_m: Option<f64>,
    pub mass_t: f64,
    pub thesis: Vec<f64>,
    pub linear: Vec<f64>,
    pub default: Vec<f64>,
    /// The hinged convoy tables only: lift-off with the dry hull's added mass kept (the
    /// excluded model, for comparison).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kept: Vec<f64>,
}

/// The tables solved a third time with the dry hull's added mass kept: the hinged convoys.
fn compares_kept(id: &str) -> bool {
    id.strip_prefix("4.")
        .and_then(|n| n.parse::<u32>().ok())
        .is_some_and(|n| (27..=35).contains(&n))
}

/// Which water a job solves with.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Water {
    Linear,
    Default,
    Kept,
}

/// One thesis table reproduced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableResult {
    pub id: String,
    /// What `Row::x` is.
    pub x_label: String,
    pub caption: String,
    pub bridge: String,
    pub quantities: Vec<Quantity>,
    pub rows: Vec<Row>,
}

/// The whole run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    pub tables: Vec<TableResult>,
    pub crossings: usize,
    pub wall_s: f64,
    pub subset: bool,
}

/// The rows of the subset (table, x): Table 4.2 (rigid, single axle) at 30 km/h and Table 4.5
/// (hinged) at 30 km/h — one of each bridge, cheap, and the hinged one lifts the hull — and
/// Table A.1 at 1 m/s (the current alone).
pub const SUBSET: &[(&str, f64)] = &[("4.2", 30.0), ("4.5", 30.0), ("A.1", 1.0)];

fn solve(v: Value) -> Result<Outcome, String> {
    let req = crate::input::request::request_from_value(v.clone())
        .map_err(|e| format!("request {v}: {e}"))?;
    let s = req.validate().map_err(|e| format!("request {v}: {e}"))?;
    fem::assess(&s, &Default::default()).map_err(|e| format!("request {v}: {e}"))
}

/// Solve every row of every table (or the [`SUBSET`]) on `threads` threads.
pub fn run(subset: bool, threads: usize) -> Result<Report, String> {
    let t0 = std::time::Instant::now();
    let tables: std::collections::BTreeMap<String, ThesisTable> =
        serde_json::from_str(THESIS_TABLES).map_err(|e| format!("thesis tables: {e}"))?;
    let mut ids: Vec<&String> = tables.keys().filter(|k| layout(k).is_some()).collect();
    ids.sort_by_key(|k| (k[..1].to_string(), k[2..].parse::<u32>().unwrap_or(0)));
    // Every (table, row, water) job, solved by a small pool of threads.
    struct Job {
        table: usize,
        row: usize,
        water: Water,
        request: Value,
    }
    let mut jobs = Vec::new();
    let mut out: Vec<TableResult> = Vec::new();
    for id in ids {
        let (t, l) = (&tables[id], layout(id).expect("filtered"));
        let mut rows = Vec::new();
        let (x_col, x_label) = match (l.speed, l.boat_force, l.current) {
            (Some(c), _, _) => (c, "speed km/h"),
            (None, Some(c), _) => (c, "boat force kN"),
            (None, None, Some(c)) => (c, "current m/s"),
            _ => return Err(format!("table {id}: no varied parameter")),
        };
        for r in &t.rows {
            let x = r[x_col];
            if subset && !SUBSET.contains(&(id.as_str(), x)) {
                continue;
            }
            if r.len() <= l.quantities.iter().map(|q| q.1).max().unwrap_or(0) {
                return Err(format!("table {id}: row {r:?} is shorter than its layout"));
            }
            let waters: &[Water] = if compares_kept(id) {
                &[Water::Linear, Water::Default, Water::Kept]
            } else {
                &[Water::Linear, Water::Default]
            };
            for &water in waters {
                jobs.push(Job {
                    table: out.len(),
                    row: rows.len(),
                    water,
                    request: request(&l, r, water),
                });
            }
            rows.push(Row {
                x,
                speed_kmh: l.speed.map_or(0.0, |c| r[c]),
                eccentricity_m: l.eccentricity.map_or(l.fixed_eccentricity_m, |c| r[c]),
                current_ms: l.current.map_or(0.0, |c| r[c]),
                separation_m: l.separation.map(|c| r[c]),
                mass_t: l.mass.map_or(0.0, |c| r[c]),
                thesis: l.quantities.iter().map(|q| r[q.1].abs()).collect(),
                linear: Vec::new(),
                default: Vec::new(),
                kept: Vec::new(),
            });
        }
        if !rows.is_empty() {
            out.push(TableResult {
                id: id.clone(),
                x_label: x_label.to_string(),
                caption: t.caption.clone(),
                bridge: l.bridge.to_string(),
                quantities: l.quantities.iter().map(|q| q.0).collect(),
                rows,
            });
        }
    }
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<(usize, Vec<f64>), String>> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..threads.max(1))
            .map(|_| {
                sc.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(j) = jobs.get(i) else { break };
                        let qs = &out[j.table].quantities;
                        mine.push(
                            solve(j.request.clone())
                                .map(|o| (i, qs.iter().map(|q| q.of(&o)).collect())),
                        );
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a validation thread panicked"))
            .collect()
    });
    for r in results {
        let (i, values) = r?;
        let j = &jobs[i];
        let row = &mut out[j.table].rows[j.row];
        match j.water {
            Water::Linear => row.linear = values,
            Water::Default => row.default = values,
            Water::Kept => row.kept = values,
        }
    }
    Ok(Report {
        tables: out,
        crossings: jobs.len(),
        wall_s: t0.elapsed().as_secs_f64(),
        subset,
    })
}

fn ratio(a: f64, b: f64) -> String {
    if b.abs() > 0.0 {
        format!("{:.3}", a / b)
    } else {
        "–".into()
    }
}

/// The file name of table `id`'s plot.
pub fn plot_name(id: &str) -> String {
    format!("table-{id}.svg")
}

/// Each table's plot: the first quantity (the deflection) against the varied parameter (speed;
/// the current or the boat's force in Appendix A), thesis and both waters.
pub fn plots(r: &Report) -> Vec<(String, String)> {
    r.tables
        .iter()
        .filter_map(|t| {
            let x: Vec<f64> = t.rows.iter().map(|r| r.x).collect();
            let q = t.quantities[0];
            let col = |f: fn(&Row) -> &Vec<f64>| t.rows.iter().map(|r| f(r)[0]).collect();
            let mut series = vec![
                Series::new("thesis", &x, col(|r| &r.thesis)),
                Series::new("Pontoon, linear water", &x, col(|r| &r.linear)).dashed(),
                Series::new("Pontoon, default (lift-off)", &x, col(|r| &r.default)),
            ];
            if t.rows.iter().all(|r| !r.kept.is_empty()) {
                series.push(
                    Series::new("Pontoon, dry hull's added mass kept", &x, col(|r| &r.kept))
                        .dashed(),
                );
            }
            let chart = Chart {
                title: format!("Table {}: {}", t.id, q.label()),
                x_label: t.x_label.clone(),
                y_label: q.label().into(),
                series,
                ..Default::default()
            };
            line_chart(&chart).map(|svg| (plot_name(&t.id), svg))
        })
        .collect()
}

/// `docs/validation/README.md`.
pub fn markdown(r: &Report, command: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Validation against the thesis, Chapter 4 and Appendix A\n\n\
         Generated by `{command}` — do not edit by hand. {} crossings (each row solved with the \
         thesis' linear water and Pontoon's default lift-off water, the hinged convoys also with \
         the dry hull's added mass kept) in {:.0} s on this machine.{}\n\n\
         Each table compares the thesis' printed dynamic maxima (magnitudes) with Pontoon's: \
         *lin.* is Pontoon with the thesis' linear buoyancy (`analysis.buoyancy: \"linear\"`), \
         *def.* is Pontoon's default model (one-sided water, lift-off, the dry hull's added mass \
         removed), *kept* the excluded model with that added mass kept, and the ratios are \
         Pontoon / thesis. `results.json` holds the same numbers for the drift test \
         (`tests/validation.rs`).\n",
        r.crossings,
        r.wall_s,
        if r.subset { " **Subset only.**" } else { "" }
    );
    s.push_str("## Assumptions the thesis leaves open\n\n");
    for a in ASSUMPTIONS {
        let _ = writeln!(s, "- {a}");
    }
    s.push('\n');
    // Summary of agreement per table: the deflection ratio range of each water.
    s.push_str("## Summary\n\n| table | bridge | rows | quantity | lin./thesis | def./thesis | kept/thesis |\n|---|---|---|---|---|---|---|\n");
    for t in &r.tables {
        let range = |f: fn(&Row) -> f64| {
            let v: Vec<f64> = t.rows.iter().map(f).collect();
            let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            format!("{lo:.3}–{hi:.3}")
        };
        let kept = if t.rows.iter().all(|r| !r.kept.is_empty()) {
            range(|r| r.kept[0] / r.thesis[0])
        } else {
            "–".into()
        };
        let _ = writeln!(
            s,
            "| [{}](#table-{}) | {} | {} | {} | {} | {} | {kept} |",
            t.id,
            t.id.replace('.', "").to_lowercase(),
            t.bridge,
            t.rows.len(),
            t.quantities[0].label(),
            range(|r| r.linear[0] / r.thesis[0]),
            range(|r| r.default[0] / r.thesis[0]),
        );
    }
    s.push('\n');
    for t in &r.tables {
        let _ = writeln!(s, "## Table {}\n\n{} (`{}`).\n", t.id, t.caption, t.bridge);
        let mut head = format!("| {} |", t.x_label);
        let mut rule = String::from("|---|");
        let extra = |f: fn(&Row) -> bool| t.rows.iter().any(f);
        let (has_sep, has_ecc, has_cur) = (
            extra(|r| r.separation_m.is_some()),
            extra(|r| r.eccentricity_m != 0.0),
            extra(|r| r.current_ms != 0.0) && t.x_label != "current m/s",
        );
        if has_sep {
            head.push_str(" separation m |");
            rule.push_str("---|");
        }
        if has_ecc {
            head.push_str(" ecc. m |");
            rule.push_str("---|");
        }
        if has_cur {
            head.push_str(" current m/s |");
            rule.push_str("---|");
        }
        let kept = t.rows.iter().all(|r| !r.kept.is_empty());
        for q in &t.quantities {
            let _ = write!(
                head,
                " {0} thesis | lin. | lin./th. | def. | def./th. |",
                q.label()
            );
            rule.push_str("---|---|---|---|---|");
            if kept {
                head.push_str(" kept | kept/th. |");
                rule.push_str("---|---|");
            }
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for r in &t.rows {
            let mut line = format!("| {} |", r.x);
            if has_sep {
                let _ = write!(line, " {} |", r.separation_m.unwrap_or(0.0));
            }
            if has_ecc {
                let _ = write!(line, " {} |", r.eccentricity_m);
            }
            if has_cur {
                let _ = write!(line, " {} |", r.current_ms);
            }
            for (i, q) in t.quantities.iter().enumerate() {
                let d = q.digits();
                let _ = write!(
                    line,
                    " {:.d$} | {:.d$} | {} | {:.d$} | {} |",
                    r.thesis[i],
                    r.linear[i],
                    ratio(r.linear[i], r.thesis[i]),
                    r.default[i],
                    ratio(r.default[i], r.thesis[i]),
                );
                if kept {
                    let _ = write!(
                        line,
                        " {:.d$} | {} |",
                        r.kept[i],
                        ratio(r.kept[i], r.thesis[i]),
                    );
                }
            }
            let _ = writeln!(s, "{line}");
        }
        let _ = writeln!(s, "\n![Table {0}]({1})\n", t.id, plot_name(&t.id));
    }
    s
}
