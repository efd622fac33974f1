//! Claims per second on the shared queue: is the queue ever the bottleneck?
//!
//! For each backend (`QUEUE_DATABASE`: `postgres`, `sqlite` or `both`, the default) it queues
//! `QUEUE_UNITS` trivial assessments (default 10,000) through the store's admission, then runs
//! `QUEUE_LOOPS` worker loops (default 32) that each claim a unit (the claim every worker
//! makes: `FOR UPDATE SKIP LOCKED` on PostgreSQL) and complete it (the fenced completion: the
//! lease checked, status, summary written; no results or permit) as fast as the database lets
//! them, until the queue is empty. Prints units claimed and completed per second, and checks
//! that every unit was claimed once. PostgreSQL is a server this bench starts
//! (`tests/store_common/pg.rs`, `fsync` off) on the same machine as the loops.
//!
//! `cargo bench --bench queue`.

#[path = "../tests/store_common/pg.rs"]
mod pg;

use std::sync::Arc;
use std::time::Instant;

use pontoon::store::*;

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let units = env("QUEUE_UNITS", 10_000).clamp(100, 200_000);
    let loops = env("QUEUE_LOOPS", 32).clamp(1, 256);
    let which = std::env::var("QUEUE_DATABASE").unwrap_or_else(|_| "both".into());
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    for backend in ["postgres", "sqlite"] {
        if which == backend || which == "both" {
            rt.block_on(run(backend, units, loops));
        }
    }
}

async fn run(backend: &str, units: usize, loops: usize) {
    let dir = tempfile::tempdir().unwrap();
    let url = if backend == "postgres" {
        pg::fresh_database().await.expect("PostgreSQL binaries")
    } else {
        format!("sqlite://{}", dir.path().join("queue.db").display())
    };
    let store: Arc<dyn Store> = open(&url).await.unwrap();
    let room = Admission {
        max_queued: i64::MAX,
        max_key_crossings: i64::MAX,
    };
    let t0 = Instant::now();
    let now = timestamp(chrono::Utc::now());
    for i in 0..units {
        let a = NewAssessment {
            id: format!("u{i:06}"),
            request_json: "{}".into(),
            bridge_spec_json: None,
            bridge_key: "b".into(),
            vehicle_id: "v".into(),
            vehicle_label: "v".into(),
            vehicle_class: None,
            convoy_count: 1,
            spacing_m: 0.0,
            speed_kmh: Some(10.0),
            eccentricity_m: 0.0,
            current_ms: 0.0,
            verify_envelope: false,
            case_count: 1,
            created_at: now.clone(),
            created_by: None,
            crossings: 1,
        };
        store.create_assessment(&a, None, &room).await.unwrap();
    }
    let queued_s = t0.elapsed().as_secs_f64();
    let done = Completion {
        verdict: "GO".into(),
        summary_json: "{}".into(),
        results: Vec::new(),
        permit: None,
    };
    let t0 = Instant::now();
    let mut set = tokio::task::JoinSet::new();
    for w in 0..loops {
        let (store, done) = (store.clone(), done.clone());
        set.spawn(async move {
            let owner = format!("bench/w{w}");
            let mut mine = 0usize;
            loop {
                let now = timestamp(chrono::Utc::now());
                let until = timestamp(chrono::Utc::now() + chrono::Duration::seconds(30));
                let Some(c) = store
                    .claim(&[Kind::Assessment], &owner, &now, &until)
                    .await
                    .unwrap()
                else {
                    return mine;
                };
                let r = store.complete(&c.lease, &now, &done).await.unwrap();
                assert_eq!(r, Completed::Succeeded);
                mine += 1;
            }
        });
    }
    let per_loop = set.join_all().await;
    let s = t0.elapsed().as_secs_f64();
    let claimed: usize = per_loop.iter().sum();
    let succeeded: i64 = store
        .list_assessments(&AssessmentFilter {
            status: Some("succeeded".into()),
            limit: 1,
            ..Default::default()
        })
        .await
        .map(|v| v.len() as i64)
        .unwrap();
    assert_eq!(claimed, units, "every unit claimed once");
    assert_eq!(succeeded, 1);
    println!(
        "queue ({backend}): {units} units queued in {queued_s:.1} s ({:.0}/s); {loops} loops claimed and completed them in {s:.2} s: {:.0} claims/s (per loop: min {}, max {})",
        units as f64 / queued_s,
        units as f64 / s,
        per_loop.iter().min().unwrap(),
        per_loop.iter().max().unwrap(),
    );
    store.close().await;
}
