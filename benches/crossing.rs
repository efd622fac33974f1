//! Reference case R1: `ribbon-84-rigid-steel`, 0.5 m elements, full 3-D model, one 50 t two-axle
//! vehicle at 15 km/h, time step 0.005 s, 2 s tail. Target: ≤ 100 ms wall on one core.
//!
//! Reported: the whole assessment (mesh + self-weight + modes + crossing: "cold") and the
//! crossing alone on a prepared bridge ("warm", what every further crossing of the same bridge
//! costs), plus µs per step per DOF of the vertical–torsional block that is stepped.
//! Run: `cargo bench --bench crossing`.

use criterion::{Criterion, criterion_group, criterion_main};
use pontoon::fem::{self, Control};
use std::hint::black_box;
use std::time::Instant;

/// R1 as the README and `examples/r1.rs` describe it (docs/examples/r1.json).
fn r1() -> pontoon::fem::model::Scenario {
    pontoon::request::parse_request(include_str!("../docs/examples/r1.json"))
        .unwrap()
        .validate()
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let s = r1();
    let ctl = Control::default();
    let prepared = fem::prepare(&s.bridge, &s.analysis).unwrap();
    // One timed run for the per-step figure.
    let t0 = Instant::now();
    let out = fem::assess_prepared(&prepared, &s, &ctl).unwrap();
    let dt = t0.elapsed().as_secs_f64();
    let dofs = prepared.model.vt.n() + prepared.model.lateral.n() + prepared.model.axial.n();
    eprintln!(
        "R1: {} steps, {} DOFs in the model ({} stepped), {:.3} µs per step per stepped DOF, {:.1} ms warm",
        out.steps,
        dofs,
        prepared.model.vt.n(),
        dt * 1e6 / out.steps as f64 / prepared.model.vt.n() as f64,
        dt * 1e3
    );
    let mut g = c.benchmark_group("R1");
    g.sample_size(20);
    g.bench_function("cold: prepare + crossing", |b| {
        b.iter(|| black_box(fem::assess(black_box(&s), &ctl).unwrap()))
    });
    g.bench_function("warm: crossing on a prepared bridge", |b| {
        b.iter(|| black_box(fem::assess_prepared(&prepared, black_box(&s), &ctl).unwrap()))
    });
    g.bench_function("prepare only", |b| {
        b.iter(|| black_box(fem::prepare(&s.bridge, &s.analysis).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
