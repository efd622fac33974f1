//! Restart survival: a job queued while the server is stopped runs after the restart; a job
//! whose worker died mid-run (an expired lease, simulated by editing its row) is re-run to
//! completion; jobs that lost their worker on every attempt fail; nothing runs twice into two
//! permits.

mod service_common;

use std::time::Duration;

use pontoon::store::db::q;
use serde_json::{Value, json};
use service_common::*;

async fn count(db: &TestDb, sql: &'static str, id: &str) -> i64 {
    db.scalar(q(sql).bind(id)).await
}

/// One permit and one result row per case solved (the bounding cases and the refinement
/// solves between grid speeds): the job's outcome was stored once, not twice.
async fn assert_ran_exactly_once(db: &TestDb, id: &str, done: &serde_json::Value) {
    let permits = count(
        db,
        "SELECT COUNT(*) FROM permits WHERE assessment_id = $1",
        id,
    )
    .await;
    assert_eq!(permits, 1, "permits for {id}");
    let results = count(
        db,
        "SELECT COUNT(*) FROM results WHERE assessment_id = $1",
        id,
    )
    .await;
    let refined = done["summary"]["refined_cases"].as_array().unwrap().len() as i64;
    assert_eq!(
        results,
        done["case_count"].as_i64().unwrap() + refined,
        "result rows for {id}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_queued_across_a_restart_runs_after_it() {
    let mut server = start(1).await;
    // Slow enough (8 cases on the 84 m bridge) that it cannot finish before the stop.
    let id = server.submit(&slow_request()).await;
    server.stop().await;

    let db = server.db().await;
    let (status, attempts): (String, i64) = db
        .one(q("SELECT status, attempts FROM assessments WHERE id = $1").bind(&id))
        .await;
    assert_eq!(
        status, "queued",
        "a stopped server hands its running job back"
    );
    assert_eq!(attempts, 0, "a graceful stop does not count as an attempt");
    db.close().await;

    server.restart(1).await;
    let done = server.wait(&id, Duration::from_secs(180)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["attempts"], 1);
    let db = server.db().await;
    assert_ran_exactly_once(&db, &id, &done).await;
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_whose_worker_died_is_rerun_once_to_completion() {
    let mut server = start(1).await;
    // Post, then stop at once: the job cannot finish in time and the stop hands it back.
    let id = server.submit(&slow_request()).await;
    server.stop().await;

    // Simulate a worker killed mid-run: running, leased to a dead worker, lease expired.
    let db = server.db().await;
    orphan(&db, &id, 1).await;
    db.close().await;

    server.restart(1).await;
    let done = server.wait(&id, Duration::from_secs(180)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["attempts"], 2, "requeued once, claimed again");
    let db = server.db().await;
    assert_ran_exactly_once(&db, &id, &done).await;
    // The event log tells each change of status: submitted, (claimed and handed back by the
    // stop, if the worker got to it), requeued when the dead worker's lease expired, claimed
    // again (attempt 2), succeeded. Never "running" twice without a "queued" between.
    let events: Vec<(String, String)> = db
        .all(
            q("SELECT type, payload_json FROM events WHERE resource_id = $1 ORDER BY seq")
                .bind(&id),
        )
        .await;
    let statuses: Vec<(String, Value)> = events
        .iter()
        .filter(|(t, _)| t != "assessment.progress")
        .map(|(t, d)| (t.clone(), serde_json::from_str(d).unwrap()))
        .collect();
    let names: Vec<&str> = statuses.iter().map(|(t, _)| t.as_str()).collect();
    assert_eq!(names[0], "assessment.queued", "{names:?}");
    assert!(statuses[0].1.get("requeued").is_none());
    assert_eq!(
        names[names.len() - 3..],
        [
            "assessment.queued",
            "assessment.running",
            "assessment.succeeded"
        ],
        "{names:?}"
    );
    let back = &statuses[names.len() - 3].1;
    assert_eq!(
        (&back["requeued"], &back["reason"]),
        (&json!(true), &json!("lease_expired"))
    );
    assert_eq!(statuses[names.len() - 2].1["attempt"], 2);
    for w in names.windows(2) {
        assert!(
            w != ["assessment.running", "assessment.running"],
            "{names:?}"
        );
    }
    if names.len() == 6 {
        // The worker had claimed it before the stop: the stop's hand-back is told too.
        assert_eq!(names[1..3], ["assessment.running", "assessment.queued"]);
        assert_eq!(statuses[2].1["reason"], "released");
    } else {
        assert_eq!(names.len(), 4, "{names:?}");
    }
    let owner: Option<String> = db
        .scalar(q("SELECT lease_owner FROM assessments WHERE id = $1").bind(&id))
        .await;
    assert!(owner.is_none());
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_that_lost_its_worker_three_times_fails() {
    let mut server = start(1).await;
    let id = server.submit(&slow_request()).await;
    server.stop().await;
    let db = server.db().await;
    orphan(&db, &id, 3).await;
    db.close().await;
    server.restart(1).await;
    let done = server.wait(&id, Duration::from_secs(30)).await;
    assert_eq!(done["status"], "failed", "{done}");
    assert!(
        done["error"].as_str().unwrap().contains("3 attempts"),
        "{done}"
    );
    let (status, v, h) = server.get(&format!("/v1/assessments/{id}/result")).await;
    assert_problem(status, 404, &v, &h, "id");
    let db = server.db().await;
    assert_eq!(
        count(
            &db,
            "SELECT COUNT(*) FROM permits WHERE assessment_id = $1",
            &id
        )
        .await,
        0
    );
    server.stop().await;
}

/// Leaves job `id` as a worker killed mid-run would: running, leased to a worker that no longer
/// exists, the lease long expired, after `attempts` claims.
async fn orphan(db: &TestDb, id: &str, attempts: i64) {
    db.execute(
        q(
            "UPDATE assessments SET status = 'running', lease_owner = 'dead-worker', \
         lease_expires_at = '2000-01-01T00:00:00.000000Z', attempts = $1, progress = 0.4, \
         started_at = '2000-01-01T00:00:00.000000Z' WHERE id = $2",
        )
        .bind(attempts)
        .bind(id),
    )
    .await;
}
