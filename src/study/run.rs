//! One line of a study run through the planner: each speed's assessment (the crossing solve
//! passed in), the rules of `rule` on the solved steps, a line's permits.

use serde::{Deserialize, Serialize};

use super::request::{Line, Study, convoy_request};
use super::rule::{self, Step};
use crate::fem::{Control, SolveError, Verdict};
use crate::input::conditions::Condition;
use crate::input::request::{BridgeSpec, ScenarioRequest};
use crate::permit::{self, Coverage};
use crate::plan::cases::TOLERANCE;
use crate::plan::{self, SolveCase, Summary};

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

pub(super) fn refused(speed_kmh: f64, spacing_m: Option<f64>, reason: String) -> Step {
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

pub(super) fn step_of(a: &Assessed, speed_kmh: f64, spacing_m: Option<f64>) -> Step {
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

pub(super) fn permit_of(a: &Assessed, condition: Condition) -> Option<StudyPermit> {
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
