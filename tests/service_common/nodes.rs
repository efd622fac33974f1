//! The built `pontoon` binary as child processes — service nodes on one database: spawn
//! (`serve`, `serve --workers 0`, `worker`), wait for health, SIGKILL, SIGTERM.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use super::split;

pub const BIN: &str = env!("CARGO_BIN_EXE_pontoon");

/// A free TCP port on 127.0.0.1.
pub fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// One node process.
pub struct Node {
    pub child: Child,
    /// `http://127.0.0.1:port` of an API node (`None` for a worker node).
    pub base: Option<String>,
    pub log: PathBuf,
}

/// The settings tests use: short leases and upkeep, so a lost node's work moves in seconds.
pub const FAST: [&str; 4] = ["--lease", "3s", "--upkeep-interval", "500ms"];

impl Node {
    /// Spawn `pontoon <args…>` against `database_url`, logging to `log`. For `serve`, an
    /// `--addr` on a free port is added and [`Node::base`] set.
    pub fn spawn(database_url: &str, args: &[&str], env: &[(&str, &str)], log: &Path) -> Node {
        Node::spawn_in(None, "127.0.0.1", database_url, args, env, log)
    }

    /// [`Node::spawn`] inside network namespace `netns` (`ip netns exec`), an API node
    /// listening on `host`.
    pub fn spawn_in(
        netns: Option<&str>,
        host: &str,
        database_url: &str,
        args: &[&str],
        env: &[(&str, &str)],
        log: &Path,
    ) -> Node {
        let out = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .unwrap();
        let mut cmd = match netns {
            Some(ns) => {
                let mut c = Command::new("ip");
                c.args(["netns", "exec", ns, BIN]);
                c
            }
            None => Command::new(BIN),
        };
        cmd.args(args);
        let base = (args.first() == Some(&"serve")).then(|| {
            let port = free_port();
            cmd.args(["--addr", &format!("{host}:{port}")]);
            format!("http://{host}:{port}")
        });
        cmd.env("PONTOON_DATABASE_URL", database_url)
            .env("PONTOON_LOG_FORMAT", "json")
            .envs(env.iter().copied())
            .stdout(Stdio::from(out.try_clone().unwrap()))
            .stderr(Stdio::from(out));
        Node {
            child: cmd.spawn().unwrap(),
            base,
            log: log.to_path_buf(),
        }
    }

    /// Wait until `/v1/ready` answers 200 (an API node), within `timeout`.
    pub async fn ready(&mut self, timeout: Duration) {
        let base = self.base.clone().expect("an API node");
        let t0 = Instant::now();
        loop {
            if let Ok(r) = reqwest::get(format!("{base}/v1/ready")).await
                && r.status() == 200
            {
                return;
            }
            if let Some(st) = self.child.try_wait().unwrap() {
                panic!(
                    "node exited ({st}) before it was ready:\n{}",
                    std::fs::read_to_string(&self.log).unwrap_or_default()
                );
            }
            assert!(t0.elapsed() < timeout, "node not ready after {timeout:?}");
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }

    pub fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base.as_deref().expect("an API node"))
    }

    /// SIGKILL, and reap.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM, and wait for the exit.
    pub fn sigterm(&mut self) -> std::process::ExitStatus {
        let st = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(st.success());
        let t0 = Instant::now();
        loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                return s;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(60),
                "no exit after SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Node {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.kill();
        }
    }
}

/// An approver key made with `pontoon keys create` on `database_url` (which migrates it).
pub fn create_key(database_url: &str) -> String {
    let out = Command::new(BIN)
        .args([
            "keys",
            "create",
            "--role",
            "approver",
            "--name",
            "node test",
        ])
        .env("PONTOON_DATABASE_URL", database_url)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

/// A node's JSON log lines.
pub fn log_events(log: &Path) -> Vec<Value> {
    std::fs::read_to_string(log)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| serde_json::from_str::<Value>(l).ok())
        .collect()
}

/// The ids of the spans named `span` in which a node logged `message`.
pub fn logged(log: &Path, message: &str, span: &str) -> Vec<String> {
    log_events(log)
        .into_iter()
        .filter(|v| v["message"] == message && v["span"]["name"] == span)
        .filter_map(|v| v["span"]["id"].as_str().map(str::to_string))
        .collect()
}

/// The units a worker node holds, from `GET /v1/nodes`: (kind, id, line index).
pub async fn holding(
    c: &reqwest::Client,
    api: &Node,
    pid: u32,
) -> Vec<(String, String, Option<i64>)> {
    let (st, v, _) = split(c.get(api.url("/v1/nodes")).send().await.unwrap()).await;
    assert_eq!(st, 200, "{v}");
    v["items"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|n| n["pid"].as_u64() == Some(u64::from(pid)))
        .flat_map(|n| n["holding"].as_array().cloned().unwrap_or_default())
        .map(|h| {
            (
                h["kind"].as_str().unwrap().to_string(),
                h["id"].as_str().unwrap().to_string(),
                h["line_index"].as_i64(),
            )
        })
        .collect()
}

/// Poll a study until it is finished.
pub async fn wait_study(c: &reqwest::Client, api: &Node, id: &str, timeout: Duration) -> Value {
    let t0 = Instant::now();
    loop {
        let (_, v, _) = split(
            c.get(api.url(&format!("/v1/capacity-studies/{id}")))
                .send()
                .await
                .unwrap(),
        )
        .await;
        if ["succeeded", "failed", "cancelled"].contains(&v["status"].as_str().unwrap_or("")) {
            return v;
        }
        assert!(t0.elapsed() < timeout, "study {id} unfinished: {v}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The study both node tests run: four lines (class × normal to 10 km/h on the hinged
/// bridge), seconds of work each.
pub fn four_lines() -> Value {
    json!({"bridge": "ribbon-84-hinged-steel",
           "vehicle_classes": ["MLC30T", "MLC50T", "MLC70T", "MLC40W"],
           "conditions": ["normal"], "max_speed_kmh": 10})
}

/// Whether `GET /v1/nodes` lists a node of process `pid`.
pub async fn nodes_with_pid(c: &reqwest::Client, api: &Node, pid: u32) -> bool {
    let (_, v, _) = split(c.get(api.url("/v1/nodes")).send().await.unwrap()).await;
    v["items"]
        .as_array()
        .unwrap()
        .iter()
        .any(|n| n["pid"].as_u64() == Some(u64::from(pid)))
}

/// Submit study `body` to API node `api`; its id.
pub async fn submit_study(c: &reqwest::Client, api: &Node, body: &Value) -> String {
    let (st, v, _) = split(
        c.post(api.url("/v1/capacity-studies"))
            .json(body)
            .send()
            .await
            .unwrap(),
    )
    .await;
    assert_eq!(st, 202, "{v}");
    v["id"].as_str().unwrap().to_string()
}
