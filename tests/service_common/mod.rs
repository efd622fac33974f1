//! Shared helpers for the service integration tests: a real server on 127.0.0.1:0 with a
//! fresh SQLite file, and a small HTTP client that authenticates with an approver key made
//! through the library before the first start (so the server creates no key of its own).
#![allow(dead_code)]

pub mod nodes;

use std::path::PathBuf;
use std::time::{Duration, Instant};

use pontoon::api::Running;
use pontoon::config::Config;
use serde_json::{Value, json};

pub struct TestServer {
    pub running: Option<Running>,
    pub base: String,
    pub db_path: PathBuf,
    pub dir: tempfile::TempDir,
    /// Sends `Authorization: Bearer <approver key>` on every request.
    pub client: reqwest::Client,
    /// The approver key `client` sends.
    pub key: String,
}

pub fn test_config(db: &std::path::Path, workers: usize) -> Config {
    Config {
        workers,
        lease: Duration::from_secs(3),
        heartbeat: Duration::from_millis(500),
        upkeep_interval: Duration::from_secs(1),
        idle_poll: Duration::from_millis(100),
        // Tests poll fast; the limiter has its own tests.
        rate_limit_per_s: 10_000.0,
        rate_limit_burst: 10_000.0,
        ..Config::for_database_file(db)
    }
}

pub async fn start(workers: usize) -> TestServer {
    let dir = tempfile::tempdir().expect("tempdir");
    let db_path = dir.path().join("pontoon.db");
    let key = create_key(&db_path, "approver", "test approver").await;
    let mut s = TestServer {
        running: None,
        base: String::new(),
        db_path,
        dir,
        client: client_with(&key),
        key,
    };
    s.restart(workers).await;
    s
}

/// A server whose configuration `tweak` adjusts (limits, hooks); not kept across restarts.
pub async fn start_with(workers: usize, tweak: impl FnOnce(&mut Config)) -> TestServer {
    let dir = tempfile::tempdir().expect("tempdir");
    let db_path = dir.path().join("pontoon.db");
    let key = create_key(&db_path, "approver", "test approver").await;
    let mut config = test_config(&db_path, workers);
    tweak(&mut config);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let running = pontoon::api::start(config, listener)
        .await
        .expect("server starts");
    TestServer {
        base: format!("http://{}", running.addr),
        running: Some(running),
        db_path,
        dir,
        client: client_with(&key),
        key,
    }
}

/// Create an API key in the database file through the library; returns the token.
pub async fn create_key(db: &std::path::Path, role: &str, name: &str) -> String {
    let store = pontoon::store::SqliteStore::open(&format!("sqlite://{}", db.display()))
        .await
        .expect("store opens");
    let role = pontoon::auth::Role::parse(role).expect("a role");
    let (_, token) = pontoon::api::auth::create_key(&store, name, role, "test")
        .await
        .expect("key created");
    store.close().await;
    token
}

/// A client that sends `key` as its bearer token.
pub fn client_with(key: &str) -> reqwest::Client {
    let mut h = reqwest::header::HeaderMap::new();
    h.insert(
        reqwest::header::AUTHORIZATION,
        format!("Bearer {key}").parse().unwrap(),
    );
    reqwest::Client::builder()
        .default_headers(h)
        .build()
        .unwrap()
}

impl TestServer {
    /// (Re)start on the same database file, on a new free port.
    pub async fn restart(&mut self, workers: usize) {
        assert!(self.running.is_none(), "stop first");
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        let running = pontoon::api::start(test_config(&self.db_path, workers), listener)
            .await
            .expect("server starts");
        self.base = format!("http://{}", running.addr);
        self.running = Some(running);
    }

    pub async fn stop(&mut self) {
        if let Some(r) = self.running.take() {
            r.stop().await.expect("clean stop");
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{}", self.base, path)
    }

    pub async fn get(&self, path: &str) -> (u16, Value, reqwest::header::HeaderMap) {
        let r = self.client.get(self.url(path)).send().await.unwrap();
        split(r).await
    }

    pub async fn post(&self, path: &str, body: &Value) -> (u16, Value, reqwest::header::HeaderMap) {
        let r = self
            .client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .unwrap();
        split(r).await
    }

    /// Submit and return the new id.
    pub async fn submit(&self, body: &Value) -> String {
        let (status, v, _) = self.post("/v1/assessments", body).await;
        assert_eq!(status, 202, "submission accepted: {v}");
        v["id"].as_str().unwrap().to_string()
    }

    /// Poll until the job is finished; return its view.
    pub async fn wait(&self, id: &str, timeout: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let (status, v, _) = self.get(&format!("/v1/assessments/{id}")).await;
            assert_eq!(status, 200, "{v}");
            if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap()) {
                return v;
            }
            assert!(
                t0.elapsed() < timeout,
                "job {id} not finished after {timeout:?}: {v}"
            );
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    /// A direct connection to the database file (to inspect or to simulate crashes).
    pub async fn db(&self) -> sqlx::SqlitePool {
        sqlx::sqlite::SqlitePoolOptions::new()
            .max_connections(1)
            .connect_with(
                sqlx::sqlite::SqliteConnectOptions::new()
                    .filename(&self.db_path)
                    .busy_timeout(Duration::from_secs(10)),
            )
            .await
            .unwrap()
    }
}

pub async fn split(r: reqwest::Response) -> (u16, Value, reqwest::header::HeaderMap) {
    let status = r.status().as_u16();
    let headers = r.headers().clone();
    let text = r.text().await.unwrap();
    let v = serde_json::from_str(&text).unwrap_or(Value::String(text));
    (status, v, headers)
}

/// A cheap crossing: a 20 m plain steel beam on water, one vehicle, the default mesh and the
/// coarsest time step a permit accepts.
pub fn beam_request(mass_t: f64) -> Value {
    json!({
        "bridge": {"length_m": 20, "width_m": 4, "depth_m": 1,
                   "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02},
                   "material": "steel"},
        "vehicles": [{"model": "force", "mass_t": mass_t}],
        "speed_kmh": 20,
        "analysis": {"element_length_m": 0.5, "time_step_s": 0.01},
        "verify_envelope": false
    })
}

/// Assert a problem+json body that names at least `field`.
pub fn assert_problem(
    status: u16,
    expected: u16,
    v: &Value,
    headers: &reqwest::header::HeaderMap,
    field: &str,
) {
    assert_eq!(status, expected, "status for {v}");
    let ct = headers
        .get("content-type")
        .and_then(|c| c.to_str().ok())
        .unwrap_or("");
    assert_eq!(ct, "application/problem+json", "content type for {v}");
    assert_eq!(v["status"].as_u64(), Some(u64::from(expected)), "{v}");
    assert!(
        v["type"]
            .as_str()
            .is_some_and(|t| t.starts_with("urn:pontoon:problem:")),
        "{v}"
    );
    assert!(v["title"].as_str().is_some_and(|t| !t.is_empty()), "{v}");
    assert!(v["detail"].as_str().is_some_and(|t| !t.is_empty()), "{v}");
    let errors = v["errors"]
        .as_array()
        .unwrap_or_else(|| panic!("errors in {v}"));
    assert!(!errors.is_empty(), "{v}");
    for e in errors {
        assert!(
            e["field"].as_str().is_some_and(|f| !f.is_empty()),
            "field named in {v}"
        );
        assert!(
            e["message"].as_str().is_some_and(|f| !f.is_empty()),
            "message in {v}"
        );
    }
    assert!(
        errors.iter().any(|e| e["field"] == field),
        "expected field {field:?} in {v}"
    );
}

/// A crossing that takes seconds (12 speeds × 2 eccentricities × 2 column lengths = 48
/// bounding cases on the 84 m hinged bridge), so a test can stop or cancel it mid-run.
pub fn slow_request() -> Value {
    json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30}], "speed_kmh": 30,
           "eccentricity_m": 0.5, "convoy": {"count": 2, "spacing_m": 30.5}})
}

/// Write one raw HTTP/1.x request on `stream` and read the answer to the end (the server
/// closes: send `Connection: close` or HTTP/1.0); (status code, whole response text).
pub async fn raw_exchange(mut stream: tokio::net::TcpStream, request: &str) -> (u16, String) {
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut out = Vec::new();
    tokio::time::timeout(Duration::from_secs(10), stream.read_to_end(&mut out))
        .await
        .expect("an answer within 10 s")
        .unwrap();
    let text = String::from_utf8_lossy(&out).to_string();
    let code = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    (code, text)
}
