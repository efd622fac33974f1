//! Issue 8 (limits): no request can crash or stall the service. One regression test per
//! finding, each against the real server on a free port with a fresh database. The expected
//! numbers are the documented limits (`pontoon::limits`, docs/service.md "Limits") and the
//! requests' own values.

mod service_common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use pontoon::config::SolveHook;
use pontoon::limits;
use pontoon::store::db::{q, qf};
use serde_json::{Value, json};
use service_common::*;

/// The field errors of a 422, as (field, message).
fn field_errors(v: &Value) -> Vec<(String, String)> {
    v["errors"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|e| {
            (
                e["field"].as_str().unwrap_or("").to_string(),
                e["message"].as_str().unwrap_or("").to_string(),
            )
        })
        .collect()
}

async fn assert_healthy(s: &TestServer) {
    let (st, v, _) = s.get("/v1/health").await;
    assert_eq!(st, 200, "{v}");
}

/// The finding: `convoy.count` was expanded into vehicles before its 1–50 range check, so
/// this body allocated ~2 GB and aborted the process.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_ten_million_convoy_is_refused_before_anything_is_allocated() {
    let mut s = start(1).await;
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40}],
                      "speed_kmh": 10, "convoy": {"count": 10_000_000}});
    let t0 = Instant::now();
    let (st, v, h) = s.post("/v1/assessments", &body).await;
    // Not a speed target (benchmarks do those): a generous bound that the 2 GB expansion
    // could never meet on this machine.
    assert!(t0.elapsed() < Duration::from_secs(5), "{:?}", t0.elapsed());
    assert_problem(st, 422, &v, &h, "convoy.count");
    let errs = field_errors(&v);
    assert!(
        errs.iter()
            .any(|(f, m)| f == "convoy.count" && m.contains("<= 50") && m.contains("10000000")),
        "{v}"
    );
    assert_healthy(&s).await;
    let ok = s.submit(&beam_request(5.0)).await;
    assert_eq!(
        s.wait(&ok, Duration::from_secs(60)).await["status"],
        "succeeded"
    );
    s.stop().await;
}

/// The finding: 20 vehicles × 20 axles × a 50-vehicle convoy (20,000 axles: two dense
/// 20,000² matrices, 3.2 GB each) was accepted with 202 and aborted the worker's process.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_axle_poison_pill_is_refused_with_the_column_limits() {
    let mut s = start(1).await;
    let unit = json!({"mass_t": 40, "axle_count": 20, "axle_spacing_m": 1.0});
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": vec![unit.clone(); 20],
                      "speed_kmh": 10, "convoy": {"count": 50}});
    let (st, v, h) = s.post("/v1/assessments", &body).await;
    assert_problem(st, 422, &v, &h, "convoy.count");
    // 20 × 50 = 1000 vehicles against the column limit.
    assert!(
        field_errors(&v).iter().any(|(f, m)| f == "convoy.count"
            && m.contains("1000 vehicles")
            && m.contains(&limits::MAX_COLUMN_VEHICLES.to_string())),
        "{v}"
    );
    // Within the vehicle limit but not the axle limit: 5 × 20 axles × 10 = 1000 axles.
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": vec![unit.clone(); 5],
                      "speed_kmh": 10, "convoy": {"count": 10}});
    let (st, v, h) = s.post("/v1/assessments", &body).await;
    assert_problem(st, 422, &v, &h, "convoy.count");
    assert!(
        field_errors(&v)
            .iter()
            .any(|(_, m)| m.contains("1000 axles")
                && m.contains(&limits::MAX_COLUMN_AXLES.to_string())),
        "{v}"
    );
    // More vehicles in the list than a request may name.
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": vec![json!({"mass_t": 10}); 21],
                      "speed_kmh": 10});
    let (st, v, h) = s.post("/v1/assessments", &body).await;
    assert_problem(st, 422, &v, &h, "vehicles");
    assert!(
        field_errors(&v)
            .iter()
            .any(|(f, m)| f == "vehicles" && m.contains("at most 20") && m.contains("got 21")),
        "{v}"
    );
    assert_healthy(&s).await;
    let db = s.db().await;
    let n: i64 = db.scalar(q("SELECT COUNT(*) FROM assessments")).await;
    assert_eq!(n, 0, "nothing refused was queued");
    s.stop().await;
}

/// The finding: `speed_kmh` had only a lower bound of 0 (5e-324 overflowed the step count,
/// 1e-6 gave ~3·10¹⁰ steps) and `time_step_s: 1e-5` with `tail_s: 600` gave ~96 cases of
/// ~1,000 s each; two such jobs held both workers.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_endless_inputs_are_refused_naming_the_limit_and_the_value() {
    let mut s = start(1).await;
    for speed in [5e-324, 1e-6] {
        let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40}],
                          "speed_kmh": speed});
        let (st, v, h) = s.post("/v1/assessments", &body).await;
        assert_problem(st, 422, &v, &h, "speed_kmh");
        let shown = format!("got {speed}");
        assert!(
            field_errors(&v)
                .iter()
                .any(|(f, m)| f == "speed_kmh" && m.contains(">= 1") && m.contains(&shown)),
            "{v}"
        );
    }
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40}],
                      "speed_kmh": 20, "analysis": {"time_step_s": 1e-5, "tail_s": 600}});
    let (st, v, h) = s.post("/v1/assessments", &body).await;
    assert_problem(st, 422, &v, &h, "analysis.time_step_s");
    // The slowest bounding case, 2.5 km/h: ((84 m + 0 m column) / 0.694 m/s + 600 s) / 1e-5 s
    // ≈ 7.2·10⁷ steps, against the per-case limit.
    assert!(
        field_errors(&v)
            .iter()
            .any(|(f, m)| f == "analysis.time_step_s"
                && m.contains(&limits::MAX_STEPS_PER_CASE.to_string())
                && m.contains("0.00001")
                && m.contains("600")),
        "{v}"
    );
    assert_healthy(&s).await;
    s.stop().await;
}

/// A job whose solve panics is failed once with a clear error — not retried after its lease
/// expires — and the process, its workers and the next job carry on. The panic comes from the
/// configuration's test hook, which no request and no environment variable can reach.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_panicking_solve_fails_its_job_once_and_the_service_carries_on() {
    let armed = Arc::new(AtomicBool::new(true));
    let calls = Arc::new(AtomicUsize::new(0));
    let (a2, c2) = (armed.clone(), calls.clone());
    let mut s = start_with(1, move |c| {
        c.solve_hook = SolveHook(Some(Arc::new(move |_id: &str| {
            c2.fetch_add(1, Ordering::SeqCst);
            if a2.swap(false, Ordering::SeqCst) {
                panic!("test hook: poison job");
            }
        })));
    })
    .await;
    let poison = s.submit(&beam_request(5.0)).await;
    let v = s.wait(&poison, Duration::from_secs(60)).await;
    assert_eq!(v["status"], "failed", "{v}");
    assert_eq!(v["attempts"], 1, "{v}");
    let err = v["error"].as_str().unwrap();
    assert!(
        err.contains("panicked") && err.contains("not retried"),
        "{err}"
    );
    // Three leases (3 s each in tests) and upkeep ticks later it is still failed, never rerun.
    tokio::time::sleep(Duration::from_secs(4)).await;
    let (_, v, _) = s.get(&format!("/v1/assessments/{poison}")).await;
    assert_eq!(v["status"], "failed");
    assert_eq!(v["attempts"], 1);
    assert_eq!(calls.load(Ordering::SeqCst), 1, "the poison job ran once");
    let stats = s.running.as_ref().unwrap().stats();
    assert_eq!(stats.alive, 1, "the worker survived");
    assert_eq!(stats.solving, 0, "the panicking solve was counted out");
    let ok = s.submit(&beam_request(5.0)).await;
    assert_eq!(
        s.wait(&ok, Duration::from_secs(60)).await["status"],
        "succeeded"
    );
    assert_healthy(&s).await;
    s.stop().await;
}

/// A job that runs past the per-job wall-time limit is failed with an error naming it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_job_past_its_wall_time_limit_is_failed_cleanly() {
    let mut s = start_with(1, |c| c.job_timeout = Duration::from_millis(200)).await;
    // 48 bounding cases on the hinged bridge: seconds of work.
    let id = s.submit(&slow_request()).await;
    let v = s.wait(&id, Duration::from_secs(120)).await;
    assert_eq!(v["status"], "failed", "{v}");
    let err = v["error"].as_str().unwrap();
    assert!(
        err.contains("wall-time limit")
            && err.contains("0.2 s")
            && err.contains("PONTOON_JOB_TIMEOUT"),
        "{err}"
    );
    assert_eq!(v["attempts"], 1);
    assert_healthy(&s).await;
    s.stop().await;
}

/// A study's line has the same wall-time limit as an assessment (one worker path for every
/// unit): a line past it fails its study with an error naming the line and the limit, once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_line_past_its_wall_time_limit_fails_the_study() {
    let mut s = start_with(1, |c| c.job_timeout = Duration::from_millis(200)).await;
    // MLC 70T under normal on the hinged bridge to 10 km/h: seconds of work per line.
    let (status, v, _) = s
        .post(
            "/v1/capacity-studies",
            &serde_json::json!({"bridge": "ribbon-84-hinged-steel", "vehicle_classes": ["MLC70T"],
                                "conditions": ["normal"], "max_speed_kmh": 10}),
        )
        .await;
    assert_eq!(status, 202, "{v}");
    let id = v["id"].as_str().unwrap().to_string();
    let t0 = std::time::Instant::now();
    let v = loop {
        let (_, v, _) = s.get(&format!("/v1/capacity-studies/{id}")).await;
        if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap()) {
            break v;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "{v}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(v["status"], "failed", "{v}");
    let err = v["error"].as_str().unwrap();
    assert!(
        err.starts_with("line 0: ")
            && err.contains("wall-time limit")
            && err.contains("0.2 s")
            && err.contains("PONTOON_JOB_TIMEOUT"),
        "{err}"
    );
    assert_healthy(&s).await;
    s.stop().await;
}

/// Issue 27's finding: 64 submitters at once overshot `PONTOON_MAX_QUEUED` (1,025 queued
/// against 1,000), because the queue was counted before planning and the job inserted after.
/// The store now counts and inserts in one step: on an API-only node (no worker drains the
/// queue) exactly the limit is accepted and queued, every other submission is a 503.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn concurrent_submitters_never_overshoot_the_queue_limit() {
    const LIMIT: u64 = 24;
    let mut s = start_with(0, |c| c.max_queued = LIMIT).await;
    let mut tasks = tokio::task::JoinSet::new();
    for i in 0..64 {
        let (client, url) = (s.client.clone(), s.url("/v1/assessments"));
        tasks.spawn(async move {
            let r = client
                .post(url)
                .json(&beam_request(5.0 + f64::from(i) * 0.01))
                .send()
                .await
                .unwrap();
            r.status().as_u16()
        });
    }
    let codes = tasks.join_all().await;
    let accepted = codes.iter().filter(|&&c| c == 202).count();
    let full = codes.iter().filter(|&&c| c == 503).count();
    assert_eq!(
        (accepted, full),
        (LIMIT as usize, 64 - LIMIT as usize),
        "{codes:?}"
    );
    let db = s.db().await;
    let queued: i64 = db
        .scalar(q(
            "SELECT COUNT(*) FROM assessments WHERE status = 'queued'",
        ))
        .await;
    assert_eq!(queued, LIMIT as i64);
    s.stop().await;
}

/// The finding: ~2,300 submissions/s were accepted with no cap. Past the queue-depth limit
/// a submission gets 503 + Retry-After, and nothing is queued for it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_queue_answers_503_with_retry_after() {
    let release = Arc::new(AtomicBool::new(false));
    let r2 = release.clone();
    let mut s = start_with(1, move |c| {
        c.max_queued = 3;
        c.queue_full_retry_after_s = 7;
        // Hold the one worker on its first job so the queue fills.
        c.solve_hook = SolveHook(Some(Arc::new(move |_id: &str| {
            let t0 = Instant::now();
            while !r2.load(Ordering::SeqCst) && t0.elapsed() < Duration::from_secs(30) {
                std::thread::sleep(Duration::from_millis(20));
            }
        })));
    })
    .await;
    let first = s.submit(&beam_request(5.0)).await;
    // Wait until the worker holds it.
    let t0 = Instant::now();
    loop {
        let (_, v, _) = s.get(&format!("/v1/assessments/{first}")).await;
        if v["status"] == "running" {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "never claimed: {v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let mut queued = Vec::new();
    for m in 0..3 {
        queued.push(s.submit(&beam_request(5.0 + f64::from(m))).await);
    }
    let (st, v, h) = s.post("/v1/assessments", &beam_request(9.0)).await;
    assert_problem(st, 503, &v, &h, "queue");
    assert_eq!(h.get("retry-after").unwrap(), "7");
    assert!(v["detail"].as_str().unwrap().contains("limit is 3"), "{v}");
    let db = s.db().await;
    let n: i64 = db.scalar(q("SELECT COUNT(*) FROM assessments")).await;
    assert_eq!(n, 4, "the refused submission queued nothing");
    release.store(true, Ordering::SeqCst);
    for id in std::iter::once(&first).chain(&queued) {
        assert_eq!(
            s.wait(id, Duration::from_secs(60)).await["status"],
            "succeeded"
        );
    }
    // Room again.
    let again = s.submit(&beam_request(9.0)).await;
    assert_eq!(
        s.wait(&again, Duration::from_secs(60)).await["status"],
        "succeeded"
    );
    s.stop().await;
}

/// The finding: with no header-read or idle timeout, 300 idle sockets exhausted file
/// descriptors and `/v1/health` stopped answering. Now connections are capped, idle ones are
/// closed by the header-read timeout, and health answers throughout.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_idle_socket_flood_does_not_stop_health() {
    use tokio::io::AsyncReadExt;
    let mut s = start_with(1, |c| {
        c.max_connections = 64;
        c.header_read_timeout = Duration::from_secs(1);
        c.idle_timeout = Duration::from_secs(2);
    })
    .await;
    let addr = s.running.as_ref().unwrap().addr;
    let mut idle = Vec::new();
    for _ in 0..300 {
        idle.push(tokio::net::TcpStream::connect(addr).await.unwrap());
    }
    // Health answers while the 300 sockets are open (after the capped ones time out, at
    // worst 300 / 64 header timeouts ahead of it in the backlog).
    let client = reqwest::Client::builder()
        .timeout(Duration::from_secs(30))
        .build()
        .unwrap();
    let t0 = Instant::now();
    let r = client.get(s.url("/v1/health")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    assert!(t0.elapsed() < Duration::from_secs(30));
    // The server closed the first idle socket (EOF) instead of holding it forever.
    let mut buf = [0u8; 256];
    let n = tokio::time::timeout(Duration::from_secs(10), idle[0].read(&mut buf))
        .await
        .expect("the server closes an idle connection")
        .unwrap_or(0);
    let text = String::from_utf8_lossy(&buf[..n]).to_string();
    assert!(n == 0 || text.starts_with("HTTP/1.1 408"), "{text}");
    let stats = &s.running.as_ref().unwrap().connections;
    assert!(
        stats.max_open.load(Ordering::SeqCst) <= 64,
        "connection cap held"
    );
    drop(idle);
    assert_healthy(&s).await;
    s.stop().await;
}

/// HTTP hygiene: JSON bodies need `Content-Type: application/json` (415), a Host that is not
/// this service is refused (DNS rebinding), and CORS is off unless origins are configured.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn content_type_host_and_cors_hygiene() {
    let mut s = start(1).await;
    let body = beam_request(5.0).to_string();
    // No Content-Type: a browser's "simple" cross-origin POST.
    let r = s
        .client
        .post(s.url("/v1/assessments"))
        .body(body.clone())
        .send()
        .await
        .unwrap();
    let (st, v, h) = split(r).await;
    assert_problem(st, 415, &v, &h, "Content-Type");
    let r = s
        .client
        .post(s.url("/v1/assessments"))
        .header("content-type", "text/plain")
        .body(body.clone())
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 415);
    // A rebinding page reaches us under its own name.
    let r = s
        .client
        .get(s.url("/v1/assessments"))
        .header("host", "attacker.example:8080")
        .send()
        .await
        .unwrap();
    let (st, v, h) = split(r).await;
    assert_problem(st, 400, &v, &h, "Host");
    let r = s
        .client
        .get(s.url("/v1/assessments"))
        .header("host", "localhost")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    // No CORS headers by default; a preflight is not approved.
    let r = s
        .client
        .request(reqwest::Method::OPTIONS, s.url("/v1/assessments"))
        .header("origin", "https://attacker.example")
        .header("access-control-request-method", "POST")
        .header("access-control-request-headers", "content-type")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    // Found by the fuzz run: an explicit null was accepted, stored and echoed where the
    // document promises a boolean; an empty query value was taken as absent.
    let mut with_null = beam_request(5.0);
    with_null["verify_envelope"] = Value::Null;
    let (st, v, h) = s.post("/v1/assessments", &with_null).await;
    assert_problem(st, 422, &v, &h, "verify_envelope");
    let mut nested = beam_request(5.0);
    nested["analysis"]["tail_s"] = Value::Null;
    let (st, v, h) = s.post("/v1/assessments", &nested).await;
    assert_problem(st, 422, &v, &h, "analysis.tail_s");
    let (st, v, h) = s.get("/v1/assessments?bridge=").await;
    assert_problem(st, 400, &v, &h, "bridge");
    let db = s.db().await;
    let n: i64 = db.scalar(q("SELECT COUNT(*) FROM assessments")).await;
    assert_eq!(n, 0);
    s.stop().await;

    let mut s = start_with(1, |c| {
        c.cors_origins = vec!["https://ops.example".into()];
        c.allowed_hosts = vec!["pontoon.internal".into()];
    })
    .await;
    let r = s
        .client
        .request(reqwest::Method::OPTIONS, s.url("/v1/assessments"))
        .header("origin", "https://ops.example")
        .header("access-control-request-method", "POST")
        .header("access-control-request-headers", "content-type")
        .send()
        .await
        .unwrap();
    assert_eq!(
        r.headers().get("access-control-allow-origin").unwrap(),
        "https://ops.example"
    );
    let r = s
        .client
        .get(s.url("/v1/health"))
        .header("origin", "https://attacker.example")
        .send()
        .await
        .unwrap();
    assert!(r.headers().get("access-control-allow-origin").is_none());
    let r = s
        .client
        .get(s.url("/v1/health"))
        .header("host", "pontoon.internal:8080")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    s.stop().await;
}

/// The finding: `GET /v1/permits/check` grew with the number of matching permits (5,000 →
/// a 475 KB "not covered" answer). With 3,000 valid permits for the same bridge and vehicle
/// inserted directly, the answer stays small and the covering permit is still found.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_permit_check_answer_is_bounded_by_the_number_of_permits() {
    let mut s = start(1).await;
    let id = s.submit(&beam_request(5.0)).await;
    let v = s.wait(&id, Duration::from_secs(60)).await;
    assert_eq!(v["summary"]["verdict"], "GO", "{v}");
    let permit_id = v["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, permit, _) = s.get(&format!("/v1/permits/{permit_id}")).await;
    let bridge = permit["bridge"].as_str().unwrap().to_string();
    let vehicle = permit["vehicle"]["id"].as_str().unwrap().to_string();

    // Clone the job and its permit 3,000 times; the clones cover only up to 10 km/h and
    // stay valid longer than the real one (so they sort first).
    let db = s.db().await;
    let a_cols = db.columns("assessments").await;
    let p_cols = db.columns("permits").await;
    let capped = if db.is_sqlite() {
        "json_set(coverage_json, '$.max_speed_kmh', 10.0)"
    } else {
        "CAST(jsonb_set(CAST(coverage_json AS JSONB), '{max_speed_kmh}', '10.0') AS TEXT)"
    };
    let select = |cols: &[String], over: &[(&str, &str)]| {
        cols.iter()
            .map(|c| {
                over.iter()
                    .find(|(k, _)| k == c)
                    .map_or(c.clone(), |(_, v)| v.to_string())
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let n = "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n WHERE i < 3000)";
    db.execute(
        qf(format!(
            "{n} INSERT INTO assessments ({}) SELECT {} FROM assessments, n WHERE id = $1",
            a_cols.join(", "),
            select(&a_cols, &[("id", "'clone-' || i")])
        ))
        .bind(&id),
    )
    .await;
    db.execute(
        qf(format!(
            "{n} INSERT INTO permits ({}) SELECT {} FROM permits, n WHERE id = $1",
            p_cols.join(", "),
            select(
                &p_cols,
                &[
                    ("id", "'pmt-clone-' || i"),
                    ("assessment_id", "'clone-' || i"),
                    ("max_speed_kmh", "10.0"),
                    ("coverage_json", capped),
                    ("valid_until", "'2999-01-01T00:00:00.000000Z'"),
                ]
            )
        ))
        .bind(&permit_id),
    )
    .await;
    let count: i64 = db.scalar(q("SELECT COUNT(*) FROM permits")).await;
    assert_eq!(count, 3001);

    // Not covered (15 km/h is above every clone's 10 km/h and not the real permit's 20):
    // the reasons are a bounded list, the answer a few kilobytes.
    let check = |speed: f64| {
        format!("/v1/permits/check?bridge={bridge}&vehicle={vehicle}&speed_kmh={speed}")
    };
    let r = s.client.get(s.url(&check(25.0))).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let text = r.text().await.unwrap();
    assert!(text.len() < 8_000, "answer of {} bytes", text.len());
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["covered"], false, "{v}");
    let reasons = v["reasons"].as_array().unwrap();
    assert!(reasons.len() <= 7, "{} reasons", reasons.len());
    // Covered by the real permit (20 km/h), found among 3,000 valid ones for the pair.
    let (st, v, _) = s.get(&check(20.0)).await;
    assert_eq!(st, 200);
    assert_eq!(v["covered"], true, "{v}");
    assert_eq!(v["permit"]["id"], permit_id);
    s.stop().await;
}

/// Result retention: results of finished jobs older than the retention are deleted (the job
/// row too when it issued no permit); a permit's evidence is kept while the permit is valid.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn result_retention_keeps_a_valid_permits_evidence() {
    let mut s = start(1).await;
    let go = s.submit(&beam_request(5.0)).await;
    let v = s.wait(&go, Duration::from_secs(60)).await;
    assert!(v["summary"]["permit_id"].is_string(), "{v}");
    // A job that ended without a permit: cancelled mid-run.
    let nogo = s.submit(&slow_request()).await;
    let (st, _, _) = s
        .post(&format!("/v1/assessments/{nogo}/cancel"), &json!({}))
        .await;
    assert!(st == 200 || st == 202, "{st}");
    let v = s.wait(&nogo, Duration::from_secs(60)).await;
    assert_eq!(v["status"], "cancelled", "{v}");
    s.stop().await;

    let store = pontoon::store::open(&s.database_url).await.unwrap();
    let day = Duration::from_secs(86_400);
    // Two days on: both past a one-day retention; the GO's permit (72 h) is still valid.
    let now = chrono::Utc::now() + chrono::Duration::days(2);
    pontoon::jobs::upkeep::expire_results(store.as_ref(), now, day)
        .await
        .unwrap();
    let db = s.db().await;
    let counts = |id: String| {
        let db = &db;
        async move {
            db.one::<(i64, i64)>(q("SELECT (SELECT COUNT(*) FROM assessments WHERE id = $1), (SELECT COUNT(*) FROM results WHERE assessment_id = $1)",).bind(&id)).await
        }
    };
    assert_eq!(
        counts(go.clone()).await,
        (1, 1),
        "valid permit: evidence kept"
    );
    assert_eq!(counts(nogo.clone()).await, (0, 0), "no permit: job deleted");
    // Five days on the permit has expired: its results go, the job row stays for the permit.
    let now = chrono::Utc::now() + chrono::Duration::days(5);
    pontoon::jobs::upkeep::expire_results(store.as_ref(), now, day)
        .await
        .unwrap();
    assert_eq!(counts(go.clone()).await, (1, 0));
    let permits: i64 = db.scalar(q("SELECT COUNT(*) FROM permits")).await;
    assert_eq!(permits, 1, "permits are never deleted by retention");
    store.close().await;
}

/// One raw HTTP/1.x request on a fresh connection; (status code, whole response text).
async fn raw(addr: std::net::SocketAddr, request: &str) -> (u16, String) {
    raw_exchange(tokio::net::TcpStream::connect(addr).await.unwrap(), request).await
}

/// Issue 27, item 8: requests without `Host`, and absolute-form URIs naming a foreign host
/// (beside an allowed Host header), were served. Raw TCP writes, since HTTP clients always
/// send one Host and origin-form URIs: each is now a 400 problem naming `Host`; the same
/// request naming this service, in either form, is served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_host_rule_covers_missing_hosts_and_absolute_form_uris() {
    let mut s = start(1).await;
    let addr = s.running.as_ref().unwrap().addr;
    let auth = format!("Authorization: Bearer {}\r\n", s.key);
    let refused = [
        "GET /v1/health HTTP/1.0\r\n\r\n".to_string(),
        "GET /v1/health HTTP/1.1\r\nConnection: close\r\n\r\n".to_string(),
        format!(
            "GET http://evil.example/v1/assessments HTTP/1.1\r\nHost: {addr}\r\n{auth}Connection: close\r\n\r\n"
        ),
        format!(
            "GET http://evil.example:{}/v1/health HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n",
            addr.port()
        ),
    ];
    for req in &refused {
        let (code, text) = raw(addr, req).await;
        assert_eq!(code, 400, "{req:?} → {text}");
        assert!(text.contains("application/problem+json"), "{text}");
        assert!(text.contains("\"field\":\"Host\""), "{text}");
    }
    let served = [
        format!("GET /v1/health HTTP/1.0\r\nHost: {addr}\r\n\r\n"),
        format!(
            "GET http://{addr}/v1/assessments HTTP/1.1\r\nHost: {addr}\r\n{auth}Connection: close\r\n\r\n"
        ),
        format!(
            "GET http://localhost:{}/v1/health HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n",
            addr.port()
        ),
    ];
    for req in &served {
        let (code, text) = raw(addr, req).await;
        assert_eq!(code, 200, "{req:?} → {text}");
    }
    s.stop().await;
}

/// Issue 27, item 4: physically absurd inline bridges were queued — `g_pa` 1e-152 solved GO
/// and issued a permit, `e_pa` 1e293 or 1 Pa failed later — and a static placement at 1e308 m
/// (no axle on the bridge) was GO at the self-weight draft. Each is a 422 now, naming the
/// field and its range (docs/scenario.md, *Ranges*: E 1e8–1e12 Pa, G 1/100–1/2 of E, an axle
/// on the bridge), before anything is stored; the same bridge with real steel is accepted.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn physically_absurd_bridges_and_placements_are_refused_before_queueing() {
    let mut s = start(1).await;
    let with_material = |m: Value| {
        let mut b = beam_request(5.0);
        b["bridge"]["material"] = m;
        b
    };
    let steel = json!({"e_pa": 2.0e11, "g_pa": 0.793e11, "density_kg_m3": 7850});
    let cases = [
        (
            with_material(json!({"e_pa": 2.0e11, "g_pa": 1e-152, "density_kg_m3": 7850})),
            "bridge.material.g_pa",
            // 1/100 and 1/2 of E = 2e11 Pa.
            "2e9 to 1e11 Pa",
        ),
        (
            with_material(json!({"e_pa": 1e293, "g_pa": 0.4e293, "density_kg_m3": 7850})),
            "bridge.material.e_pa",
            ">= 100000000 and <= 1000000000000",
        ),
        (
            with_material(json!({"e_pa": 1.0, "g_pa": 0.4, "density_kg_m3": 7850})),
            "bridge.material.e_pa",
            ">= 100000000 and <= 1000000000000",
        ),
        (
            with_material(json!({"e_pa": 2.0e11, "g_pa": 0.793e11, "density_kg_m3": 1e6})),
            "bridge.material.density_kg_m3",
            "<= 25000",
        ),
        (
            {
                let mut b = beam_request(5.0);
                b["bridge"]["section"]["iz_m4"] = json!(1e30);
                b
            },
            "bridge.section.iz_m4",
            "<= 1000",
        ),
        (
            {
                let mut b = beam_request(5.0);
                b["mode"] = json!("static");
                b.as_object_mut().unwrap().remove("speed_kmh");
                b["vehicle_positions_m"] = json!([10.0, 1e308]);
                b
            },
            "vehicle_positions_m[1]",
            // The 20 m beam plus the one-axle force vehicle's 0 m.
            ">= 0 and <= 20 ",
        ),
    ];
    for (body, field, range) in &cases {
        let (st, v, h) = s.post("/v1/assessments", body).await;
        assert_problem(st, 422, &v, &h, field);
        let text = v["errors"].to_string();
        assert!(text.contains(range), "{field}: {range:?} in {text}");
    }
    // Registering such a bridge is refused the same way.
    let (st, v, h) = s
        .post(
            "/v1/bridges",
            &json!({"id": "absurd", "bridge": cases[0].0["bridge"]}),
        )
        .await;
    assert_problem(st, 422, &v, &h, "bridge.material.g_pa");
    let db = s.db().await;
    let n: i64 = db.scalar(q("SELECT COUNT(*) FROM assessments")).await;
    assert_eq!(n, 0, "nothing was queued");
    let good = s.submit(&with_material(steel)).await;
    assert_eq!(
        s.wait(&good, Duration::from_secs(60)).await["status"],
        "succeeded"
    );
    s.stop().await;
}
