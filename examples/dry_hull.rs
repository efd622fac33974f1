//! Assesses heavy crossings of the hinged bridges whose hull lifts out of the water (the dry
//! hull's added mass leaving and re-joining the structure, `fem::water::wetted`), for profilers:
//! `valgrind --tool=callgrind target/release/examples/dry_hull 0` runs the first case alone;
//! no argument runs them all. Prints each case's steps, verdict and wall time.
const CASES: [&str; 4] = [
    r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}],
        "speed_kmh": 10, "eccentricity_m": 0.2925}"#,
    r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}],
        "speed_kmh": 20, "eccentricity_m": 0.2925}"#,
    r#"{"bridge": "ribbon-84-hinged-aluminium", "vehicles": [{"vehicle_class": "MLC50T"}],
        "speed_kmh": 12.9, "eccentricity_m": 0.2925}"#,
    r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}],
        "speed_kmh": 16, "current": {"velocity_ms": 1.0}}"#,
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
        let d = out.added_mass_when_dry.as_ref();
        println!(
            "case {k}: {} steps, hull dry {}, mass changes {}, largest rise {:.3} m, utilisation {:.4}, {:.1} ms",
            out.steps,
            d.is_some_and(|d| d.hull_dry),
            d.map_or(0, |d| d.mass_changes),
            out.max_hull_rise_m,
            out.freeboard_utilisation,
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}
