//! The planner: the one place that decides which crossings a verdict solves and which of them
//! governs. `pontoon assess`, the job service (`POST /v1/assessments`) and capacity studies all
//! call it, so a request gets the same cases, the same governing case, the same verdict and the
//! same warnings whichever way it comes in.
//!
//! Data flows one way: request → [`plan`] (validation and the crossing condition's rules via
//! `resolve`, the bounding cases of [`cases`], the uncertain inputs' box) → [`execute`] (solve
//! the bounding cases, then [`refine`] around every local maximum along the speed axis, then
//! the [`robust`] search of the box, which solves the plan again at its worst corners) →
//! [`governing`] (the single worst-case rule) → [`summary`] (the stored and printed shape).
//! A capacity study plans many requests on one bridge and bounds its cost with
//! [`Plan::max_solves`].

pub mod cases;
pub mod refine;
pub mod robust;
pub mod summary;

use serde::Serialize;

use crate::fem::model::{Mode, Scenario};
use crate::fem::{self, Control, Outcome, SolveError};
use crate::input::conditions::{Applied, Condition};
use crate::input::request::{
    BridgeRef, BridgeSpec, ConvoySpec, FieldError, ScenarioRequest, ValidationErrors,
};
use crate::input::uncertainty::{self, UncertaintyBox};
use cases::{Case, TOLERANCE, bounding_cases, convoy_count};

pub use summary::{CaseSummary, Summary, summarise};

/// A validated request and every bounding case its verdict solves.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The request with any crossing condition made explicit ([`explicit_request`]).
    pub request: ScenarioRequest,
    /// The crossing condition it is assessed under.
    pub condition: Option<Condition>,
    /// What the condition filled in and its warnings (`None` without a condition).
    pub applied: Option<Applied>,
    /// The bounding cases, the requested crossing first, each with its resolved scenario (at
    /// the nominal inputs).
    pub cases: Vec<(Case, Scenario)>,
    /// The uncertain inputs' box the verdict must hold across (`crate::input::uncertainty`).
    pub uncertainty: UncertaintyBox,
    /// `None`: the plan at the nominal inputs. `Some(p)`: the same plan at point `p` of the box
    /// (the robust search's corners, [`robust::plan_at`]); each case's scenario is moved there
    /// when it is solved.
    pub point: Option<Vec<f64>>,
}

/// Validate `request` against the built-in presets and plan its cases.
pub fn plan(request: &ScenarioRequest) -> Result<Plan, ValidationErrors> {
    plan_with(request, &|name| crate::input::presets::bridge(name))
}

/// Validate `request` (named bridges resolved by `lookup`) and every case it implies.
pub fn plan_with(
    request: &ScenarioRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<Plan, ValidationErrors> {
    // Condition rules first (they refuse what a condition forbids), then the explicit request.
    let resolved = request.resolve_with(lookup)?;
    if resolved.condition.is_some() && request.verify_envelope == Some(false) {
        // A condition is a promise about every lateral position and speed it allows.
        return Err(ValidationErrors::single(
            "verify_envelope",
            "must not be false with a `condition`: a condition is assessed over every speed and lateral position it allows",
        ));
    }
    let explicit = explicit_request(request, &resolved);
    let mut cases = Vec::new();
    for case in bounding_cases(&explicit) {
        let s = case
            .request
            .validate_with(lookup)
            .map_err(|e| ValidationErrors {
                errors: e
                    .errors
                    .into_iter()
                    .map(|f| FieldError {
                        field: f.field,
                        message: format!("in bounding case \"{}\": {}", case.label, f.message),
                    })
                    .collect(),
            })?;
        cases.push((case, s));
    }
    let bridge_box = match &request.bridge {
        BridgeRef::Inline(b) => b.uncertainty,
        BridgeRef::Named(n) => lookup(n).and_then(|b| b.uncertainty),
    };
    let requested = &cases[0].1;
    let class_vehicle =
        !requested.vehicles.is_empty() && requested.vehicles.iter().all(|v| v.class_id.is_some());
    let uncertainty = uncertainty::resolve(
        request.uncertainty.as_ref(),
        bridge_box.as_ref(),
        requested,
        class_vehicle,
    )
    .map_err(|errors| ValidationErrors { errors })?;
    Ok(Plan {
        request: explicit,
        condition: resolved.condition,
        applied: resolved.applied,
        cases,
        uncertainty,
        point: None,
    })
}

/// The request with its crossing condition (if any) replaced by the explicit values the
/// condition resolved to — speed, clear spacing and the largest lateral offset the roadway allows
/// (its mirror is a bounding case anyway) — so that bounding cases can vary them freely. The
/// condition's rules were checked on the original request.
pub fn explicit_request(
    req: &ScenarioRequest,
    resolved: &crate::input::resolve::Resolved,
) -> ScenarioRequest {
    if resolved.condition.is_none() {
        return req.clone();
    }
    let s = &resolved.scenario;
    let e = resolved
        .eccentricities_m
        .iter()
        .copied()
        .fold(0.0, |m: f64, x| if x.abs() > m.abs() { x } else { m });
    // The speed the condition used, in km/h as given or filled (`s.speed_ms · 3.6` would turn
    // 7.5 km/h into 7.500000000000001 km/h; both give the same m/s).
    let speed_kmh = resolved
        .applied
        .as_ref()
        .and_then(|a| a.speed_kmh)
        .unwrap_or(s.speed_ms * 3.6);
    ScenarioRequest {
        condition: None,
        speed_kmh: (s.mode == Mode::Dynamic).then_some(speed_kmh),
        eccentricity_m: Some(e),
        convoy: Some(ConvoySpec {
            count: convoy_count(req),
            spacing_m: Some(s.spacing_m),
        }),
        ..req.clone()
    }
}

/// Bounding cases that differ only in speed, sorted by speed (indices into `Plan::cases`).
/// Empty unless the plan verifies a speed grid.
fn lines(plan: &Plan) -> Vec<Vec<usize>> {
    let verified = cases::verifies_envelope(&plan.request)
        && plan.request.mode == Mode::Dynamic
        && plan.cases.len() > 1;
    if !verified {
        return Vec::new();
    }
    let mut out: Vec<Vec<usize>> = Vec::new();
    for (i, (c, _)) in plan.cases.iter().enumerate() {
        let same = |j: &usize| {
            let d = &plan.cases[*j].0;
            (d.eccentricity_m - c.eccentricity_m).abs() <= TOLERANCE
                && d.convoy_count == c.convoy_count
                && d.with_current == c.with_current
        };
        match out.iter_mut().find(|l| same(&l[0])) {
            Some(l) => l.push(i),
            None => out.push(vec![i]),
        }
    }
    let speed = |i: &usize| plan.cases[*i].0.speed_kmh.unwrap_or(0.0);
    for l in &mut out {
        l.sort_by(|a, b| speed(a).total_cmp(&speed(b)));
    }
    out
}

impl Plan {
    /// The requested crossing's scenario.
    pub fn requested(&self) -> &Scenario {
        &self.cases[0].1
    }

    /// Per line of speeds: the index (into `cases`) of its costliest end, the slowest or the
    /// fastest bounding case, and the most refinement solves the line can need. Every
    /// refinement solve of a line is at a speed between its grid speeds, and a case's steps
    /// are convex in speed (`cost::case_steps`: the larger of (length / v + tail) / h and
    /// (length + tail · v) / element length when the element bounds the step), so it costs at
    /// most what that end costs: a job's work is bounded before it is queued by
    /// Σ cost(case) · solves.
    pub fn refinement_bound(&self) -> Vec<(usize, usize)> {
        lines(self)
            .iter()
            .map(|l| {
                let speeds: Vec<f64> = l
                    .iter()
                    .map(|&i| self.cases[i].0.speed_kmh.unwrap_or(0.0))
                    .collect();
                let (slow, fast) = (l[0], l[l.len() - 1]);
                let steps = |i: usize| crate::cost::case_steps(&self.cases[i].1);
                let end = if steps(fast) > steps(slow) {
                    fast
                } else {
                    slow
                };
                (end, refine::max_solves(&speeds))
            })
            .collect()
    }

    /// The most refinement solves [`execute`] can add to the bounding cases (known before
    /// anything is solved, so a job's cost can be bounded before it is queued).
    pub fn max_refinement_solves(&self) -> usize {
        self.refinement_bound().iter().map(|b| b.1).sum()
    }

    /// Bounding cases plus the most refinement solves: every solve the nominal plan can cost.
    pub fn max_nominal_solves(&self) -> usize {
        self.cases.len() + self.max_refinement_solves()
    }

    /// Every solve this plan can cost: the nominal plan's, then the robust search's
    /// ([`robust::bound`]: the plan again at most `rounds` times, and single solves).
    pub fn max_solves(&self) -> usize {
        let (rounds, single) = self.robust_bound();
        self.max_nominal_solves() * (1 + rounds) + single
    }

    /// [`robust::bound`] of this plan's box (nothing for a plan already at a point).
    pub fn robust_bound(&self) -> (usize, usize) {
        if self.point.is_some() {
            return (0, 0);
        }
        robust::bound(&self.uncertainty)
    }

    /// Every per-job limit ([`crate::limits`]) the plan's cases and refinement exceed, each a
    /// field error naming the request field to change; `Ok` when it is within them all.
    pub fn within_limits(&self) -> Result<(), ValidationErrors> {
        let exceeded = crate::cost::check_with_refinement(
            self.cases.iter().map(|(_, s)| s),
            &self.refinement_bound(),
            self.robust_bound(),
        );
        if exceeded.is_empty() {
            return Ok(());
        }
        Err(ValidationErrors {
            errors: exceeded
                .into_iter()
                .map(|x| FieldError {
                    field: x.field,
                    message: x.message,
                })
                .collect(),
        })
    }
}

/// Relative cost of a case (simulated seconds ∝ 1 / speed), for progress weighting.
pub fn case_weight(case: &Case) -> f64 {
    match case.speed_kmh {
        Some(v) if v > 0.0 => 1.0 / v,
        _ => 1.0,
    }
}

/// The one worst-case rule, beside the verdict it ranks ([`fem::verdict::governing`]): the
/// planner, the robust search and the studies call it through these names.
pub use crate::fem::verdict::{governing, is_worse};

/// One solved case.
#[derive(Debug, Clone, Serialize)]
pub struct SolvedCase {
    pub case: Case,
    /// Clear spacing the case was solved with [m].
    pub spacing_m: f64,
    pub outcome: Outcome,
    /// The earlier case (index into [`Solved::cases`]) whose mirror image this case is: its
    /// outcome is that case's, mirrored ([`fem::mirror`]), not a solve of its own.
    pub mirror_of: Option<usize>,
    /// The case's scenario at the nominal inputs (the plan's, or a refinement speed of it).
    #[serde(skip)]
    pub scenario: Scenario,
}

/// Every case a plan solved: the bounding cases (in plan order), then the refinement solves.
#[derive(Debug, Clone, Serialize)]
pub struct Solved {
    pub cases: Vec<SolvedCase>,
    /// How many of `cases` are bounding cases (the rest are refinement solves).
    pub bounding: usize,
    /// Index of the governing case in `cases`.
    pub governing: usize,
    /// The bound the refinement stayed within ([`Plan::max_refinement_solves`]).
    pub max_refinement_solves: usize,
    /// The robust verdict over the plan's box ([`robust::search`]); `None` when the box is not
    /// searched (and for a plan solved at a point of it).
    pub robust: Option<robust::Robust>,
}

impl Solved {
    pub fn governing(&self) -> &SolvedCase {
        &self.cases[self.governing]
    }
}

/// Solve the plan, each bridge (the plan's, and those of the robust search's points) prepared
/// once.
pub fn execute(plan: &Plan, ctl: &Control) -> Result<Solved, SolveError> {
    let prepared = fem::PreparedBridges::default();
    execute_with(plan, ctl, &mut |s, c| {
        fem::assess_prepared(&*prepared.get(s)?, s, c)
    })
}

/// The outcome of `scenario`: the mirror image of an earlier case's (`solved`, whose
/// scenarios are `scenarios`) when it is that case mirrored in still water ([`fem::mirror`]:
/// exactly what solving it gives), else `solve`'s. Returns the twin's index when mirrored.
fn solve_or_mirror(
    solved: &[SolvedCase],
    scenarios: &[Scenario],
    scenario: &Scenario,
    ctl: &Control,
    solve: &mut SolveCase<'_>,
) -> Result<(Outcome, Option<usize>), SolveError> {
    if scenario.eccentricity_m != 0.0 && fem::mirror::symmetric(scenario) {
        let twin = fem::mirror::scenario(scenario);
        if let Some(j) = scenarios.iter().position(|s| *s == twin) {
            ctl.report(1.0);
            return Ok((fem::mirror::mirrored(&solved[j].outcome), Some(j)));
        }
    }
    Ok((solve(scenario, ctl)?, None))
}

/// Share of the progress bar the bounding cases take; refinement fills the rest.
const BOUNDING_PROGRESS: f64 = 0.85;

/// One crossing's solve as the planner calls it: a scenario of the plan (or a refinement speed
/// of one, or a point of its box) in, its outcome out. [`execute`] passes the solver itself
/// (each bridge prepared once: a point of the box is another bridge); the service
/// passes the solver behind its outcome cache (a case with the same content hash is not
/// solved twice), so the cases, the refinement and the governing case stay the planner's.
pub type SolveCase<'s> = dyn FnMut(&Scenario, &Control) -> Result<Outcome, SolveError> + 's;

/// [`execute`] with the crossing solve supplied by the caller ([`SolveCase`]): the
/// plan at its nominal inputs, then the robust search over its box ([`robust::search`]).
pub fn execute_with(
    plan: &Plan,
    ctl: &Control,
    solve: &mut SolveCase<'_>,
) -> Result<Solved, SolveError> {
    if plan.point.is_some() || !plan.uncertainty.searched() {
        return execute_nominal(plan, ctl, solve);
    }
    let report = |f: f64| ctl.report(robust::NOMINAL_PROGRESS * f);
    let sub = ctl.with_progress(&report);
    let mut solved = execute_nominal(plan, &sub, solve)?;
    solved.robust = robust::search_and_sample(plan, &solved, ctl, solve, &execute_nominal)?;
    Ok(solved)
}

/// The plan's bounding cases and refinement at its point of the box (the nominal inputs, or
/// [`Plan::point`]), and the governing case.
fn execute_nominal(
    plan: &Plan,
    ctl: &Control,
    outer: &mut SolveCase<'_>,
) -> Result<Solved, SolveError> {
    // At a point of the box every scenario is moved there as it is solved; the cases, their
    // labels, the mirror pairs and the refinement are the nominal plan's.
    let mut moved = |s: &Scenario, c: &Control| match &plan.point {
        Some(p) => outer(
            &crate::input::uncertainty::apply(s, &plan.uncertainty, p),
            c,
        ),
        None => outer(s, c),
    };
    let solve: &mut SolveCase<'_> = &mut moved;
    // Progress follows each case's time steps (crate::cost), so progress and ETA are honest.
    let weights: Vec<f64> = plan
        .cases
        .iter()
        .map(|(_, s)| crate::cost::case_steps(s).max(1) as f64)
        .collect();
    let total: f64 = weights.iter().sum();
    let lines = lines(plan);
    let share = if lines.is_empty() {
        1.0
    } else {
        BOUNDING_PROGRESS
    };
    let mut done = 0.0;
    let mut out: Vec<SolvedCase> = Vec::with_capacity(plan.max_nominal_solves());
    // The scenario of each entry of `out`, to find mirror twins.
    let mut scenarios: Vec<Scenario> = Vec::with_capacity(plan.max_nominal_solves());
    for (i, (case, scenario)) in plan.cases.iter().enumerate() {
        debug_assert_eq!(scenario.bridge, plan.requested().bridge);
        let w = weights[i];
        let report = |f: f64| ctl.report(share * (done + f * w) / total);
        let sub = ctl.with_progress(&report);
        if ctl.cancelled() {
            return Err(SolveError::Cancelled);
        }
        let (outcome, mirror_of) = solve_or_mirror(&out, &scenarios, scenario, &sub, solve)?;
        out.push(SolvedCase {
            case: case.clone(),
            spacing_m: scenario.spacing_m,
            outcome,
            mirror_of,
            scenario: scenario.clone(),
        });
        scenarios.push(scenario.clone());
        done += w;
    }
    let bounding = out.len();

    // Refinement along the speed axis, line by line: each bracket with the line's solved
    // points inside it (its ends included), where its search starts.
    let planned: Vec<(usize, Vec<(f64, f64)>)> = lines
        .iter()
        .enumerate()
        .flat_map(|(li, l)| {
            let points: Vec<(f64, f64)> = l
                .iter()
                .map(|&i| {
                    (
                        plan.cases[i].0.speed_kmh.unwrap_or(0.0),
                        out[i].outcome.freeboard_utilisation,
                    )
                })
                .collect();
            refine::brackets(&points).into_iter().map(move |(lo, hi)| {
                let known = points
                    .iter()
                    .copied()
                    .filter(|p| p.0 >= lo && p.0 <= hi)
                    .collect();
                (li, known)
            })
        })
        .collect();
    let expected: usize = planned
        .iter()
        .map(|(_, known)| {
            refine::max_evaluations(known.iter().map(|p| p.0), refine::SPEED_TOLERANCE_KMH)
        })
        .sum::<usize>()
        .max(1);
    let max_refinement_solves = plan.max_refinement_solves();
    for (li, known) in planned {
        let template = lines[li][0];
        let (tcase, tscen) = &plan.cases[template];
        let mut suffix = Vec::new();
        if (tcase.eccentricity_m - plan.cases[0].0.eccentricity_m).abs() > TOLERANCE {
            suffix.push(format!("mirrored eccentricity {} m", tcase.eccentricity_m));
        }
        if tcase.convoy_count != plan.cases[0].0.convoy_count {
            suffix.push("single vehicle".to_string());
        }
        if !tcase.with_current && plan.cases[0].0.with_current {
            suffix.push("still water".to_string());
        }
        refine::search(&known, refine::SPEED_TOLERANCE_KMH, |v| {
            if ctl.cancelled() {
                return Err(SolveError::Cancelled);
            }
            assert!(
                out.len() < bounding + max_refinement_solves,
                "refinement stays within its bound"
            );
            let scenario = Scenario {
                speed_ms: v / 3.6,
                ..tscen.clone()
            };
            let mut label = vec![format!("{v} km/h (refined)")];
            label.extend(suffix.iter().cloned());
            let case = Case {
                index: out.len(),
                label: label.join(", "),
                requested: false,
                speed_kmh: Some(v),
                request: ScenarioRequest {
                    speed_kmh: Some(v),
                    ..tcase.request.clone()
                },
                ..tcase.clone()
            };
            let k = (out.len() - bounding) as f64;
            let report =
                |f: f64| ctl.report(share + (1.0 - share) * ((k + f) / expected as f64).min(1.0));
            let sub = ctl.with_progress(&report);
            let (outcome, mirror_of) = solve_or_mirror(&out, &scenarios, &scenario, &sub, solve)?;
            let u = outcome.freeboard_utilisation;
            out.push(SolvedCase {
                case,
                spacing_m: scenario.spacing_m,
                outcome,
                mirror_of,
                scenario: scenario.clone(),
            });
            scenarios.push(scenario);
            Ok(u)
        })?;
    }
    ctl.report(1.0);
    let refs: Vec<&Outcome> = out.iter().map(|c| &c.outcome).collect();
    let governing = governing(&refs).expect("at least one case");
    Ok(Solved {
        cases: out,
        bounding,
        governing,
        max_refinement_solves,
        robust: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::request::parse_request;

    fn req(extra: &str) -> ScenarioRequest {
        parse_request(&format!(
            r#"{{"bridge": "ribbon-84-hinged-steel", "vehicles": [{{"vehicle_class": "MLC70T"}}] {extra}}}"#
        ))
        .unwrap()
    }

    /// A caution crossing solves the 2.5 km/h grid up to its 12.9 km/h cap on the centre line
    /// (TM 5-5420-209-12 via mlc-vehicles.md), not the cap alone.
    #[test]
    fn a_condition_plans_the_grid_up_to_its_cap() {
        let p = plan(&req(r#", "condition": "caution""#)).unwrap();
        let speeds: Vec<f64> = p.cases.iter().map(|c| c.0.speed_kmh.unwrap()).collect();
        assert_eq!(speeds.len(), 6);
        assert!((speeds[0] - 12.9).abs() < 1e-9);
        assert_eq!(&speeds[1..], &[2.5, 5.0, 7.5, 10.0, 12.5]);
        assert!(p.cases.iter().all(|c| c.0.eccentricity_m == 0.0));
        // One line of 6 speeds over 2.5–12.9 km/h: ⌈6/2⌉ maxima × (2 solves per halving of
        // its widest interval, 2.5 km/h, to 0.1 km/h — 5 halvings: 2.5 / 2^5 = 0.078 — and
        // the parabola's vertex).
        assert_eq!(p.max_refinement_solves(), 3 * (2 * 5 + 1));
        assert_eq!(p.max_nominal_solves(), 6 + p.max_refinement_solves());
        // The bound is priced at the line's costlier end: here its slowest case (2.5 km/h,
        // index 1; 12.9 km/h takes fewer steps).
        assert_eq!(p.refinement_bound(), vec![(1, p.max_refinement_solves())]);
        // A convoy off the centre line: 4 lines (±e × convoy/single), each its own bound.
        let c = plan(&req(
            r#", "speed_kmh": 7, "eccentricity_m": 0.2, "convoy": {"count": 2, "spacing_m": 40}"#,
        ))
        .unwrap();
        let b = c.refinement_bound();
        assert_eq!(b.len(), 4);
        for (i, n) in b {
            assert_eq!(c.cases[i].0.speed_kmh, Some(2.5));
            // Speeds 2.5, 5, 7: ⌈3/2⌉ maxima × (2 × 5 halvings of 2.5 km/h + the vertex).
            assert_eq!(n, 2 * (2 * 5 + 1));
        }
        let one = plan(&req(r#", "speed_kmh": 10, "verify_envelope": false"#)).unwrap();
        assert_eq!((one.cases.len(), one.max_refinement_solves()), (1, 0));
        assert!(
            plan(&req(
                r#", "condition": "caution", "verify_envelope": false"#
            ))
            .is_err()
        );
    }

    /// A condition's explicit speed stays the number given: 7.5 km/h through m/s and back is
    /// 7.500000000000001 km/h, which the labels and the job's speed must not show. The scenario
    /// (m/s) is the same either way, so no outcome's content hash moves.
    #[test]
    fn a_conditions_speed_keeps_its_decimal() {
        let p = plan(&req(r#", "condition": "normal", "speed_kmh": 7.5"#)).unwrap();
        assert_eq!(p.cases[0].0.speed_kmh, Some(7.5));
        assert_eq!(p.requested().speed_ms, 7.5 / 3.6);
        assert!(
            p.cases.iter().all(|c| !c.0.label.contains("0000")),
            "{:?}",
            p.cases.iter().map(|c| &c.0.label).collect::<Vec<_>>()
        );
    }

    /// A plan's ±e pairs in still water: the planner solves one of each pair and mirrors it
    /// (`fem::mirror`); every mirrored case's summary equals a direct solve of its own
    /// scenario (the independent reference), and the verdict is the one solving all gives.
    #[test]
    fn mirror_pairs_are_solved_once() {
        let p = plan(&req(
            r#", "condition": "normal", "speed_kmh": 7.5, "analysis": {"element_length_m": 1.0}, "uncertainty": {"nominal_only": true}"#,
        ))
        .unwrap();
        assert!(p.cases.iter().any(|c| c.0.eccentricity_m < 0.0));
        let prepared = fem::prepare(&p.requested().bridge, &p.requested().analysis).unwrap();
        let mut solves = 0;
        let solved = execute_with(&p, &Control::default(), &mut |s, c| {
            solves += 1;
            fem::assess_prepared(&prepared, s, c)
        })
        .unwrap();
        let mirrored: Vec<&SolvedCase> = solved
            .cases
            .iter()
            .filter(|c| c.mirror_of.is_some())
            .collect();
        assert_eq!(solves + mirrored.len(), solved.cases.len());
        assert_eq!(2 * mirrored.len(), solved.cases.len(), "one of each pair");
        let mut all_direct = Vec::new();
        for (i, c) in solved.cases.iter().enumerate() {
            let scenario = Scenario {
                speed_ms: c.case.speed_kmh.unwrap() / 3.6,
                eccentricity_m: c.case.eccentricity_m,
                ..p.requested().clone()
            };
            let direct = fem::assess_prepared(&prepared, &scenario, &Control::default()).unwrap();
            if let Some(j) = c.mirror_of {
                assert!(j < i);
                assert_eq!(solved.cases[j].case.eccentricity_m, -c.case.eccentricity_m);
                assert_eq!(
                    summary::CaseSummary::of(&c.case, &c.outcome, None),
                    summary::CaseSummary::of(&c.case, &direct, None),
                    "{}",
                    c.case.label
                );
            }
            all_direct.push(direct);
        }
        let refs: Vec<&Outcome> = all_direct.iter().collect();
        let g = governing(&refs).unwrap();
        assert_eq!(
            solved.governing().outcome.freeboard_utilisation,
            all_direct[g].freeboard_utilisation
        );
    }
}
