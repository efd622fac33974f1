//! The cost of a job, estimated from its resolved cases before it is queued, and checked
//! against [`crate::limits`].
//!
//! The estimate needs no mesh and no modes, so it is cheap at submission time:
//! - stepped DOFs: 3 vertical–torsional DOFs per node (heave, pitch, roll), plus 2 lateral ones
//!   per node when a current loads the lateral block (an upper bound: supports remove a few);
//! - steps of a dynamic case: (bridge length + column length) / speed + tail, divided by the
//!   time step — the request's `analysis.time_step_s`, or else the longest step the automatic
//!   rule can choose (0.01 s, one element per step, 40 steps per vehicle body period). The
//!   automatic step also resolves the bridge's modes and can be shorter, so the solver checks
//!   the exact count again before it allocates ([`crate::fem`]);
//! - steps of a static case: its placements (1 for a current-only study).

use crate::fem::model::vehicle::Column;
use crate::fem::model::{Mode, Scenario};
use crate::limits::{Estimate, Exceeded};

/// Longest automatic time step [s] (`fem::prepared::default_time_step`).
const MAX_AUTO_STEP_S: f64 = 0.01;

/// Nodes and elements of the bridge mesh.
fn elements(s: &Scenario) -> u64 {
    let n = (s.bridge.length_m / s.analysis.element_length_m).round();
    if n.is_finite() && n >= 0.0 {
        n as u64
    } else {
        u64::MAX
    }
}

/// Time steps (dynamic) or placements (static) of one case.
pub fn case_steps(s: &Scenario) -> u64 {
    match s.mode {
        Mode::Static => (s.vehicle_positions_m.len() as u64).max(1),
        Mode::Dynamic => {
            let column = Column::new(&s.vehicles, s.spacing_m);
            let v = s.speed_ms;
            let h = s.analysis.time_step_s.unwrap_or_else(|| {
                let f = column.max_body_frequency_hz().max(1e-3);
                let mut h = (1.0 / (40.0 * f)).min(MAX_AUTO_STEP_S);
                if v > 0.0 {
                    h = h.min(s.analysis.element_length_m / v);
                }
                h
            });
            let total = (s.bridge.length_m + column.length_m) / v + s.analysis.tail_s;
            let n = (total / h).ceil();
            if n.is_finite() && n >= 0.0 && n < u64::MAX as f64 {
                n as u64
            } else {
                u64::MAX
            }
        }
    }
}

/// The estimate over every case a job solves (`cases` in job order).
pub fn estimate<'a>(cases: impl IntoIterator<Item = &'a Scenario>) -> Estimate {
    estimate_with_refinement(cases, &[], (0, 0))
}

/// The estimate with the planner's refinement solves: `refinement` lists (case index, most
/// solves) per line of speeds (`plan::Plan::refinement_bound`); each such solve is priced at
/// that case's cost, the costlier of the line's slowest and fastest. `robust` is the robust
/// search's bound (`plan::robust::bound`): the whole plan solved again `rounds` times, and
/// `single` single cases more, each priced at the plan's costliest case (a point of the box
/// changes masses and damping, not the steps a case takes).
pub fn estimate_with_refinement<'a>(
    cases: impl IntoIterator<Item = &'a Scenario>,
    refinement: &[(usize, usize)],
    (rounds, single): (usize, usize),
) -> Estimate {
    let cases: Vec<&Scenario> = cases.into_iter().collect();
    let mut e = bounding_estimate(cases.iter().copied());
    let costliest = cases.iter().map(|s| case_work(s)).fold(0.0, f64::max);
    for &(i, solves) in refinement {
        if let Some(s) = cases.get(i) {
            let axles: usize = s.vehicles.iter().map(|v| v.axles.len()).sum();
            let nodes = elements(s).saturating_add(1);
            let stepped = nodes.saturating_mul(if s.current.is_some() { 5 } else { 3 });
            e.work_units +=
                solves as f64 * e.steps[i] as f64 * (stepped as f64 + (axles as f64).powi(2));
            e.refinement_solves += solves;
        }
    }
    e.work_units = e.work_units * (1 + rounds) as f64 + single as f64 * costliest;
    e.robust_solves = rounds * (e.cases + e.refinement_solves) + single;
    e
}

/// Steps × (stepped DOFs + axles²) of one case.
fn case_work(s: &Scenario) -> f64 {
    let nodes = elements(s).saturating_add(1);
    let stepped = nodes.saturating_mul(if s.current.is_some() { 5 } else { 3 });
    let axles: usize = s.vehicles.iter().map(|v| v.axles.len()).sum();
    case_steps(s) as f64 * (stepped as f64 + (axles as f64).powi(2))
}

fn bounding_estimate<'a>(cases: impl IntoIterator<Item = &'a Scenario>) -> Estimate {
    let mut e = Estimate::default();
    for (i, s) in cases.into_iter().enumerate() {
        let el = elements(s);
        let nodes = el.saturating_add(1);
        let vt = nodes.saturating_mul(3);
        let stepped = vt.saturating_add(if s.current.is_some() {
            nodes.saturating_mul(2)
        } else {
            0
        });
        let axles: usize = s.vehicles.iter().map(|v| v.axles.len()).sum();
        let steps = case_steps(s);
        e.cases += 1;
        e.steps.push(steps);
        if steps > e.max_steps {
            e.max_steps = steps;
            e.max_steps_case = i;
        }
        e.work_units += steps as f64 * (stepped as f64 + (axles as f64).powi(2));
        e.axles = e.axles.max(axles);
        e.stepped_dofs = e.stepped_dofs.max(stepped);
        e.contact_entries = e.contact_entries.max((axles as u64).saturating_mul(vt));
        e.elements = e.elements.max(el);
        if s.mode == Mode::Static {
            e.output_points = e
                .output_points
                .max((s.vehicle_positions_m.len() as u64).saturating_mul(nodes));
        }
    }
    e
}

/// Every limit the job's cases exceed, with the request field to change and its value.
pub fn check<'a>(cases: impl IntoIterator<Item = &'a Scenario> + Clone) -> Vec<Exceeded> {
    check_with_refinement(cases, &[], (0, 0))
}

/// [`check`] with the planner's refinement and robust-search solves priced in
/// ([`estimate_with_refinement`]).
pub fn check_with_refinement<'a>(
    cases: impl IntoIterator<Item = &'a Scenario> + Clone,
    refinement: &[(usize, usize)],
    robust: (usize, usize),
) -> Vec<Exceeded> {
    let e = estimate_with_refinement(cases.clone(), refinement, robust);
    let Some(first) = cases.into_iter().next() else {
        return Vec::new();
    };
    let a = &first.analysis;
    let (field, hint) = match (first.mode, a.time_step_s) {
        (Mode::Static, _) => (
            "vehicle_positions_m",
            format!("{} positions given", first.vehicle_positions_m.len()),
        ),
        (Mode::Dynamic, Some(h)) => (
            "analysis.time_step_s",
            format!(
                "the request has analysis.time_step_s {h} s, analysis.tail_s {} s and speed_kmh {}: a longer time step, a shorter tail or a higher speed",
                a.tail_s,
                crate::input::resolve::fmt_num(first.speed_ms * 3.6)
            ),
        ),
        (Mode::Dynamic, None) => (
            "speed_kmh",
            format!(
                "the request has speed_kmh {} and analysis.tail_s {} s: a higher speed, a shorter tail or fewer vehicles",
                crate::input::resolve::fmt_num(first.speed_ms * 3.6),
                a.tail_s
            ),
        ),
    };
    e.exceeded(field, &hint)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A refusal names the speed as the request gave it: 30 km/h, not the
    /// 30 / 3.6 · 3.6 = 30.000000000000004 its m/s turns back into (IEEE 754 arithmetic).
    #[test]
    fn a_refusal_shows_the_speed_as_given() {
        assert_ne!(30.0 / 3.6 * 3.6, 30.0, "the value this test is about");
        let req = crate::input::request::parse_request(
            r#"{"bridge": "ribbon-84-hinged-steel", "speed_kmh": 30,
                "vehicles": [{"vehicle_class": "MLC70T"}],
                "analysis": {"time_step_s": 0.00001}}"#,
        )
        .unwrap();
        let p = crate::plan::plan(&req).unwrap();
        let over = check_with_refinement(
            p.cases.iter().map(|c| &c.1),
            &p.refinement_bound(),
            p.robust_bound(),
        );
        assert!(
            !over.is_empty(),
            "10 µs steps over 84 m and a tail exceed the step limit"
        );
        assert!(
            over.iter().all(|e| e.message.contains("speed_kmh 30:")),
            "{over:?}"
        );
    }
}
