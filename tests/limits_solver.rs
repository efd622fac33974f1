//! The solver's own guards (issue 8): a scenario that got past validation — a stored job from
//! an older version, a library caller — fails with `SolveError::Limit` before the solver
//! allocates anything that large, instead of aborting the process. The sizes are the
//! documented limits of `pontoon::limits`.

use pontoon::fem::integrator::newmark::{CoupledStepper, StepperError};
use pontoon::fem::model::Scenario;
use pontoon::fem::model::vehicle::Column;
use pontoon::fem::{Control, SolveError};
use pontoon::limits;
use pontoon::request::parse_request;
use serde_json::json;

/// A cheap valid scenario: a 20 m steel beam on water, one two-axle vehicle.
fn beam() -> Scenario {
    let r = parse_request(
        &json!({
            "bridge": {"length_m": 20, "width_m": 4, "depth_m": 1,
                       "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02},
                       "material": "steel"},
            "vehicles": [{"mass_t": 20, "axle_count": 20, "axle_spacing_m": 1.0}],
            "speed_kmh": 20,
            "analysis": {"element_length_m": 0.5, "time_step_s": 0.01},
            "verify_envelope": false
        })
        .to_string(),
    )
    .unwrap();
    r.validate().unwrap()
}

/// The poison pill, built past validation: 1000 vehicles of 20 axles (20,000 axles;
/// the stepper's two axles² matrices alone would be 3.2 GB each).
#[test]
fn the_poison_pill_column_is_refused_by_the_solver() {
    let mut s = beam();
    let unit = s.vehicles[0].clone();
    s.vehicles = vec![unit; 1000];
    let t0 = std::time::Instant::now();
    let err = pontoon::fem::assess(&s, &Control::default()).unwrap_err();
    match err {
        SolveError::Limit(m) => assert!(m.contains("20000 axles"), "{m}"),
        other => panic!("expected a limit, got {other:?}"),
    }
    assert!(t0.elapsed() < std::time::Duration::from_secs(10));
}

/// The stepper checks its own buffer sizes: one axle over the column limit is an error.
#[test]
fn the_stepper_refuses_buffers_beyond_the_limits() {
    let s = beam();
    let p = pontoon::fem::prepare(&s.bridge, &s.analysis).unwrap();
    let unit = s.vehicles[0].clone(); // 20 axles
    let n_units = limits::MAX_COLUMN_AXLES / 20 + 1;
    let column = Column::new(&vec![unit.clone(); n_units], 10.0);
    assert!(column.axles.len() > limits::MAX_COLUMN_AXLES);
    let r = CoupledStepper::new(&p.model.vt.m, &p.model.vt.k, 0.0, 0.0, 0.01, column);
    assert!(matches!(r, Err(StepperError::TooLarge(_))));
    // At the limit it builds.
    let column = Column::new(&vec![unit; limits::MAX_COLUMN_AXLES / 20], 10.0);
    assert!(CoupledStepper::new(&p.model.vt.m, &p.model.vt.k, 0.0, 0.0, 0.01, column).is_ok());
}

/// A speed that makes the step count overflow (5e-324 km/h) or huge (1e-6 km/h) is refused
/// by the solver before it steps: the bridge (20 m) at 1e-6 km/h takes 7.2·10⁷ s, i.e.
/// 7.2·10⁹ steps of 0.01 s.
#[test]
fn endless_crossings_are_refused_by_the_solver() {
    for kmh in [5e-324, 1e-6] {
        let mut s = beam();
        s.speed_ms = kmh / 3.6;
        match pontoon::fem::assess(&s, &Control::default()) {
            Err(SolveError::Limit(m)) => assert!(m.contains("time steps"), "{m}"),
            other => panic!("expected a limit at {kmh} km/h, got {other:?}"),
        }
    }
}

/// The cost estimate the API checks agrees with the solver's step count on the reference
/// beam: ((20 m + 19 m wheelbase) / 5.556 m/s + 2 s tail) / 0.01 s = 903 steps (the solver
/// reports its own count in the outcome).
#[test]
fn the_estimate_counts_the_solvers_steps() {
    let s = beam();
    let est = pontoon::cost::case_steps(&s);
    let out = pontoon::fem::assess(&s, &Control::default()).unwrap();
    let expected = ((20.0 + 19.0) / (20.0 / 3.6) + 2.0) / 0.01_f64;
    assert_eq!(est, expected.ceil() as u64);
    assert_eq!(out.steps as u64, est);
}
