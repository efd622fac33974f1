//! The freeboard verdict of one crossing (thesis §4): the model's self-weight draft (its
//! largest value anywhere) plus the largest downward deflection at either deck edge over the
//! crossing, dynamic or static, over the depth, against the freeboard fraction. Adding the two
//! maxima even where they occur at different nodes is conservative: it is never below the
//! node-by-node total draft. Outside the model's validity no GO is given.
//!
//! Which of several crossings governs ([`governing`], [`is_worse`]) is ranked here too, the
//! one worst-case rule of the project; the planner decides which crossings are solved.

pub mod wheels;

use crate::fem::record::recorder::Peak;
use crate::fem::result::{Outcome, Verdict};

/// One crossing's freeboard check.
#[derive(Debug, Clone, PartialEq)]
pub struct Freeboard {
    pub verdict: Verdict,
    pub utilisation: f64,
    pub limit: f64,
    pub governing_node: usize,
    pub governing_time_s: Option<f64>,
    /// The edge deflection that governs [m].
    pub edge_m: f64,
    pub reason: String,
}

/// The freeboard verdict. `edge_dynamic` is `None` for a static analysis. `invalid`: why the
/// crossing lies outside the model's validity; `refused`: another rule the crossing breaks
/// (wheels leaving the deck beyond their limit, fem/verdict/wheels.rs). Either is NO-GO.
#[allow(clippy::too_many_arguments)]
pub fn freeboard(
    draft_m: f64,
    depth_m: f64,
    limit: f64,
    edge_dynamic: Option<Peak>,
    edge_static: Peak,
    invalid: Option<&str>,
    refused: Option<&str>,
    nodes_x: &[f64],
) -> Freeboard {
    let dynamic = edge_dynamic.is_some();
    let (edge, node, time) = match edge_dynamic {
        Some(d) if d.value >= edge_static.value => (d.value, d.node, Some(d.time_s)),
        _ => (
            edge_static.value,
            edge_static.node,
            dynamic.then_some(edge_static.time_s),
        ),
    };
    let utilisation = (draft_m + edge) / depth_m;
    // A response that is not a number anywhere it is read (a degenerate model) gives no GO,
    // even where the value that governs is finite.
    let finite = draft_m.is_finite()
        && edge_static.value.is_finite()
        && edge_dynamic.is_none_or(|d| d.value.is_finite());
    let verdict = if utilisation <= limit
        && utilisation.is_finite()
        && finite
        && invalid.is_none()
        && refused.is_none()
    {
        Verdict::Go
    } else {
        Verdict::NoGo
    };
    let mut reason = format!(
        "self-weight draft {:.3} m + deck-edge deflection {:.3} m (at {:.1} m{}) = {:.1}% of the {:.2} m depth; the limit is {:.0}%",
        draft_m,
        edge,
        nodes_x[node],
        time.map_or(String::new(), |t| format!(", t = {t:.2} s")),
        utilisation * 100.0,
        depth_m,
        limit * 100.0
    );
    if !finite {
        reason = format!(
            "NO-GO: the solve gave a response that is not a finite number (the model cannot be trusted); {reason}"
        );
    }
    if let Some(why) = refused {
        reason = format!("NO-GO: {why}; {reason}");
    }
    if let Some(why) = invalid {
        reason = format!("NO-GO outside the model's validity: {why}; {reason}");
    }
    Freeboard {
        verdict,
        utilisation,
        limit,
        governing_node: node,
        governing_time_s: time,
        edge_m: edge,
        reason,
    }
}

/// Ordering key of a utilisation: a non-finite value ranks above every finite one (worst).
pub fn utilisation_rank(u: f64) -> f64 {
    if u.is_finite() { u } else { f64::INFINITY }
}

/// The case that governs: any NO-GO beats every GO, then the highest freeboard utilisation
/// (a non-finite utilisation counts as the worst); ties go to the lower index. The one
/// worst-case rule of the project: the planner picks its governing case by it
/// (`plan::governing`) and the robust search its worst point (`plan::is_worse`).
pub fn governing(outcomes: &[&Outcome]) -> Option<usize> {
    let rank = |o: &Outcome| {
        (
            o.verdict == Verdict::NoGo,
            utilisation_rank(o.freeboard_utilisation),
        )
    };
    let mut best: Option<usize> = None;
    for (i, o) in outcomes.iter().enumerate() {
        match best {
            None => best = Some(i),
            Some(b) => {
                let (nb, ub) = rank(outcomes[b]);
                let (ni, ui) = rank(o);
                if (ni && !nb) || (ni == nb && ui > ub) {
                    best = Some(i);
                }
            }
        }
    }
    best
}

/// Whether `a` governs over `b` by [`governing`] (`b` is the earlier case: ties keep it).
pub fn is_worse(a: &Outcome, b: &Outcome) -> bool {
    governing(&[b, a]) == Some(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peak(value: f64, node: usize, time_s: f64) -> Peak {
        Peak {
            value,
            node,
            time_s,
        }
    }

    /// (0.1 + 0.7) / 1.0 = 0.8 sits on an 80 % limit: GO; a hair more is NO-GO; the larger of
    /// the dynamic and static edge deflections governs; outside the model's validity, or with
    /// wheels beyond their separation limit, it is NO-GO at any value.
    #[test]
    fn utilisation_is_draft_plus_edge_over_depth() {
        let x = [0.0, 1.0, 2.0];
        let f = freeboard(
            0.1,
            1.0,
            0.8,
            Some(peak(0.7, 1, 3.0)),
            peak(0.5, 2, 4.0),
            None,
            None,
            &x,
        );
        assert_eq!(f.verdict, Verdict::Go);
        assert!((f.utilisation - 0.8).abs() < 1e-15);
        assert_eq!((f.governing_node, f.governing_time_s), (1, Some(3.0)));
        let f = freeboard(
            0.1,
            1.0,
            0.8,
            Some(peak(0.5, 1, 3.0)),
            peak(0.71, 2, 4.0),
            None,
            None,
            &x,
        );
        assert_eq!(f.verdict, Verdict::NoGo);
        assert_eq!((f.governing_node, f.governing_time_s), (2, Some(4.0)));
        let f = freeboard(0.1, 1.0, 0.8, None, peak(0.2, 0, 0.0), None, None, &x);
        assert_eq!((f.verdict, f.governing_time_s), (Verdict::Go, None));
        let f = freeboard(
            0.1,
            1.0,
            0.8,
            None,
            peak(0.2, 0, 0.0),
            Some("deck"),
            None,
            &x,
        );
        assert_eq!(f.verdict, Verdict::NoGo);
        assert!(
            f.reason
                .starts_with("NO-GO outside the model's validity: deck")
        );
        let f = freeboard(
            0.1,
            1.0,
            0.8,
            None,
            peak(0.2, 0, 0.0),
            None,
            Some("wheels"),
            &x,
        );
        assert_eq!(f.verdict, Verdict::NoGo);
        assert!(f.reason.starts_with("NO-GO: wheels"), "{}", f.reason);
        // A non-finite dynamic peak below a finite static one: the static one governs the
        // number, but the solve is not trusted (issue 27, item 4).
        let f = freeboard(
            0.1,
            1.0,
            0.8,
            Some(peak(f64::NAN, 1, 3.0)),
            peak(0.2, 0, 0.0),
            None,
            None,
            &x,
        );
        assert_eq!(f.verdict, Verdict::NoGo);
        assert!(f.reason.contains("not a finite number"), "{}", f.reason);
        let f = freeboard(f64::NAN, 1.0, 0.8, None, peak(0.2, 0, 0.0), None, None, &x);
        assert_eq!(f.verdict, Verdict::NoGo);
    }
}
