//! Columns on the crossing card (issue 31): each class and grid spacing gets its own line of
//! speeds under the single-vehicle rule, and the card gives the (spacing, speed) that moves the
//! most vehicles per hour. The issue's three cases on `ribbon-84-hinged-steel`, `normal`,
//! spacings 30.5, 50 and 100 m (coarser analysis than a permit's: 1 m elements, 0.01 s steps,
//! and a 7.5 km/h grid to keep CI cheap; the rule does not depend on them):
//! - MLC 30T, which the card answered "no convoy spacing on the grid is GO at 45 km/h", now gets
//!   a column answer;
//! - MLC 20T's card column is the throughput's maximum over every permitted (spacing, speed),
//!   not the largest spacing at the vehicle alone's speed;
//! - MLC 70T's column is capped by its own lower speed.
//!
//! Every number is checked from outside the study: vehicles per hour by hand from the
//! catalogue's axle span, and each column's answer by the assessment a client would submit for
//! it, solved without the study's cache: GO at its permitted speed with the study's
//! utilisation, NO-GO at the next grid speed when the study found one.

use pontoon::conditions::Condition;
use pontoon::jobs::cache::Cache;
use pontoon::study::{self, ClassResult};

fn lookup(name: &str) -> Option<pontoon::request::BridgeSpec> {
    pontoon::presets::bridge(name)
}

const COARSE: &str = r#"{"element_length_m": 1.0, "time_step_s": 0.01}"#;

/// The assessment a client would submit for the column of `class` at `gap_m` and `speed_kmh`
/// (the same request the study makes: the condition made explicit, the bridge full of it):
/// its robust verdict and utilisation, solved here without a cache.
fn column_assessment(class: &str, speed_kmh: f64, gap_m: f64) -> (bool, f64) {
    let alone = pontoon::request::parse_request(&format!(
        r#"{{"bridge": "ribbon-84-hinged-steel", "vehicles": [{{"vehicle_class": "{class}"}}],
             "condition": "normal", "speed_kmh": {speed_kmh}, "analysis": {COARSE}}}"#
    ))
    .unwrap();
    let p = pontoon::plan::plan(&alone).unwrap();
    let column = study::convoy_request(&p.request, p.requested().bridge.length_m, gap_m);
    let cp = pontoon::plan::plan(&column).unwrap();
    let solved = pontoon::plan::execute(&cp, &Default::default()).unwrap();
    let s = pontoon::plan::summarise(&cp, &solved);
    (
        s.verdict == pontoon::fem::Verdict::Go,
        s.robust_utilisation(),
    )
}

#[test]
fn columns_get_a_speed_and_a_spacing() {
    let req = study::parse_study(&format!(
        r#"{{"bridge": "ribbon-84-hinged-steel", "vehicle_classes": ["MLC20T", "MLC30T", "MLC70T"],
             "conditions": ["normal"], "speed_step_kmh": 7.5, "max_speed_kmh": 22.5,
             "spacings_m": [30.5, 50, 100], "analysis": {COARSE}}}"#
    ))
    .unwrap();
    let (s, expected) = pontoon::jobs::study::admit(&req, &lookup).unwrap();
    let cache = Cache::memory();
    let r = pontoon::jobs::study::run_local(&s, &expected, &lookup, 2, &cache, &|_, _| {}).unwrap();
    print!("{}", study::table(&r));
    let class = |id: &str| -> &ClassResult {
        r.classes
            .iter()
            .find(|c| c.vehicle_class == id && c.condition == Condition::Normal)
            .unwrap()
    };
    for id in ["MLC20T", "MLC30T", "MLC70T"] {
        let c = class(id);
        let v_alone = c.max_speed_kmh.expect("the vehicle alone crosses");
        assert_eq!(c.columns.len(), 3, "{id}");
        let span = pontoon::catalogue::get(id)
            .unwrap()
            .axle_positions_behind_front_m()
            .last()
            .copied()
            .unwrap();
        // Vehicles per hour by hand: one vehicle per (span + gap) of road at v.
        let mut best: Option<(f64, f64, f64)> = None;
        for k in &c.columns {
            if let Some(v) = k.max_speed_kmh {
                assert!(
                    v <= v_alone,
                    "{id} at {} m: {v} above the vehicle alone",
                    k.spacing_m
                );
                let vph = v * 1000.0 / (span + k.spacing_m);
                assert!((k.vehicles_per_hour.unwrap() - vph).abs() < 1e-9);
                if best.is_none_or(|b| vph > b.2 || (vph == b.2 && k.spacing_m > b.0)) {
                    best = Some((k.spacing_m, v, vph));
                }
            }
        }
        let col = c.column.as_ref().expect("a column answer");
        let (gap, v, vph) = best.unwrap();
        assert_eq!((col.spacing_m, col.max_speed_kmh), (gap, Some(v)), "{id}");
        assert!((col.vehicles_per_hour.unwrap() - vph).abs() < 1e-9);
        // The card's column is the assessment a client would submit for it.
        let (go, u) = column_assessment(id, v, gap);
        assert!(go, "{id}: {gap} m at {v} km/h");
        assert_eq!(Some(u), col.utilisation, "{id}: {gap} m at {v} km/h");
        if let Some(n) = col.nogo_speed_kmh {
            let (go, _) = column_assessment(id, n, gap);
            assert!(!go, "{id}: {gap} m at {n} km/h should be NO-GO");
        }
        assert!(c.reason.contains("columns:"), "{}", c.reason);
    }
    // MLC 30T: a column answer where the card had said "no convoy spacing on the grid".
    assert!(!class("MLC30T").reason.contains("no convoy spacing"));
    // MLC 20T: the best column moves more vehicles per hour than the widest spacing at the
    // vehicle alone's speed, the card's old answer (100 m at 45 km/h).
    let c20 = class("MLC20T");
    let wide = c20.columns.iter().find(|k| k.spacing_m == 100.0).unwrap();
    assert!(
        c20.column.as_ref().unwrap().vehicles_per_hour.unwrap() >= wide.vehicles_per_hour.unwrap()
    );
}
