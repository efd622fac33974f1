//! Read load on the job service while both workers are busy, authentication on, on SQLite and
//! on PostgreSQL.
//!
//! For each backend (`LOAD_DATABASE`: `sqlite`, `postgres` or `both`, the default) it starts
//! the service in this process (2 workers, a fresh database — on PostgreSQL one of a server
//! this bench starts, `tests/store_common/pg.rs` — and an approver key made through the
//! library), queues long assessments so both workers solve throughout, then runs 64 concurrent
//! HTTP/1.1 clients on loopback, each sending `GET /v1/assessments/{id}` with its bearer token
//! as fast as answers come, for `LOAD_SECONDS` (default 10, at most 60). Prints reads per
//! second and the latency percentiles. The rate limiter stays in the path but with a limit no
//! client reaches (on PostgreSQL it is the bucket every node shares: one write per request);
//! the clients, the server, the solvers and PostgreSQL share the machine, so the figures are
//! floors for a dedicated host.
//!
//! `cargo bench --bench load` (or `LOAD_SECONDS=5 LOAD_DATABASE=postgres cargo bench --bench load`;
//! `LOAD_RATE_LIMIT=0` runs without the rate limiter).

#[path = "../tests/store_common/pg.rs"]
mod pg;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde_json::json;

const CLIENTS: usize = 64;

fn main() {
    let seconds: u64 = std::env::var("LOAD_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10)
        .clamp(1, 60);
    let which = std::env::var("LOAD_DATABASE").unwrap_or_else(|_| "both".into());
    for backend in ["sqlite", "postgres"] {
        if which == backend || which == "both" {
            run(backend, seconds);
        }
    }
}

fn run(backend: &str, seconds: u64) {
    let dir = tempfile::tempdir().expect("tempdir");
    let server_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let (running, token) = server_rt.block_on(async {
        let url = if backend == "postgres" {
            pg::fresh_database().await.expect("PostgreSQL binaries")
        } else {
            format!("sqlite://{}", dir.path().join("load.db").display())
        };
        let store = pontoon::store::open(&url).await.unwrap();
        let (_, token) = pontoon::api::auth::create_key(
            store.as_ref(),
            "load",
            pontoon::auth::Role::Approver,
            "bench",
        )
        .await
        .unwrap();
        store.close().await;
        // `LOAD_RATE_LIMIT=0` takes the limiter out of the path (no shared bucket write).
        let rate: f64 = std::env::var("LOAD_RATE_LIMIT")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(1e9);
        let config = pontoon::config::Config {
            workers: 2,
            rate_limit_per_s: rate,
            rate_limit_burst: 1e9,
            database_url: url,
            signing_key_file: Some(dir.path().join("load.signing-key")),
            ..pontoon::config::Config::default()
        };
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
        (pontoon::api::start(config, listener).await.unwrap(), token)
    });
    let base = format!("http://{}", running.addr);

    let client_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let (reads, mut lat, errors, busy) = client_rt.block_on(async {
        let mut h = reqwest::header::HeaderMap::new();
        h.insert(
            reqwest::header::AUTHORIZATION,
            format!("Bearer {token}").parse().unwrap(),
        );
        let c = reqwest::Client::builder()
            .default_headers(h)
            .pool_max_idle_per_host(CLIENTS)
            .build()
            .unwrap();
        // Long jobs: 48 bounding cases each on the 84 m hinged bridge, four per worker.
        let mut ids = Vec::new();
        for i in 0..8 {
            let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 30 + i}],
                "speed_kmh": 30, "eccentricity_m": 0.5, "convoy": {"count": 2, "spacing_m": 30.5}});
            let r = c
                .post(format!("{base}/v1/assessments"))
                .json(&body)
                .send()
                .await
                .unwrap();
            assert_eq!(r.status(), 202);
            let v: serde_json::Value = r.json().await.unwrap();
            ids.push(v["id"].as_str().unwrap().to_string());
        }
        // Wait until both workers solve.
        let t0 = Instant::now();
        while running.stats().solving < 2 {
            assert!(t0.elapsed() < Duration::from_secs(30), "workers never busy");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let stop = Arc::new(AtomicBool::new(false));
        let ids = Arc::new(ids);
        let mut set = tokio::task::JoinSet::new();
        for n in 0..CLIENTS {
            let (c, stop, ids, base) = (c.clone(), stop.clone(), ids.clone(), base.clone());
            set.spawn(async move {
                let mut lat = Vec::with_capacity(4096);
                let mut errors = 0u64;
                let url = format!("{base}/v1/assessments/{}", ids[n % ids.len()]);
                while !stop.load(Ordering::Relaxed) {
                    let t = Instant::now();
                    match c.get(&url).send().await {
                        Ok(r) if r.status() == 200 => {
                            let _ = r.bytes().await;
                            lat.push(t.elapsed());
                        }
                        _ => errors += 1,
                    }
                }
                (lat, errors)
            });
        }
        let t0 = Instant::now();
        tokio::time::sleep(Duration::from_secs(seconds)).await;
        let busy = running.stats().solving;
        stop.store(true, Ordering::Relaxed);
        let elapsed = t0.elapsed();
        let mut all = Vec::new();
        let mut errors = 0;
        for (l, e) in set.join_all().await {
            all.extend(l);
            errors += e;
        }
        for id in ids.iter() {
            let _ = c
                .post(format!("{base}/v1/assessments/{id}/cancel"))
                .send()
                .await;
        }
        (all.len() as f64 / elapsed.as_secs_f64(), all, errors, busy)
    });
    lat.sort();
    let pct = |p: f64| {
        lat.get(((lat.len() as f64 * p) as usize).min(lat.len().saturating_sub(1)))
            .map_or(0.0, |d| d.as_secs_f64() * 1000.0)
    };
    println!(
        "load ({backend}): {CLIENTS} clients, {seconds} s, auth on, workers solving at the end: {busy}/2"
    );
    println!(
        "load ({backend}): {reads:.0} reads/s, latency p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms, {} errors, {} reads",
        pct(0.50),
        pct(0.99),
        pct(1.0),
        errors,
        lat.len()
    );
    server_rt.block_on(async { running.stop().await.unwrap() });
}
