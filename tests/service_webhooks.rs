//! Webhooks end to end: the real server delivers to tiny HTTP receivers this test runs on
//! loopback addresses (127.0.0.x only; no other address is ever connected to — the private
//! ranges are the classifier's unit tests, `webhook::address`).
//!
//! Where the expected values come from: the retry schedule is the one docs/service.md states
//! (base · 2^(n−1), less at most a quarter); the signature is checked by the Standard
//! Webhooks reference library from PyPI (`standardwebhooks`, an independent implementation),
//! which must also refuse an altered body and a replay outside its five-minute tolerance; the
//! refusals are the allow-list rules of `PONTOON_WEBHOOK_ALLOWED_HOSTS`.

mod service_common;

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde_json::{Value, json};
use service_common::receiver::{Received, Receiver, always};
use service_common::{TestServer, assert_problem, beam_request, start_with};

/// The retry schedule the tests run with: 300 ms doubling, 4 attempts.
const BASE_MS: u64 = 300;

fn fast_webhooks(c: &mut pontoon::config::Config, allowed: Vec<String>) {
    c.webhooks.allowed_hosts = allowed;
    c.webhooks.max_attempts = 4;
    c.webhooks.retry_base = Duration::from_millis(BASE_MS);
    c.webhooks.retry_max = Duration::from_secs(10);
    c.webhooks.poll = Duration::from_millis(25);
    c.webhooks.connect_timeout = Duration::from_secs(2);
    c.webhooks.response_timeout = Duration::from_secs(3);
}

/// Create a subscription; (status, body).
async fn subscribe(s: &TestServer, url: &str, types: &[&str]) -> (u16, Value) {
    let (st, v, _) = s
        .post(
            "/v1/webhooks",
            &json!({"url": url, "event_types": types, "description": "test receiver"}),
        )
        .await;
    (st, v)
}

/// The deliveries of a subscription (newest first).
async fn deliveries(s: &TestServer, hook: &str) -> Vec<Value> {
    let (st, v, _) = s.get(&format!("/v1/webhooks/{hook}/deliveries")).await;
    assert_eq!(st, 200, "{v}");
    v["items"].as_array().unwrap().clone()
}

/// Wait until `pred` holds of a subscription's deliveries.
async fn wait_deliveries(
    s: &TestServer,
    hook: &str,
    timeout: Duration,
    pred: impl Fn(&[Value]) -> bool,
) -> Vec<Value> {
    let t0 = Instant::now();
    loop {
        let d = deliveries(s, hook).await;
        if pred(&d) {
            return d;
        }
        assert!(t0.elapsed() < timeout, "deliveries never settled: {d:#?}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn is_status(d: &[Value], status: &str) -> bool {
    !d.is_empty() && d.iter().all(|x| x["status"] == status)
}

/// A receiver that fails three times then succeeds gets four attempts at increasing
/// intervals, each logged; one that always fails is dead-lettered after the fourth and last
/// attempt, then redelivered by hand once it is fixed — with the same `webhook-id`.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn retries_back_off_then_dead_letter_and_manual_redelivery() {
    let flaky = Receiver::start(
        "127.0.0.2:0",
        Arc::new(|n| (if n < 3 { 500 } else { 204 }, vec![])),
    )
    .await;
    let fixed = Arc::new(AtomicBool::new(false));
    let f = fixed.clone();
    let broken = Receiver::start(
        "127.0.0.3:0",
        Arc::new(move |_| (if f.load(Ordering::SeqCst) { 200 } else { 503 }, vec![])),
    )
    .await;
    let s = start_with(1, |c| {
        fast_webhooks(c, vec!["127.0.0.2".into(), "127.0.0.3".into()])
    })
    .await;
    let (st, a) = subscribe(&s, &flaky.url(), &["assessment.succeeded"]).await;
    assert_eq!(st, 201, "{a}");
    assert!(a["secret"].as_str().unwrap().starts_with("whsec_"));
    let (st, b) = subscribe(&s, &broken.url(), &["assessment.succeeded"]).await;
    assert_eq!(st, 201, "{b}");
    // The secret is shown once: not in the subscription's own view.
    let (_, shown, _) = s
        .get(&format!("/v1/webhooks/{}", a["id"].as_str().unwrap()))
        .await;
    assert!(shown.get("secret").is_none(), "{shown}");

    let job = s.submit(&beam_request(5.0)).await;
    let done = s.wait(&job, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "succeeded", "{done}");

    let hook_a = a["id"].as_str().unwrap();
    let d = wait_deliveries(&s, hook_a, Duration::from_secs(30), |d| {
        is_status(d, "succeeded")
    })
    .await;
    assert_eq!(d.len(), 1);
    let attempts = d[0]["attempts"].as_array().unwrap();
    let statuses: Vec<i64> = attempts
        .iter()
        .map(|a| a["http_status"].as_i64().unwrap())
        .collect();
    assert_eq!(statuses, [500, 500, 500, 204], "{attempts:#?}");
    assert!(
        attempts[..3]
            .iter()
            .all(|a| a["error"] == "HTTP 500 Internal Server Error")
    );
    assert!(
        attempts
            .iter()
            .all(|a| a["duration_ms"].as_i64().unwrap() >= 0)
    );
    // The receiver saw four requests, one webhook-id, at increasing intervals, each at
    // least three quarters of base · 2^(n−1) (the schedule).
    let got = flaky.requests();
    assert_eq!(got.len(), 4);
    let id = &got[0].headers["webhook-id"];
    assert!(got.iter().all(|r| &r.headers["webhook-id"] == id));
    assert_eq!(id, d[0]["id"].as_str().unwrap());
    let gaps: Vec<Duration> = got.windows(2).map(|w| w[1].at - w[0].at).collect();
    for (n, g) in gaps.iter().enumerate() {
        let least = Duration::from_millis(BASE_MS << n).mul_f64(0.75);
        assert!(*g >= least, "interval {n}: {g:?} < {least:?} ({gaps:?})");
    }
    assert!(gaps.windows(2).all(|w| w[1] > w[0]), "{gaps:?}");

    // The always-failing receiver: dead after its 4th attempt, and no fifth comes.
    let hook_b = b["id"].as_str().unwrap();
    let d = wait_deliveries(&s, hook_b, Duration::from_secs(30), |d| {
        is_status(d, "failed")
    })
    .await;
    assert_eq!(d[0]["attempts"].as_array().unwrap().len(), 4);
    assert_eq!(d[0]["attempt_count"], 4);
    tokio::time::sleep(Duration::from_millis(BASE_MS * 8)).await;
    assert_eq!(broken.count(), 4);
    // Fixed, and redelivered by hand: a fifth request, the same webhook-id, delivered.
    fixed.store(true, Ordering::SeqCst);
    let delivery = d[0]["id"].as_str().unwrap();
    let (st, r, _) = s
        .post(
            &format!("/v1/webhooks/{hook_b}/deliveries/{delivery}/redeliver"),
            &json!({}),
        )
        .await;
    assert_eq!(st, 202, "{r}");
    let d = wait_deliveries(&s, hook_b, Duration::from_secs(30), |d| {
        is_status(d, "succeeded")
    })
    .await;
    let log = d[0]["attempts"].as_array().unwrap();
    assert_eq!(log.len(), 5, "{log:#?}");
    assert_eq!(log[4]["http_status"], 200);
    assert_eq!(
        log[4]["attempt"], 1,
        "a redelivery counts its attempts afresh"
    );
    let got = broken.requests();
    assert_eq!(got.len(), 5);
    assert!(got.iter().all(|r| r.headers["webhook-id"] == delivery));
    // The redelivery is audited.
    let (_, audit, _) = s.get("/v1/audit?action=webhook.redeliver").await;
    assert_eq!(audit["items"].as_array().map(Vec::len), Some(1), "{audit}");
}

/// Destinations outside the rules are refused before any request: a loopback port not on
/// the allow-list (422 naming `url`), a name that resolves to loopback with no allow-list
/// (refused at the attempt, on the resolved address: the receiver gets nothing), and a
/// redirect from an allowed receiver is not followed (a failed attempt; the second receiver,
/// allowed too, gets nothing).
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn destinations_are_refused_and_redirects_not_followed() {
    let second = Receiver::start("127.0.0.5:0", always(204)).await;
    let target = second.url();
    let first = Receiver::start(
        "127.0.0.4:0",
        Arc::new(move |_| (302, vec![("location".into(), target.clone())])),
    )
    .await;
    let outside = Receiver::start("127.0.0.6:0", always(204)).await;
    let s = start_with(1, |c| {
        fast_webhooks(c, vec!["127.0.0.4".into(), "127.0.0.5".into()])
    })
    .await;
    // Not on the list: refused at creation, naming the field.
    let (st, v, h) = s
        .post(
            "/v1/webhooks",
            &json!({"url": outside.url(), "event_types": ["assessment.succeeded"]}),
        )
        .await;
    assert_problem(st, 422, &v, &h, "url");
    assert!(v.to_string().contains("allow-list"), "{v}");
    // Other bad bodies name their fields.
    for (body, field) in [
        (
            json!({"url": "ftp://127.0.0.4/", "event_types": ["assessment.succeeded"]}),
            "url",
        ),
        (
            json!({"url": first.url(), "event_types": ["assessment.done"]}),
            "event_types[0]",
        ),
        (
            json!({"url": first.url(), "event_types": []}),
            "event_types",
        ),
        (
            json!({"url": first.url(), "event_types": ["permit.issued"], "description": "x".repeat(501)}),
            "description",
        ),
    ] {
        let (st, v, h) = s.post("/v1/webhooks", &body).await;
        assert_problem(st, 422, &v, &h, field);
    }
    let (st, hook) = subscribe(&s, &first.url(), &["assessment.succeeded"]).await;
    assert_eq!(st, 201, "{hook}");
    let job = s.submit(&beam_request(5.0)).await;
    assert_eq!(
        s.wait(&job, Duration::from_secs(120)).await["status"],
        "succeeded"
    );
    let hook_id = hook["id"].as_str().unwrap();
    let d = wait_deliveries(&s, hook_id, Duration::from_secs(30), |d| {
        is_status(d, "failed")
    })
    .await;
    let log = d[0]["attempts"].as_array().unwrap();
    assert_eq!(log.len(), 4);
    for a in log {
        assert_eq!(a["http_status"], 302);
        assert!(
            a["error"]
                .as_str()
                .unwrap()
                .contains("redirects are not followed"),
            "{a}"
        );
    }
    assert_eq!(first.count(), 4);
    assert_eq!(second.count(), 0, "the redirect was followed");
    assert_eq!(outside.count(), 0);

    // No allow-list: a name that resolves to loopback is refused at each attempt, on the
    // resolved address, before any connection.
    let local = Receiver::start("127.0.0.1:0", always(204)).await;
    let open = start_with(1, |c| fast_webhooks(c, vec![])).await;
    let url = format!("http://localhost:{}/hooks", local.addr.port());
    let (st, hook) = subscribe(&open, &url, &["assessment.succeeded"]).await;
    assert_eq!(st, 201, "a name passes creation: {hook}");
    // A loopback literal does not even pass creation.
    let (st, v, h) = open
        .post(
            "/v1/webhooks",
            &json!({"url": local.url(), "event_types": ["assessment.succeeded"]}),
        )
        .await;
    assert_problem(st, 422, &v, &h, "url");
    let job = open.submit(&beam_request(5.0)).await;
    assert_eq!(
        open.wait(&job, Duration::from_secs(120)).await["status"],
        "succeeded"
    );
    let hook_id = hook["id"].as_str().unwrap();
    let d = wait_deliveries(&open, hook_id, Duration::from_secs(30), |d| {
        is_status(d, "failed")
    })
    .await;
    for a in d[0]["attempts"].as_array().unwrap() {
        let e = a["error"].as_str().unwrap();
        assert!(e.contains("resolves to") && e.contains("loopback"), "{e}");
        assert!(a["http_status"].is_null());
    }
    assert_eq!(local.count(), 0, "a refused address was connected to");
}

/// A CA the test makes, and a certificate it signs for `san` (an address or a name) with its
/// key, as the receiver's TLS acceptor.
fn tls_receiver_identity(
    ca: &rcgen::Issuer<'_, rcgen::KeyPair>,
    san: &str,
) -> tokio_rustls::TlsAcceptor {
    use tokio_rustls::rustls::{self, pki_types::PrivateKeyDer};
    let key = rcgen::KeyPair::generate().unwrap();
    let cert = rcgen::CertificateParams::new(vec![san.to_string()])
        .unwrap()
        .signed_by(&key, ca)
        .unwrap();
    let key = PrivateKeyDer::try_from(key.serialize_der()).unwrap();
    #[expect(deprecated)]
    let provider = Arc::new(rustls::crypto::ring::default_provider());
    let cfg = rustls::ServerConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_no_client_auth()
        .with_single_cert(vec![cert.der().clone()], key)
        .unwrap();
    tokio_rustls::TlsAcceptor::from(Arc::new(cfg))
}

fn new_ca(name: &str) -> rcgen::CertifiedIssuer<'static, rcgen::KeyPair> {
    let mut p = rcgen::CertificateParams::new(Vec::<String>::new()).unwrap();
    p.is_ca = rcgen::IsCa::Ca(rcgen::BasicConstraints::Unconstrained);
    p.distinguished_name.push(rcgen::DnType::CommonName, name);
    rcgen::CertifiedIssuer::self_signed(p, rcgen::KeyPair::generate().unwrap()).unwrap()
}

/// `https://` receivers (served by the test on 127.0.0.x with certificates from a CA it
/// makes): one whose certificate chains to the CA of `PONTOON_WEBHOOK_CA_FILE` and names its
/// address gets the delivery at the first attempt; one signed by another CA, one by an
/// impostor CA of the same name (a different key), and one whose certificate names another
/// host, are refused in the TLS handshake — the attempt fails
/// with the certificate named, and no request reaches them (the receiver keeps every
/// request it reads after a handshake). The rules are the TLS ones (RFC 8446 §4.4.2, RFC 6125
/// for the name), as the `rustls` client the server uses enforces them.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn https_deliveries_verify_the_receivers_certificate() {
    let ca = new_ca("pontoon test CA");
    let rogue = new_ca("another CA");
    let impostor = new_ca("pontoon test CA");
    let good = Receiver::start_tls(
        "127.0.0.7:0",
        always(204),
        tls_receiver_identity(&ca, "127.0.0.7"),
    )
    .await;
    let unknown = Receiver::start_tls(
        "127.0.0.8:0",
        always(204),
        tls_receiver_identity(&rogue, "127.0.0.8"),
    )
    .await;
    let misnamed = Receiver::start_tls(
        "127.0.0.9:0",
        always(204),
        tls_receiver_identity(&ca, "receiver.example"),
    )
    .await;
    let forged = Receiver::start_tls(
        "127.0.0.10:0",
        always(204),
        tls_receiver_identity(&impostor, "127.0.0.10"),
    )
    .await;
    let dir = tempfile::tempdir().unwrap();
    let ca_file = dir.path().join("ca.pem");
    std::fs::write(&ca_file, ca.pem()).unwrap();
    let s = start_with(1, |c| {
        fast_webhooks(
            c,
            ["127.0.0.7", "127.0.0.8", "127.0.0.9", "127.0.0.10"]
                .map(String::from)
                .to_vec(),
        );
        c.webhooks.ca_file = Some(ca_file.clone());
    })
    .await;
    let mut hooks = Vec::new();
    for r in [&good, &unknown, &misnamed, &forged] {
        assert!(r.url().starts_with("https://"));
        let (st, hook) = subscribe(&s, &r.url(), &["assessment.succeeded"]).await;
        assert_eq!(st, 201, "{hook}");
        hooks.push(hook["id"].as_str().unwrap().to_string());
    }
    let job = s.submit(&beam_request(5.0)).await;
    assert_eq!(
        s.wait(&job, Duration::from_secs(120)).await["status"],
        "succeeded"
    );
    let d = wait_deliveries(&s, &hooks[0], Duration::from_secs(30), |d| {
        is_status(d, "succeeded")
    })
    .await;
    assert_eq!(d[0]["attempts"].as_array().unwrap().len(), 1, "{d:#?}");
    let got = good.requests();
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].headers["webhook-id"], d[0]["id"].as_str().unwrap());
    let body: Value = serde_json::from_str(&got[0].body).unwrap();
    assert_eq!(body["type"], "assessment.succeeded", "{body}");
    assert_eq!(body["data"]["assessment_id"], job.as_str(), "{body}");

    for (hook, receiver, why) in [
        (&hooks[1], &unknown, "UnknownIssuer"),
        (&hooks[2], &misnamed, "not valid for name \"127.0.0.9\""),
        (&hooks[3], &forged, "BadSignature"),
    ] {
        let d = wait_deliveries(&s, hook, Duration::from_secs(30), |d| {
            d.first()
                .is_some_and(|x| !x["attempts"].as_array().unwrap().is_empty())
        })
        .await;
        let a = &d[0]["attempts"][0];
        let e = a["error"].as_str().unwrap();
        assert!(
            e.starts_with("TLS: ") && e.contains("certificate") && e.contains(why),
            "{e}"
        );
        assert!(a["http_status"].is_null(), "{a}");
        assert_eq!(
            receiver.count(),
            0,
            "a request was sent after a refused handshake"
        );
    }
}

const VERIFY: &str = r#"
import sys, json, datetime
import standardwebhooks.webhooks as m
a = json.load(sys.stdin)
if a["shift_s"]:
    real = datetime.datetime
    class Later(real):
        @classmethod
        def now(cls, tz=None):
            return real.now(tz) + datetime.timedelta(seconds=a["shift_s"])
    m.datetime = Later
try:
    m.Webhook(a["secret"]).verify(a["body"], a["headers"])
    print("ok")
except m.WebhookVerificationError as e:
    print("refused: " + str(e))
"#;

/// The reference verifier's verdict on a request: `ok` or `refused: …`.
fn verify(secret: &str, r: &Received, body: &str, shift_s: i64) -> String {
    use std::io::Write;
    let headers: HashMap<&str, &str> = ["webhook-id", "webhook-timestamp", "webhook-signature"]
        .into_iter()
        .map(|k| (k, r.headers[k].as_str()))
        .collect();
    let input = json!({"secret": secret, "headers": headers, "body": body, "shift_s": shift_s});
    let mut child = std::process::Command::new("python3")
        .args(["-c", VERIFY])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("python3 runs");
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.to_string().as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Whether the reference library is installed; without it the test fails under CI
/// (`PONTOON_REQUIRE_PG`, which `.ci/run` sets, as the PostgreSQL tests do) and is skipped
/// with a message elsewhere.
fn reference_library() -> bool {
    let ok = std::process::Command::new("python3")
        .args(["-c", "import standardwebhooks"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("PONTOON_REQUIRE_PG").is_none(),
            "PONTOON_REQUIRE_PG is set but the Standard Webhooks reference library is missing \
             (pip install standardwebhooks==1.1.0)"
        );
        eprintln!("SKIPPED: python3 -m pip install standardwebhooks==1.1.0 to run this test");
    }
    ok
}

/// Every delivery verifies under the reference library with the subscription's secret; an
/// altered body and the same request replayed ten minutes later are refused by it; after
/// the secret is rotated, the new secret signs and the old one no longer verifies.
#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn deliveries_verify_under_the_reference_library() {
    if !reference_library() {
        return;
    }
    let rx = Receiver::start("127.0.0.7:0", always(200)).await;
    let s = start_with(1, |c| fast_webhooks(c, vec!["127.0.0.7".into()])).await;
    let (st, hook) = subscribe(
        &s,
        &rx.url(),
        &[
            "assessment.succeeded",
            "assessment.running",
            "assessment.queued",
        ],
    )
    .await;
    assert_eq!(st, 201, "{hook}");
    let secret = hook["secret"].as_str().unwrap().to_string();
    let job = s.submit(&beam_request(5.0)).await;
    assert_eq!(
        s.wait(&job, Duration::from_secs(120)).await["status"],
        "succeeded"
    );
    let hook_id = hook["id"].as_str().unwrap();
    wait_deliveries(&s, hook_id, Duration::from_secs(30), |d| {
        d.len() == 3 && is_status(d, "succeeded")
    })
    .await;
    let got = rx.requests();
    assert_eq!(got.len(), 3);
    let mut types = Vec::new();
    for r in &got {
        assert_eq!(verify(&secret, r, &r.body, 0), "ok", "{r:?}");
        let v: Value = serde_json::from_str(&r.body).unwrap();
        assert_eq!(v["data"]["assessment_id"], job.as_str());
        assert!(chrono::DateTime::parse_from_rfc3339(v["timestamp"].as_str().unwrap()).is_ok());
        types.push(v["type"].as_str().unwrap().to_string());
    }
    types.sort();
    assert_eq!(
        types,
        [
            "assessment.queued",
            "assessment.running",
            "assessment.succeeded"
        ]
    );
    let done = got
        .iter()
        .find(|r| r.body.contains("assessment.succeeded"))
        .unwrap();
    let v: Value = serde_json::from_str(&done.body).unwrap();
    assert_eq!(v["data"]["status"], "succeeded");
    assert!(["GO", "NO-GO"].contains(&v["data"]["verdict"].as_str().unwrap()));
    assert!(v["data"]["freeboard_utilisation"].as_f64().is_some());
    // Altered: one byte of the body changed.
    let altered = done.body.replacen("succeeded", "succeedes", 1);
    assert!(verify(&secret, done, &altered, 0).starts_with("refused"));
    // Replayed ten minutes later: outside the library's five-minute tolerance.
    assert_eq!(
        verify(&secret, done, &done.body, 600),
        "refused: Message timestamp too old"
    );
    // Rotation: the new secret is shown once; the next delivery verifies under it only.
    let (st, rotated, _) = s
        .post(&format!("/v1/webhooks/{hook_id}/rotate-secret"), &json!({}))
        .await;
    assert_eq!(st, 200, "{rotated}");
    let new_secret = rotated["secret"].as_str().unwrap().to_string();
    assert_ne!(new_secret, secret);
    let job2 = s.submit(&beam_request(6.0)).await;
    s.wait(&job2, Duration::from_secs(120)).await;
    wait_deliveries(&s, hook_id, Duration::from_secs(30), |d| {
        d.len() == 6 && is_status(d, "succeeded")
    })
    .await;
    let r = rx
        .requests()
        .into_iter()
        .find(|r| r.body.contains(job2.as_str()))
        .unwrap();
    assert_eq!(verify(&new_secret, &r, &r.body, 0), "ok");
    assert!(verify(&secret, &r, &r.body, 0).starts_with("refused"));
    // Delete: gone, and so is its log.
    let st = s
        .client
        .delete(s.url(&format!("/v1/webhooks/{hook_id}")))
        .send()
        .await
        .unwrap()
        .status();
    assert_eq!(st, 204);
    let (st, _, _) = s.get(&format!("/v1/webhooks/{hook_id}")).await;
    assert_eq!(st, 404);
}

/// Planners and viewers may not see or change subscriptions (their URLs are an approver's
/// business).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn only_approvers_manage_webhooks() {
    let s = start_with(0, |c| fast_webhooks(c, vec!["127.0.0.8".into()])).await;
    for role in ["planner", "viewer"] {
        let key = service_common::create_key(&s.database_url, role, role).await;
        let c = service_common::client_with(&key);
        let r = c.get(s.url("/v1/webhooks")).send().await.unwrap();
        assert_eq!(r.status(), 403, "{role}");
        let r = c
            .post(s.url("/v1/webhooks"))
            .json(&json!({"url": "http://127.0.0.8:9/", "event_types": ["permit.issued"]}))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 403, "{role}");
    }
}
