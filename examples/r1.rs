//! Runs the benchmark's reference case R1 (docs/examples/r1.json) once and prints its wall time,
//! for profilers (`valgrind --tool=callgrind target/release/examples/r1`).
fn main() {
    let s = pontoon::request::parse_request(include_str!("../docs/examples/r1.json"))
        .unwrap()
        .validate()
        .unwrap();
    let t = std::time::Instant::now();
    let out = pontoon::fem::assess(&s, &Default::default()).unwrap();
    println!(
        "R1: {} steps in {:.1} ms",
        out.steps,
        t.elapsed().as_secs_f64() * 1e3
    );
}
