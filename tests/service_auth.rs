//! Access control end to end: who may call what (viewer, planner, approver), 401/403/429 as
//! problem+json, a revoked key refused at once, jobs owned by the key that submitted them,
//! the audit trail, the first-start key, and `PONTOON_AUTH=off` only on loopback.

mod service_common;

use std::time::Duration;

use serde_json::{Value, json};
use service_common::*;

/// `POST /v1/keys` as the approver; (id, token).
async fn new_key(s: &TestServer, role: &str, name: &str) -> (String, String) {
    let (st, v, _) = s
        .post("/v1/keys", &json!({"role": role, "name": name}))
        .await;
    assert_eq!(st, 201, "{v}");
    assert_eq!(v["role"], role);
    (
        v["id"].as_str().unwrap().to_string(),
        v["token"].as_str().unwrap().to_string(),
    )
}

async fn call(
    c: &reqwest::Client,
    method: reqwest::Method,
    url: String,
    body: Option<&Value>,
) -> (u16, Value, reqwest::header::HeaderMap) {
    let mut r = c.request(method, url);
    if let Some(b) = body {
        r = r.json(b);
    }
    split(r.send().await.unwrap()).await
}

async fn audit(s: &TestServer, query: &str) -> Vec<Value> {
    let (st, v, _) = s.get(&format!("/v1/audit?{query}")).await;
    assert_eq!(st, 200, "{v}");
    v["items"].as_array().unwrap().clone()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn roles_decide_who_may_do_what() {
    use reqwest::Method;
    let mut s = start(1).await;

    // No key, a malformed header, an unknown key: 401 with a Bearer challenge. Probes are open.
    let anon = reqwest::Client::new();
    let (st, v, h) = call(&anon, Method::GET, s.url("/v1/assessments"), None).await;
    assert_problem(st, 401, &v, &h, "Authorization");
    assert_eq!(h["www-authenticate"], "Bearer realm=\"pontoon\"");
    let (st, v, h) = call(
        &client_with("pnt_not-a-key"),
        Method::GET,
        s.url("/v1/bridges"),
        None,
    )
    .await;
    assert_problem(st, 401, &v, &h, "Authorization");
    assert!(
        h["www-authenticate"]
            .to_str()
            .unwrap()
            .contains("invalid_token")
    );
    let (st, v, h) = call(&anon, Method::GET, s.url("/v1/no-such-route"), None).await;
    assert_problem(st, 401, &v, &h, "Authorization");
    for probe in ["/v1/health", "/v1/ready"] {
        let (st, _, _) = call(&anon, Method::GET, s.url(probe), None).await;
        assert_eq!(st, 200, "{probe} needs no key");
    }

    let (viewer_id, viewer) = new_key(&s, "viewer", "dashboard").await;
    let (a_id, a) = new_key(&s, "planner", "planner A").await;
    let (b_id, b) = new_key(&s, "planner", "planner B").await;
    let (viewer, a, b) = (client_with(&viewer), client_with(&a), client_with(&b));

    // Viewer: reads, cannot submit, register, cancel, revoke, manage keys or read the audit.
    let (st, _, _) = call(&viewer, Method::GET, s.url("/v1/assessments"), None).await;
    assert_eq!(st, 200);
    let refused = [
        (Method::POST, "/v1/assessments", Some(beam_request(5.0))),
        (
            Method::POST,
            "/v1/bridges",
            Some(json!({"id": "x", "bridge": {}})),
        ),
        (Method::POST, "/v1/assessments/x/cancel", None),
        (
            Method::POST,
            "/v1/permits/x/revoke",
            Some(json!({"reason": "r"})),
        ),
        (
            Method::POST,
            "/v1/keys",
            Some(json!({"role": "approver", "name": "me"})),
        ),
        (Method::GET, "/v1/audit", None),
        (Method::GET, "/v1/keys", None),
    ];
    for (m, path, body) in &refused {
        let (st, v, h) = call(&viewer, m.clone(), s.url(path), body.as_ref()).await;
        assert_problem(st, 403, &v, &h, "Authorization");
        assert!(v["detail"].as_str().unwrap().contains("viewer"), "{v}");
    }

    // Planner A submits; the job records its owner.
    let (st, job, _) = call(
        &a,
        Method::POST,
        s.url("/v1/assessments"),
        Some(&slow_request()),
    )
    .await;
    assert_eq!(st, 202, "{job}");
    let slow = job["id"].as_str().unwrap().to_string();
    assert_eq!(job["submitted_by"], a_id.as_str());
    let (st, job, _) = call(
        &a,
        Method::POST,
        s.url("/v1/assessments"),
        Some(&beam_request(5.0)),
    )
    .await;
    assert_eq!(st, 202, "{job}");
    let quick = job["id"].as_str().unwrap().to_string();

    // Planner B cannot cancel A's job, nor revoke, nor manage keys; A can cancel its own.
    let (st, v, h) = call(
        &b,
        Method::POST,
        s.url(&format!("/v1/assessments/{slow}/cancel")),
        None,
    )
    .await;
    assert_problem(st, 403, &v, &h, "Authorization");
    let (st, v, _) = s.get(&format!("/v1/assessments/{slow}")).await;
    assert_eq!(st, 200);
    assert_eq!(
        v["cancel_requested"], false,
        "a refused cancel changes nothing: {v}"
    );
    let (st, v, h) = call(
        &b,
        Method::POST,
        s.url("/v1/keys"),
        Some(&json!({"role": "approver", "name": "me"})),
    )
    .await;
    assert_problem(st, 403, &v, &h, "Authorization");
    let (st, v, _) = call(
        &a,
        Method::POST,
        s.url(&format!("/v1/assessments/{slow}/cancel")),
        None,
    )
    .await;
    assert!(st == 200 || st == 202, "owner cancels: {st} {v}");
    s.wait(&slow, Duration::from_secs(60)).await;

    // The approver may cancel anyone's job.
    let (st, job, _) = call(
        &b,
        Method::POST,
        s.url("/v1/assessments"),
        Some(&slow_request()),
    )
    .await;
    assert_eq!(st, 202);
    let bs = job["id"].as_str().unwrap().to_string();
    let (st, v, _) = s
        .post(&format!("/v1/assessments/{bs}/cancel"), &json!({}))
        .await;
    assert!(st == 200 || st == 202, "approver cancels: {st} {v}");

    // A's GO permit: A cannot revoke it, the approver can, and check refuses it afterwards.
    let done = s.wait(&quick, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let permit = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let revoke = format!("/v1/permits/{permit}/revoke");
    let (st, v, h) = call(
        &a,
        Method::POST,
        s.url(&revoke),
        Some(&json!({"reason": "mine"})),
    )
    .await;
    assert_problem(st, 403, &v, &h, "Authorization");
    let (_, p, _) = s.get(&format!("/v1/permits/{permit}")).await;
    let check = format!(
        "/v1/permits/check?bridge={}&vehicle={}&speed_kmh=20",
        p["bridge"].as_str().unwrap(),
        p["vehicle"]["id"].as_str().unwrap()
    );
    let (_, c, _) = s.get(&check).await;
    assert_eq!(c["covered"], true, "{c}");
    let (st, v, h) = s.post(&revoke, &json!({})).await;
    assert_problem(st, 422, &v, &h, "reason");
    let (st, v, _) = s
        .post(&revoke, &json!({"reason": "pontoon 3 damaged"}))
        .await;
    assert_eq!(st, 200, "{v}");
    assert!(v["revoked_at"].is_string());
    assert_eq!(v["valid_now"], false);
    assert_eq!(
        v["signature"]["valid"], true,
        "the revocation is signed: {v}"
    );
    let (st, v, h) = s.post(&revoke, &json!({"reason": "again"})).await;
    assert_problem(st, 409, &v, &h, "id");
    let (_, c, _) = s.get(&check).await;
    assert_eq!(c["covered"], false, "a revoked permit is not honoured: {c}");

    // A revoked key is refused on its very next request.
    let (st, _, _) = call(&b, Method::GET, s.url("/v1/assessments"), None).await;
    assert_eq!(st, 200);
    let (st, v, _) = s.post(&format!("/v1/keys/{b_id}/revoke"), &json!({})).await;
    assert_eq!(st, 200, "{v}");
    assert!(v["revoked_at"].is_string());
    let (st, v, h) = call(&b, Method::GET, s.url("/v1/assessments"), None).await;
    assert_problem(st, 401, &v, &h, "Authorization");
    assert!(v["detail"].as_str().unwrap().contains("revoked"), "{v}");

    // The audit says who did each of these, newest first.
    let submits = audit(&s, "action=assessment.submit").await;
    assert_eq!(submits.len(), 3);
    assert_eq!(
        submits
            .iter()
            .filter(|r| r["actor"] == a_id.as_str())
            .count(),
        2
    );
    assert!(submits[0]["seq"].as_i64() > submits[1]["seq"].as_i64());
    let issued = audit(&s, "action=permit.issue").await;
    assert_eq!(issued.len(), 1);
    assert_eq!(
        issued[0]["actor"],
        a_id.as_str(),
        "issued for its submitter"
    );
    assert_eq!(issued[0]["target"]["id"], permit.as_str());
    let (_, keys, _) = s.get("/v1/keys").await;
    let approver_id = keys["items"]
        .as_array()
        .unwrap()
        .iter()
        .find(|k| k["name"] == "test approver")
        .unwrap()["id"]
        .clone();
    assert!(
        !keys.to_string().contains("pnt_"),
        "tokens are never listed: {keys}"
    );
    assert!(
        keys["items"]
            .as_array()
            .unwrap()
            .iter()
            .all(|k| k.get("token").is_none())
    );
    let revokes = audit(&s, "action=permit.revoke").await;
    assert_eq!(revokes.len(), 1);
    assert_eq!(revokes[0]["actor"], approver_id);
    assert_eq!(revokes[0]["detail"], "pontoon 3 damaged");
    let cancels = audit(&s, "action=assessment.cancel").await;
    let actors: Vec<&Value> = cancels.iter().map(|r| &r["actor"]).collect();
    assert_eq!(actors, vec![&approver_id, &json!(a_id)]);
    let key_revokes = audit(&s, &format!("action=key.revoke&target={b_id}")).await;
    assert_eq!(key_revokes.len(), 1);
    let created = audit(&s, "action=key.create&page_size=2").await;
    assert_eq!(created.len(), 2);
    let (_, page, _) = s.get("/v1/audit?action=key.create&page_size=2").await;
    let token = page["next_page_token"].as_str().unwrap();
    let (_, page2, _) = s
        .get(&format!(
            "/v1/audit?action=key.create&page_size=2&page_token={token}"
        ))
        .await;
    // Four keys: the test's approver and the three above.
    assert_eq!(page2["items"].as_array().unwrap().len(), 2, "{page2}");
    let _ = viewer_id;
    s.stop().await;
}

async fn start_with(config: pontoon::config::Config) -> pontoon::api::Running {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    pontoon::api::start(config, listener).await.expect("starts")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn each_key_has_its_own_rate_limit() {
    let dir = tempfile::tempdir().unwrap();
    let db = fresh_database(dir.path()).await;
    let k1 = create_key(&db, "viewer", "one").await;
    let k2 = create_key(&db, "viewer", "two").await;
    let config = pontoon::config::Config {
        rate_limit_per_s: 0.5,
        rate_limit_burst: 3.0,
        ..test_config_at(&db, dir.path(), 1)
    };
    let r = start_with(config).await;
    let url = format!("http://{}/v1/bridges", r.addr);
    let (c1, c2) = (client_with(&k1), client_with(&k2));
    for _ in 0..3 {
        assert_eq!(c1.get(&url).send().await.unwrap().status(), 200);
    }
    let (st, v, h) = split(c1.get(&url).send().await.unwrap()).await;
    assert_problem(st, 429, &v, &h, "Authorization");
    let wait: u64 = h["retry-after"].to_str().unwrap().parse().unwrap();
    // One token at 0.5/s is 2 s away.
    assert_eq!(wait, 2, "{h:?}");
    assert_eq!(
        c2.get(&url).send().await.unwrap().status(),
        200,
        "other keys unaffected"
    );
    r.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_first_start_creates_one_approver_key() {
    let dir = tempfile::tempdir().unwrap();
    let db = fresh_database(dir.path()).await;
    let r = start_with(test_config_at(&db, dir.path(), 1)).await;
    let token = r.bootstrap_key.clone().expect("first start creates a key");
    let c = client_with(&token);
    let (st, v, _) = split(
        c.get(format!("http://{}/v1/keys", r.addr))
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 200, "the key is an approver's: {v}");
    assert_eq!(v["items"][0]["role"], "approver");
    r.stop().await.unwrap();
    let r = start_with(test_config_at(&db, dir.path(), 1)).await;
    assert!(r.bootstrap_key.is_none(), "only when no key exists");
    r.stop().await.unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn authentication_off_is_for_loopback_only() {
    assert!(pontoon::api::check_auth_address(false, "0.0.0.0:8080".parse().unwrap()).is_err());
    assert!(pontoon::api::check_auth_address(false, "192.168.1.4:8080".parse().unwrap()).is_err());
    assert!(pontoon::api::check_auth_address(true, "0.0.0.0:8080".parse().unwrap()).is_ok());
    assert!(pontoon::api::check_auth_address(false, "[::1]:8080".parse().unwrap()).is_ok());
    let dir = tempfile::tempdir().unwrap();
    let config = pontoon::config::Config {
        auth: false,
        ..test_config_at(&fresh_database(dir.path()).await, dir.path(), 1)
    };
    let r = start_with(config).await;
    assert!(r.bootstrap_key.is_none(), "no key needed, none created");
    let (st, v, _) = split(
        reqwest::Client::new()
            .post(format!("http://{}/v1/assessments", r.addr))
            .json(&beam_request(5.0))
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 202, "{v}");
    assert_eq!(v["submitted_by"], "local-dev");
    r.stop().await.unwrap();
}

/// Issue 27, item 5: with two `Authorization` headers the first had won, so an approver key
/// followed by a viewer key read the approver-only audit (200). More than one is refused
/// (401 problem+json naming `Authorization`), whichever order, whichever keys; one header
/// with the same approver key is served.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn more_than_one_authorization_header_is_refused() {
    let mut s = start(1).await;
    let (_, viewer) = new_key(&s, "viewer", "second header").await;
    let anon = reqwest::Client::new();
    let pairs = [
        (s.key.clone(), viewer.clone()),
        (viewer.clone(), s.key.clone()),
        (s.key.clone(), s.key.clone()),
    ];
    for (first, second) in pairs {
        let r = anon
            .get(s.url("/v1/audit"))
            .header("authorization", format!("Bearer {first}"))
            .header("authorization", format!("Bearer {second}"))
            .send()
            .await
            .unwrap();
        let (st, v, h) = split(r).await;
        assert_problem(st, 401, &v, &h, "Authorization");
        assert!(
            v.to_string().contains("more than one Authorization header"),
            "{v}"
        );
    }
    let r = anon
        .get(s.url("/v1/audit"))
        .header("authorization", format!("Bearer {}", s.key))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    s.stop().await;
}
