//! One-sided water contact as a model uncertainty: the added mass of hull out of the water.
//!
//! Whether the water that moves with a hull leaves it when the hull rises clear (`"removed"`,
//! the physical default, `fem/wetted.rs`) or stays (`"kept"`, the thesis' and earlier Pontoon's
//! model) is not validated against measurements, and on the hinged bridge it moves verdicts
//! both ways. Until a robust verdict treats it as an uncertainty, a crossing in which some hull
//! lifted out is solved with both choices and the worse one governs: its result is returned,
//! marked with which choice governed and both utilisations. A request that pins the choice
//! (`analysis.added_mass_when_dry`) or chose the linear water gets that solve alone, and
//! `permit::permit_obstacle` withholds the permit.

use super::analysis::{self, PreparedBridge};
use super::buoyancy::Excursion;
use super::mesh::BridgeModel;
use super::model::{DryAddedMass, Scenario};
use super::result::{Outcome, Verdict, WaterState};
use super::{Control, SolveError};

/// The worse of two outcomes for the verdict: NO-GO before GO, then the higher utilisation
/// (a non-finite utilisation is the worst). `true` if `b` is worse than `a`.
pub fn worse_of(a: &Outcome, b: &Outcome) -> bool {
    let bad = |o: &Outcome| {
        (
            o.verdict == Verdict::NoGo,
            !o.freeboard_utilisation.is_finite(),
        )
    };
    match bad(b).cmp(&bad(a)) {
        std::cmp::Ordering::Greater => true,
        std::cmp::Ordering::Less => false,
        std::cmp::Ordering::Equal => b.freeboard_utilisation > a.freeboard_utilisation,
    }
}

/// Solve `s` as [`assess_prepared`](super::assess_prepared) documents.
///
/// The "kept" solve is not started again from t = 0: up to the "removed" run's first change of
/// mass the two runs are the same step for step (the "kept" run never changes mass), so the
/// "removed" run hands back its state from just before that change ([`analysis::Fork`]) and
/// the "kept" run is finished from there, without the quasi-static twin (it does not depend on
/// the added mass: the "removed" run's is taken). Its outcome is bitwise the one of a solve
/// from scratch (`tests::forked_kept_solve_is_the_solve_from_scratch`). Where the "removed" run
/// took no fork (its mass never changed; a static run has no dry hull to decide on), the
/// "kept" crossing is solved in full, as before.
pub fn assess_both(p: &PreparedBridge, s: &Scenario, ctl: &Control) -> Result<Outcome, SolveError> {
    let first_choice = s
        .analysis
        .added_mass_when_dry
        .unwrap_or(DryAddedMass::Removed);
    let unpinned = s.analysis.added_mass_when_dry.is_none();
    let (first, fork) = analysis::assess_with(p, s, ctl, first_choice, unpinned)?;
    let needs_second = unpinned
        && first
            .added_mass_when_dry
            .as_ref()
            .is_some_and(|d| d.hull_dry);
    if !needs_second {
        return Ok(first);
    }
    // The second solve reports no progress (the first already ran to 1.0) but can be cancelled.
    let quiet = Control {
        progress: None,
        cancel: ctl.cancel,
    };
    let second = match fork {
        Some(fork) => analysis::finish_fork(p, s, &quiet, fork)?,
        None => analysis::assess_with(p, s, &quiet, DryAddedMass::Kept, false)?.0,
    };
    Ok(governing(first, second))
}

/// The outcome that governs of the "removed" (`first`) and the "kept" (`second`) solves of
/// one crossing, marked with which governs and both utilisations.
pub(super) fn governing(first: Outcome, second: Outcome) -> Outcome {
    let (u_removed, u_kept) = (first.freeboard_utilisation, second.freeboard_utilisation);
    let (mut gov, other) = if worse_of(&first, &second) {
        (second, first)
    } else {
        (first, second)
    };
    let used = gov
        .added_mass_when_dry
        .as_ref()
        .map_or(
            "removed",
            |d| if d.used == "kept" { "kept" } else { "removed" },
        )
        .to_string();
    if let Some(d) = gov.added_mass_when_dry.as_mut() {
        d.governing = Some(used.clone());
        d.removed_utilisation = Some(u_removed);
        d.kept_utilisation = Some(u_kept);
    }
    gov.verdict_reason = format!(
        "{}; hull lifted out of the water: solved with its added mass removed ({:.1}%) and kept ({:.1}%), \"{used}\" governs",
        gov.verdict_reason,
        u_removed * 100.0,
        u_kept * 100.0
    );
    for w in other.warnings {
        if !gov.warnings.contains(&w) {
            gov.warnings.push(w);
        }
    }
    gov
}

/// The range of validity of the water model (issue 10, part 2). Beyond it the reported
/// deflections are not physical and the verdict is NO-GO:
/// - the deck went under water anywhere (the hull displaces no more; water on the deck);
/// - the hull rose out of the water by more than its own depth (a bay standing a whole hull
///   height in the air: the hinges' and ramps' travel, and the small-rotation frame, are left
///   behind). Lesser lift is modelled (no buoyancy there) and only reported.
///
/// Returns the two states for the result and, when outside validity, why.
pub fn water_states(
    model: &BridgeModel,
    lifted: Option<Excursion>,
    submerged: Option<Excursion>,
    dynamic: bool,
) -> (Option<WaterState>, Option<WaterState>, Option<String>) {
    let depth = model.bridge.depth_m;
    let state = |x: Excursion, outside: bool| {
        let mid = |e: usize| model.elements[e].x0 + 0.5 * model.elements[e].length;
        WaterState {
            max_m: x.max_m,
            position_m: mid(x.element),
            time_s: dynamic.then_some(x.time_s),
            from_m: model.elements[x.first].x0,
            to_m: model.elements[x.last].x0 + model.elements[x.last].length,
            outside_validity: outside,
        }
    };
    let lifted = lifted.map(|x| state(x, x.max_m > depth));
    let submerged = submerged.map(|x| state(x, true));
    let mut why = Vec::new();
    let when = |w: &WaterState| {
        w.time_s
            .map_or(String::new(), |t| format!(", t = {t:.2} s"))
    };
    if let Some(w) = &submerged {
        why.push(format!(
            "the deck goes under water ({:.3} m below the surface at {:.1} m{}; {:.1}–{:.1} m): the reported deflections are outside the model's validity",
            w.max_m,
            w.position_m,
            when(w),
            w.from_m,
            w.to_m
        ));
    }
    if let Some(w) = lifted.as_ref().filter(|w| w.outside_validity) {
        why.push(format!(
            "the hull rises {:.3} m out of the water at {:.1} m{} — more than its {:.2} m depth: the reported deflections are outside the model's validity",
            w.max_m,
            w.position_m,
            when(w),
            depth
        ));
    }
    let why = (!why.is_empty()).then(|| why.join("; "));
    (lifted, submerged, why)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::analysis::{assess_with, finish_fork, prepare};
    use serde_json::{Value, json};
    use std::sync::Mutex;
    use std::sync::atomic::AtomicBool;

    fn scenario(v: Value) -> Scenario {
        crate::scenario::request_from_value(v)
            .unwrap()
            .validate()
            .unwrap()
    }

    /// The first path at which two JSON documents differ (`None` if they are the same).
    /// serde_json prints every f64 in its shortest round-trip form (and −0 as "-0.0"), so
    /// equal documents mean bitwise equal numbers.
    fn first_difference(a: &Value, b: &Value, at: &str) -> Option<String> {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let keys: std::collections::BTreeSet<_> = x.keys().chain(y.keys()).collect();
                keys.into_iter().find_map(|k| match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => first_difference(u, v, &format!("{at}.{k}")),
                    _ => Some(format!("{at}.{k}: present in one only")),
                })
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
                .iter()
                .zip(y)
                .enumerate()
                .find_map(|(i, (u, v))| first_difference(u, v, &format!("{at}[{i}]"))),
            _ => {
                // As printed, not `==`: serde_json's numbers compare 0.0 and −0.0 equal.
                let (x, y) = (a.to_string(), b.to_string());
                (x != y).then(|| format!("{at}: {x} vs {y}"))
            }
        }
    }

    fn same(a: &Outcome, b: &Outcome, what: &str) {
        let (a, b) = (
            serde_json::to_value(a).unwrap(),
            serde_json::to_value(b).unwrap(),
        );
        if let Some(d) = first_difference(&a, &b, "outcome") {
            panic!("{what}: {d}");
        }
        assert_eq!(a.to_string(), b.to_string(), "{what}");
    }

    /// Heavy crossings whose hull lifts out of the water (the capacity study's kind): MLC 70
    /// tracked on the hinged steel bridge at 10 and 20 km/h, normal condition's eccentricity
    /// 0.2925 m; MLC 50 tracked on the hinged aluminium bridge; MLC 70 tracked in a 1 m/s
    /// current (the lateral block stepped too).
    fn dry_hull_cases() -> Vec<Value> {
        let mlc70 = json!([{"vehicle_class": "MLC70T"}]);
        vec![
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": mlc70, "speed_kmh": 10, "eccentricity_m": 0.2925}),
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": mlc70, "speed_kmh": 20, "eccentricity_m": 0.2925}),
            json!({"bridge": "ribbon-84-hinged-aluminium", "vehicles": [{"vehicle_class": "MLC50T"}],
                   "speed_kmh": 12.9, "eccentricity_m": 0.2925}),
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": mlc70, "speed_kmh": 16,
                   "current": {"velocity_ms": 1.0}}),
        ]
    }

    /// The "kept" run finished from the "removed" run's fork is the "kept" run solved from
    /// t = 0 (and, but for `pinned`, a request pinning "kept"), every field of the outcome
    /// bitwise; the forking run is the run without a fork;
    /// and `assess_both` gives what it gave before forks (both solved from scratch, the worse
    /// governs). Each fork skips a part of the crossing (it resumes after step 1).
    #[test]
    fn forked_kept_solve_is_the_solve_from_scratch() {
        let ctl = Control::default();
        for case in dry_hull_cases() {
            let s = scenario(case.clone());
            let p = prepare(&s.bridge, &s.analysis).unwrap();
            let (removed, fork) = assess_with(&p, &s, &ctl, DryAddedMass::Removed, true).unwrap();
            let d = removed.added_mass_when_dry.as_ref().unwrap();
            assert!(d.hull_dry && d.mass_changes > 0, "{case}: {d:?}");
            let fork = fork.unwrap_or_else(|| panic!("{case}: no fork"));
            let (at, steps) = fork.resumes_at();
            assert!(1 < at && at <= steps, "{case}: resumes at {at} of {steps}");
            eprintln!(
                "{case}: the kept run resumes at step {at} of {steps} ({:.1} % skipped)",
                100.0 * (at - 1) as f64 / steps as f64
            );
            let forked = finish_fork(&p, &s, &ctl, fork).unwrap();
            let (scratch, none) = assess_with(&p, &s, &ctl, DryAddedMass::Kept, true).unwrap();
            assert!(none.is_none(), "a kept run never forks");
            same(
                &forked,
                &scratch,
                &format!("{case}: forked vs from scratch"),
            );
            // The request that pins "kept" is solved from scratch alone, and says it was pinned.
            let mut pinned_case = case.clone();
            pinned_case["analysis"] = json!({"added_mass_when_dry": "kept"});
            let pinned = super::super::assess_prepared(&p, &scenario(pinned_case), &ctl).unwrap();
            let mut forked_pinned = forked.clone();
            forked_pinned.added_mass_when_dry.as_mut().unwrap().pinned = true;
            same(
                &forked_pinned,
                &pinned,
                &format!("{case}: forked vs pinned"),
            );
            let (plain, _) = assess_with(&p, &s, &ctl, DryAddedMass::Removed, false).unwrap();
            same(&removed, &plain, &format!("{case}: forking run vs plain"));
            let both = assess_both(&p, &s, &ctl).unwrap();
            same(
                &both,
                &governing(plain, scratch),
                &format!("{case}: assess_both vs both from scratch"),
            );
        }
    }

    /// The quasi-static twin's factor cache (`buoyancy::FactorCache`) changes no result: each
    /// lift-off crossing's whole outcome (both added-mass solves, the fork, the twin's
    /// envelopes and excursions, the verdict) with the cache is the one with a cache of
    /// capacity 0, which factors every round afresh as before. The reference is the uncached
    /// solve in the same test, not a stored number. The crossings: the dry-hull cases
    /// (hinged steel and aluminium, a 1 m/s current) and the rigid aluminium bridge under an
    /// eccentric 150 t (GO) and 300 t (NO-GO) two-axle vehicle; the rigid steel bridge lifts
    /// under none of these loads (not even 300 t), so it never reaches the active set. Each
    /// case must reach it and reuse factors (hits counted), or the comparison proves nothing.
    #[test]
    fn twin_factor_cache_changes_no_outcome() {
        use crate::fem::buoyancy::{FACTOR_CACHE_CAPACITY, FACTOR_CACHE_STATS};
        let ctl = Control::default();
        let mut cases = dry_hull_cases();
        for mass_t in [150, 300] {
            cases.push(
                json!({"bridge": "ribbon-84-rigid-aluminium", "speed_kmh": 10,
                "vehicles": [{"mass_t": mass_t, "axle_count": 2, "axle_spacing_m": 4}],
                "eccentricity_m": 0.2925}),
            );
        }
        for case in cases {
            let s = scenario(case.clone());
            let p = prepare(&s.bridge, &s.analysis).unwrap();
            let run = |capacity: Option<usize>| {
                FACTOR_CACHE_CAPACITY.with(|c| c.set(capacity));
                FACTOR_CACHE_STATS.with(|c| c.set([0; 2]));
                let o = assess_both(&p, &s, &ctl).unwrap();
                FACTOR_CACHE_CAPACITY.with(|c| c.set(None));
                (o, FACTOR_CACHE_STATS.with(|c| c.get()))
            };
            let (cached, [hits, factored]) = run(None);
            let (uncached, [no_hits, rounds]) = run(Some(0));
            // A cache of one (every new set evicts the last) is exact too.
            let (one, _) = run(Some(1));
            eprintln!(
                "{case}: {rounds} rounds, {factored} factored with the cache ({hits} reused)"
            );
            assert_eq!(no_hits, 0, "{case}: capacity 0 reuses nothing");
            assert_eq!(hits + factored, rounds, "{case}: the same rounds");
            assert!(hits > 0, "{case}: the cache was never used");
            same(&cached, &uncached, &format!("{case}: cached vs uncached"));
            same(
                &one,
                &uncached,
                &format!("{case}: one set cached vs uncached"),
            );
        }
    }

    /// Where no hull lifts (the rigid bridge under R1's vehicle) the run takes no fork: there
    /// is nothing to decide and one solve.
    #[test]
    fn no_fork_where_no_hull_lifts() {
        let s = scenario(json!({"bridge": "ribbon-84-rigid-steel",
            "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}], "speed_kmh": 15}));
        let p = prepare(&s.bridge, &s.analysis).unwrap();
        let (o, fork) =
            assess_with(&p, &s, &Control::default(), DryAddedMass::Removed, true).unwrap();
        assert!(!o.added_mass_when_dry.as_ref().unwrap().hull_dry);
        assert!(fork.is_none());
    }

    /// Progress runs once from 0 to 1 (the finished fork reports none), and a cancelled solve
    /// stops in the forked part too.
    #[test]
    fn forked_solve_keeps_progress_and_cancellation() {
        let s = scenario(dry_hull_cases().swap_remove(1));
        let p = prepare(&s.bridge, &s.analysis).unwrap();
        let seen = Mutex::new(Vec::new());
        let report = |f: f64| seen.lock().unwrap().push(f);
        let ctl = Control {
            progress: Some(&report),
            cancel: None,
        };
        assess_both(&p, &s, &ctl).unwrap();
        let seen = seen.into_inner().unwrap();
        assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
        assert_eq!(seen.last(), Some(&1.0));
        assert!(seen.len() >= 100, "{}", seen.len());

        let (_, fork) =
            assess_with(&p, &s, &Control::default(), DryAddedMass::Removed, true).unwrap();
        let stop = AtomicBool::new(true);
        let ctl = Control {
            progress: None,
            cancel: Some(&stop),
        };
        assert!(matches!(
            finish_fork(&p, &s, &ctl, fork.unwrap()),
            Err(SolveError::Cancelled)
        ));
    }
}
