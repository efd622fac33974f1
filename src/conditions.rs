//! Crossing conditions on floating bridges — `normal`, `caution`, `risk` — and the assessment
//! of a crossing under one.
//!
//! A condition is a set of traffic rules (Standard Ribbon Bridge manual TM 5-5420-209-12, §2-24,
//! via `/work/shared/reference/mlc-vehicles.md`):
//!
//! | condition | placement | speed | clear spacing |
//! |---|---|---|---|
//! | normal | anywhere on the roadway | any; default the thesis Table 1.1 essential speed | ≥ 30.5 m |
//! | caution | centre line | ≤ 12.9 km/h | ≥ 45.7 m |
//! | risk | centre line | ≤ 4.8 km/h | one vehicle on the bridge |
//!
//! A request naming a condition may omit `speed_kmh`, `convoy.spacing_m` and `eccentricity_m`;
//! the condition fills them (speed: the condition's maximum, or for `normal` 25 km/h up to
//! MLC 30 and 16 km/h above; spacing: the condition's minimum). Explicit values that break the
//! rules are field errors naming the field and the condition.
//!
//! "Anywhere on the roadway" is assessed at the two extreme lateral positions the roadway
//! allows, `±(roadway width − vehicle width)/2`, and the worse one is reported ([`assess`]).
//! The solver places every vehicle of a column at one eccentricity, so a column of different
//! widths is placed at the narrowest vehicle's limit (wider vehicles are then modelled further
//! out than they can drive: the safe side). A vehicle of unknown width (not a catalogue class,
//! no `width_m`) is placed with its centre line on the roadway edge, again the safe side, with
//! a warning.

use serde::{Deserialize, Serialize};

use crate::fem::{self, Control, Outcome, SolveError, Verdict};
use crate::scenario::{
    BridgeSpec, Checker, DEFAULT_SPACING_M, Mode, Scenario, ScenarioRequest, ValidationErrors,
    Vehicle,
};

/// Clear spacing of a normal crossing [m] (100 ft; the classification tables assume it too).
pub const NORMAL_SPACING_M: f64 = DEFAULT_SPACING_M;
/// Clear spacing of a caution crossing, tail to head [m] (150 ft).
pub const CAUTION_SPACING_M: f64 = 45.7;
/// Highest speed of a caution crossing [km/h] (8 mph).
pub const CAUTION_MAX_SPEED_KMH: f64 = 12.9;
/// Highest speed of a risk crossing [km/h] (3 mph).
pub const RISK_MAX_SPEED_KMH: f64 = 4.8;
/// Roadway width of the Standard Ribbon Bridge [m] (the presets' roadway).
pub const SRB_ROADWAY_WIDTH_M: f64 = 4.09;

/// A crossing condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    Normal,
    Caution,
    Risk,
}

/// The traffic rules of a condition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rules {
    /// `true`: on the centre line; `false`: anywhere on the roadway.
    pub centre_line: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_kmh: Option<f64>,
    /// Least clear gap between successive vehicles [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_spacing_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_vehicles_on_bridge: Option<usize>,
}

impl Condition {
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Normal => "normal",
            Condition::Caution => "caution",
            Condition::Risk => "risk",
        }
    }

    pub fn rules(self) -> Rules {
        match self {
            Condition::Normal => Rules {
                centre_line: false,
                max_speed_kmh: None,
                min_spacing_m: Some(NORMAL_SPACING_M),
                max_vehicles_on_bridge: None,
            },
            Condition::Caution => Rules {
                centre_line: true,
                max_speed_kmh: Some(CAUTION_MAX_SPEED_KMH),
                min_spacing_m: Some(CAUTION_SPACING_M),
                max_vehicles_on_bridge: None,
            },
            Condition::Risk => Rules {
                centre_line: true,
                max_speed_kmh: Some(RISK_MAX_SPEED_KMH),
                min_spacing_m: None,
                max_vehicles_on_bridge: Some(1),
            },
        }
    }
}

/// What a condition set and why (echoed in the result).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Applied {
    pub rules: Rules,
    /// Speed used [km/h] (`None` in static mode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// Clear spacing used [m].
    pub spacing_m: f64,
    /// The lateral positions assessed: `[+e, −e]` for normal, `[0]` otherwise.
    pub eccentricities_m: Vec<f64>,
    pub roadway_width_m: Option<f64>,
    /// The width the eccentricity limit was computed with (`None`: unknown, taken as 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_width_m: Option<f64>,
    /// `(roadway − vehicle width)/2` for normal crossings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_limit_m: Option<f64>,
    /// Values the condition filled in, in words.
    pub filled: Vec<String>,
    pub warnings: Vec<String>,
}

/// A validated request: the scenario and every lateral position it must be assessed at.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub condition: Option<Condition>,
    /// The scenario at the first position (`eccentricities_m[0]`).
    pub scenario: Scenario,
    pub eccentricities_m: Vec<f64>,
    /// What the condition applied (`None` without a condition).
    pub applied: Option<Applied>,
}

impl Plan {
    pub(crate) fn new(
        condition: Option<Condition>,
        scenario: Scenario,
        eccentricities_m: Vec<f64>,
        applied: Option<Applied>,
    ) -> Self {
        Plan {
            condition,
            scenario,
            eccentricities_m,
            applied,
        }
    }

    /// One scenario per lateral position.
    pub fn cases(&self) -> Vec<Scenario> {
        self.eccentricities_m
            .iter()
            .map(|&e| Scenario {
                eccentricity_m: e,
                ..self.scenario.clone()
            })
            .collect()
    }
}

/// Validate a request against the built-in presets and plan its cases.
pub fn plan(req: &ScenarioRequest) -> Result<Plan, ValidationErrors> {
    plan_with(req, &|name| crate::presets::bridge(name))
}

/// Validate a request and plan its cases; `lookup` resolves a bridge name.
pub fn plan_with(
    req: &ScenarioRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<Plan, ValidationErrors> {
    req.plan_with(lookup)
}

fn fmt_num(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Apply a condition's rules to a request (called from scenario validation once the bridge
/// and the vehicles are resolved). Explicit values are checked, missing ones filled.
pub(crate) fn apply(
    cond: Condition,
    req: &ScenarioRequest,
    bridge: Option<&crate::scenario::Bridge>,
    base: &[Vehicle],
    count: usize,
    c: &mut Checker,
) -> Applied {
    let rules = cond.rules();
    let name = cond.as_str();
    let mut filled = Vec::new();
    let mut warnings = Vec::new();

    // How many vehicles go on the bridge.
    let n = base.len().saturating_mul(count);
    if let Some(max) = rules.max_vehicles_on_bridge
        && n > max
    {
        let field = if count > 1 {
            "convoy.count"
        } else {
            "vehicles"
        };
        c.fail(
            field,
            format!(
                "condition \"{name}\" allows {max} vehicle on the bridge, but this request puts {n} on it ({} in `vehicles` × convoy.count {count}); assess each vehicle as its own risk crossing, or use condition \"caution\"",
                base.len()
            ),
        );
    }

    // Spacing.
    let explicit_spacing = req.convoy.and_then(|cv| cv.spacing_m);
    let spacing_m = match (explicit_spacing, rules.min_spacing_m) {
        (Some(s), Some(min)) => {
            if s < min {
                c.fail(
                    "convoy.spacing_m",
                    format!(
                        "condition \"{name}\" needs at least {} m clear between vehicles, got {} m",
                        fmt_num(min),
                        fmt_num(s)
                    ),
                );
            }
            s
        }
        (Some(s), None) => s,
        (None, min) => {
            let s = min.unwrap_or(DEFAULT_SPACING_M);
            if n > 1 {
                filled.push(format!("spacing_m = {} (condition \"{name}\")", fmt_num(s)));
            }
            s
        }
    };

    // Speed (dynamic mode only).
    let mut speed_kmh = None;
    if req.mode == Mode::Dynamic {
        match (req.speed_kmh, rules.max_speed_kmh) {
            (Some(s), Some(max)) => {
                if s > max {
                    c.fail(
                        "speed_kmh",
                        format!(
                            "condition \"{name}\" allows at most {} km/h, got {} km/h",
                            fmt_num(max),
                            fmt_num(s)
                        ),
                    );
                }
                speed_kmh = Some(s);
            }
            (Some(s), None) => speed_kmh = Some(s),
            (None, Some(max)) => {
                speed_kmh = Some(max);
                filled.push(format!(
                    "speed_kmh = {} (condition \"{name}\": its maximum)",
                    fmt_num(max)
                ));
            }
            (None, None) => {
                // Normal: the thesis Table 1.1 essential speed of the heaviest class.
                let mut top = 0;
                let mut unknown = None;
                for (i, v) in base.iter().enumerate() {
                    match v
                        .class_id
                        .as_deref()
                        .and_then(crate::catalogue::get)
                        .filter(|k| (v.total_mass_kg() / (k.mass_t * 1000.0) - 1.0).abs() < 1e-9)
                    {
                        Some(k) => top = top.max(k.mlc),
                        None => unknown = unknown.or(Some(i)),
                    }
                }
                if let Some(i) = unknown {
                    c.fail(
                        "speed_kmh",
                        format!(
                            "condition \"{name}\" takes its speed from the vehicle class (thesis Table 1.1: 25 km/h up to MLC 30, 16 km/h above), but vehicles[{i}] is not an unscaled catalogue class: give speed_kmh"
                        ),
                    );
                } else {
                    let s = crate::catalogue::essential_speed_kmh(top);
                    speed_kmh = Some(s);
                    filled.push(format!(
                        "speed_kmh = {} (condition \"{name}\": thesis Table 1.1 essential speed for MLC {top})",
                        fmt_num(s)
                    ));
                }
            }
        }
    }

    // Lateral placement.
    let roadway = bridge.map(|b| b.roadway_width_m);
    for (i, v) in base.iter().enumerate() {
        if let (Some(w), Some(r)) = (v.width_m, roadway)
            && w > r
        {
            c.fail(
                format!("vehicles[{i}]"),
                format!(
                    "{} is {} m wide, wider than the {} m roadway (bridge.roadway_width_m): it cannot cross under condition \"{name}\"",
                    v.name,
                    fmt_num(w),
                    fmt_num(r)
                ),
            );
        }
    }
    let mut vehicle_width_m = None;
    let mut eccentricity_limit_m = None;
    let eccentricities_m = if rules.centre_line {
        if let Some(e) = req.eccentricity_m
            && e != 0.0
        {
            c.fail(
                "eccentricity_m",
                format!(
                    "condition \"{name}\" keeps vehicles on the centre line: eccentricity_m must be 0 or omitted, got {} m",
                    fmt_num(e)
                ),
            );
        }
        vec![0.0]
    } else {
        let widths: Vec<Option<f64>> = base.iter().map(|v| v.width_m).collect();
        let w = if widths.iter().all(Option::is_some) {
            widths.iter().flatten().copied().reduce(f64::min)
        } else {
            None
        };
        if let Some(i) = widths.iter().position(Option::is_none) {
            warnings.push(format!(
                "vehicles[{i}] has no known width (give width_m): a normal crossing places it with its centre line on the roadway edge"
            ));
        }
        if let (Some(wmin), Some(wmax)) = (w, widths.iter().flatten().copied().reduce(f64::max))
            && wmax - wmin > 1e-9
        {
            warnings.push(format!(
                "the column's vehicles are {}–{} m wide; all are placed at the narrowest one's extreme position (the solver uses one eccentricity per crossing)",
                fmt_num(wmin),
                fmt_num(wmax)
            ));
        }
        vehicle_width_m = w;
        if let Some(e) = req.eccentricity_m {
            c.fail(
                "eccentricity_m",
                format!(
                    "condition \"{name}\" lets vehicles use the whole roadway and is assessed at both extreme eccentricities; omit eccentricity_m (got {} m), or omit condition to assess one lateral position",
                    fmt_num(e)
                ),
            );
        }
        match roadway {
            Some(r) => {
                let e = ((r - w.unwrap_or(0.0)) / 2.0).max(0.0);
                eccentricity_limit_m = Some(e);
                filled.push(format!(
                    "eccentricity_m = ±{} (condition \"{name}\": (roadway {} m − vehicle width {} m)/2)",
                    fmt_num(e),
                    fmt_num(r),
                    w.map_or("unknown, taken as 0".to_string(), fmt_num)
                ));
                if e > 0.0 { vec![e, -e] } else { vec![0.0] }
            }
            None => vec![0.0],
        }
    };

    Applied {
        rules,
        speed_kmh,
        spacing_m,
        eccentricities_m,
        roadway_width_m: roadway,
        vehicle_width_m,
        eccentricity_limit_m,
        filled,
        warnings,
    }
}

/// One lateral position's result, summarised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    pub eccentricity_m: f64,
    pub verdict: Verdict,
    pub freeboard_utilisation: f64,
    pub max_deflection_m: f64,
    pub max_edge_deflection_m: f64,
    pub max_moment_knm: f64,
    pub max_torsion_knm: f64,
}

impl CaseSummary {
    fn of(o: &Outcome) -> Self {
        CaseSummary {
            eccentricity_m: o.eccentricity_m,
            verdict: o.verdict,
            freeboard_utilisation: o.freeboard_utilisation,
            max_deflection_m: o.max_deflection_m,
            max_edge_deflection_m: o.max_edge_deflection_m,
            max_moment_knm: o.max_moment_knm,
            max_torsion_knm: o.max_torsion_knm,
        }
    }
}

/// The condition part of a result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConditionReport {
    pub condition: Condition,
    #[serde(flatten)]
    pub applied: Applied,
    /// The eccentricity of the reported (worse) case.
    pub governing_eccentricity_m: f64,
    /// Every case assessed, in plan order.
    pub cases: Vec<CaseSummary>,
}

/// A crossing's result: the governing [`Outcome`] (flattened, so the JSON is the outcome's
/// with two more fields) and, under a condition, what the condition set and every case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assessment {
    /// The condition assessed under (`None`: the request's own placement).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<Condition>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition_report: Option<ConditionReport>,
    #[serde(flatten)]
    pub outcome: Outcome,
}

/// Whether `a` is a worse outcome than `b`: NO-GO before GO, then the higher freeboard
/// utilisation, then the larger bending moment. Ties keep `b` (the earlier case).
pub fn is_worse(a: &Outcome, b: &Outcome) -> bool {
    let rank = |v: Verdict| match v {
        Verdict::NoGo => 1,
        Verdict::Go => 0,
    };
    match rank(a.verdict).cmp(&rank(b.verdict)) {
        std::cmp::Ordering::Greater => return true,
        std::cmp::Ordering::Less => return false,
        std::cmp::Ordering::Equal => {}
    }
    if a.freeboard_utilisation != b.freeboard_utilisation {
        return a.freeboard_utilisation > b.freeboard_utilisation;
    }
    a.max_moment_knm > b.max_moment_knm
}

/// Assess every case of a plan (one solver run per lateral position, sharing the prepared
/// bridge) and report the worse, naming the condition and the governing eccentricity.
pub fn assess(plan: &Plan, ctl: &Control) -> Result<Assessment, SolveError> {
    let cases = plan.cases();
    let prepared = fem::prepare(&plan.scenario.bridge, &plan.scenario.analysis)?;
    let n = cases.len() as f64;
    let mut outcomes = Vec::with_capacity(cases.len());
    for (i, s) in cases.iter().enumerate() {
        let scaled = |f: f64| ctl.report((i as f64 + f) / n);
        let sub = Control {
            progress: if ctl.progress.is_some() {
                Some(&scaled)
            } else {
                None
            },
            cancel: ctl.cancel,
        };
        outcomes.push(fem::assess_prepared(&prepared, s, &sub)?);
    }
    let mut gov = 0;
    for i in 1..outcomes.len() {
        if is_worse(&outcomes[i], &outcomes[gov]) {
            gov = i;
        }
    }
    let summaries: Vec<CaseSummary> = outcomes.iter().map(CaseSummary::of).collect();
    let mut outcome = outcomes.swap_remove(gov);
    let report = match (plan.condition, &plan.applied) {
        (Some(cond), Some(applied)) => {
            outcome.warnings.extend(applied.warnings.iter().cloned());
            outcome.verdict_reason = format!(
                "{} (condition \"{}\", {} {} m)",
                outcome.verdict_reason,
                cond.as_str(),
                if summaries.len() > 1 {
                    "worse of the extreme eccentricities, governing"
                } else {
                    "eccentricity"
                },
                fmt_num(outcome.eccentricity_m)
            );
            Some(ConditionReport {
                condition: cond,
                applied: applied.clone(),
                governing_eccentricity_m: outcome.eccentricity_m,
                cases: summaries,
            })
        }
        _ => None,
    };
    Ok(Assessment {
        condition: plan.condition,
        condition_report: report,
        outcome,
    })
}
