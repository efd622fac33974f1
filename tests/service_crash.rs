//! The built `pontoon` binary as a child process, on a fresh database and a free port:
//! SIGKILL mid-run and a restart (every job completes exactly once, no duplicate permit, the
//! database passes `PRAGMA integrity_check`), and SIGTERM (running work handed back, clean
//! exit) with `pontoon backup` taken while the server runs.

mod service_common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use service_common::nodes::{BIN, FAST, Node};
use service_common::{beam_request, client_with, slow_request, split};

fn db_url(db: &Path) -> String {
    format!("sqlite://{}", db.display())
}

/// `pontoon serve` with two workers on the database file `db`, logging to `log`, up.
async fn serve(db: &Path, log: &Path) -> Node {
    let mut n = Node::spawn(
        &db_url(db),
        &["serve", "--workers", "2"]
            .iter()
            .chain(&FAST)
            .copied()
            .collect::<Vec<_>>(),
        &[],
        log,
    );
    n.ready(Duration::from_secs(30)).await;
    n
}

async fn get(c: &reqwest::Client, url: String) -> Value {
    let (st, v, _) = split(c.get(url).send().await.unwrap()).await;
    assert_eq!(st, 200, "{v}");
    v
}

async fn wait_all(c: &reqwest::Client, base: &str, ids: &[String]) -> Vec<Value> {
    let mut out = Vec::new();
    for id in ids {
        let t0 = Instant::now();
        loop {
            let v = get(c, format!("{base}/v1/assessments/{id}")).await;
            if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap()) {
                out.push(v);
                break;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(300),
                "{id} unfinished: {v}"
            );
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }
    out
}

async fn open(db: &Path) -> sqlx::SqlitePool {
    sqlx::sqlite::SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(
            sqlx::sqlite::SqliteConnectOptions::new()
                .filename(db)
                .busy_timeout(Duration::from_secs(10)),
        )
        .await
        .unwrap()
}

async fn scalar(db: &sqlx::SqlitePool, sql: &'static str) -> i64 {
    sqlx::query_scalar(sql).fetch_one(db).await.unwrap()
}

fn dir() -> (tempfile::TempDir, PathBuf, PathBuf) {
    let d = tempfile::tempdir().unwrap();
    let db = d.path().join("pontoon.db");
    let log = d.path().join("server.log");
    (d, db, log)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigkill_mid_run_then_restart_completes_every_job_once() {
    let (_d, db, log) = dir();
    let key = service_common::nodes::create_key(&db_url(&db));
    let c = client_with(&key);
    let mut p = serve(&db, &log).await;
    let mut ids = Vec::new();
    let mut second_slow = slow_request();
    second_slow["speed_kmh"] = json!(15);
    second_slow["verify_envelope"] = json!(false);
    let bodies = [
        slow_request(),
        beam_request(4.0),
        second_slow,
        beam_request(6.0),
    ];
    for b in bodies {
        let (st, v, _) = split(
            c.post(p.url("/v1/assessments"))
                .json(&b)
                .send()
                .await
                .unwrap(),
        )
        .await;
        assert_eq!(st, 202, "{v}");
        ids.push(v["id"].as_str().unwrap().to_string());
    }
    // Kill while the first slow job is part-way through.
    let t0 = Instant::now();
    loop {
        let v = get(&c, p.url(&format!("/v1/assessments/{}", ids[0]))).await;
        if v["status"] == "running" && v["progress"].as_f64().unwrap() > 0.0 {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "never ran: {v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    p.kill(); // SIGKILL

    let mut p = serve(&db, &log).await;
    let done = wait_all(&c, p.base.as_deref().unwrap(), &ids).await;
    let status = p.sigterm();
    assert!(status.success(), "clean exit after SIGTERM: {status:?}");

    let db = open(&db).await;
    let ok: String = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_one(&db)
        .await
        .unwrap();
    assert_eq!(ok, "ok");
    for (id, v) in ids.iter().zip(&done) {
        assert_eq!(v["status"], "succeeded", "{v}");
        let (results, permits): (i64, i64) = sqlx::query_as(
            "SELECT (SELECT COUNT(*) FROM results WHERE assessment_id = ?1), \
             (SELECT COUNT(*) FROM permits WHERE assessment_id = ?1)",
        )
        .bind(id)
        .fetch_one(&db)
        .await
        .unwrap();
        // The planned cases plus those the planner added when refining around peaks.
        let refined = v["summary"]["refined_cases"]
            .as_array()
            .map_or(0, |a| a.len() as i64);
        assert_eq!(
            results,
            v["case_count"].as_i64().unwrap() + refined,
            "results of {id}"
        );
        let go = v["summary"]["verdict"] == "GO";
        assert_eq!(permits, i64::from(go), "permits of {id}: {v}");
    }
    assert!(
        done[0]["attempts"].as_i64().unwrap() >= 2,
        "the killed job was re-run: {}",
        done[0]
    );
    // Stored once each: one completion per job, one issue record per permit.
    assert_eq!(
        scalar(
            &db,
            "SELECT COUNT(*) FROM assessments WHERE status = 'succeeded'"
        )
        .await,
        4
    );
    assert_eq!(
        scalar(
            &db,
            "SELECT COUNT(*) FROM audit WHERE action = 'permit.issue'"
        )
        .await,
        scalar(&db, "SELECT COUNT(*) FROM permits").await
    );
    assert_eq!(
        scalar(
            &db,
            "SELECT COUNT(*) FROM audit WHERE action = 'assessment.submit'"
        )
        .await,
        4
    );
    db.close().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sigterm_hands_work_back_and_backup_runs_alongside() {
    let (d, db, log) = dir();
    let key = service_common::nodes::create_key(&db_url(&db));
    let c = client_with(&key);
    let mut p = serve(&db, &log).await;
    let (st, v, _) = split(
        c.post(p.url("/v1/assessments"))
            .json(&slow_request())
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 202, "{v}");
    let id = v["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        let v = get(&c, p.url(&format!("/v1/assessments/{id}"))).await;
        if v["status"] == "running" {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "{v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    // A backup while the job runs (heartbeats write every second).
    let copy = d.path().join("copy.db");
    let out = backup(&db, &copy);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let again = backup(&db, &copy);
    assert!(
        !again.status.success(),
        "an existing file is never overwritten"
    );
    let b = open(&copy).await;
    let ok: String = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_one(&b)
        .await
        .unwrap();
    assert_eq!(ok, "ok");
    let n: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM assessments WHERE id = ?")
        .bind(&id)
        .fetch_one(&b)
        .await
        .unwrap();
    assert_eq!(n, 1, "the copy holds the job");
    assert_eq!(scalar(&b, "SELECT COUNT(*) FROM api_keys").await, 1);
    b.close().await;

    let status = p.sigterm();
    assert!(status.success(), "{status:?}");
    let db = open(&db).await;
    let (st, attempts): (String, i64) =
        sqlx::query_as("SELECT status, attempts FROM assessments WHERE id = ?")
            .bind(&id)
            .fetch_one(&db)
            .await
            .unwrap();
    assert_eq!(
        (st.as_str(), attempts),
        ("queued", 0),
        "handed back to the queue"
    );
    let ok: String = sqlx::query_scalar("PRAGMA integrity_check")
        .fetch_one(&db)
        .await
        .unwrap();
    assert_eq!(ok, "ok");
    db.close().await;
}

#[test]
fn keys_cli_creates_lists_and_revokes() {
    let (_d, db, _) = dir();
    let run = |args: &[&str]| {
        let out = Command::new(BIN)
            .args(args)
            .env("PONTOON_DATABASE_URL", db_url(&db))
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let (code, token, err) = run(&["keys", "create", "--role", "planner", "--name", "ops 1"]);
    assert_eq!(code, Some(0), "{err}");
    let token = token.trim();
    assert!(token.starts_with("pnt_") && token.len() == 47, "{token}");
    let id = err
        .split_whitespace()
        .find(|w| w.starts_with("key-"))
        .unwrap()
        .to_string();
    let (code, list, _) = run(&["keys", "list"]);
    assert_eq!(code, Some(0));
    assert!(
        list.contains(&id) && list.contains("planner") && list.contains("ops 1"),
        "{list}"
    );
    assert!(!list.contains(token), "the list never shows a token");
    let (code, _, err) = run(&["keys", "create", "--role", "admin", "--name", "x"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--role"), "{err}");
    let (code, _, err) = run(&["keys", "revoke", &id]);
    assert_eq!(code, Some(0), "{err}");
    let (code, _, _) = run(&["keys", "revoke", "key-nonexistent"]);
    assert_eq!(code, Some(2));
    let (_, list, _) = run(&["keys", "list"]);
    let line = list.lines().find(|l| l.contains(&id)).unwrap();
    assert!(!line.contains(" - "), "revoked_at shown: {line}");
}

/// `pontoon backup COPY` of the database at `db`.
fn backup(db: &Path, copy: &Path) -> std::process::Output {
    Command::new(BIN)
        .arg("backup")
        .arg(copy)
        .env("PONTOON_DATABASE_URL", db_url(db))
        .output()
        .unwrap()
}
