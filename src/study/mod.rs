//! Capacity studies: the bridge's crossing card — which vehicle classes may cross under which
//! condition and current, how fast, and how close in a convoy.
//!
//! A study is many assessments of one bridge, each made by the one planner (`plan`): the
//! answer for a class at a speed is the planner's governing verdict of the assessment
//! `{bridge, vehicle_class, condition, speed_kmh, current}` — the same cases, refinement and
//! utilisation that `POST /v1/assessments` with that body gets. On top of those verdicts:
//!
//! - **highest permitted speed** ([`rule::highest_permitted`]): per class × condition ×
//!   current ("a line"), the largest speed of the study grid (`speed_step_kmh` up to
//!   `max_speed_kmh`, capped by the condition's own limit, the cap itself the last point)
//!   such that the assessment at it and at every lower grid speed is GO. Each assessment
//!   already covers the planner's 2.5 km/h grid below its speed and the peaks its refinement
//!   finds; requiring every lower study speed too makes a NO-GO anywhere below final.
//! - **pruning** ([`rule::next_speed`]): speeds are solved in ascending order and a line stops
//!   at its first NO-GO — no higher speed can be permitted by the rule above, so none is
//!   solved, and a speed that was not solved is never permitted. No other pruning: every
//!   class the study reports was solved.
//! - **convoys** (normal condition, `spacings_m`): at the class's permitted speed, spacings
//!   are solved largest first until the first NO-GO; the smallest spacing such that it and
//!   every larger grid spacing are GO is reported with the column's throughput.
//! - **the card** ([`card`]): per condition and current, the heaviest tracked and the
//!   heaviest wheeled class with a permitted speed.
//!
//! Pure: the crossing solve comes in as a callback ([`crate::plan::SolveCase`]), so the
//! service puts its outcome cache and the CLI its threads behind it; this module imports the
//! planner and below, never the service.

pub mod rule;

use serde::{Deserialize, Serialize};

use crate::catalogue::{self, Kind};
use crate::conditions::Condition;
use crate::fem::{Control, SolveError, Verdict};
use crate::limits;
use crate::permit::{self, Coverage};
use crate::plan::cases::TOLERANCE;
use crate::plan::{self, SolveCase, Summary};
use crate::request::{
    AnalysisSpec, BridgeRef, BridgeSpec, ConvoySpec, FieldError, ScenarioRequest, ValidationErrors,
};
pub use rule::Step;

/// Default grid step of a study [km/h] (the planner's own grid).
pub const DEFAULT_SPEED_STEP_KMH: f64 = 2.5;
/// Default top speed of a study [km/h].
pub const DEFAULT_MAX_SPEED_KMH: f64 = 45.0;

/// `POST /v1/capacity-studies` and `pontoon card`: what to study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyRequest {
    /// A preset name, a registered bridge id, or an inline bridge.
    pub bridge: BridgeRef,
    /// Catalogue class ids (default: the whole catalogue).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_classes: Option<Vec<String>>,
    /// Default: normal, caution, risk.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<Vec<Condition>>,
    /// Maximum current velocities [m/s] (default `[0]`: still water).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub currents_ms: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_step_kmh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_kmh: Option<f64>,
    /// Clear gaps for the convoy study [m] (normal condition only; none: no convoy study).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacings_m: Option<Vec<f64>>,
    /// Analysis settings of every assessment (as in an assessment request).
    #[serde(default, skip_serializing_if = "is_default")]
    pub analysis: AnalysisSpec,
    /// The uncertain inputs' ranges of every assessment (as in an assessment request).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::request::UncertaintySpec>,
}

fn is_default(a: &AnalysisSpec) -> bool {
    *a == AnalysisSpec::default()
}

/// Parse a study request with the JSON path of any error (`""`: the body itself).
pub fn parse_study(text: &str) -> Result<StudyRequest, ValidationErrors> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        ValidationErrors::single(
            if path == "." { String::new() } else { path },
            e.into_inner().to_string(),
        )
    })
}

/// One class × condition × current of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Line {
    pub index: usize,
    pub vehicle_class: String,
    pub condition: Condition,
    pub current_ms: f64,
    /// The study grid of this line, ascending, the condition's cap the last point.
    pub speeds_kmh: Vec<f64>,
}

/// A validated study: its lines and the spacing grid.
#[derive(Debug, Clone)]
pub struct Study {
    pub request: StudyRequest,
    pub lines: Vec<Line>,
    /// Ascending, without duplicates.
    pub spacings_m: Vec<f64>,
    /// The most assessments the study can make (every line's speeds, and its spacings).
    pub max_assessments: usize,
}

/// The study grid up to `cap`: `step`, 2·`step`, … strictly below `cap`, then `cap`.
pub fn speed_grid(step: f64, cap: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = 1u32;
    while f64::from(k) * step < cap - TOLERANCE {
        // Rounded to the planner's stored precision so 3 × 0.1 prints as 0.3.
        out.push(((f64::from(k) * step) * 1e6).round() / 1e6);
        k += 1;
    }
    out.push(cap);
    out
}

fn range(errs: &mut Vec<FieldError>, field: String, x: f64, lo: f64, hi: f64) {
    if !(x.is_finite() && x >= lo && x <= hi) {
        errs.push(FieldError {
            field,
            message: format!("must be >= {lo} and <= {hi}, got {x}"),
        });
    }
}

impl Study {
    /// Validate the study's own fields and build its lines (the assessments themselves are
    /// planned, and priced, by [`admit`]).
    pub fn new(request: &StudyRequest) -> Result<Study, ValidationErrors> {
        let mut errs = Vec::new();
        let classes: Vec<String> = match &request.vehicle_classes {
            None => catalogue::all().iter().map(|c| c.id.clone()).collect(),
            Some(v) => {
                if v.is_empty() || v.len() > limits::MAX_STUDY_CLASSES {
                    errs.push(FieldError {
                        field: "vehicle_classes".into(),
                        message: format!(
                            "give 1 to {} catalogue class ids, or omit it for the whole catalogue",
                            limits::MAX_STUDY_CLASSES
                        ),
                    });
                }
                let mut out: Vec<String> = Vec::new();
                for (i, id) in v.iter().enumerate() {
                    match catalogue::get(id) {
                        Some(c) if !out.contains(&c.id) => out.push(c.id.clone()),
                        Some(_) => {}
                        None => errs.push(FieldError {
                            field: format!("vehicle_classes[{i}]"),
                            message: format!(
                                "unknown vehicle class {id:?}; one of {}",
                                catalogue::ids().join(", ")
                            ),
                        }),
                    }
                }
                out
            }
        };
        let mut conditions: Vec<Condition> = request
            .conditions
            .clone()
            .unwrap_or_else(|| vec![Condition::Normal, Condition::Caution, Condition::Risk]);
        conditions.dedup();
        if conditions.is_empty() {
            errs.push(FieldError {
                field: "conditions".into(),
                message: "give at least one of normal, caution, risk, or omit it for all three"
                    .into(),
            });
        }
        let currents = request.currents_ms.clone().unwrap_or_else(|| vec![0.0]);
        if currents.is_empty() || currents.len() > limits::MAX_STUDY_CURRENTS {
            errs.push(FieldError {
                field: "currents_ms".into(),
                message: format!(
                    "give 1 to {} current velocities, or omit it for still water",
                    limits::MAX_STUDY_CURRENTS
                ),
            });
        }
        for (i, &c) in currents.iter().enumerate() {
            range(
                &mut errs,
                format!("currents_ms[{i}]"),
                c,
                0.0,
                limits::MAX_STUDY_CURRENT_MS,
            );
        }
        let step = request.speed_step_kmh.unwrap_or(DEFAULT_SPEED_STEP_KMH);
        range(
            &mut errs,
            "speed_step_kmh".into(),
            step,
            limits::MIN_STUDY_SPEED_STEP_KMH,
            limits::MAX_STUDY_SPEED_STEP_KMH,
        );
        let top = request.max_speed_kmh.unwrap_or(DEFAULT_MAX_SPEED_KMH);
        range(
            &mut errs,
            "max_speed_kmh".into(),
            top,
            limits::MIN_SPEED_KMH.max(step.min(limits::MAX_STUDY_SPEED_STEP_KMH)),
            crate::request::MAX_SPEED_KMH,
        );
        let mut spacings = request.spacings_m.clone().unwrap_or_default();
        if spacings.len() > limits::MAX_STUDY_SPACINGS {
            errs.push(FieldError {
                field: "spacings_m".into(),
                message: format!("at most {} spacings", limits::MAX_STUDY_SPACINGS),
            });
        }
        for (i, &s) in spacings.iter().enumerate() {
            range(
                &mut errs,
                format!("spacings_m[{i}]"),
                s,
                limits::MIN_STUDY_SPACING_M,
                limits::MAX_STUDY_SPACING_M,
            );
        }
        if !spacings.is_empty() && !conditions.contains(&Condition::Normal) {
            errs.push(FieldError {
                field: "spacings_m".into(),
                message:
                    "the convoy study runs under the normal condition; add \"normal\" to conditions"
                        .into(),
            });
        }
        if !errs.is_empty() {
            return Err(ValidationErrors { errors: errs });
        }
        spacings.sort_by(f64::total_cmp);
        spacings.dedup_by(|a, b| (*a - *b).abs() <= TOLERANCE);

        let mut lines = Vec::new();
        let mut max_assessments = 0usize;
        for class in &classes {
            for &condition in &conditions {
                for &current_ms in &currents {
                    let cap = condition.rules().max_speed_kmh.map_or(top, |c| c.min(top));
                    let speeds_kmh = speed_grid(step, cap);
                    max_assessments += speeds_kmh.len();
                    if condition == Condition::Normal {
                        max_assessments += spacings.len();
                    }
                    lines.push(Line {
                        index: lines.len(),
                        vehicle_class: class.clone(),
                        condition,
                        current_ms,
                        speeds_kmh,
                    });
                }
            }
        }
        if lines.len() > limits::MAX_STUDY_LINES || max_assessments > limits::MAX_STUDY_ASSESSMENTS
        {
            return Err(ValidationErrors::single(
                "vehicle_classes",
                format!(
                    "the study has {} class × condition × current lines and up to {max_assessments} assessments; at most {} lines and {} assessments per study (limits `max_study_lines`, `max_study_assessments`): fewer classes, conditions, currents or spacings, or a coarser speed_step_kmh",
                    lines.len(),
                    limits::MAX_STUDY_LINES,
                    limits::MAX_STUDY_ASSESSMENTS
                ),
            ));
        }
        Ok(Study {
            request: request.clone(),
            lines,
            spacings_m: spacings,
            max_assessments,
        })
    }

    /// The assessment of `line` at `speed_kmh` (the vehicle alone), exactly as a client would
    /// submit it to `POST /v1/assessments`.
    pub fn request(&self, line: &Line, speed_kmh: f64) -> ScenarioRequest {
        let mut v = serde_json::json!({
            "bridge": self.request.bridge,
            "vehicles": [{"vehicle_class": line.vehicle_class}],
            "condition": line.condition,
            "speed_kmh": speed_kmh,
        });
        if line.current_ms > 0.0 {
            v["current"] = serde_json::json!({"velocity_ms": line.current_ms});
        }
        if !is_default(&self.request.analysis) {
            v["analysis"] = serde_json::to_value(self.request.analysis).expect("analysis");
        }
        if let Some(u) = &self.request.uncertainty {
            v["uncertainty"] = serde_json::to_value(u).expect("uncertainty");
        }
        serde_json::from_value(v).expect("a study's request is well-formed")
    }
}

/// A convoy of `explicit` (a planned request: condition made explicit) at clear gap `gap_m`:
/// enough vehicles that the bridge is full at once — ⌊L / (span + gap)⌋ + 2 — within the
/// column limit.
pub fn convoy_request(
    explicit: &ScenarioRequest,
    bridge_length_m: f64,
    gap_m: f64,
) -> ScenarioRequest {
    let span = class_span_m(explicit);
    let n = ((bridge_length_m / (span + gap_m)).floor() as usize + 2)
        .min(limits::MAX_COLUMN_VEHICLES / explicit.vehicles.len().max(1));
    ScenarioRequest {
        convoy: Some(ConvoySpec {
            count: n,
            spacing_m: Some(gap_m),
        }),
        ..explicit.clone()
    }
}

/// First to last axle of the request's (single) catalogue vehicle [m].
fn class_span_m(req: &ScenarioRequest) -> f64 {
    req.vehicles
        .first()
        .and_then(|v| v.vehicle_class.as_ref())
        .and_then(|c| c.resolve())
        .map_or(0.0, |c| {
            c.axle_positions_behind_front_m()
                .last()
                .copied()
                .unwrap_or(0.0)
        })
}

/// One assessment as a study needs it: the planner's summary, the request with its condition
/// made explicit, and the permit coverage a GO would carry.
#[derive(Debug, Clone)]
pub struct Assessed {
    pub request: ScenarioRequest,
    pub summary: Summary,
    pub explicit: ScenarioRequest,
    pub bridge_length_m: f64,
}

/// Summaries of assessments already made, by their plan. The planner is deterministic on a
/// plan — the same cases solve to the same outcomes (the outcome cache relies on it too), the
/// refinement picks the same speeds, the same case governs — so a summary memoised for the
/// same request, plan and solver build is exactly the one executing the plan would give. The
/// service and `pontoon card` put the outcome cache behind it (`jobs::cache`), keyed by a
/// content hash of the request, every planned case's resolved scenario and the solver build.
pub trait SummaryMemo {
    fn get(&self, request: &ScenarioRequest, plan: &plan::Plan) -> Option<Summary>;
    fn put(&self, request: &ScenarioRequest, plan: &plan::Plan, summary: &Summary);
}

/// No memo: every assessment is executed.
pub struct NoMemo;

impl SummaryMemo for NoMemo {
    fn get(&self, _: &ScenarioRequest, _: &plan::Plan) -> Option<Summary> {
        None
    }
    fn put(&self, _: &ScenarioRequest, _: &plan::Plan, _: &Summary) {}
}

/// Plan, solve (through `solve`) and summarise one assessment — `pontoon assess` and the job
/// service do exactly this with the solver itself as `solve`; `memo` answers a plan it has
/// seen before without executing it ([`SummaryMemo`]).
/// `Ok(Err(reason))`: the planner refused the request before solving (a class too wide for
/// the condition's roadway, say) — the class is not permitted, for that reason.
pub fn assess(
    request: &ScenarioRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
    ctl: &Control,
    memo: &dyn SummaryMemo,
    solve: &mut SolveCase<'_>,
) -> Result<Result<Assessed, String>, SolveError> {
    let p = match plan::plan_with(request, lookup) {
        Ok(p) => p,
        Err(e) => return Ok(Err(e.to_string())),
    };
    let summary = match memo.get(request, &p) {
        Some(s) => {
            ctl.report(1.0);
            s
        }
        None => {
            let solved = plan::execute_with(&p, ctl, solve)?;
            let s = plan::summarise(&p, &solved);
            memo.put(request, &p, &s);
            s
        }
    };
    Ok(Ok(Assessed {
        request: request.clone(),
        summary,
        explicit: p.request.clone(),
        bridge_length_m: p.requested().bridge.length_m,
    }))
}

fn refused(speed_kmh: f64, spacing_m: Option<f64>, reason: String) -> Step {
    Step {
        speed_kmh,
        spacing_m,
        go: false,
        utilisation: None,
        daf_deflection: None,
        governing_case: String::new(),
        reason: format!("refused before solving: {reason}"),
        not_robust: None,
        vehicles: None,
    }
}

/// One assessment as [`run_line`] calls it: normally [`assess`] with the caller's solve.
pub type AssessFn<'a> =
    dyn FnMut(&ScenarioRequest) -> Result<Result<Assessed, String>, SolveError> + 'a;

/// A GO assessment a study issues a permit for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyPermit {
    /// The assessment as submitted (the permit's vehicle and bridge names come from it).
    pub request: ScenarioRequest,
    pub coverage: Coverage,
    /// The planner's summary of that assessment.
    pub summary: Summary,
}

/// What one line's run leaves: every assessment made, in order, the permits, and the response
/// against speed of its last assessment of the vehicle alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineResult {
    pub line: usize,
    pub steps: Vec<Step>,
    pub permits: Vec<StudyPermit>,
    /// [`curve`] of the line's last assessment of the vehicle alone (it solved every speed below
    /// its own), empty when every assessment was refused before solving.
    #[serde(default)]
    pub curve: Vec<SpeedPoint>,
    /// That assessment's freeboard limit (a fraction of the depth).
    #[serde(default)]
    pub freeboard_limit: Option<f64>,
}

/// One speed of a class's response (the card's plots): the worst, over the cases the planner
/// solved at that speed (both lateral positions, with and without the current), of the
/// utilisation and the deflection DAF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedPoint {
    pub speed_kmh: f64,
    /// Every case solved at this speed is GO.
    pub go: bool,
    /// `None`: some case's utilisation is not finite (that case is NO-GO).
    pub utilisation: Option<f64>,
    pub daf_deflection: Option<f64>,
    /// A speed the planner's refinement solved between grid speeds.
    pub refined: bool,
}

/// The response of an assessment against speed: one point per speed it solved (its bounding
/// cases and its refinement solves), ascending; a speed's point is the worst of its cases.
pub fn curve(s: &Summary) -> Vec<SpeedPoint> {
    let mut out: Vec<SpeedPoint> = Vec::new();
    let cases = s
        .cases
        .iter()
        .map(|c| (c, false))
        .chain(s.refined_cases.iter().map(|c| (c, true)));
    for (c, refined) in cases {
        let Some(v) = c.speed_kmh else { continue };
        let u = c.freeboard_utilisation;
        let p = match out
            .iter_mut()
            .find(|p| (p.speed_kmh - v).abs() <= TOLERANCE)
        {
            Some(p) => p,
            None => {
                out.push(SpeedPoint {
                    speed_kmh: v,
                    go: true,
                    utilisation: Some(f64::NEG_INFINITY),
                    daf_deflection: None,
                    refined,
                });
                out.last_mut().expect("just pushed")
            }
        };
        p.go &= c.verdict == Verdict::Go;
        p.refined &= refined;
        p.utilisation = match p.utilisation {
            Some(w) if u.is_finite() => Some(w.max(u)),
            _ => None,
        };
        if let Some(d) = c.daf_deflection.filter(|d| d.is_finite()) {
            p.daf_deflection = Some(p.daf_deflection.map_or(d, |e: f64| e.max(d)));
        }
    }
    out.sort_by(|a, b| a.speed_kmh.total_cmp(&b.speed_kmh));
    out
}

fn step_of(a: &Assessed, speed_kmh: f64, spacing_m: Option<f64>) -> Step {
    let s = &a.summary;
    Step {
        speed_kmh,
        spacing_m,
        go: s.verdict == Verdict::Go,
        utilisation: Some(s.robust_utilisation()).filter(|u| u.is_finite()),
        daf_deflection: s.daf_deflection,
        governing_case: s.governing_case.label.clone(),
        reason: s.verdict_reason.clone(),
        not_robust: s
            .robust
            .as_ref()
            .filter(|r| r.verdict == crate::plan::robust::RobustVerdict::NoGoNotRobust)
            .map(|r| Box::new(r.clone())),
        vehicles: s.cases.iter().map(|c| c.convoy_count).max(),
    }
}

fn permit_of(a: &Assessed, condition: Condition) -> Option<StudyPermit> {
    if a.summary.verdict != Verdict::Go {
        return None;
    }
    let coverage = permit::coverage(&a.explicit)?;
    permit::RobustCoverage::of(&a.summary)?;
    Some(StudyPermit {
        request: a.request.clone(),
        coverage: Coverage {
            condition: Some(condition.as_str().to_string()),
            robust: permit::RobustCoverage::of(&a.summary),
            ..coverage
        },
        summary: a.summary.clone(),
    })
}

/// Run one line: the vehicle alone's speeds ascending until the first NO-GO
/// ([`rule::next_speed`]); then, under the normal condition with a permitted speed, for each
/// grid spacing the column's speeds ascending the same way, up to the vehicle alone's permitted
/// speed (a column's assessment contains the vehicle alone, so it cannot be GO above it).
/// `assess` makes one assessment (normally [`assess`] with the caller's cached solve). The
/// permits are the GO assessment at the highest permitted speed of the vehicle alone and of
/// each column.
pub fn run_line(
    study: &Study,
    line: &Line,
    assess: &mut AssessFn<'_>,
) -> Result<LineResult, SolveError> {
    let mut steps = Vec::new();
    // The vehicle alone's GO assessments, in speed order (a column at a speed is planned from
    // the explicit request of the vehicle alone at that speed).
    let mut alone: Vec<Assessed> = Vec::new();
    let (mut curve_of_last, mut freeboard_limit) = (Vec::new(), None);
    while let Some(v) = rule::next_speed(&line.speeds_kmh, &steps) {
        match assess(&study.request(line, v))? {
            Ok(a) => {
                steps.push(step_of(&a, v, None));
                curve_of_last = curve(&a.summary);
                freeboard_limit = Some(a.summary.freeboard_limit);
                if a.summary.verdict == Verdict::Go {
                    alone.push(a);
                }
            }
            // A refusal ends the line like a NO-GO: nothing above it is permitted.
            Err(why) => steps.push(refused(v, None, why)),
        }
    }
    let mut permits = Vec::new();
    let permitted = rule::highest_permitted(&line.speeds_kmh, &steps);
    if let Some(k) = permitted {
        let a = &alone[k];
        permits.extend(permit_of(a, line.condition));
        if line.condition == Condition::Normal {
            let cap = &line.speeds_kmh[..=k];
            for &s in &study.spacings_m {
                let mut top: Option<Assessed> = None;
                while let Some(v) = rule::next_speed_at(cap, Some(s), &steps) {
                    let i = cap
                        .iter()
                        .position(|&x| (x - v).abs() <= TOLERANCE)
                        .expect("a grid speed");
                    let base = &alone[i];
                    match assess(&convoy_request(&base.explicit, base.bridge_length_m, s))? {
                        Ok(c) => {
                            steps.push(step_of(&c, v, Some(s)));
                            if c.summary.verdict == Verdict::Go {
                                top = Some(c);
                            }
                        }
                        Err(why) => steps.push(refused(v, Some(s), why)),
                    }
                }
                if rule::highest_permitted_at(cap, Some(s), &steps).is_some()
                    && let Some(c) = &top
                {
                    permits.extend(permit_of(c, line.condition));
                }
            }
        }
    }
    Ok(LineResult {
        line: line.index,
        steps,
        permits,
        curve: curve_of_last,
        freeboard_limit,
    })
}

/// A column of one class at one grid spacing (the contract's `classes[].columns[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnResult {
    /// Clear gap between the vehicles [m].
    pub spacing_m: f64,
    /// Vehicles in the column assessed (the bridge full of it).
    pub vehicles: usize,
    /// Highest grid speed such that it and every lower one are GO for the column (`null`: not
    /// permitted at the slowest).
    pub max_speed_kmh: Option<f64>,
    /// The column's governing (robust) utilisation at `max_speed_kmh`.
    pub utilisation: Option<f64>,
    /// Vehicles per hour past a point at `max_speed_kmh`.
    pub vehicles_per_hour: Option<f64>,
    /// The next grid speed, solved NO-GO (`null`: the vehicle alone's permitted speed reached).
    pub nogo_speed_kmh: Option<f64>,
    pub reason: String,
}

/// One class × condition × current of a finished study (the contract's `classes[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassResult {
    pub vehicle_class: String,
    pub kind: Kind,
    pub mlc: u32,
    pub condition: Condition,
    pub current_ms: f64,
    /// `null`: not permitted (even the slowest speed fails; see `reason`).
    pub max_speed_kmh: Option<f64>,
    /// Governing utilisation at `max_speed_kmh` (not permitted: at the speed that failed;
    /// `null` when the class was refused before solving).
    pub utilisation: Option<f64>,
    pub daf_deflection: Option<f64>,
    pub governing_case: String,
    pub reason: String,
    /// The next grid speed above `max_speed_kmh`, solved NO-GO (`null`: the cap was reached).
    pub nogo_speed_kmh: Option<f64>,
    pub nogo_utilisation: Option<f64>,
    /// The column that moves the most vehicles per hour of those permitted (`null`: no
    /// convoy study, or no column permitted): its spacing, speed and throughput.
    #[serde(default)]
    pub column: Option<ColumnResult>,
    /// Every grid spacing's column (empty without a convoy study).
    #[serde(default)]
    pub columns: Vec<ColumnResult>,
    /// Assessments made on this line.
    pub assessments: usize,
    /// Utilisation and DAF against speed, from the line's last assessment of the vehicle
    /// alone ([`curve`]): every grid speed up to the highest assessed and the refined peaks.
    #[serde(default)]
    pub speeds: Vec<SpeedPoint>,
    /// The freeboard limit the utilisation is judged against (a fraction of the depth).
    #[serde(default)]
    pub freeboard_limit: Option<f64>,
    /// The line was cut by robustness: its first NO-GO speed is GO at the nominal inputs and
    /// NO-GO across the uncertain inputs' box; that robust verdict (worst point, tornado).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cut_by_robustness: Option<crate::plan::robust::Robust>,
}

/// The heaviest permitted class of one kind on the card.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CardClass {
    pub vehicle_class: String,
    pub mlc: u32,
    pub max_speed_kmh: f64,
}

/// One row of the card (the contract's `card[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CardEntry {
    pub condition: Condition,
    pub current_ms: f64,
    pub heaviest_tracked: Option<CardClass>,
    pub heaviest_wheeled: Option<CardClass>,
}

/// A finished study's `result`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyResult {
    pub classes: Vec<ClassResult>,
    pub card: Vec<CardEntry>,
    /// Crossings solved by this study.
    pub cases_solved: u64,
    /// Crossings whose outcome was reused (the outcome cache).
    pub cases_reused: u64,
    pub wall_s: f64,
}

/// The class result of a finished line.
pub fn class_result(study: &Study, line: &Line, r: &LineResult) -> ClassResult {
    let class = catalogue::get(&line.vehicle_class).expect("validated class");
    let speeds: Vec<&Step> = r.steps.iter().filter(|s| s.spacing_m.is_none()).collect();
    let permitted = rule::highest_permitted(&line.speeds_kmh, &r.steps);
    let nogo = speeds.iter().find(|s| !s.go).copied();
    let at: Option<&Step> = permitted
        .and_then(|k| {
            speeds
                .iter()
                .find(|s| (s.speed_kmh - line.speeds_kmh[k]).abs() <= TOLERANCE)
                .copied()
        })
        .or(nogo);
    let max_speed_kmh = permitted.map(|k| line.speeds_kmh[k]);
    let mut reason = match (max_speed_kmh, nogo) {
        (Some(v), Some(n)) => format!(
            "GO at every grid speed up to {v} km/h; NO-GO at {} km/h: {}",
            n.speed_kmh, n.reason
        ),
        (Some(v), None) => format!(
            "GO at every grid speed up to {v} km/h, the {} cap",
            if line.condition == Condition::Normal {
                "study's".to_string()
            } else {
                format!("{} condition's", line.condition.as_str())
            }
        ),
        (None, Some(n)) if n.utilisation.is_none() && n.governing_case.is_empty() => {
            format!("not permitted: {}", n.reason)
        }
        (None, Some(n)) => format!(
            "not permitted: NO-GO at the slowest grid speed {} km/h: {}",
            n.speed_kmh, n.reason
        ),
        (None, None) => "not permitted: no speed was solved".to_string(),
    };
    let span = class
        .axle_positions_behind_front_m()
        .last()
        .copied()
        .unwrap_or(0.0);
    let mut columns = Vec::new();
    if let (Some(k), false, Condition::Normal) =
        (permitted, study.spacings_m.is_empty(), line.condition)
    {
        let cap = &line.speeds_kmh[..=k];
        for &s in &study.spacings_m {
            let mine: Vec<&Step> = r
                .steps
                .iter()
                .filter(|x| x.spacing_m.is_some_and(|m| (m - s).abs() <= TOLERANCE))
                .collect();
            let kc = rule::highest_permitted_at(cap, Some(s), &r.steps);
            let v = kc.map(|i| cap[i]);
            let at_v = v.and_then(|v| {
                mine.iter()
                    .find(|x| (x.speed_kmh - v).abs() <= TOLERANCE)
                    .copied()
            });
            let fail = mine.iter().find(|x| !x.go).copied();
            let vehicles = mine.first().and_then(|x| x.vehicles).unwrap_or(0);
            columns.push(ColumnResult {
                spacing_m: s,
                vehicles,
                max_speed_kmh: v,
                utilisation: at_v.and_then(|x| x.utilisation),
                vehicles_per_hour: v.map(|v| rule::vehicles_per_hour(v, span, s)),
                nogo_speed_kmh: fail.map(|x| x.speed_kmh),
                reason: match (v, fail) {
                    (Some(v), Some(f)) => format!(
                        "GO at every grid speed up to {v} km/h; NO-GO at {} km/h: {}",
                        f.speed_kmh, f.reason
                    ),
                    (Some(v), None) => format!(
                        "GO at every grid speed up to {v} km/h, the vehicle alone's permitted speed"
                    ),
                    (None, Some(f)) => format!(
                        "not permitted: NO-GO at the slowest grid speed {} km/h: {}",
                        f.speed_kmh, f.reason
                    ),
                    (None, None) => "not permitted: no speed was solved".into(),
                },
            });
        }
        let pairs: Vec<(f64, Option<f64>)> = columns
            .iter()
            .map(|c| (c.spacing_m, c.max_speed_kmh))
            .collect();
        match rule::best_column(&pairs, span) {
            Some(i) => {
                let c = &columns[i];
                reason.push_str(&format!(
                    "; columns: {} m at {} km/h moves the most, {:.0} vehicles/h",
                    c.spacing_m,
                    c.max_speed_kmh.unwrap_or(0.0),
                    c.vehicles_per_hour.unwrap_or(0.0)
                ));
            }
            None => reason.push_str("; no column on the grid of spacings is GO at any speed"),
        }
    }
    let column = {
        let pairs: Vec<(f64, Option<f64>)> = columns
            .iter()
            .map(|c| (c.spacing_m, c.max_speed_kmh))
            .collect();
        rule::best_column(&pairs, span).map(|i| columns[i].clone())
    };
    ClassResult {
        vehicle_class: line.vehicle_class.clone(),
        kind: class.kind,
        mlc: class.mlc,
        condition: line.condition,
        current_ms: line.current_ms,
        max_speed_kmh,
        utilisation: at.and_then(|s| s.utilisation),
        daf_deflection: at.and_then(|s| s.daf_deflection),
        governing_case: at.map_or_else(String::new, |s| s.governing_case.clone()),
        reason,
        nogo_speed_kmh: nogo.map(|n| n.speed_kmh),
        nogo_utilisation: nogo.and_then(|n| n.utilisation),
        column,
        columns,
        assessments: r.steps.len(),
        speeds: r.curve.clone(),
        freeboard_limit: r.freeboard_limit,
        cut_by_robustness: nogo.and_then(|n| n.not_robust.as_deref().cloned()),
    }
}

/// The card: per condition and current (in the study's order), the heaviest tracked and
/// wheeled class with a permitted speed ([`rule::heaviest`]).
pub fn card(classes: &[ClassResult]) -> Vec<CardEntry> {
    let mut out: Vec<CardEntry> = Vec::new();
    for c in classes {
        if out
            .iter()
            .any(|e| e.condition == c.condition && e.current_ms == c.current_ms)
        {
            continue;
        }
        let pick = |kind: Kind| {
            rule::heaviest(
                classes
                    .iter()
                    .filter(|x| {
                        x.condition == c.condition && x.current_ms == c.current_ms && x.kind == kind
                    })
                    .map(|x| (x, x.mlc, x.max_speed_kmh)),
            )
            .map(|(x, v)| CardClass {
                vehicle_class: x.vehicle_class.clone(),
                mlc: x.mlc,
                max_speed_kmh: v,
            })
        };
        out.push(CardEntry {
            condition: c.condition,
            current_ms: c.current_ms,
            heaviest_tracked: pick(Kind::Tracked),
            heaviest_wheeled: pick(Kind::Wheeled),
        });
    }
    out
}

/// The finished study from every line's result (any order).
pub fn result(
    study: &Study,
    lines: &[LineResult],
    cases_solved: u64,
    cases_reused: u64,
    wall_s: f64,
) -> StudyResult {
    let classes: Vec<ClassResult> = study
        .lines
        .iter()
        .filter_map(|l| {
            lines
                .iter()
                .find(|r| r.line == l.index)
                .map(|r| class_result(study, l, r))
        })
        .collect();
    StudyResult {
        card: card(&classes),
        classes,
        cases_solved,
        cases_reused,
        wall_s,
    }
}

/// Plan every line's assessments so a study that cannot be solved is refused before it is
/// queued, and bound the study's work by what those plans can cost (each with its refinement
/// bound, `cost::estimate_with_refinement`). No reuse from the outcome cache is assumed: a
/// case two assessments share is priced in each.
///
/// - Each speed of a line: the assessment at it, as the line will make it, which must also
///   pass the per-job limits (a line's assessment that failed them would fail the study).
/// - Under `normal`, the convoys: the line makes them at its highest permitted speed, one per
///   spacing, each planned here at the top speed (and checked against the per-job limits).
///   A convoy at a lower permitted speed v solves, per plan line, the top's lattice speeds
///   below v (a subset of the top's), one case at v and at most as many refinement solves;
///   the case at v costs at most the line's slowest or fastest case (a case's steps are convex
///   in speed, `cost::case_steps`), so each spacing is priced at the top's plan, plus its
///   bounding cases once more, plus the plan of the same convoy at the line's slowest speed.
///
/// Planning stops once the bound passes the study limit (the largest study the assessment
/// limit lets through takes about 4 s of planning to the end, 2026-12-22).
pub fn admit(
    study: &Study,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<Vec<u64>, ValidationErrors> {
    let (expected, work) = priced(study, lookup)?;
    if work > limits::MAX_WORK_UNITS_PER_STUDY {
        return Err(ValidationErrors::single(
            "vehicle_classes",
            format!(
                "the study can cost up to {work:.3e} work units; at most {:.1e} per study (limit `max_work_units_per_study`): fewer classes, conditions, currents or spacings, a lower max_speed_kmh or a coarser speed_step_kmh",
                limits::MAX_WORK_UNITS_PER_STUDY
            ),
        ));
    }
    Ok(expected)
}

/// [`admit`]'s plans: each line's expected crossings and the study's work bound.
fn priced(
    study: &Study,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<(Vec<u64>, f64), ValidationErrors> {
    let mut work = 0.0;
    let mut expected = vec![0u64; study.lines.len()];
    let mut length: Option<f64> = None;
    let price = |p: &plan::Plan, refinement: bool| {
        let bound = if refinement {
            p.refinement_bound()
        } else {
            Vec::new()
        };
        crate::cost::estimate_with_refinement(
            p.cases.iter().map(|(_, s)| s),
            &bound,
            p.robust_bound(),
        )
        .work_units
    };
    let limits_of = |p: &plan::Plan, what: &str| p.within_limits().map_err(|e| prefix(e, what));
    // A line whose class the condition refuses (too wide for the roadway, say) is reported
    // "not permitted" with the reason, not refused as a study, as long as some line plans:
    // a study every line of which is refused has a bridge or analysis at fault.
    let mut first_refusal: Option<ValidationErrors> = None;
    let mut planned = 0usize;
    for (li, line) in study.lines.iter().enumerate() {
        let top = *line.speeds_kmh.last().expect("a grid has its cap");
        let what_at = |v: f64| {
            format!(
                "{} {} at {v} km/h{}",
                line.vehicle_class,
                line.condition.as_str(),
                if line.current_ms > 0.0 {
                    format!(" in a {} m/s current", line.current_ms)
                } else {
                    String::new()
                }
            )
        };
        let what = what_at(top);
        let p = match plan::plan_with(&study.request(line, top), lookup) {
            Ok(p) => p,
            Err(e) => {
                first_refusal.get_or_insert(prefix(e, &what));
                continue;
            }
        };
        planned += 1;
        limits_of(&p, &what)?;
        expected[li] = expected_cases(line, &p);
        work += price(&p, true);
        let l = *length.get_or_insert(p.requested().bridge.length_m);
        // Every speed's assessment of the vehicle alone, and under the normal condition every
        // column the line can assess at that speed: one per grid spacing (`run_line`).
        let n = line.speeds_kmh.len();
        for (i, &v) in line.speeds_kmh.iter().enumerate() {
            let q = if i + 1 == n {
                p.clone()
            } else {
                // A speed the top plans at is valid at every lower speed of the grid (1 km/h
                // and up), so a plan refused here is refused for the same reason as the top's.
                match plan::plan_with(&study.request(line, v), lookup) {
                    Ok(q) => {
                        limits_of(&q, &what_at(v))?;
                        work += price(&q, true);
                        q
                    }
                    Err(_) => continue,
                }
            };
            if line.condition == Condition::Normal {
                for &s in &study.spacings_m {
                    let what = format!("{}, column at {s} m", what_at(v));
                    let c = plan::plan_with(&convoy_request(&q.request, l, s), lookup)
                        .map_err(|e| prefix(e, &what))?;
                    limits_of(&c, &what)?;
                    work += price(&c, true);
                }
            }
            if work > limits::MAX_WORK_UNITS_PER_STUDY {
                break;
            }
        }
        if work > limits::MAX_WORK_UNITS_PER_STUDY {
            break;
        }
    }
    if planned == 0
        && let Some(e) = first_refusal
    {
        return Err(e);
    }
    Ok((expected, work))
}

/// The crossings (solved or reused) a line's speed grid is expected to take: every grid
/// speed's assessment GO, each solving its bounding cases and refining one bracket per line of
/// its plan — its top interval, where a response that rises with speed peaks, searched from
/// the top speed (`plan::refine::rising`) — and then the robust search's tornado (two solves
/// per varying input of the box, `plan::robust`), which every GO assessment makes.
/// `p` is the plan of the line's top speed. An estimate, the denominator of a study's
/// progress: a line that stops at a NO-GO takes fewer, one whose response peaks inside its
/// grid or whose box is searched beyond the screen more, and its convoy assessments come on
/// top.
pub fn expected_cases(line: &Line, p: &plan::Plan) -> u64 {
    let lines = p.refinement_bound().len().max(1) as u64;
    let tornado = if p.uncertainty.searched() {
        p.uncertainty
            .varying()
            .map(|(_, r)| usize::from(r.min != r.nominal) + usize::from(r.max != r.nominal))
            .sum::<usize>() as u64
    } else {
        0
    };
    line.speeds_kmh
        .iter()
        .map(|&v| {
            let grid = plan::cases::speed_grid_kmh(v);
            let n = grid.len();
            let refined = if n >= 2 {
                plan::refine::rising(grid[n - 2], grid[n - 1], plan::refine::SPEED_TOLERANCE_KMH)
            } else {
                0
            };
            lines * (n + refined) as u64 + tornado
        })
        .sum()
}

/// A planning error of one of the study's assessments, named as such. Fields of the study
/// request keep their names; the assessment's own fields are reported under the study's
/// `bridge` or `analysis`, which is where a study sets them.
fn prefix(e: ValidationErrors, what: &str) -> ValidationErrors {
    ValidationErrors {
        errors: e
            .errors
            .into_iter()
            .map(|f| FieldError {
                field: if f.field.starts_with("analysis") || f.field.starts_with("bridge") {
                    f.field
                } else {
                    "vehicle_classes".into()
                },
                message: format!("in the study's assessment of {what}: {}", f.message),
            })
            .collect(),
    }
}

/// The card as a table for people (`pontoon card`).
pub fn table(r: &StudyResult) -> String {
    let mut out = String::new();
    let speed = |v: Option<f64>| v.map_or("not permitted".to_string(), |v| format!("{v} km/h"));
    for e in &r.card {
        let show = |c: &Option<CardClass>| {
            c.as_ref().map_or("none".to_string(), |c| {
                format!(
                    "{} (MLC {}) up to {} km/h",
                    c.vehicle_class, c.mlc, c.max_speed_kmh
                )
            })
        };
        out.push_str(&format!(
            "{:<8} current {} m/s: tracked {}; wheeled {}\n",
            e.condition.as_str(),
            e.current_ms,
            show(&e.heaviest_tracked),
            show(&e.heaviest_wheeled)
        ));
    }
    out.push_str(&format!(
        "\n{:<8} {:<8} {:>7} {:>14} {:>6} {:>9} {:>14} {:>8}\n",
        "class", "cond.", "I m/s", "max speed", "util.", "column", "at", "veh/h"
    ));
    for c in &r.classes {
        let col = c.column.as_ref();
        out.push_str(&format!(
            "{:<8} {:<8} {:>7} {:>14} {:>6} {:>9} {:>14} {:>8}\n",
            c.vehicle_class,
            c.condition.as_str(),
            c.current_ms,
            speed(c.max_speed_kmh),
            c.utilisation.map_or("-".to_string(), |u| format!("{u:.3}")),
            col.map_or("-".to_string(), |x| format!("{} m", x.spacing_m)),
            speed(col.and_then(|x| x.max_speed_kmh)),
            col.and_then(|x| x.vehicles_per_hour)
                .map_or("-".to_string(), |v| format!("{v:.0}"))
        ));
    }
    out.push_str(&format!(
        "\n{} crossings solved, {} reused, {:.1} s\n",
        r.cases_solved, r.cases_reused, r.wall_s
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(extra: &str) -> Study {
        Study::new(
            &parse_study(&format!(r#"{{"bridge": "ribbon-84-hinged-steel"{extra}}}"#)).unwrap(),
        )
        .unwrap()
    }

    /// The grid up to each condition's cap (caution 12.9 km/h, risk 4.8 km/h: TM 5-5420-209-12
    /// via conditions), the cap itself the last point; the default card is the 32 catalogue
    /// classes × 3 conditions.
    #[test]
    fn lines_and_grids() {
        let s = study("");
        assert_eq!(s.lines.len(), catalogue::all().len() * 3);
        let grid = |c: Condition| {
            s.lines
                .iter()
                .find(|l| l.condition == c)
                .unwrap()
                .speeds_kmh
                .clone()
        };
        assert_eq!(grid(Condition::Risk), vec![2.5, 4.8]);
        assert_eq!(
            grid(Condition::Caution),
            vec![2.5, 5.0, 7.5, 10.0, 12.5, 12.9]
        );
        let n = grid(Condition::Normal);
        assert_eq!((n.len(), n[0], n[17]), (18, 2.5, 45.0));
        assert_eq!(speed_grid(4.0, 10.0), vec![4.0, 8.0, 10.0]);
        // The study's request is an ordinary assessment request.
        let line = &s.lines[0];
        let r = s.request(line, 7.5);
        assert_eq!(r.speed_kmh, Some(7.5));
        assert_eq!(r.condition, Some(Condition::Normal));
        assert!(r.current.is_none());
    }

    /// The issue's `pontoon card --bridge ribbon-84-hinged-steel --current 1.5` (the default
    /// card, 32 classes × 3 conditions, in a 1.5 m/s current) is admitted under the study
    /// limit, and so is the same card in four currents (issue 29: the request a planner makes
    /// before the river rises: 1.4·10¹³ work units with the robust search's bound); the limit
    /// still bounds a study: that card on a 0.003 s time step (4.0·10¹³) is refused. Each
    /// assessment is priced from its own plan: the 18-speed normal line's refinement bound is
    /// Σ over k = 2..18 of ⌈k/2⌉ × 11 solves per plan line (⌈k/2⌉ maxima, each 2·5 halvings of
    /// 2.5 km/h to 0.1 km/h and the vertex; one speed alone has no bracket) = 89 × 11, not
    /// 18 × the top's 9 × 11.
    #[test]
    fn the_default_card_in_a_current_is_admitted() {
        let lookup = |n: &str| crate::presets::bridge(n);
        assert!(admit(&study(r#", "currents_ms": [1.5]"#), &lookup).is_ok());
        let four = r#", "currents_ms": [0, 0.5, 1, 1.5]"#;
        assert!(admit(&study(four), &lookup).is_ok());
        let finer = admit(
            &study(&format!(r#"{four}, "analysis": {{"time_step_s": 0.003}}"#)),
            &lookup,
        )
        .unwrap_err();
        assert!(
            finer.errors[0].message.contains("max_work_units_per_study"),
            "{finer:?}"
        );
        let normal: usize = (2..=18).map(|k: usize| k.div_ceil(2) * 11).sum();
        assert_eq!(normal, 89 * 11);
        let s = study(r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"]"#);
        let line = &s.lines[0];
        let sum: usize = line
            .speeds_kmh
            .iter()
            .map(|&v| {
                plan::plan(&s.request(line, v))
                    .unwrap()
                    .max_refinement_solves()
            })
            .sum();
        // Per plan line: the normal condition's two lateral positions (±e) are two.
        assert_eq!(sum, 2 * normal);
    }

    /// The work bound covers every assessment a line can make, priced here independently
    /// (each assessment's own plan and `cost::estimate_with_refinement`, no reuse assumed):
    /// speeds off the 2.5 km/h lattice and below it (1 and 2 km/h: neither is a case of the
    /// top's plan but the 2 km/h one), and convoys at every spacing, the largest (1,000 m: the
    /// longest column) and at the line's slowest permitted speed as well as its top.
    #[test]
    fn the_work_bound_covers_every_assessment() {
        let lookup = |n: &str| crate::presets::bridge(n);
        let cost = |r: &ScenarioRequest| {
            let p = plan::plan_with(r, &lookup).unwrap();
            crate::cost::estimate_with_refinement(
                p.cases.iter().map(|(_, s)| s),
                &p.refinement_bound(),
                p.robust_bound(),
            )
            .work_units
        };
        let s = study(
            r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"], "max_speed_kmh": 2, "speed_step_kmh": 1, "spacings_m": [30.5, 1000]"#,
        );
        let line = &s.lines[0];
        assert_eq!(line.speeds_kmh, vec![1.0, 2.0]);
        let (_, work) = priced(&s, &lookup).unwrap();
        let speeds: f64 = [1.0, 2.0].iter().map(|&v| cost(&s.request(line, v))).sum();
        // Convoys at whichever speed is the highest permitted, at each spacing.
        let l = 84.0;
        let convoys = [1.0, 2.0]
            .iter()
            .map(|&v| {
                let explicit = plan::plan_with(&s.request(line, v), &lookup)
                    .unwrap()
                    .request;
                s.spacings_m
                    .iter()
                    .map(|&g| cost(&convoy_request(&explicit, l, g)))
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        assert!(speeds > 0.0 && convoys > 0.0);
        assert!(
            work >= speeds + convoys,
            "{work:e} < {speeds:e} + {convoys:e}"
        );
    }

    /// Every assessment a line makes passes the per-job limits before the study is queued,
    /// not only the top's: at a 5·10⁻⁵ s step the 84 m crossing at 2 km/h is about 3.4 M steps
    /// (under the 5 M per case), at 1 km/h about 6.8 M (over), so the study is refused, naming
    /// the 1 km/h assessment, instead of failing when its line reaches it. (Nominal inputs
    /// only: the robust search's solves would take the 2 km/h assessment over the work limit
    /// on their own.)
    #[test]
    fn a_lower_speed_over_the_job_limits_refuses_the_study() {
        let lookup = |n: &str| crate::presets::bridge(n);
        let top = study(
            r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"], "max_speed_kmh": 2, "speed_step_kmh": 2, "analysis": {"time_step_s": 5e-5}, "uncertainty": {"nominal_only": true}"#,
        );
        assert!(admit(&top, &lookup).is_ok());
        let s = study(
            r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"], "max_speed_kmh": 2, "speed_step_kmh": 1, "analysis": {"time_step_s": 5e-5}, "uncertainty": {"nominal_only": true}"#,
        );
        let e = admit(&s, &lookup).unwrap_err();
        assert!(e.errors[0].message.contains("at 1 km/h"), "{e:?}");
    }

    /// MLC 120 tracked is 4.27 m wide, wider than the SRB's 4.09 m roadway (catalogue and
    /// conditions), so `normal` refuses it before anything is solved: the study is admitted
    /// and reports it "not permitted" with the reason; a study of it alone is refused.
    #[test]
    fn a_class_refused_by_the_condition_is_not_permitted() {
        let lookup = |n: &str| crate::presets::bridge(n);
        let s = study(
            r#", "vehicle_classes": ["MLC120T", "MLC30T"], "conditions": ["normal"], "max_speed_kmh": 5"#,
        );
        assert!(admit(&s, &lookup).is_ok());
        let alone = study(r#", "vehicle_classes": ["MLC120T"], "conditions": ["normal"]"#);
        assert!(admit(&alone, &lookup).is_err());
        let line = &s.lines[0];
        let r = run_line(&s, line, &mut |req| {
            assess(req, &lookup, &Control::default(), &NoMemo, &mut |_, _| {
                panic!("a refused class is not solved")
            })
        })
        .unwrap();
        assert_eq!(r.steps.len(), 1, "the line stops at its refusal");
        let c = class_result(&s, line, &r);
        assert_eq!((c.max_speed_kmh, c.utilisation), (None, None));
        assert!(c.reason.contains("wider than"), "{}", c.reason);
        assert!(r.permits.is_empty());
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = |body: &str| {
            Study::new(
                &parse_study(&format!(
                    r#"{{"bridge": "ribbon-84-hinged-steel", {body}}}"#
                ))
                .unwrap(),
            )
            .unwrap_err()
            .errors[0]
                .field
                .clone()
        };
        assert_eq!(
            bad(r#""vehicle_classes": ["MLC70T", "MLC999X"]"#),
            "vehicle_classes[1]"
        );
        assert_eq!(bad(r#""currents_ms": [0, 9]"#), "currents_ms[1]");
        assert_eq!(bad(r#""speed_step_kmh": 0.01"#), "speed_step_kmh");
        // The grid's first speed is the step: below 1 km/h no assessment would accept it.
        assert_eq!(bad(r#""speed_step_kmh": 0.5"#), "speed_step_kmh");
        assert_eq!(bad(r#""max_speed_kmh": 500"#), "max_speed_kmh");
        assert_eq!(bad(r#""spacings_m": [-1]"#), "spacings_m[0]");
        assert_eq!(
            bad(r#""conditions": ["risk"], "spacings_m": [30.5]"#),
            "spacings_m"
        );
        assert_eq!(
            parse_study(r#"{"bridge": "x", "speeds": 1}"#)
                .unwrap_err()
                .errors[0]
                .field,
            "speeds"
        );
    }
}
