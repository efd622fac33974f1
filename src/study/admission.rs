//! A study's admission: its plans checked against the limits and its cases counted before it
//! is queued.

use super::request::{Line, Study, convoy_request};
use crate::input::conditions::Condition;
use crate::input::request::{BridgeSpec, FieldError, ValidationErrors};
use crate::limits;
use crate::plan;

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
/// Planning stops once the bound passes the study limit (what the largest study costs to
/// plan: docs/performance.md, *Figures the code's comments used to carry*).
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
pub(super) fn priced(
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
pub(super) fn prefix(e: ValidationErrors, what: &str) -> ValidationErrors {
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
