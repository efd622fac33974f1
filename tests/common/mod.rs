//! Helpers shared by the solver tests: run a scenario given as JSON.
#![allow(dead_code)]

use pontoon::fem::{self, Outcome};
use pontoon::request::request_from_value;

/// Validate and solve a scenario; panics with the validation errors if it is invalid.
pub fn run(v: serde_json::Value) -> Outcome {
    let req = request_from_value(v).expect("request parses");
    let s = req
        .validate()
        .unwrap_or_else(|e| panic!("invalid scenario: {e}"));
    fem::assess(&s, &Default::default()).expect("solver runs")
}

pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// Classical fourth-order Runge–Kutta on a state vector, fixed step.
/// A first-order system: (t, state, derivative out).
pub type Rhs<'a> = &'a dyn Fn(f64, &[f64], &mut [f64]);

pub fn rk4(state: &mut [f64], t: f64, dt: f64, f: Rhs) {
    let n = state.len();
    let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut tmp = vec![0.0; n];
    f(t, state, &mut k1);
    for i in 0..n {
        tmp[i] = state[i] + 0.5 * dt * k1[i];
    }
    f(t + 0.5 * dt, &tmp, &mut k2);
    for i in 0..n {
        tmp[i] = state[i] + 0.5 * dt * k2[i];
    }
    f(t + 0.5 * dt, &tmp, &mut k3);
    for i in 0..n {
        tmp[i] = state[i] + dt * k3[i];
    }
    f(t + dt, &tmp, &mut k4);
    for i in 0..n {
        state[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}
