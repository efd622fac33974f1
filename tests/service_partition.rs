//! A network partition across hosts made for this test (issue 29): PostgreSQL, an API node and
//! two worker nodes each in their own network namespace, joined by veth pairs (the test talks
//! to PostgreSQL and the API node over two more). Mid-study one worker's link is cut
//! (`ip link set … down`); its lease expires and the other worker takes its line; the link is
//! restored. The cut-off worker's late writes are refused (fencing: it logs the lost lease and
//! stores nothing for that line), and the study's result and permits are exactly those of an
//! uninterrupted run of the same study (`jobs::study::run_local` in this process).
//!
//! Needs root (network namespaces): `#[ignore]`d, and run by `.ci/run` with `--ignored` when
//! it runs as root. Run by hand as root, it fails — never passes silently — if namespaces
//! cannot be made.

mod service_common;

use std::time::{Duration, Instant};

use pontoon::store::db::q;
use service_common::netns::{Net, unavailable};
use service_common::nodes::{
    FAST, Node, create_key, four_lines, holding, log_events, submit_study, wait_study,
};
use service_common::pg::{Cluster, Options};
use service_common::{TestDb, client_with};

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs root for network namespaces; .ci/run runs it with --ignored as root"]
async fn a_cut_off_worker_writes_nothing_late_and_the_study_is_an_uninterrupted_runs() {
    if let Some(why) = unavailable() {
        panic!("the partition test cannot run here: {why}");
    }
    // Dropped last: the namespaces outlive the processes in them.
    let mut net = Net::new();
    let db_ns = net.host("db");
    let api_ns = net.host("api");
    let w1_ns = net.host("w1");
    let w2_ns = net.host("w2");
    let (_, db_for_test) = net.link(None, &db_ns);
    let (_, api_for_test) = net.link(None, &api_ns);
    let (_, db_for_api) = net.link(Some(&api_ns), &db_ns);
    let (w1_link, db_for_w1) = net.link(Some(&w1_ns), &db_ns);
    let (_, db_for_w2) = net.link(Some(&w2_ns), &db_ns);
    let subnet = {
        let o: Vec<&str> = db_for_test.ip.split('.').collect();
        format!("{}.{}.0.0/16", o[0], o[1])
    };
    let cluster = Cluster::start(Options {
        host: db_for_test.ip.clone(),
        listen: Some("*".into()),
        hba: vec![format!("host all all {subnet} trust")],
        wrap: Net::exec(&db_ns),
    })
    .expect("PostgreSQL binaries (this test needs them)");
    let url = cluster.create_database().await;
    let name = url.rsplit('/').next().unwrap().to_string();
    let key = create_key(&url);
    let d = tempfile::tempdir().unwrap();
    let spawn = |ns: &str, host: &str, db: &str, label: &str, args: &[&str]| {
        let mut all: Vec<&str> = args.to_vec();
        all.extend(FAST);
        Node::spawn_in(
            Some(ns),
            host,
            &cluster.url_at(db, &name),
            &all,
            &[(
                "PONTOON_SIGNING_KEY_FILE",
                d.path()
                    .join(format!("{label}.signing-key"))
                    .to_str()
                    .unwrap(),
            )],
            &d.path().join(format!("{label}.log")),
        )
    };
    let mut api = spawn(
        &api_ns,
        &api_for_test.ip,
        &db_for_api.ip,
        "api",
        &["serve", "--workers", "0", "--rate-limit-per-s", "0"],
    );
    api.ready(Duration::from_secs(60)).await;
    let mut w1 = spawn(
        &w1_ns,
        "",
        &db_for_w1.ip,
        "w1",
        &["worker", "--workers", "1"],
    );
    let mut w2 = spawn(
        &w2_ns,
        "",
        &db_for_w2.ip,
        "w2",
        &["worker", "--workers", "1"],
    );
    let c = client_with(&key);
    let id = submit_study(&c, &api, &four_lines()).await;

    // Cut w1 off while it holds a line.
    let t0 = Instant::now();
    let line = loop {
        if let Some(h) = holding(&c, &api, w1.child.id()).await.first() {
            break h.2.expect("a line");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "w1 never held a line"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    net.set(&w1_link, false);
    // Its lease expires (3 s), upkeep requeues the line and w2 claims it: attempt 2.
    let db = TestDb::open(&url).await;
    let attempts = || {
        db.scalar::<i64>(
            q("SELECT attempts FROM study_lines WHERE study_id = $1 AND line_index = $2")
                .bind(&id)
                .bind(line),
        )
    };
    let t0 = Instant::now();
    while attempts().await < 2 {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "line {line} never leased again"
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    net.set(&w1_link, true);
    let done = wait_study(&c, &api, &id, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");

    // Fencing: w1 learnt it lost the lease and stored nothing for the line; w2 stored it.
    let t0 = Instant::now();
    let w1_events = loop {
        let ev = log_events(&w1.log);
        if ev.iter().any(|e| {
            let m = e["message"].as_str().unwrap_or("");
            m.contains("lease lost") || m.contains("lost before")
        }) {
            break ev;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "w1 never saw its lease lost: {ev:?}"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    let stored = |events: &[serde_json::Value]| {
        events
            .iter()
            .filter(|e| e["message"] == "study line done" && e["span"]["line"] == line)
            .count()
    };
    assert_eq!(
        stored(&w1_events),
        0,
        "the cut-off worker stored line {line}"
    );
    assert_eq!(
        stored(&log_events(&w2.log)),
        1,
        "the other worker stored it once"
    );
    let (status, attempts_after): (String, i64) = db
        .one(
            q("SELECT status, attempts FROM study_lines WHERE study_id = $1 AND line_index = $2")
                .bind(&id)
                .bind(line),
        )
        .await;
    assert_eq!((status.as_str(), attempts_after), ("done", 2));
    w1.kill();
    w2.kill();
    api.kill();

    // Exactly the result and permits of an uninterrupted run of the same study.
    let lookup = |n: &str| pontoon::presets::bridge(n);
    let req = pontoon::study::parse_study(&four_lines().to_string()).unwrap();
    let (study, expected) = pontoon::jobs::study::admit(&req, &lookup).unwrap();
    let reference = tokio::task::spawn_blocking(move || {
        let cache = pontoon::jobs::cache::Cache::memory();
        pontoon::jobs::study::run_local(&study, &expected, &lookup, 2, &cache, &|_, _| {})
    })
    .await
    .unwrap()
    .unwrap();
    let reference = serde_json::to_value(&reference).unwrap();
    for part in ["card", "classes"] {
        assert_eq!(done["result"][part], reference[part], "{part}");
    }
    let permits: Vec<(String, f64, f64)> = db
        .all(q(
            "SELECT vehicle_class, min_speed_kmh, max_speed_kmh FROM permits ORDER BY vehicle_class",
        ))
        .await;
    let mut want: Vec<(String, f64)> = reference["classes"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| {
            Some((
                c["vehicle_class"].as_str()?.to_string(),
                c["max_speed_kmh"].as_f64()?,
            ))
        })
        .collect();
    want.sort_by(|a, b| a.0.cmp(&b.0));
    let got: Vec<(String, f64)> = permits.iter().map(|p| (p.0.clone(), p.2)).collect();
    assert_eq!(
        got, want,
        "one permit per permitted line, at its permitted speed"
    );
    db.close().await;
    drop(cluster);
}
