//! Every 4xx is problem+json naming the field; unknown routes and methods answer 404/405 in
//! the same shape; malformed JSON is a 400; Idempotency-Key semantics; cancellation; and bad
//! input never changes what is stored.

mod service_common;

use std::time::Duration;

use pontoon::store::db::q;
use serde_json::{Value, json};
use service_common::*;

async fn raw_post(
    s: &TestServer,
    path: &str,
    ct: Option<&str>,
    body: &str,
) -> (u16, Value, reqwest::header::HeaderMap) {
    let mut r = s.client.post(s.url(path)).body(body.to_string());
    if let Some(ct) = ct {
        r = r.header("content-type", ct);
    }
    split(r.send().await.unwrap()).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_client_error_is_a_problem_naming_the_field() {
    let mut s = start(1).await;
    let good = s.submit(&beam_request(5.0)).await;
    let before = s.wait(&good, Duration::from_secs(60)).await;
    let db = s.db().await;
    let rows_before: (i64, i64, i64) = db.one(q("SELECT (SELECT COUNT(*) FROM assessments), (SELECT COUNT(*) FROM results), (SELECT COUNT(*) FROM permits)",)).await;

    let json_ct = Some("application/json");
    let cases: Vec<(&str, Option<&str>, String, u16, &str)> = vec![
        ("/v1/assessments", json_ct, "{\"bridge\": ".into(), 400, "body"),
        ("/v1/assessments", json_ct, "".into(), 400, "body"),
        ("/v1/assessments", json_ct, "[1, 2".into(), 400, "body"),
        ("/v1/assessments", Some("text/plain"), "{}".into(), 415, "Content-Type"),
        ("/v1/assessments", json_ct, "{}".into(), 422, "bridge"),
        ("/v1/assessments", json_ct, json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30}], "speed_kmh": 300}).to_string(), 422, "speed_kmh"),
        ("/v1/assessments", json_ct, json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30}], "speed_kmh": "fast"}).to_string(), 422, "speed_kmh"),
        ("/v1/assessments", json_ct, json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30}], "speed_kmh": 10, "colour": "red"}).to_string(), 422, "colour"),
        ("/v1/assessments", json_ct, json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": -1}], "speed_kmh": 10}).to_string(), 422, "vehicles[0].mass_t"),
        ("/v1/assessments", json_ct, json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30}], "speed_kmh": 10, "eccentricity_m": 9}).to_string(), 422, "eccentricity_m"),
        ("/v1/assessments", json_ct, json!({"bridge": "no-such-bridge", "vehicles": [{"mass_t": 30}], "speed_kmh": 10}).to_string(), 422, "bridge"),
        ("/v1/assessments", json_ct, json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30}], "speed_kmh": 10, "current": {"velocity_ms": 50}}).to_string(), 422, "current.velocity_ms"),
        ("/v1/bridges", json_ct, "{".into(), 400, "body"),
        ("/v1/bridges", json_ct, json!({"bridge": {"length_m": 20, "width_m": -4, "depth_m": 1, "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02}, "material": "steel"}}).to_string(), 422, "bridge.width_m"),
        ("/v1/bridges", json_ct, json!({"id": "Bad Id!", "bridge": {"length_m": 20, "width_m": 4, "depth_m": 1, "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02}, "material": "steel"}}).to_string(), 422, "id"),
        ("/v1/bridges", json_ct, json!({"id": "ribbon-84-rigid-steel", "bridge": {"length_m": 20, "width_m": 4, "depth_m": 1, "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02}, "material": "steel"}}).to_string(), 409, "id"),
        ("/v1/bridges", json_ct, json!({"id": "x"}).to_string(), 422, "bridge"),
        ("/v1/assessments/nope/cancel", None, "".into(), 404, "id"),
        (&*format!("/v1/assessments/{good}/cancel"), None, "".into(), 409, "id"),
    ]
    .into_iter()
    .map(|(p, c, b, st, f)| (Box::leak(p.to_string().into_boxed_str()) as &str, c, b, st, f))
    .collect();
    for (path, ct, body, status, field) in &cases {
        let (st, v, h) = raw_post(&s, path, *ct, body).await;
        assert_problem(st, *status, &v, &h, field);
        assert!(h.contains_key("x-request-id"));
        assert_eq!(v["instance"], *path);
    }

    let gets: [(&str, u16, &str); 16] = [
        ("/v1/nowhere", 404, "path"),
        ("/v1/assessments/nope", 404, "id"),
        ("/v1/assessments/nope/result", 404, "id"),
        ("/v1/assessments?status=done", 400, "status"),
        ("/v1/assessments?verdict=maybe", 400, "verdict"),
        ("/v1/assessments?page_size=0", 400, "page_size"),
        ("/v1/assessments?page_size=1000", 400, "page_size"),
        ("/v1/assessments?page_token=garbage", 400, "page_token"),
        ("/v1/assessments?sort=desc", 400, "sort"),
        ("/v1/bridges/nope", 404, "id"),
        ("/v1/permits/nope", 404, "id"),
        ("/v1/permits?valid_now=perhaps", 400, "valid_now"),
        ("/v1/permits/check", 400, "speed_kmh"),
        (
            "/v1/permits/check?bridge=b&vehicle=v&speed_kmh=500",
            400,
            "speed_kmh",
        ),
        (
            "/v1/permits/check?bridge=b&vehicle=v&speed_kmh=5&current_ms=-1",
            400,
            "current_ms",
        ),
        (
            "/v1/permits/check?bridge=b&vehicle=v&speed_kmh=5&vehicle_count=0",
            400,
            "vehicle_count",
        ),
    ];
    for (path, status, field) in gets {
        let (st, v, h) = s.get(path).await;
        assert_problem(st, status, &v, &h, field);
    }
    let (st, v, h) = s.get("/v1/permits/check").await;
    for f in ["bridge", "vehicle", "speed_kmh"] {
        assert_problem(st, 400, &v, &h, f);
    }
    let (st, v, h) = s
        .get(&format!("/v1/assessments/{good}/result?case=7"))
        .await;
    assert_problem(st, 404, &v, &h, "case");

    // Unknown methods: 405 in the same shape, with Allow.
    for (method, path, allow) in [
        (reqwest::Method::DELETE, "/v1/assessments", "GET, POST"),
        (
            reqwest::Method::PUT,
            "/v1/bridges/ribbon-84-rigid-steel",
            "GET",
        ),
        (reqwest::Method::GET, "/v1/assessments/x/cancel", "POST"),
        (reqwest::Method::PATCH, "/v1/permits/check", "GET"),
    ] {
        let r = s.client.request(method, s.url(path)).send().await.unwrap();
        let (st, v, h) = split(r).await;
        assert_problem(st, 405, &v, &h, "method");
        assert_eq!(h["allow"].to_str().unwrap(), allow);
    }

    // Nothing stored changed.
    let rows_after: (i64, i64, i64) = db.one(q("SELECT (SELECT COUNT(*) FROM assessments), (SELECT COUNT(*) FROM results), (SELECT COUNT(*) FROM permits)",)).await;
    assert_eq!(rows_before, rows_after);
    let (_, after, _) = s.get(&format!("/v1/assessments/{good}")).await;
    assert_eq!(before, after);
    let ok = db.integrity().await;
    assert_eq!(ok, "ok");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn idempotency_keys() {
    let mut s = start(1).await;
    let post = |key: &str, body: Value| {
        let r = s
            .client
            .post(s.url("/v1/assessments"))
            .header("idempotency-key", key)
            .json(&body);
        async move { split(r.send().await.unwrap()).await }
    };
    let (st1, v1, h1) = post("key-1", beam_request(5.0)).await;
    assert_eq!(st1, 202);
    let (st2, v2, h2) = post("key-1", beam_request(5.0)).await;
    assert_eq!(st2, 202, "same key, same body: same response");
    assert_eq!(v1, v2);
    assert_eq!(h1["location"], h2["location"]);
    assert_eq!(h2["idempotent-replayed"], "true");
    let (st, v, h) = post("key-1", beam_request(6.0)).await;
    assert_problem(st, 422, &v, &h, "Idempotency-Key");
    // A rejected request does not burn its key: fix the body and retry with the same key.
    let mut bad = beam_request(5.0);
    bad["speed_kmh"] = json!(0);
    let (st, v, h) = post("key-2", bad).await;
    assert_problem(st, 422, &v, &h, "speed_kmh");
    let (st, _, _) = post("key-2", beam_request(7.0)).await;
    assert_eq!(st, 202);
    // A retry while the first request is still in flight: 409.
    let db = s.db().await;
    // Idempotency keys are per API key: reserve it for the test client's key.
    let hash = pontoon::permit::short_hash(beam_request(8.0).to_string().as_bytes(), 16);
    db.execute(
        q(
            "INSERT INTO idempotency_keys (principal, key, request_hash, state, created_at) \
           SELECT id, 'key-3', $1, 'in_flight', '2100-01-01T00:00:00.000000Z' FROM api_keys \
           WHERE name = 'test approver'",
        )
        .bind(&hash),
    )
    .await;
    let (st, v, h) = post("key-3", beam_request(8.0)).await;
    assert_problem(st, 409, &v, &h, "Idempotency-Key");
    let n: i64 = db.scalar(q("SELECT COUNT(*) FROM assessments")).await;
    assert_eq!(n, 2, "one job per accepted key");
    // The length limit is the one the served document publishes (minLength/maxLength of the
    // header parameter), and it holds for the value as sent: quotes do not make a value over
    // the limit acceptable (schemathesis' fuzzing phase found a 257-character `"…"` accepted
    // as the 255 characters inside it).
    let (_, doc, _) = s.get("/v1/openapi.json").await;
    let param = doc["paths"]["/v1/assessments"]["post"]["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["name"] == "Idempotency-Key")
        .unwrap();
    let max = param["schema"]["maxLength"].as_u64().unwrap() as usize;
    assert_eq!(param["schema"]["minLength"], 1);
    for over in [
        format!("\"{}\"", "q".repeat(max - 1)),
        format!("\"{}\"", "q".repeat(max - 1)).replace('q', "\""),
        "r".repeat(max + 1),
    ] {
        let (st, v, h) = post(&over, beam_request(9.0)).await;
        assert_problem(st, 400, &v, &h, "Idempotency-Key");
    }
    let (st, _, _) = post(&format!("\"{}\"", "q".repeat(max - 2)), beam_request(9.0)).await;
    assert_eq!(st, 202, "a quoted key of exactly the limit is accepted");
    // Whitespace around a field value is not part of it (RFC 9110 section 5.5; hyper drops
    // it before the handler runs): a key and the key with a trailing space are one key.
    let (st, _, _) = post(&format!("{} ", "t".repeat(max)), beam_request(10.0)).await;
    assert_eq!(st, 202);
    let (st, _, h) = post(&"t".repeat(max), beam_request(10.0)).await;
    assert_eq!(st, 202);
    assert_eq!(h["idempotent-replayed"], "true");
    let n: i64 = db.scalar(q("SELECT COUNT(*) FROM assessments")).await;
    assert_eq!(n, 4, "no job for a key over the limit");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancelling_a_running_job() {
    let mut s = start(1).await;
    let id = s.submit(&slow_request()).await;
    // Wait until it runs.
    let t0 = std::time::Instant::now();
    loop {
        let (_, v, _) = s.get(&format!("/v1/assessments/{id}")).await;
        if v["status"] == "running" {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "{v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let (st, v, h) = s.get(&format!("/v1/assessments/{id}/result")).await;
    assert_problem(st, 404, &v, &h, "id");
    assert!(h.contains_key("retry-after"), "not finished yet");
    let (st, v, _) = s
        .post(&format!("/v1/assessments/{id}/cancel"), &json!({}))
        .await;
    assert_eq!(st, 202, "{v}");
    assert_eq!(v["cancel_requested"], true);
    let done = s.wait(&id, Duration::from_secs(30)).await;
    assert_eq!(done["status"], "cancelled", "{done}");
    let (_, permits, _) = s.get("/v1/permits").await;
    assert!(permits["items"].as_array().unwrap().is_empty());
    s.stop().await;
}
