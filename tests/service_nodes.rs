//! Several `pontoon` processes on one database: started at once on a fresh database, each
//! comes up (the migrations run once, under a lock) and the first start's approver key is
//! created once; on PostgreSQL, two worker processes share a thousand jobs with none claimed
//! twice and none lost, and a worker node killed mid-study loses and duplicates nothing.

mod service_common;

use std::path::Path;
use std::time::{Duration, Instant};

use pontoon::store::db::q;
use service_common::nodes::{
    FAST, Node, create_key, four_lines, holding, logged, nodes_with_pid, submit_study, wait_study,
};
use service_common::{TestDb, beam_request, client_with, split};

/// Issue 27's finding: two processes started at once on a fresh database, one exited ("table
/// bridges already exists", 3 of 3 tries). Both must come up, on the schema version this build
/// carries, with exactly one bootstrap approver key between them.
async fn two_nodes_started_at_once_both_come_up(url: &str, dir: &std::path::Path) {
    let mut nodes: Vec<Node> = (0..2)
        .map(|i| {
            Node::spawn(
                url,
                &["serve", "--workers", "1"],
                &[(
                    "PONTOON_SIGNING_KEY_FILE",
                    dir.join(format!("node{i}.signing-key")).to_str().unwrap(),
                )],
                &dir.join(format!("node{i}.log")),
            )
        })
        .collect();
    for n in &mut nodes {
        n.ready(Duration::from_secs(60)).await;
    }
    let logs: Vec<String> = nodes
        .iter()
        .map(|n| std::fs::read_to_string(&n.log).unwrap())
        .collect();
    let printed = logs
        .iter()
        .filter(|l| l.contains("export PONTOON_KEY="))
        .count();
    assert_eq!(printed, 1, "one bootstrap key between them:\n{logs:#?}");
    for n in &mut nodes {
        n.kill();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sqlite_two_nodes_started_at_once_both_come_up() {
    for _ in 0..3 {
        let d = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", d.path().join("pontoon.db").display());
        two_nodes_started_at_once_both_come_up(&url, d.path()).await;
    }
}

/// PostgreSQL: two nodes started at once on a fresh database both come up too.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn postgres_two_nodes_started_at_once_both_come_up() {
    let Some(url) = service_common::pg::fresh_database().await else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    two_nodes_started_at_once_both_come_up(&url, d.path()).await;
}

/// A node of `args` on `url`, with its own signing key file and log in `dir`.
fn node(url: &str, dir: &Path, name: &str, args: &[&str]) -> Node {
    let mut all: Vec<&str> = args.to_vec();
    all.extend(FAST);
    Node::spawn(
        url,
        &all,
        &[(
            "PONTOON_SIGNING_KEY_FILE",
            dir.join(format!("{name}.signing-key")).to_str().unwrap(),
        )],
        &dir.join(format!("{name}.log")),
    )
}

/// Issue 29: two worker processes (two worker loops each) on one PostgreSQL database and
/// 1,000 trivial jobs queued through an API-only node: every job succeeds once (one claim,
/// one permit, each solved by exactly one of the two processes, by their own logs), none is
/// lost, and both processes took a share.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn two_worker_processes_share_a_thousand_jobs_none_twice_none_lost() {
    const JOBS: usize = 1000;
    let Some(url) = service_common::pg::fresh_database().await else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let key = create_key(&url);
    let mut api = node(
        &url,
        d.path(),
        "api",
        &[
            "serve",
            "--workers",
            "0",
            "--max-queued",
            "5000",
            "--rate-limit-per-s",
            "0",
        ],
    );
    api.ready(Duration::from_secs(60)).await;
    let mut workers: Vec<Node> = (0..2)
        .map(|i| {
            node(
                &url,
                d.path(),
                &format!("w{i}"),
                &["worker", "--workers", "2"],
            )
        })
        .collect();
    let c = client_with(&key);
    let mut submitters = tokio::task::JoinSet::new();
    for part in 0..8 {
        let (c, url) = (c.clone(), api.url("/v1/assessments"));
        submitters.spawn(async move {
            let mut ids = Vec::new();
            for i in (part..JOBS).step_by(8) {
                let body = beam_request(5.0 + i as f64 * 0.001);
                let r = c.post(&url).json(&body).send().await.unwrap();
                let (st, v, _) = split(r).await;
                assert_eq!(st, 202, "{v}");
                ids.push(v["id"].as_str().unwrap().to_string());
            }
            ids
        });
    }
    let mut ids: Vec<String> = submitters.join_all().await.into_iter().flatten().collect();
    ids.sort();
    assert_eq!(ids.len(), JOBS);
    let db = TestDb::open(&url).await;
    let t0 = Instant::now();
    loop {
        let done: i64 = db
            .scalar(q("SELECT COUNT(*) FROM assessments WHERE status IN ('succeeded', 'failed', 'cancelled')"))
            .await;
        if done == JOBS as i64 {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(240),
            "{done} of {JOBS} finished"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    let (succeeded, once, permits, distinct, issued): (i64, i64, i64, i64, i64) = db
        .one(q(
            "SELECT (SELECT COUNT(*) FROM assessments WHERE status = 'succeeded'), \
             (SELECT COUNT(*) FROM assessments WHERE attempts = 1), \
             (SELECT COUNT(*) FROM permits), (SELECT COUNT(DISTINCT assessment_id) FROM permits), \
             (SELECT COUNT(*) FROM audit WHERE action = 'permit.issue')",
        ))
        .await;
    assert_eq!(
        (succeeded, once, permits, distinct, issued),
        (1000, 1000, 1000, 1000, 1000)
    );
    for w in &mut workers {
        w.sigterm();
    }
    api.kill();
    let by: Vec<Vec<String>> = workers
        .iter()
        .map(|w| logged(&w.log, "job succeeded", "job"))
        .collect();
    let (a, b) = (&by[0], &by[1]);
    assert!(
        !a.is_empty() && !b.is_empty(),
        "both took a share: {} + {}",
        a.len(),
        b.len()
    );
    let mut all: Vec<String> = a.iter().chain(b).cloned().collect();
    all.sort();
    assert_eq!(all, ids, "every job solved by exactly one process, once");
    println!("shares: {} and {}", a.len(), b.len());
    db.close().await;
}

/// Issue 29: kill -9 of a worker node mid-study: the line it held is leased again (after its
/// lease expires) by the other node, the study completes once, with one permit per permitted
/// line, each verifying.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_worker_node_killed_mid_study_loses_nothing_and_duplicates_nothing() {
    let Some(url) = service_common::pg::fresh_database().await else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let key = create_key(&url);
    let mut api = node(
        &url,
        d.path(),
        "api",
        &["serve", "--workers", "0", "--rate-limit-per-s", "0"],
    );
    api.ready(Duration::from_secs(60)).await;
    let mut w1 = node(&url, d.path(), "w1", &["worker", "--workers", "1"]);
    let mut w2 = node(&url, d.path(), "w2", &["worker", "--workers", "1"]);
    let c = client_with(&key);
    let id = submit_study(&c, &api, &four_lines()).await;
    // Both nodes at work; then kill the first.
    let t0 = Instant::now();
    let lost = loop {
        let (h1, h2) = (
            holding(&c, &api, w1.child.id()).await,
            holding(&c, &api, w2.child.id()).await,
        );
        if !h1.is_empty() && !h2.is_empty() {
            break h1[0].clone();
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "{h1:?} {h2:?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    w1.kill();
    let done = wait_study(&c, &api, &id, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["lines_done"], 4);
    let db = TestDb::open(&url).await;
    let line = lost.2.expect("a line");
    let (status, attempts): (String, i64) = db
        .one(
            q("SELECT status, attempts FROM study_lines WHERE study_id = $1 AND line_index = $2")
                .bind(&id)
                .bind(line),
        )
        .await;
    assert_eq!(
        (status.as_str(), attempts),
        ("done", 2),
        "leased again once"
    );
    let permitted = done["result"]["classes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| !c["max_speed_kmh"].is_null())
        .count() as i64;
    assert!(permitted > 0, "{done}");
    let issued: i64 = db
        .scalar(
            q("SELECT COUNT(*) FROM audit WHERE action = 'permit.issue' \
               AND detail LIKE 'for study ' || $1 || '%'")
            .bind(&id),
        )
        .await;
    assert_eq!(issued, permitted, "one permit per permitted line");
    let dup: i64 = db
        .scalar(q(
            "SELECT COUNT(*) FROM (SELECT vehicle_class FROM permits \
             GROUP BY vehicle_class HAVING COUNT(*) > 1) AS d",
        ))
        .await;
    assert_eq!(dup, 0);
    let (_, permits, _) = split(c.get(api.url("/v1/permits")).send().await.unwrap()).await;
    for p in permits["items"].as_array().unwrap() {
        assert_eq!(p["signature"]["valid"], true, "{p}");
    }
    // The killed node leaves the node list once its heartbeat is a lease old.
    let t0 = Instant::now();
    while !holding(&c, &api, w1.child.id()).await.is_empty()
        || nodes_with_pid(&c, &api, w1.child.id()).await
    {
        assert!(t0.elapsed() < Duration::from_secs(30));
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    w2.sigterm();
    api.kill();
    db.close().await;
}
