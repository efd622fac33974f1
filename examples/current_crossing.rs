//! One crossing of a capacity study's current line and the same crossing in still water, for
//! profilers: `perf record -g target/release/examples/current_crossing 1` runs the current
//! crossing alone, `… 0` the still one; no argument runs both. Prints each one's steps, stepped
//! blocks and wall time.
const CASES: [&str; 2] = [
    r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC50T"}],
        "condition": "normal", "speed_kmh": 7.5}"#,
    r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC50T"}],
        "condition": "normal", "speed_kmh": 7.5, "current": {"velocity_ms": 1.5}}"#,
];

fn main() {
    let only: Option<usize> = std::env::args().nth(1).map(|a| a.parse().unwrap());
    for (k, case) in CASES.iter().enumerate() {
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let s = pontoon::request::parse_request(case)
            .unwrap()
            .validate()
            .unwrap();
        let t = std::time::Instant::now();
        let out = pontoon::fem::assess(&s, &Default::default()).unwrap();
        println!(
            "case {k}: {} steps, current {}, utilisation {:.4}, {:.1} ms",
            out.steps,
            s.current.is_some(),
            out.freeboard_utilisation,
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}
