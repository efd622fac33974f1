//! One-sided water contact: the range of validity of the water model.
//!
//! Where hull rises out of the water the solver removes its buoyancy (`fem/water/buoyancy.rs`) and
//! its added mass (`fem/water/wetted.rs`, brought up to speed again on re-entry: von Kármán's
//! momentum theory of water entry). The thesis' alternative — added mass kept on a hull in the
//! air — is excluded by evidence (docs/scenario.md, *Water contact*; `tests/dry_hull.rs`) and
//! stays available only pinned, for comparison (`analysis.added_mass_when_dry: "kept"`, never a
//! permit). This module says where the model stops being valid.

use crate::fem::model::mesh::BridgeModel;
use crate::fem::result::WaterState;
use crate::fem::water::buoyancy::Excursion;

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
    use crate::fem::model::Scenario;
    use crate::fem::prepared::prepare;
    use crate::fem::{Control, Outcome, assess_prepared};
    use serde_json::{Value, json};

    fn scenario(v: Value) -> Scenario {
        crate::input::request::request_from_value(v)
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

    /// The quasi-static twin's factor cache (`buoyancy::FactorCache`) changes no result: each
    /// lift-off crossing's whole outcome (the dynamic run with its changes of wetted mass, the
    /// twin's envelopes and excursions, the verdict) with the cache is the one with a cache of
    /// capacity 0, which factors every round afresh. The reference is the uncached solve in
    /// the same test, not a stored number. The crossings: the dry-hull cases (hinged steel and
    /// aluminium, a 1 m/s current) and the rigid aluminium bridge under an eccentric 150 t (GO)
    /// and 300 t (NO-GO) two-axle vehicle; the rigid steel bridge lifts under none of these
    /// loads (not even 300 t), so it never reaches the active set. Each case must reach it and
    /// reuse factors (hits counted), or the comparison proves nothing.
    #[test]
    fn twin_factor_cache_changes_no_outcome() {
        use crate::fem::water::buoyancy::{FACTOR_CACHE_CAPACITY, FACTOR_CACHE_STATS};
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
                let o = assess_prepared(&p, &s, &ctl).unwrap();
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

    /// Every dry-hull case lifts its hull out and reports the largest rise; a crossing of the
    /// rigid steel bridge under R1's vehicle never lifts it (rise 0, no dry set).
    #[test]
    fn the_largest_hull_rise_is_reported() {
        let ctl = Control::default();
        for case in dry_hull_cases() {
            let s = scenario(case.clone());
            let p = prepare(&s.bridge, &s.analysis).unwrap();
            let o = assess_prepared(&p, &s, &ctl).unwrap();
            let d = o.added_mass_when_dry.as_ref().unwrap();
            assert!(
                d.hull_dry && d.mass_changes > 0 && d.used == "removed",
                "{case}: {d:?}"
            );
            let w = o.hull_lifted_out.as_ref().unwrap();
            assert!(
                o.max_hull_rise_m > 0.0 && o.max_hull_rise_m == w.max_m,
                "{case}"
            );
        }
        let s = scenario(json!({"bridge": "ribbon-84-rigid-steel",
            "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}], "speed_kmh": 15}));
        let p = prepare(&s.bridge, &s.analysis).unwrap();
        let o = assess_prepared(&p, &s, &ctl).unwrap();
        assert!(!o.added_mass_when_dry.as_ref().unwrap().hull_dry);
        assert_eq!(o.max_hull_rise_m, 0.0);
        assert!(o.hull_lifted_out.is_none());
    }
}
