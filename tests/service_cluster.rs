//! Several nodes on one database, in this process (each a real server on its own port): the
//! node table and `GET /v1/nodes`, the role `/v1/ready` reports, an API-only node whose work
//! another node solves, signing keys across nodes with rotation and revocation, the rate limit
//! every node shares (PostgreSQL), and admission that scales: the default card in four
//! currents is admitted, and what one key may hold queued is bounded instead.

mod service_common;

use std::time::Duration;

use serde_json::{Value, json};
use service_common::*;

/// Another server on `s`'s database (its own port, its own node), with `tweak` applied.
async fn another_node(
    s: &TestServer,
    workers: usize,
    tweak: impl FnOnce(&mut pontoon::config::Config),
) -> pontoon::api::Running {
    let mut config = test_config_at(&s.database_url, s.dir.path(), workers);
    tweak(&mut config);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    pontoon::api::start(config, listener).await.unwrap()
}

async fn new_key(s: &TestServer, role: &str) -> String {
    let (st, v, _) = s
        .post(
            "/v1/keys",
            &json!({"role": role, "name": format!("a {role}")}),
        )
        .await;
    assert_eq!(st, 201, "{v}");
    v["token"].as_str().unwrap().to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn ready_says_the_role_and_nodes_lists_what_each_node_holds() {
    let mut s = start(1).await;
    let (st, ready, _) = s.get("/v1/ready").await;
    assert_eq!(st, 200, "{ready}");
    assert_eq!(ready["role"], "api+workers");
    let node_id = ready["node"]["id"].as_str().unwrap().to_string();
    // A job that runs for seconds: its worker holds it.
    let id = s.submit(&slow_request()).await;
    let t0 = std::time::Instant::now();
    let me = loop {
        let (st, v, _) = s.get("/v1/nodes").await;
        assert_eq!(st, 200, "{v}");
        let items = v["items"].as_array().unwrap();
        assert_eq!(items.len(), 1, "{v}");
        let me = items[0].clone();
        if !me["holding"].as_array().unwrap().is_empty() {
            break me;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "{v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(me["id"], node_id.as_str());
    assert_eq!(me["this_node"], true);
    assert_eq!(
        (me["role"].as_str(), me["workers"].as_i64()),
        (Some("api+workers"), Some(1))
    );
    assert_eq!(me["build"], ready["node"]["build"]);
    let held = &me["holding"][0];
    assert_eq!(
        (held["kind"].as_str(), held["id"].as_str()),
        (Some("assessment"), Some(id.as_str()))
    );
    assert_eq!(held["lease_owner"], format!("{node_id}/w0"));
    // Approvers only.
    let viewer = client_with(&new_key(&s, "viewer").await);
    let (st, v, h) = split(viewer.get(s.url("/v1/nodes")).send().await.unwrap()).await;
    assert_problem(st, 403, &v, &h, "Authorization");
    s.stop().await;
    // A stopped node leaves the list at once (a killed one when its heartbeat ages out).
    let other = another_node(&s, 1, |_| {}).await;
    let c = &s.client;
    let (_, v, _) = split(
        c.get(format!("http://{}/v1/nodes", other.addr))
            .send()
            .await
            .unwrap(),
    )
    .await;
    let ids: Vec<&str> = v["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n["id"].as_str().unwrap())
        .collect();
    assert!(!ids.contains(&node_id.as_str()), "{v}");
    assert_eq!(ids.len(), 1);
    other.stop().await.unwrap();
}

/// `serve --workers 0` queues and never solves; a node with workers that joins later solves
/// what it queued; the queued job's permit is signed by the worker node's key and verifies on
/// the API node, which has another key of its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_api_only_nodes_work_is_solved_by_a_node_that_joins() {
    let mut api = start_with(0, |_| {}).await;
    let (_, ready, _) = api.get("/v1/ready").await;
    assert_eq!(ready["role"], "api", "{ready}");
    let id = api.submit(&beam_request(5.0)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (_, v, _) = api.get(&format!("/v1/assessments/{id}")).await;
    assert_eq!(
        v["status"], "queued",
        "nobody solves on an API-only node: {v}"
    );
    let worker = another_node(&api, 1, |c| {
        c.signing_key_file = Some(api.dir.path().join("worker.signing-key"));
    })
    .await;
    let done = api.wait(&id, Duration::from_secs(60)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let permit = done["summary"]["permit_id"].as_str().unwrap();
    let (_, p, _) = api.get(&format!("/v1/permits/{permit}")).await;
    let (_, mine, _) = api.get("/v1/permit-signing-key").await;
    assert_ne!(
        p["signature"]["key_id"], mine["key_id"],
        "signed by the worker's key"
    );
    assert_eq!(p["signature"]["valid"], true, "{p}");
    let listed: Vec<&str> = mine["keys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["key_id"].as_str().unwrap())
        .collect();
    assert!(
        listed.contains(&p["signature"]["key_id"].as_str().unwrap()),
        "{mine}"
    );
    assert!(listed.contains(&mine["key_id"].as_str().unwrap()), "{mine}");
    worker.stop().await.unwrap();
    api.stop().await;
}

/// Rotation: a new key signs, permits of the old one still verify; a revoked key's permits
/// are refused, naming the key; the listing holds every key still valid.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn signing_keys_rotate_and_a_revoked_keys_permits_are_refused() {
    let mut s = start(1).await;
    let first = s.submit(&beam_request(5.0)).await;
    let done = s.wait(&first, Duration::from_secs(60)).await;
    let p1 = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, k, _) = s.get("/v1/permit-signing-key").await;
    let k1 = k["key_id"].as_str().unwrap().to_string();
    s.stop().await;

    let store = pontoon::store::open(&s.database_url).await.unwrap();
    let (old, new) = pontoon::jobs::node::rotate_signing_key(
        store.as_ref(),
        &s.dir.path().join("pontoon.signing-key"),
        "test",
    )
    .await
    .unwrap();
    assert_eq!(old, k1);
    s.restart(1).await;
    let (_, k, _) = s.get("/v1/permit-signing-key").await;
    assert_eq!(k["key_id"], new.as_str(), "the new key signs: {k}");
    let listed = |k: &Value| -> Vec<(String, bool)> {
        k["keys"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| {
                (
                    k["key_id"].as_str().unwrap().to_string(),
                    k["retired_at"].is_null(),
                )
            })
            .collect()
    };
    assert_eq!(listed(&k), [(new.clone(), true), (k1.clone(), false)]);
    let (_, v, _) = s.get(&format!("/v1/permits/{p1}")).await;
    assert_eq!(
        v["signature"]["valid"], true,
        "the retired key still verifies: {v}"
    );
    let second = s.submit(&beam_request(5.5)).await;
    let done = s.wait(&second, Duration::from_secs(60)).await;
    let p2 = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, v, _) = s.get(&format!("/v1/permits/{p2}")).await;
    assert_eq!(v["signature"]["key_id"], new.as_str());
    // A node handed the retired key file refuses to start.
    let retired_file = s.dir.path().join(format!(
        "pontoon.signing-key.{}.retired",
        k1.replace(':', "-")
    ));
    let mut config = test_config_at(&s.database_url, s.dir.path(), 1);
    config.signing_key_file = Some(retired_file);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let refused = pontoon::api::start(config, listener).await.err().unwrap();
    assert!(refused.to_string().contains("retired"), "{refused}");
    // Revoke the old key: its permit is refused, naming it; the listing drops it.
    let now = pontoon::store::timestamp(chrono::Utc::now());
    assert!(store.revoke_signing_key(&k1, &now, "test").await.unwrap());
    let (_, v, _) = s.get(&format!("/v1/permits/{p1}")).await;
    assert_eq!(v["signature"]["valid"], false, "{v}");
    let problem = v["signature"]["problem"].as_str().unwrap();
    assert!(
        problem.contains(&k1) && problem.contains("revoked"),
        "{problem}"
    );
    let (_, v, _) = s.get(&format!("/v1/permits/{p2}")).await;
    assert_eq!(v["signature"]["valid"], true);
    let (_, k, _) = s.get("/v1/permit-signing-key").await;
    assert_eq!(listed(&k), [(new.clone(), true)]);
    store.close().await;
    s.stop().await;
}

/// The per-key rate limit: on PostgreSQL every node draws from one bucket (0.5/s, burst 3:
/// three requests over two nodes, then a 429 on either); on SQLite each process keeps its own.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_rate_limit_is_shared_by_every_node_on_postgres() {
    let limited = |c: &mut pontoon::config::Config| {
        c.rate_limit_per_s = 0.5;
        c.rate_limit_burst = 3.0;
    };
    let mut a = start_with(1, limited).await;
    let b = another_node(&a, 1, limited).await;
    let b_url = format!("http://{}/v1/bridges", b.addr);
    let mut codes = Vec::new();
    for i in 0..4 {
        let url = if i % 2 == 0 {
            a.url("/v1/bridges")
        } else {
            b_url.clone()
        };
        codes.push(a.client.get(url).send().await.unwrap().status().as_u16());
    }
    if on_postgres() {
        assert_eq!(codes, [200, 200, 200, 429], "one bucket for both nodes");
    } else {
        assert_eq!(codes, [200, 200, 200, 200], "a bucket per process");
    }
    b.stop().await.unwrap();
    a.stop().await;
}

/// The default card of the hinged bridge in four currents (0, 0.5, 1.0, 1.5 m/s) was refused
/// at submission (over the per-study work limit); it is admitted now. What one key may hold
/// queued is bounded instead: past its share a key's next submission is a 429 with
/// Retry-After, while another key is served; a submission larger than the whole share is a 422
/// before anything is queued.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_card_in_four_currents_is_admitted_and_one_key_holds_its_share() {
    let card = json!({"bridge": "ribbon-84-hinged-steel", "currents_ms": [0, 0.5, 1.0, 1.5]});
    // An API-only node: nothing starts solving.
    let mut s = start_with(0, |_| {}).await;
    let (st, v, _) = s.post("/v1/capacity-studies", &card).await;
    assert_eq!(st, 202, "{v}");
    assert_eq!(
        v["line_count"],
        32 * 3 * 4,
        "32 classes × 3 conditions × 4 currents"
    );
    let expected = v["cases_expected"].as_i64().unwrap();
    assert!(expected > 0);
    println!("the card in four currents: {expected} crossings expected");
    s.stop().await;

    // A share of one card and a bit: the second card of the same key waits, another key's
    // small assessment is served, and a share smaller than one card refuses it outright.
    let share = (expected + 100) as u64;
    let mut s = start_with(0, |c| c.max_key_crossings = share).await;
    let (st, _, _) = s.post("/v1/capacity-studies", &card).await;
    assert_eq!(st, 202);
    let (st, v, h) = s.post("/v1/capacity-studies", &card).await;
    assert_problem(st, 429, &v, &h, "queue");
    assert!(h.get("retry-after").is_some(), "{h:?}");
    assert!(
        v["detail"]
            .as_str()
            .unwrap()
            .contains("PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY")
    );
    let planner = client_with(&new_key(&s, "planner").await);
    let r = planner
        .post(s.url("/v1/assessments"))
        .json(&beam_request(5.0))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 202, "another key has its own share");
    s.stop().await;
    let mut s = start_with(0, |c| c.max_key_crossings = share / 2).await;
    let (st, v, h) = s.post("/v1/capacity-studies", &card).await;
    assert_problem(st, 422, &v, &h, "vehicle_classes");
    let db = s.db().await;
    let n: i64 = db
        .scalar(pontoon::store::db::q("SELECT COUNT(*) FROM studies"))
        .await;
    assert_eq!(n, 0, "nothing queued for a refused study");
    s.stop().await;
}
