//! The robust verdict's cost against the nominal verdict's, in crossings solved and wall time,
//! on three assessments: MLC 70T under `caution` on the hinged bridge (screened near the limit
//! since the dry hull's added mass leaves with the water), MLC 70T's vehicle at 67 t under
//! `caution` (searched: nominal GO, robust NO-GO), and MLC 40T under `normal` on the rigid
//! bridge in still water and in a 1 m/s current (far from the limit: screened). Each is planned
//! and solved without a cache, best of 3 wall times, on one thread. README.md records the
//! figures. Run: `cargo bench --bench robust`.

use std::time::Instant;

fn solves(body: &serde_json::Value) -> (usize, f64, String) {
    let req = pontoon::request::parse_request(&body.to_string()).expect("request parses");
    let plan = pontoon::plan::plan(&req).expect("request plans");
    let mut best = f64::INFINITY;
    let mut out = (0, String::new());
    for _ in 0..3 {
        let prepared = pontoon::fem::PreparedBridges::default();
        let mut n = 0;
        let t = Instant::now();
        let solved = pontoon::plan::execute_with(&plan, &Default::default(), &mut |s, c| {
            n += 1;
            pontoon::fem::assess_prepared(&*prepared.get(s)?, s, c)
        })
        .expect("solves");
        best = best.min(t.elapsed().as_secs_f64());
        let verdict = match &solved.robust {
            Some(r) => format!(
                "{} {:.4}{}",
                r.verdict.as_str(),
                r.freeboard_utilisation,
                if r.screened { " (screened)" } else { "" }
            ),
            None => format!(
                "{} {:.4}",
                solved.governing().outcome.verdict.as_str(),
                solved.governing().outcome.freeboard_utilisation
            ),
        };
        out = (n, verdict);
    }
    (out.0, best, out.1)
}

fn main() {
    use serde_json::json;
    let cases = [
        (
            "MLC70T caution, hinged",
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "condition": "caution"}),
        ),
        (
            "MLC70T at 67 t caution, hinged",
            json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T", "mass_t": 67}], "condition": "caution"}),
        ),
        (
            "MLC40T normal, rigid, still water",
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"vehicle_class": "MLC40T"}], "condition": "normal"}),
        ),
        (
            "MLC40T normal, rigid, 1 m/s current",
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"vehicle_class": "MLC40T"}], "condition": "normal",
                   "current": {"velocity_ms": 1.0}}),
        ),
    ];
    println!(
        "| assessment | nominal: solves, wall | robust: solves, wall | ratio solves, wall | robust verdict |"
    );
    println!("|---|---|---|---|---|");
    for (name, body) in cases {
        let mut nominal = body.clone();
        nominal["uncertainty"] = json!({"nominal_only": true});
        let (n0, t0, _) = solves(&nominal);
        let (n1, t1, v) = solves(&body);
        println!(
            "| {name} | {n0}, {:.2} s | {n1}, {:.2} s | {:.2}×, {:.2}× | {v} |",
            t0,
            t1,
            n1 as f64 / n0 as f64,
            t1 / t0
        );
    }
}
