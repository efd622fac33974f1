//! One-sided contact between hull and water (issue 10, parts 1 and 2).

mod common;
use common::{rel, run};
use pontoon::fem::{Outcome, Verdict};
use serde_json::{Value, json};

fn with_analysis(mut c: Value, analysis: Value) -> Value {
    c["analysis"] = analysis;
    c
}

/// Dry-hull added mass on the hinged bridge, both choices and the time-step convergence.
///
/// Independent numbers (issue 10, an independent 2-D model with the same no-tension buoyancy,
/// solved implicitly every step): added mass kept, 0.83 m (utilisation 0.85) for MLC 70 tracked
/// at 16 km/h and 0.71 m for the 50 t two-axle vehicle at 20 km/h; removed where dry, about
/// 0.70 m (0.74) and 0.60 m. That model restores the added mass of a re-entering hull without
/// the impulse that brings the water up to speed; Pontoon applies it (fem/water/wetted.rs), which
/// adds a few per cent to the response: "removed" is held to within +6 % / −1 % of those
/// numbers. The default time step (0.01 s) and half of it agree within 0.5 % (the issue's
/// criterion).
fn dry_hull_case(case: Value, kept_m: f64, removed_m: f64) -> (Outcome, Outcome) {
    let kept = run(with_analysis(
        case.clone(),
        json!({"added_mass_when_dry": "kept"}),
    ));
    assert!(
        rel(kept.max_deflection_m, kept_m) < 0.02,
        "kept: {} vs {kept_m}",
        kept.max_deflection_m
    );
    let removed = run(with_analysis(
        case.clone(),
        json!({"added_mass_when_dry": "removed"}),
    ));
    let r = removed.max_deflection_m / removed_m;
    assert!(
        (0.99..1.06).contains(&r),
        "removed: {} vs {removed_m}",
        removed.max_deflection_m
    );
    let d = removed.added_mass_when_dry.as_ref().unwrap();
    assert!(
        d.hull_dry && d.pinned && d.used == "removed" && d.mass_changes > 0,
        "{d:?}"
    );
    let h = removed.time_step_s.unwrap();
    let half = run(with_analysis(
        case,
        json!({"added_mass_when_dry": "removed", "time_step_s": h / 2.0}),
    ));
    assert!(
        rel(half.max_deflection_m, removed.max_deflection_m) < 0.005,
        "dt {h}: {} m, dt/2: {} m",
        removed.max_deflection_m,
        half.max_deflection_m
    );
    assert!(rel(half.freeboard_utilisation, removed.freeboard_utilisation) < 0.005);
    (kept, removed)
}

#[test]
fn mlc70_tracked_dry_hull_added_mass_leaves_with_the_water() {
    let case = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "speed_kmh": 16});
    let (kept, removed) = dry_hull_case(case.clone(), 0.83, 0.70);
    assert_eq!(kept.verdict, Verdict::NoGo);
    assert!(
        rel(kept.freeboard_utilisation, 0.85) < 0.02,
        "{}",
        kept.freeboard_utilisation
    );
    assert_eq!(removed.verdict, Verdict::Go, "{}", removed.verdict_reason);
    // Unpinned: the added mass leaves with the water (the thesis' "kept" is excluded by the
    // evidence of tests/dry_hull.rs), one solve, the same as the pinned "removed" one.
    let default = run(case);
    assert_eq!(default.max_deflection_m, removed.max_deflection_m);
    let d = default.added_mass_when_dry.as_ref().unwrap();
    assert!(d.used == "removed" && !d.pinned && d.hull_dry, "{d:?}");
    assert!(default.max_hull_rise_m > 0.0);
}

#[test]
fn two_axle_dry_hull_added_mass_converges() {
    let case = json!({"bridge": "ribbon-84-hinged-steel",
                      "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}], "speed_kmh": 20});
    dry_hull_case(case, 0.71, 0.60);
}

/// Where no hull lifts out (the rigid bridge at 15 km/h, reference case R1) the choice is moot:
/// marked so, and identical to a pinned "kept" solve.
#[test]
fn no_second_solve_where_no_hull_lifts() {
    let case = json!({"bridge": "ribbon-84-rigid-steel",
                      "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}], "speed_kmh": 15});
    let o = run(case.clone());
    let d = o.added_mass_when_dry.as_ref().unwrap();
    assert!(
        !d.hull_dry && d.mass_changes == 0 && o.max_hull_rise_m == 0.0,
        "{d:?}"
    );
    let kept = run(with_analysis(case, json!({"added_mass_when_dry": "kept"})));
    assert_eq!(o.max_deflection_m, kept.max_deflection_m);
}

/// Saturating buoyancy, against an independent model: three stiff 7 m bays (Iz = 50 m⁴, so
/// bending is negligible beside the rigid-body motion) hinged to each other and pinned at the
/// shores, depth 0.4 m, a 30 t load in the middle of the centre bay. By symmetry both hinges
/// heave by w (total, from the unloaded waterline); the water pushes up k·clamp(−w(x), 0, d)
/// (no more than the whole hull's displacement once the deck is under). Side bay, moments about
/// its shore: V·7 = ∫₀⁷ (b − q)·x dx; centre bay: (b − q)·7 + 2V = P. Solved for w by bisection.
/// The model's hinge heave matches to 1 %, differs from the linear water's, and the result
/// reports the submerged deck and refuses a GO.
#[test]
fn submerged_deck_saturates_the_buoyancy() {
    let (q, k, d, p) = (812.0 * 9.81, 1000.0 * 9.81 * 8.13, 0.4, 30_000.0 * 9.81);
    let b = |w: f64| k * (-w).clamp(0.0, d);
    let residual = |w: f64| {
        let n = 20_000;
        let h = 7.0 / n as f64;
        let side: f64 = (0..=n)
            .map(|i| {
                let x = i as f64 * h;
                let wt = if i == 0 || i == n { 0.5 } else { 1.0 };
                wt * (b(w * x / 7.0) - q) * x * h
            })
            .sum();
        (b(w) - q) * 7.0 + 2.0 * side / 7.0 - p
    };
    let (mut lo, mut hi) = (-3.0, 0.0); // residual(lo) > 0 > residual(hi)
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if residual(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let w_exact = 0.5 * (lo + hi);
    assert!(
        w_exact < -d,
        "the centre bay must be under water: {w_exact}"
    );
    let case = |water: &str| {
        run(json!({
            "bridge": {"pontoon_count": 3, "pontoon_length_m": 7, "hinge_every": 1, "width_m": 8.13, "depth_m": d,
                       "section": {"area_m2": 0.103, "iz_m4": 50, "iy_m4": 50, "j_m4": 50},
                       "material": "steel", "mass_per_length_kg_m": 812},
            "vehicles": [{"model": "force", "mass_t": 30}],
            "mode": "static", "vehicle_positions_m": [10.5],
            "analysis": {"buoyancy": water},
        }))
    };
    let hinge = |o: &Outcome| {
        let i = o.placements[0]
            .x_m
            .iter()
            .position(|&x| (x - 7.0).abs() < 1e-9)
            .unwrap();
        o.self_weight_deflection_m[i] + o.placements[0].deflection_m[i]
    };
    let o = case("lift-off");
    assert!(rel(hinge(&o), w_exact) < 0.01, "{} vs {w_exact}", hinge(&o));
    let lin = case("linear");
    assert!(
        rel(hinge(&lin), w_exact) > 0.05,
        "linear {} vs {w_exact}",
        hinge(&lin)
    );
    let sub = o.deck_submerged.as_ref().expect("deck_submerged reported");
    assert!(sub.outside_validity);
    assert!(
        rel(sub.max_m, -w_exact - d) < 0.05,
        "{} vs {}",
        sub.max_m,
        -w_exact - d
    );
    // Under water: the centre bay and the side bays where w·x/7 < −d, symmetric about 10.5 m.
    let x_sub = 7.0 * d / -w_exact;
    assert!((sub.from_m - x_sub).abs() < 1.0, "{sub:?} vs {x_sub}");
    assert!((sub.from_m + sub.to_m - 21.0).abs() < 1e-6, "{sub:?}");
    assert_eq!(o.verdict, Verdict::NoGo);
    assert!(
        o.verdict_reason.contains("deck goes under water"),
        "{}",
        o.verdict_reason
    );
    assert!(
        o.warnings
            .iter()
            .any(|w| w.contains("outside the model's validity"))
    );
}

/// The docs' table (docs/scenario.md, "Water contact"): the hinged-bridge thesis cases under
/// the three water models. Run with `cargo test --test contact water_model_table -- --ignored
/// --nocapture`; it prints the table (no assertion: the asserted numbers are above).
#[test]
#[ignore]
fn water_model_table() {
    let two = json!({"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6});
    let mut rows: Vec<(String, f64, Option<f64>, Value)> = Vec::new();
    let speeds = [5.0, 10.0, 15.0, 20.0, 25.0, 30.0];
    let t45 = [0.552, 0.570, 0.567, 0.732, 0.805, 0.813];
    let t411 = [0.447, 0.476, 0.531, 0.671, 0.747, 0.762];
    let t430 = [0.456, 0.465, 0.527, 0.895, 1.266];
    let t433 = [0.438, 0.476, 0.523, 0.788, 0.788];
    for (i, v) in speeds.iter().enumerate() {
        rows.push(("4.5 single axle 50 t".into(), *v, Some(t45[i]),
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 50, "axle_count": 1}], "speed_kmh": v})));
    }
    for (i, v) in speeds.iter().enumerate() {
        rows.push((
            "4.11 two-axle 50 t".into(),
            *v,
            Some(t411[i]),
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [two], "speed_kmh": v}),
        ));
    }
    for (table, gap, vals) in [
        ("4.30 2 × 50 t, S_v 40 m", 34.0, t430),
        ("4.33 2 × 50 t, S_v 30 m", 24.0, t433),
    ] {
        for (i, v) in speeds[..5].iter().enumerate() {
            rows.push((table.into(), *v, Some(vals[i]),
                json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [two], "convoy": {"count": 2, "spacing_m": gap}, "speed_kmh": v})));
        }
    }
    rows.push(("MLC 70 tracked".into(), 16.0, None,
        json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "speed_kmh": 16})));
    println!(
        "| thesis table | km/h | thesis max displ. (m) | linear | lift-off, added mass kept | lift-off, added mass removed |"
    );
    println!("|---|---|---|---|---|---|");
    for (name, v, thesis, case) in rows {
        let cell = |o: &Outcome| {
            format!(
                "{:.3} m · {:.3} · {}",
                o.max_deflection_m,
                o.freeboard_utilisation,
                o.verdict.as_str()
            )
        };
        let lin = run(with_analysis(case.clone(), json!({"buoyancy": "linear"})));
        let kept = run(with_analysis(
            case.clone(),
            json!({"added_mass_when_dry": "kept"}),
        ));
        let removed = run(with_analysis(
            case,
            json!({"added_mass_when_dry": "removed"}),
        ));
        println!(
            "| {name} | {v} | {} | {} | {} | {} |",
            thesis.map_or("—".into(), |t| format!("{t:.3}")),
            cell(&lin),
            cell(&kept),
            cell(&removed)
        );
    }
}
