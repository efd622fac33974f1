//! The outbox across a crash, with the built `pontoon` binary as a child process: a job
//! succeeds while its webhook receiver is down (refusing connections on 127.0.0.9), the
//! server is killed with SIGKILL before any attempt gets through, the receiver comes up, the
//! server restarts on the same database — and the event is delivered, with the `webhook-id`
//! the delivery had before the kill (at least once, the same id: the Standard Webhooks rule
//! a receiver de-duplicates by). And a job's late success on a node whose lease was taken
//! over (SIGSTOP past the lease; the other node finished it) is never sent: one success, one
//! delivery.

mod service_common;

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use service_common::nodes::{FAST, Node};
use service_common::receiver::{Receiver, always};
use service_common::{beam_request, client_with, create_key, fresh_database, slow_request, split};

const ENV: [(&str, &str); 6] = [
    ("PONTOON_WEBHOOK_ALLOWED_HOSTS", "127.0.0.9"),
    ("PONTOON_WEBHOOK_RETRY_BASE", "200ms"),
    ("PONTOON_WEBHOOK_RETRY_MAX", "500ms"),
    ("PONTOON_WEBHOOK_MAX_ATTEMPTS", "20"),
    ("PONTOON_WEBHOOK_CONNECT_TIMEOUT", "1s"),
    ("PONTOON_WEBHOOK_TIMEOUT", "2s"),
];

async fn serve(db: &str, log: &std::path::Path, workers: &str) -> Node {
    let args: Vec<&str> = ["serve", "--workers", workers]
        .iter()
        .chain(&FAST)
        .copied()
        .collect();
    // The signing key beside the log (on PostgreSQL there is no database file to put it by).
    let key = log.with_file_name("pontoon.signing-key");
    let key = key.to_str().unwrap();
    let mut env = ENV.to_vec();
    env.push(("PONTOON_SIGNING_KEY_FILE", key));
    let mut n = Node::spawn(db, &args, &env, log);
    n.ready(Duration::from_secs(30)).await;
    n
}

async fn get(c: &reqwest::Client, url: String) -> Value {
    let (st, v, _) = split(c.get(url).send().await.unwrap()).await;
    assert_eq!(st, 200, "{v}");
    v
}

async fn wait_until(what: &str, timeout: Duration, mut f: impl AsyncFnMut() -> bool) {
    let t0 = Instant::now();
    while !f().await {
        assert!(t0.elapsed() < timeout, "{what}: not within {timeout:?}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

async fn subscribe(c: &reqwest::Client, base: &str, url: &str) -> String {
    let (st, v, _) = split(
        c.post(format!("{base}/v1/webhooks"))
            .json(&json!({"url": url, "event_types": ["assessment.succeeded"]}))
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 201, "{v}");
    v["id"].as_str().unwrap().to_string()
}

async fn submit(c: &reqwest::Client, base: &str, body: &Value) -> String {
    let (st, v, _) = split(
        c.post(format!("{base}/v1/assessments"))
            .json(body)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 202, "{v}");
    v["id"].as_str().unwrap().to_string()
}

async fn deliveries(c: &reqwest::Client, base: &str, hook: &str) -> Vec<Value> {
    get(c, format!("{base}/v1/webhooks/{hook}/deliveries")).await["items"]
        .as_array()
        .unwrap()
        .clone()
}

/// A port on 127.0.0.9 nothing listens on (bound, then closed: connections are refused).
fn closed_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.9:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn sigkill_before_delivery_then_restart_delivers_with_the_same_id() {
    let dir = tempfile::tempdir().unwrap();
    let db = fresh_database(dir.path()).await;
    let key = create_key(&db, "approver", "crash").await;
    let c = client_with(&key);
    let log = dir.path().join("node.log");
    let port = closed_port();
    let url = format!("http://127.0.0.9:{port}/hooks");

    let mut a = serve(&db, &log, "1").await;
    let base = a.base.clone().unwrap();
    let hook = subscribe(&c, &base, &url).await;
    let job = submit(&c, &base, &beam_request(5.0)).await;
    // Succeeded, and its delivery attempted at least once against the closed port.
    let mut before = Vec::new();
    wait_until("a refused attempt", Duration::from_secs(120), async || {
        let v = get(&c, format!("{base}/v1/assessments/{job}")).await;
        before = deliveries(&c, &base, &hook).await;
        v["status"] == "succeeded"
            && before.len() == 1
            && !before[0]["attempts"].as_array().unwrap().is_empty()
    })
    .await;
    assert_ne!(before[0]["status"], "succeeded");
    let e = before[0]["attempts"][0]["error"]
        .as_str()
        .unwrap()
        .to_string();
    assert!(e.contains("cannot connect"), "{e}");
    let id = before[0]["id"].as_str().unwrap().to_string();
    a.kill(); // SIGKILL

    let rx = Receiver::start(&format!("127.0.0.9:{port}"), always(204)).await;
    let b = serve(&db, &log, "1").await;
    let base = b.base.clone().unwrap();
    wait_until(
        "the delivery after restart",
        Duration::from_secs(60),
        async || rx.count() >= 1,
    )
    .await;
    let got = rx.requests();
    assert!(got.iter().all(|r| r.headers["webhook-id"] == id), "{got:?}");
    let body: Value = serde_json::from_str(&got[0].body).unwrap();
    assert_eq!(body["type"], "assessment.succeeded");
    assert_eq!(body["data"]["assessment_id"], job.as_str());
    wait_until("the delivery logged", Duration::from_secs(30), async || {
        deliveries(&c, &base, &hook).await[0]["status"] == "succeeded"
    })
    .await;
    drop(b);
}

/// Node A runs a slow job and is paused (SIGSTOP) past its lease; node B's upkeep takes the
/// job over and finishes it. A, resumed, finds its lease fenced: it writes nothing, so the
/// only success event, and the only delivery, are B's.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn a_fenced_late_success_is_never_sent() {
    let dir = tempfile::tempdir().unwrap();
    let db = fresh_database(dir.path()).await;
    let key = create_key(&db, "approver", "fence").await;
    let c = client_with(&key);
    let rx = Receiver::start("127.0.0.9:0", always(204)).await;
    let a = serve(&db, &dir.path().join("a.log"), "1").await;
    let base = a.base.clone().unwrap();
    let hook = subscribe(&c, &base, &rx.url()).await;
    let job = submit(&c, &base, &slow_request()).await;
    wait_until("A runs the job", Duration::from_secs(60), async || {
        get(&c, format!("{base}/v1/assessments/{job}")).await["status"] == "running"
    })
    .await;
    let pid = a.child.id().to_string();
    assert!(
        std::process::Command::new("kill")
            .args(["-STOP", &pid])
            .status()
            .unwrap()
            .success()
    );
    let b = serve(&db, &dir.path().join("b.log"), "1").await;
    let base_b = b.base.clone().unwrap();
    let done = async || {
        let v = get(&c, format!("{base_b}/v1/assessments/{job}")).await;
        v["status"] == "succeeded"
    };
    wait_until("B finishes the job", Duration::from_secs(600), done).await;
    assert!(
        std::process::Command::new("kill")
            .args(["-CONT", &pid])
            .status()
            .unwrap()
            .success()
    );
    wait_until("one delivery", Duration::from_secs(30), async || {
        rx.count() >= 1
    })
    .await;
    // Give A time to come back, find its lease gone, and (not) write.
    tokio::time::sleep(Duration::from_secs(5)).await;
    assert_eq!(rx.count(), 1, "{:?}", rx.requests());
    let d = deliveries(&c, &base_b, &hook).await;
    assert_eq!(d.len(), 1, "{d:#?}");
    let v = get(&c, format!("{base_b}/v1/assessments/{job}")).await;
    assert_eq!(v["attempts"], 2, "{v}");
    drop((a, b));
}
