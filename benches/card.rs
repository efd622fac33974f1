//! The full default crossing card of `ribbon-84-hinged-steel` at one current (still water):
//! every catalogue class × normal, caution and risk, on 2 worker threads, through the outcome
//! cache in a fresh SQLite file — then the same study again on the same file (every crossing
//! reused). Prints the crossings solved and reused and the wall time of each run; README.md
//! records them. Run: `cargo bench --bench card` (minutes: each run is thousands of crossings).
//! `PONTOON_CARD_CLASSES=MLC30T,MLC70T` restricts the classes for a quick look;
//! `PONTOON_CARD_NOMINAL=1` runs the same card at the nominal inputs alone
//! (`uncertainty.nominal_only`), the baseline the robust card is measured against.

use std::sync::Arc;
use std::time::Instant;

use pontoon::jobs::cache::Cache;

fn main() {
    let lookup = |name: &str| pontoon::presets::bridge(name);
    let mut body = serde_json::json!({"bridge": "ribbon-84-hinged-steel"});
    if let Ok(c) = std::env::var("PONTOON_CARD_CLASSES") {
        body["vehicle_classes"] = serde_json::json!(c.split(',').collect::<Vec<_>>());
    }
    let nominal = std::env::var("PONTOON_CARD_NOMINAL").is_ok_and(|v| v == "1");
    if nominal {
        body["uncertainty"] = serde_json::json!({"nominal_only": true});
    }
    let req = pontoon::study::parse_study(&body.to_string()).expect("study parses");
    let (study, expected) = pontoon::jobs::study::admit(&req, &lookup).expect("study admitted");
    let dir = tempfile::tempdir().expect("tempdir");
    let url = format!("sqlite://{}", dir.path().join("card.db").display());
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .expect("runtime");
    let store = Arc::new(
        rt.block_on(pontoon::store::SqliteStore::open(&url))
            .expect("store"),
    );
    println!(
        "card ({}): {} lines (class × condition), up to {} assessments, 2 workers",
        if nominal {
            "nominal inputs only"
        } else {
            "robust verdicts"
        },
        study.lines.len(),
        study.max_assessments
    );
    for run in ["first", "repeat"] {
        let cache = Cache::store(store.clone(), rt.handle().clone());
        let t = Instant::now();
        let progress = |done: usize, total: usize| {
            eprintln!(
                "{run}: {done}/{total} lines, {:.0} s",
                t.elapsed().as_secs_f64()
            )
        };
        let r = pontoon::jobs::study::run_local(&study, &expected, &lookup, 2, &cache, &progress)
            .expect("study runs");
        let wall = t.elapsed().as_secs_f64();
        println!(
            "{run:>6}: {} crossings solved, {} reused, {wall:.1} s wall",
            r.cases_solved, r.cases_reused
        );
        if run == "first" {
            print!("{}", pontoon::study::table(&r));
        }
    }
}
