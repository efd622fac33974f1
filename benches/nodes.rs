//! The default card of `ribbon-84-hinged-steel` through the service on real node processes
//! (the release binary) on one PostgreSQL database, in node layouts with the same total
//! worker loops: `1x2` (one `pontoon serve --workers 2`) and `2x1` (a `serve --workers 1` and
//! a `worker --workers 1`), each on a fresh database (a fresh outcome cache). Prints each
//! layout's wall time from submission to success, its crossings solved and reused, and when
//! its progress passed each tenth, so the coordination overhead of two nodes is the ratio of
//! the two walls. `NODES_LAYOUTS` (default `1x2,2x1`) picks layouts (`NxW`: N nodes of W
//! workers), `NODES_CURRENTS` (e.g. `0,0.5,1,1.5`) the study's currents (default still
//! water), `NODES_CLASSES` restricts the classes for a quick look.
//!
//! `cargo bench --bench nodes` (minutes: each layout solves the whole card).

#[path = "../tests/service_common/mod.rs"]
mod service_common;

use std::time::{Duration, Instant};

use serde_json::{Value, json};
use service_common::nodes::{Node, create_key};
use service_common::{client_with, split};

fn main() {
    let layouts = std::env::var("NODES_LAYOUTS").unwrap_or_else(|_| "1x2,2x1".into());
    let mut body = json!({"bridge": "ribbon-84-hinged-steel"});
    if let Ok(c) = std::env::var("NODES_CURRENTS") {
        let currents: Vec<f64> = c.split(',').map(|x| x.trim().parse().unwrap()).collect();
        body["currents_ms"] = json!(currents);
    }
    if let Ok(c) = std::env::var("NODES_CLASSES") {
        body["vehicle_classes"] = json!(c.split(',').collect::<Vec<_>>());
    }
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .unwrap();
    for layout in layouts.split(',') {
        let (n, w) = layout.split_once('x').expect("NxW");
        let (n, w): (usize, usize) = (n.parse().unwrap(), w.parse().unwrap());
        rt.block_on(run(n, w, &body));
    }
}

async fn run(nodes: usize, workers: usize, body: &Value) {
    let url = service_common::pg::fresh_database()
        .await
        .expect("PostgreSQL binaries");
    let dir = tempfile::tempdir().unwrap();
    let key = create_key(&url);
    let w = workers.to_string();
    let mut procs: Vec<Node> = (0..nodes)
        .map(|i| {
            let args: Vec<&str> = if i == 0 {
                vec!["serve", "--workers", &w, "--rate-limit-per-s", "0"]
            } else {
                vec!["worker", "--workers", &w]
            };
            Node::spawn(
                &url,
                &args,
                &[(
                    "PONTOON_SIGNING_KEY_FILE",
                    dir.path()
                        .join(format!("n{i}.signing-key"))
                        .to_str()
                        .unwrap(),
                )],
                &dir.path().join(format!("n{i}.log")),
            )
        })
        .collect();
    procs[0].ready(Duration::from_secs(60)).await;
    let c = client_with(&key);
    let t0 = Instant::now();
    let (st, v, _) = split(
        c.post(procs[0].url("/v1/capacity-studies"))
            .json(body)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 202, "{v}");
    let admitted_s = t0.elapsed().as_secs_f64();
    let id = v["id"].as_str().unwrap().to_string();
    println!(
        "nodes {nodes}x{workers}: admitted in {admitted_s:.2} s: {} lines, {} crossings expected",
        v["line_count"], v["cases_expected"]
    );
    let mut tenth = 1;
    let done = loop {
        let (_, v, _) = split(
            c.get(procs[0].url(&format!("/v1/capacity-studies/{id}")))
                .send()
                .await
                .unwrap(),
        )
        .await;
        let p = v["progress"].as_f64().unwrap_or(0.0);
        while tenth < 10 && p >= tenth as f64 / 10.0 {
            println!(
                "nodes {nodes}x{workers}: progress {:>3}% at {:.0} s",
                tenth * 10,
                t0.elapsed().as_secs_f64()
            );
            tenth += 1;
        }
        if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap_or("")) {
            break v;
        }
        tokio::time::sleep(Duration::from_millis(500)).await;
    };
    let wall = t0.elapsed().as_secs_f64();
    assert_eq!(done["status"], "succeeded", "{done}");
    println!(
        "nodes {nodes}x{workers}: succeeded in {wall:.1} s (the study's own wall_s {}), {} crossings solved, {} reused",
        done["result"]["wall_s"], done["cases_solved"], done["cases_reused"]
    );
    for p in &mut procs {
        p.sigterm();
    }
    // Each line's time on its worker, from the nodes' logs (claimed → done).
    let mut lines: Vec<(f64, i64)> = Vec::new();
    for p in &procs {
        let mut claimed = std::collections::HashMap::new();
        for e in service_common::nodes::log_events(&p.log) {
            let (Some(t), Some(line)) = (e["timestamp"].as_str(), e["span"]["line"].as_i64())
            else {
                continue;
            };
            let t = chrono::DateTime::parse_from_rfc3339(t).unwrap();
            match e["message"].as_str() {
                Some("line claimed") => {
                    claimed.insert(line, t);
                }
                Some("study line done") => {
                    if let Some(t0) = claimed.get(&line) {
                        lines.push(((t - *t0).num_milliseconds() as f64 / 1e3, line));
                    }
                }
                _ => {}
            }
        }
    }
    lines.sort_by(|a, b| b.0.total_cmp(&a.0));
    let total: f64 = lines.iter().map(|l| l.0).sum();
    println!(
        "nodes {nodes}x{workers}: {} lines, Σ line time {total:.1} s, longest {:?}",
        lines.len(),
        &lines[..lines.len().min(3)]
    );
}
