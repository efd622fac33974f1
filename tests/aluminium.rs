//! The aluminium presets at their real mass (issue 10, part 3): ρ·A = 2700 × 0.103 = 278 kg/m,
//! not the steel bridge's 812 kg/m.

mod common;
use common::{rel, run};
use serde_json::json;

/// Thesis §4.5.1 and §4.5.2 (reference README item 12): the aluminium bridge's self-weight
/// deflection is −0.038 m (rigid) and −0.043 m (hinged), "about one third of that in the steel
/// bridge in accordance with the ratio of aluminum to steel density". The thesis quotes three
/// decimals: the model must round to them (± 0.0005 m, with 0.0002 m for the last digit's
/// rounding). Lower bound, closed form: a free-floating uniform beam sinks q/k =
/// 278.1 / (1000 · 8.13) = 0.0342 m; held at the shores it overshoots that near mid-span.
#[test]
fn aluminium_self_weight_drafts_match_the_thesis() {
    let force = json!({"model": "force", "mass_t": 1});
    for (bridge, thesis) in [
        ("ribbon-84-rigid-aluminium", 0.038),
        ("ribbon-84-hinged-aluminium", 0.043),
    ] {
        let o = run(
            json!({"bridge": bridge, "vehicles": [force], "mode": "static", "vehicle_positions_m": [42.0]}),
        );
        let d = o.self_weight_draft_m;
        assert!(
            (d - thesis).abs() < 0.0007,
            "{bridge}: draft {d} vs {thesis}"
        );
        assert!(d > 2700.0 * 0.103 / (1000.0 * 8.13), "{bridge}: {d}");
    }
}

/// Thesis Table 4.16: rigid aluminium bridge, 50 t two-axle vehicle (axles 6 m apart), 5–45
/// km/h: maximum deflection and bending moment. With the thesis' own water (`buoyancy:
/// "linear"`, which at 30 and 45 km/h holds down the hull that lifts out at the far end) both
/// are reproduced within 2 %; the lift-off water with the thesis' added mass kept on a dry hull
/// reproduces the deflections within 2 % too. The default lift-off water (that added mass
/// removed: docs/scenario.md, *Water contact*) is the same within 2 % wherever no hull leaves
/// the water, and below the thesis where it does (45 km/h: the far end's hull rises out and
/// its added mass no longer drives the loaded span), by no more than 10 %.
#[test]
fn rigid_aluminium_follows_table_4_16() {
    let table = [
        (5.0, 0.205, 1672.0),
        (10.0, 0.210, 1701.0),
        (15.0, 0.221, 1755.0),
        (20.0, 0.248, 1866.0),
        (25.0, 0.272, 1939.0),
        (30.0, 0.291, 2025.0),
        (45.0, 0.424, 3617.0),
    ];
    for (speed, defl, moment) in table {
        let case = |water: &str| {
            run(json!({
                "bridge": "ribbon-84-rigid-aluminium",
                "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
                "speed_kmh": speed,
                "analysis": {"buoyancy": water},
            }))
        };
        let lin = case("linear");
        assert!(
            rel(lin.max_deflection_m, defl) < 0.02,
            "{speed} km/h: {} vs {defl}",
            lin.max_deflection_m
        );
        assert!(
            rel(lin.max_moment_knm, moment) < 0.02,
            "{speed} km/h: {} vs {moment}",
            lin.max_moment_knm
        );
        let kept = run(json!({
            "bridge": "ribbon-84-rigid-aluminium",
            "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
            "speed_kmh": speed,
            "analysis": {"added_mass_when_dry": "kept"},
        }));
        assert!(
            rel(kept.max_deflection_m, defl) < 0.02,
            "{speed} km/h lift-off, kept: {} vs {defl}",
            kept.max_deflection_m
        );
        let lift = case("lift-off");
        if lift
            .added_mass_when_dry
            .as_ref()
            .is_some_and(|d| d.mass_changes > 0)
        {
            let r = lift.max_deflection_m / defl;
            assert!(
                (0.9..1.02).contains(&r),
                "{speed} km/h lift-off: {} vs {defl}",
                lift.max_deflection_m
            );
        } else {
            assert!(
                rel(lift.max_deflection_m, defl) < 0.02,
                "{speed} km/h lift-off: {} vs {defl}",
                lift.max_deflection_m
            );
        }
    }
}

/// The wrong GO that issue 10 found: hinged aluminium bridge, 50 t two-axle vehicle at 20 km/h,
/// 0.3 m off the centre line. At the steel bridge's 812 kg/m it was GO (utilisation 0.748); at
/// the aluminium bridge's real mass the independent model (added mass kept on a dry
/// hull, as the thesis) gives ≈ 0.82: NO-GO against the 0.8 limit, which Pontoon's "kept"
/// model reproduces. With the added mass leaving the dry hull (the default since issue 31) the
/// light bays that lift out no longer drag 61 t/m of water with them: 0.66, GO (a verdict that
/// moved: README, *Changes that affect stored permits*).
#[test]
fn hinged_aluminium_at_20_kmh_is_no_go() {
    let case = |analysis: serde_json::Value| {
        run(json!({
            "bridge": "ribbon-84-hinged-aluminium",
            "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
            "speed_kmh": 20,
            "eccentricity_m": 0.3,
            "analysis": analysis,
        }))
    };
    let default = case(json!({}));
    assert_eq!(default.verdict, pontoon::fem::Verdict::Go);
    assert!(
        (0.6..0.72).contains(&default.freeboard_utilisation),
        "{}",
        default.freeboard_utilisation
    );
    assert!(default.max_hull_rise_m > 0.0);
    let o = case(json!({"added_mass_when_dry": "kept"}));
    assert_eq!(
        o.verdict,
        pontoon::fem::Verdict::NoGo,
        "{}",
        o.verdict_reason
    );
    assert!(
        rel(o.freeboard_utilisation, 0.82) < 0.02,
        "{}",
        o.freeboard_utilisation
    );
}
