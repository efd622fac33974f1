//! The built `pontoon` binary as child processes — service nodes on one database: spawn
//! (`serve`, `serve --workers 0`, `worker`), wait for health, SIGKILL, SIGTERM.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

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
        let out = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .unwrap();
        let mut cmd = Command::new(BIN);
        cmd.args(args);
        let base = (args.first() == Some(&"serve")).then(|| {
            let port = free_port();
            cmd.args(["--addr", &format!("127.0.0.1:{port}")]);
            format!("http://127.0.0.1:{port}")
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
