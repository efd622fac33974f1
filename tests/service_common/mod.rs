//! Shared helpers for the service integration tests: a real server on 127.0.0.1:0 with a
//! fresh database, and a small HTTP client that authenticates with an approver key made
//! through the library before the first start (so the server creates no key of its own).
//!
//! The database is a fresh SQLite file, or with `PONTOON_TEST_DATABASE=postgres` a fresh
//! database of a real PostgreSQL server this test binary starts (`store_common/pg.rs`): the
//! same suite runs against both backends. [`TestServer::db`] gives the tests that inspect or
//! edit rows a connection to either, through the store's own query layer.
#![allow(dead_code)]

pub mod netns;
pub mod nodes;
#[path = "../store_common/pg.rs"]
pub mod pg;
pub mod receiver;

use std::ffi::OsStr;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use pontoon::api::Running;
use pontoon::config::Config;
use pontoon::store::db::{Backend, Exec, FromRows, Q, q, qf};
use serde_json::{Value, json};

pub struct TestServer {
    pub running: Option<Running>,
    pub base: String,
    /// The database's URL (`sqlite://…` or `postgres://…`).
    pub database_url: String,
    /// The SQLite file (on PostgreSQL: a path nothing uses).
    pub db_path: PathBuf,
    pub dir: tempfile::TempDir,
    /// Sends `Authorization: Bearer <approver key>` on every request.
    pub client: reqwest::Client,
    /// The approver key `client` sends.
    pub key: String,
}

/// Whether this run's service tests use PostgreSQL (`PONTOON_TEST_DATABASE=postgres`).
pub fn on_postgres() -> bool {
    std::env::var("PONTOON_TEST_DATABASE").is_ok_and(|v| v == "postgres")
}

/// A fresh database for a test whose files live in `dir`: `dir/pontoon.db`, or a new database
/// of the PostgreSQL server.
pub async fn fresh_database(dir: &std::path::Path) -> String {
    if on_postgres() {
        pg::fresh_database()
            .await
            .expect("PONTOON_TEST_DATABASE=postgres needs the PostgreSQL binaries")
    } else {
        format!("sqlite://{}", dir.join("pontoon.db").display())
    }
}

/// The tests' settings on database `url`, the signing key in `dir`.
pub fn test_config_at(url: &str, dir: &std::path::Path, workers: usize) -> Config {
    Config {
        workers,
        lease: Duration::from_secs(3),
        heartbeat: Duration::from_millis(500),
        upkeep_interval: Duration::from_secs(1),
        idle_poll: Duration::from_millis(100),
        // Tests poll fast; the limiter has its own tests.
        rate_limit_per_s: 10_000.0,
        rate_limit_burst: 10_000.0,
        database_url: url.to_string(),
        signing_key_file: Some(dir.join("pontoon.signing-key")),
        ..Config::default()
    }
}

async fn fresh(dir: tempfile::TempDir) -> TestServer {
    let database_url = fresh_database(dir.path()).await;
    let key = create_key(&database_url, "approver", "test approver").await;
    TestServer {
        running: None,
        base: String::new(),
        db_path: dir.path().join("pontoon.db"),
        database_url,
        dir,
        client: client_with(&key),
        key,
    }
}

pub async fn start(workers: usize) -> TestServer {
    let mut s = fresh(tempfile::tempdir().expect("tempdir")).await;
    s.restart(workers).await;
    s
}

/// A server whose configuration `tweak` adjusts (limits, hooks); not kept across restarts.
pub async fn start_with(workers: usize, tweak: impl FnOnce(&mut Config)) -> TestServer {
    let mut s = fresh(tempfile::tempdir().expect("tempdir")).await;
    let mut config = test_config_at(&s.database_url, s.dir.path(), workers);
    tweak(&mut config);
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let running = pontoon::api::start(config, listener)
        .await
        .expect("server starts");
    s.base = format!("http://{}", running.addr);
    s.running = Some(running);
    s
}

/// Create an API key in database `url` through the library; returns the token.
pub async fn create_key(url: &str, role: &str, name: &str) -> String {
    let store = pontoon::store::open(url).await.expect("store opens");
    let role = pontoon::auth::Role::parse(role).expect("a role");
    let (_, token) = pontoon::api::auth::create_key(store.as_ref(), name, role, "test")
        .await
        .expect("key created");
    store.close().await;
    token
}

/// A connection to a test's database, either backend, through the store's query layer
/// (`pontoon::store::db::q` with `$N` placeholders).
pub enum TestDb {
    Sqlite(pontoon::store::SqliteStore),
    Postgres(pontoon::store::PgStore),
}

impl TestDb {
    pub async fn open(url: &str) -> TestDb {
        if pontoon::store::is_postgres(url) {
            TestDb::Postgres(pontoon::store::PgStore::open(url).await.unwrap())
        } else {
            TestDb::Sqlite(pontoon::store::SqliteStore::open(url).await.unwrap())
        }
    }
    pub fn is_sqlite(&self) -> bool {
        matches!(self, TestDb::Sqlite(_))
    }
    pub async fn execute(&self, q: Q<'_>) -> u64 {
        match self {
            TestDb::Sqlite(s) => s.backend().w().execute(q).await,
            TestDb::Postgres(s) => s.backend().w().execute(q).await,
        }
        .unwrap()
    }
    pub async fn all<T: FromRows>(&self, q: Q<'_>) -> Vec<T> {
        match self {
            TestDb::Sqlite(s) => s.backend().w().all(q).await,
            TestDb::Postgres(s) => s.backend().w().all(q).await,
        }
        .unwrap()
    }
    pub async fn one<T: FromRows>(&self, q: Q<'_>) -> T {
        match self {
            TestDb::Sqlite(s) => s.backend().w().one(q).await,
            TestDb::Postgres(s) => s.backend().w().one(q).await,
        }
        .unwrap()
    }
    pub async fn scalar<T: Send>(&self, q: Q<'_>) -> T
    where
        (T,): FromRows,
    {
        self.one::<(T,)>(q).await.0
    }
    /// A table's column names.
    pub async fn columns(&self, table: &str) -> Vec<String> {
        let sql = if self.is_sqlite() {
            format!("SELECT name FROM pragma_table_info('{table}')")
        } else {
            format!(
                "SELECT column_name::TEXT FROM information_schema.columns \
                 WHERE table_name = '{table}' ORDER BY ordinal_position"
            )
        };
        self.all::<(String,)>(qf(sql))
            .await
            .into_iter()
            .map(|c| c.0)
            .collect()
    }
    /// SQLite's `PRAGMA integrity_check` ("ok"); PostgreSQL keeps its own (always "ok" here).
    pub async fn integrity(&self) -> String {
        if self.is_sqlite() {
            self.scalar(q("PRAGMA integrity_check")).await
        } else {
            "ok".into()
        }
    }
    pub async fn close(&self) {
        match self {
            TestDb::Sqlite(s) => s.close().await,
            TestDb::Postgres(s) => s.close().await,
        }
    }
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
        let config = test_config_at(&self.database_url, self.dir.path(), workers);
        let running = pontoon::api::start(config, listener)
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

    /// The body of `GET path` as text (a page, a report).
    pub async fn text(&self, path: &str) -> String {
        let r = self.client.get(self.url(path)).send().await.unwrap();
        r.text().await.unwrap()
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

    /// Poll until the capacity study is finished; return its view.
    pub async fn wait_study(&self, id: &str, timeout: Duration) -> Value {
        let t0 = Instant::now();
        loop {
            let (status, v, _) = self.get(&format!("/v1/capacity-studies/{id}")).await;
            assert_eq!(status, 200, "{v}");
            if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap()) {
                return v;
            }
            assert!(t0.elapsed() < timeout, "study {id} not finished: {v}");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
    }

    /// A direct connection to the database (to inspect or to simulate crashes).
    pub async fn db(&self) -> TestDb {
        TestDb::open(&self.database_url).await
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

/// Run the `pontoon` binary with `args` and `stdin` on its standard input: (exit success,
/// standard output followed by standard error).
pub fn run_pontoon(args: &[impl AsRef<OsStr>], stdin: &str) -> (bool, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pontoon"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}
