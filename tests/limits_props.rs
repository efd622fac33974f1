//! Property tests over request JSON (issue 8): validation never panics, and every request the
//! service would accept (`jobs::admit`, what both the API and the worker run) stays within the
//! documented limits of `pontoon::limits` — checked here on the resolved cases themselves
//! (column size, axles, speed, steps), not only through the estimate's own verdict.

use proptest::prelude::*;
use serde_json::{Map, Value, json};

use pontoon::fem::model::Mode;
use pontoon::limits;
use pontoon::request::request_from_value;

/// Numbers that probe the edges: zero, the smallest subnormal, tiny, negative, huge, ordinary.
fn num() -> impl Strategy<Value = Value> {
    prop_oneof![
        8 => (1.0..60.0f64).prop_map(|x| json!(x)),
        1 => Just(json!(0)),
        1 => Just(json!(5e-324)),
        1 => Just(json!(1e-6)),
        1 => Just(json!(1e-5)),
        1 => Just(json!(-1)),
        1 => Just(json!(1e308)),
        1 => (0.0..150.0f64).prop_map(|x| json!(x)),
        1 => (0.0..2.0f64).prop_map(|x| json!(x)),
        1 => any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| json!(x)),
    ]
}

fn count() -> impl Strategy<Value = Value> {
    prop_oneof![
        6 => (0u64..4).prop_map(|x| json!(x)),
        2 => (0u64..200).prop_map(|x| json!(x)),
        1 => Just(json!(10_000_000u64)),
        1 => Just(json!(u64::MAX)),
    ]
}

fn opt(map: &mut Map<String, Value>, key: &str, v: Option<Value>) {
    if let Some(v) = v {
        map.insert(key.into(), v);
    }
}

fn vehicle() -> impl Strategy<Value = Value> {
    prop_oneof![
        usual(1.0, 70.0).prop_map(|m| json!({"mass_t": m})),
        (usual(1.0, 70.0), count(), usual(0.5, 6.0))
            .prop_map(|(m, n, s)| json!({"mass_t": m, "axle_count": n, "axle_spacing_m": s})),
        num().prop_map(|m| json!({"model": "force", "mass_t": m})),
        Just(json!({"vehicle_class": "MLC40T"})),
    ]
}

fn bridge() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(json!("ribbon-84-hinged-steel")),
        Just(json!("ribbon-84-rigid-steel")),
        usual(4.0, 100.0).prop_map(|l| json!({"length_m": l, "width_m": 4, "depth_m": 1,
            "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02},
            "material": "steel"})),
    ]
}

/// Mostly ordinary values of a field, sometimes an edge value.
fn usual(lo: f64, hi: f64) -> impl Strategy<Value = Value> {
    prop_oneof![4 => (lo..hi).prop_map(|x| json!(x)), 1 => num()]
}

prop_compose! {
    fn request()(
        bridge in bridge(),
        vehicles in prop_oneof![3 => prop::collection::vec(vehicle(), 1..3), 1 => prop::collection::vec(vehicle(), 0..25)],
        speed in prop::option::weighted(0.9, usual(1.0, 60.0)),
        convoy in prop::option::weighted(0.3, (count(), prop::option::of(usual(0.0, 60.0)))),
        time_step in prop::option::weighted(0.3, usual(1e-4, 0.02)),
        tail in prop::option::weighted(0.3, usual(0.0, 20.0)),
        element in prop::option::weighted(0.2, prop_oneof![Just(json!(0.5)), Just(json!(0.25)), Just(json!(1e-3)), num()]),
        mode in prop::option::weighted(0.2, prop_oneof![Just("static"), Just("dynamic")]),
        positions in prop::option::weighted(0.2, prop::collection::vec(usual(0.0, 80.0), 0..4)),
        verify in prop::option::weighted(0.3, any::<bool>()),
        condition in prop::option::weighted(0.2, prop_oneof![Just("normal"), Just("caution"), Just("risk")]),
        ecc in prop::option::weighted(0.3, usual(-2.0, 2.0)),
    ) -> Value {
        let mut m = Map::new();
        m.insert("bridge".into(), bridge);
        m.insert("vehicles".into(), Value::Array(vehicles));
        opt(&mut m, "speed_kmh", speed);
        opt(&mut m, "convoy", convoy.map(|(c, s)| {
            let mut cm = Map::new();
            cm.insert("count".into(), c);
            opt(&mut cm, "spacing_m", s);
            Value::Object(cm)
        }));
        let mut a = Map::new();
        opt(&mut a, "time_step_s", time_step);
        opt(&mut a, "tail_s", tail);
        opt(&mut a, "element_length_m", element);
        if !a.is_empty() {
            m.insert("analysis".into(), Value::Object(a));
        }
        opt(&mut m, "mode", mode.map(|s| json!(s)));
        opt(&mut m, "vehicle_positions_m", positions.map(Value::Array));
        opt(&mut m, "verify_envelope", verify.map(|b| json!(b)));
        opt(&mut m, "condition", condition.map(|s| json!(s)));
        opt(&mut m, "eccentricity_m", ecc);
        Value::Object(m)
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// Arbitrary text never panics the parser.
    #[test]
    fn parsing_any_text_never_panics(text in ".{0,200}") {
        let _ = pontoon::request::parse_request(&text);
    }

    /// Validation never panics, and an accepted request is within every limit.
    #[test]
    fn an_accepted_request_is_within_the_limits(body in request()) {
        let Ok(req) = request_from_value(body.clone()) else { return Ok(()); };
        let lookup = |name: &str| pontoon::presets::bridge(name);
        let Ok(plan) = pontoon::jobs::admit(&req, &lookup) else { return Ok(()); };
        if std::env::var_os("LIMITS_PROPS_TRACE").is_some() {
            eprintln!("accepted: {} cases", plan.cases.len());
        }
        prop_assert!(plan.cases.len() <= limits::MAX_CASES_PER_JOB, "{body}");
        let mut work = 0.0;
        for (_, s) in &plan.cases {
            prop_assert!(s.vehicles.len() <= limits::MAX_COLUMN_VEHICLES, "{body}");
            let axles: usize = s.vehicles.iter().map(|v| v.axles.len()).sum();
            prop_assert!(axles <= limits::MAX_COLUMN_AXLES, "{body}");
            let elements = (s.bridge.length_m / s.analysis.element_length_m).round();
            prop_assert!(elements <= limits::MAX_ELEMENTS as f64, "{body}");
            let steps = pontoon::cost::case_steps(s);
            prop_assert!(steps <= limits::MAX_STEPS_PER_CASE, "{body}");
            if s.mode == Mode::Dynamic {
                prop_assert!(s.speed_ms * 3.6 >= limits::MIN_SPEED_KMH - 1e-9, "{body}");
                prop_assert!(s.speed_ms.is_finite() && s.speed_ms > 0.0);
            }
            work += steps as f64 * ((elements + 1.0) * 5.0 + (axles * axles) as f64);
        }
        // Independent upper bound on the estimate's work (5 DOFs per node at most).
        prop_assert!(work.is_finite());
        let e = pontoon::cost::estimate(plan.cases.iter().map(|(_, s)| s));
        prop_assert!(e.work_units <= limits::MAX_WORK_UNITS_PER_JOB, "{body}");
        prop_assert!(e.work_units <= work + 1.0);
    }
}
