//! The solver against the thesis' own numbers (Chapter 4) and trends.
//!
//! Expected values come from the thesis "Dynamic Behaviour of Short-Term Floating Bridges"
//! (../shared/reference), with the placements pinned down in the reference README, item 9.

mod common;
use common::{rel, run};
use serde_json::json;

fn static_run(
    bridge: &str,
    vehicle: serde_json::Value,
    positions: &[f64],
) -> pontoon::fem::Outcome {
    run(
        json!({"bridge": bridge, "vehicles": [vehicle], "mode": "static", "vehicle_positions_m": positions}),
    )
}

/// Thesis Tables 4.2 and 4.5, "Static" columns: 50 t single axle. Rigid bridge, load at mid-span:
/// 0.162 m and 2382 kN·m. Hinged bridge, load on the centre hinge (42 m): 0.514 m; at mid first
/// bay (10.5 m): 1998 kN·m. Tolerance 0.5 %.
#[test]
fn single_axle_static_values_match_thesis() {
    let force = json!({"model": "force", "mass_t": 50});
    let r = static_run("ribbon-84-rigid-steel", force.clone(), &[42.0]);
    let p = &r.placements[0];
    assert!(
        rel(p.max_deflection_m, 0.162) < 0.005,
        "{}",
        p.max_deflection_m
    );
    assert!(
        rel(p.max_moment_knm, 2382.0) < 0.005,
        "{}",
        p.max_moment_knm
    );

    let h = static_run("ribbon-84-hinged-steel", force, &[42.0, 10.5]);
    assert!(
        rel(h.placements[0].max_deflection_m, 0.514) < 0.005,
        "{}",
        h.placements[0].max_deflection_m
    );
    assert!(
        rel(h.placements[1].max_moment_knm, 1998.0) < 0.005,
        "{}",
        h.placements[1].max_moment_knm
    );
}

/// Thesis Tables 4.14/4.16 "Static" columns: two axles of 25 t, 6 m apart. Rigid, one axle at
/// mid-span: 0.159 m / 1778 kN·m. Hinged: one axle on the centre hinge 0.417 m; the pair centred
/// on mid first bay (axles at 13.5 m and 7.5 m) 1361 kN·m. Tolerance 0.5 %.
#[test]
fn two_axle_static_values_match_thesis() {
    let v = json!({"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6});
    let r = static_run("ribbon-84-rigid-steel", v.clone(), &[42.0]);
    assert!(
        rel(r.placements[0].max_deflection_m, 0.159) < 0.005,
        "{}",
        r.placements[0].max_deflection_m
    );
    assert!(
        rel(r.placements[0].max_moment_knm, 1778.0) < 0.005,
        "{}",
        r.placements[0].max_moment_knm
    );
    let h = static_run("ribbon-84-hinged-steel", v, &[42.0, 13.5]);
    assert!(
        rel(h.placements[0].max_deflection_m, 0.417) < 0.005,
        "{}",
        h.placements[0].max_deflection_m
    );
    assert!(
        rel(h.placements[1].max_moment_knm, 1361.0) < 0.005,
        "{}",
        h.placements[1].max_moment_knm
    );
}

/// Self-weight: the thesis quotes −0.113 m (rigid) and −0.127 m (hinged) under self-weight (§4
/// introduction). The model computes the draft itself (reference README item 8); an infinite
/// beam would sink q/k = 0.0999 m, the finite pinned-end beam overshoots that near mid-span.
#[test]
fn self_weight_draft_matches_thesis() {
    let force = json!({"model": "force", "mass_t": 1});
    let r = static_run("ribbon-84-rigid-steel", force.clone(), &[42.0]);
    assert!(
        rel(r.self_weight_draft_m, 0.113) < 0.01,
        "{}",
        r.self_weight_draft_m
    );
    let h = static_run("ribbon-84-hinged-steel", force, &[42.0]);
    assert!(
        rel(h.self_weight_draft_m, 0.127) < 0.01,
        "{}",
        h.self_weight_draft_m
    );
}

/// Thesis Table 4.2 (rigid bridge, 50 t single-axle vehicle): maximum dynamic deflection at
/// 5, 15, 30 and 45 km/h is 0.165, 0.176, 0.210 and 0.272 m. The thesis does not state the
/// suspension; with the documented default vehicle (90 % sprung, 2 Hz) and the default added
/// mass the model lands within 2 %.
#[test]
fn rigid_bridge_dynamic_deflections_follow_table_4_2() {
    for (speed, expected) in [(5.0, 0.165), (15.0, 0.176), (30.0, 0.210), (45.0, 0.272)] {
        let o = run(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"mass_t": 50, "axle_count": 1}], "speed_kmh": speed}),
        );
        assert!(
            rel(o.max_deflection_m, expected) < 0.02,
            "{speed} km/h: {} vs {expected}",
            o.max_deflection_m
        );
    }
}

/// Trends of thesis Chapter 4 with the default vehicle: the DAF grows with speed (Tables 4.2,
/// 4.5); the hinged bridge deflects more and bends less than the rigid one (§4.1.3); a two-axle
/// vehicle loads the bridge less than a single axle of the same mass (§4.3); a closer convoy
/// deflects more (§4.4).
#[test]
fn chapter_4_trends() {
    let single = json!({"mass_t": 50, "axle_count": 1});
    let dyn_run = |bridge: &str, v: &serde_json::Value, speed: f64| {
        run(json!({"bridge": bridge, "vehicles": [v], "speed_kmh": speed}))
    };
    let dafs: Vec<f64> = [5.0, 15.0, 30.0, 45.0]
        .iter()
        .map(|&s| {
            dyn_run("ribbon-84-rigid-steel", &single, s)
                .daf_deflection
                .unwrap()
        })
        .collect();
    assert!(
        dafs.windows(2).all(|w| w[1] > w[0]),
        "DAF not increasing with speed: {dafs:?}"
    );

    let rigid = dyn_run("ribbon-84-rigid-steel", &single, 15.0);
    let hinged = dyn_run("ribbon-84-hinged-steel", &single, 15.0);
    assert!(hinged.max_deflection_m > rigid.max_deflection_m);
    assert!(hinged.max_moment_knm < rigid.max_moment_knm);

    let two = dyn_run(
        "ribbon-84-rigid-steel",
        &json!({"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}),
        15.0,
    );
    assert!(two.max_deflection_m < rigid.max_deflection_m);
    assert!(two.max_moment_knm < rigid.max_moment_knm);

    // Closer convoys deflect more (thesis §4.4; clear gaps 12, 24 and 40 m). Shown on the rigid
    // bridge: on the hinged one, once lifted bays lose their buoyancy, the convoy response is
    // not monotonic in the gap (a 46 m vehicle pitch at 15 km/h excites the bays' 0.18 Hz mode).
    let convoy = |gap: f64| {
        run(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
                   "convoy": {"count": 3, "spacing_m": gap}, "speed_kmh": 15}),
        )
        .max_deflection_m
    };
    let (near, mid, far) = (convoy(12.0), convoy(24.0), convoy(40.0));
    assert!(near > mid && mid > far, "{near} {mid} {far}");
}

/// A convoy in resonance with the hinged bridge: three 60 t vehicles 30.5 m apart at 25 km/h pass
/// one every 36.5 m / 6.9 m/s = 5.3 s, the period of the bays' first mode (0.18 Hz). In the
/// thesis' model of the dry hull (its added mass kept in the air) the bays swing so hard that
/// they rise 2 m and axles leave the deck: on compliant tyres they land with nearly twice
/// their static load (a free fall from 5 cm and more lands at over 1 m/s), beyond the 33 %
/// dynamic load allowance (fem/verdict/wheels.rs): NO-GO for that reason, although the freeboard rule
/// alone (a deck deep enough) would pass. With the added mass leaving the dry hull (the
/// default) the resonance is far weaker: the bays rise half a metre, no axle leaves the deck,
/// and the crossing is GO on the freeboard rule.
#[test]
fn hard_landings_are_never_a_go() {
    let case = |analysis: serde_json::Value| {
        run(json!({
            "bridge": {"pontoon_count": 12, "pontoon_length_m": 7, "hinge_every": 3, "width_m": 8.13, "depth_m": 5.0,
                       "section": {"area_m2": 0.103, "iz_m4": 0.015, "iy_m4": 0.048, "j_m4": 0.063},
                       "material": "steel", "mass_per_length_kg_m": 812},
            "vehicles": [{"mass_t": 60, "axle_count": 2}], "convoy": {"count": 3, "spacing_m": 30.5},
            "speed_kmh": 25, "analysis": analysis}))
    };
    let o = case(json!({"added_mass_coefficient": 1.18, "added_mass_when_dry": "kept"}));
    // A separated axle carries nothing; in contact the force is never negative.
    assert!(o.min_contact_force_kn.unwrap() >= 0.0);
    let fastest = o
        .axle_separations
        .iter()
        .filter_map(|s| s.landing_speed_ms)
        .fold(0.0, f64::max);
    assert!(fastest > 1.0, "{:?}", o.axle_separations);
    let hardest = o
        .axle_separations
        .iter()
        .filter_map(|s| Some(s.landing_force_kn? / s.static_load_kn))
        .fold(0.0, f64::max);
    assert!(hardest > 1.33, "{:?}", o.axle_separations);
    assert!(o.freeboard_utilisation < o.freeboard_limit);
    assert_eq!(o.verdict, pontoon::fem::Verdict::NoGo);
    assert!(
        o.verdict_reason
            .starts_with("NO-GO: wheels leave the deck: an axle lands with"),
        "{}",
        o.verdict_reason
    );
    let default = case(json!({"added_mass_coefficient": 1.18}));
    assert!(default.axle_separations.is_empty());
    assert!(default.max_hull_rise_m < o.max_hull_rise_m / 2.0);
    assert_eq!(default.verdict, pontoon::fem::Verdict::Go);
}
