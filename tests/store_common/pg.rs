//! A real PostgreSQL server for tests and benchmarks: `initdb` and `pg_ctl` from the Debian
//! binaries (`/usr/lib/postgresql/<version>/bin`, or `PONTOON_PG_BIN`) into a temporary
//! folder, listening on 127.0.0.1 at a free port (and a Unix socket in that folder), trust
//! authentication, `fsync` off (a test database need not survive a power cut). The binaries
//! refuse to run as root, so as root they run as the `postgres` user (`runuser`), in a folder
//! that user owns. One server per test binary ([`shared`]); each test takes a fresh database
//! of it ([`fresh_database`]). A watchdog process stops the server and removes its folder when
//! the test binary exits, however it exits.
//!
//! Without the binaries the PostgreSQL tests are skipped with a message on stderr — unless
//! `PONTOON_REQUIRE_PG` is set (CI sets it), when that is a failure.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// A running server.
pub struct Cluster {
    pub dir: PathBuf,
    pub port: u16,
    /// The address it listens on.
    pub host: String,
    bin: PathBuf,
    /// The command prefix it runs under (`runuser -u postgres --`, an `ip netns exec`).
    prefix: Vec<String>,
}

/// Where the PostgreSQL binaries are, if anywhere.
pub fn bin_dir() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("PONTOON_PG_BIN") {
        return Some(PathBuf::from(p));
    }
    let mut found: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path().join("bin")))
        .filter(|b| b.join("initdb").exists() && b.join("pg_ctl").exists())
        .collect();
    found.sort();
    found.pop()
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

fn uid_of(user: &str) -> Option<(u32, u32)> {
    let out = Command::new("id").args(["-u", user]).output().ok()?;
    let uid = String::from_utf8_lossy(&out.stdout).trim().parse().ok()?;
    let out = Command::new("id").args(["-g", user]).output().ok()?;
    let gid = String::from_utf8_lossy(&out.stdout).trim().parse().ok()?;
    Some((uid, gid))
}

/// What [`Cluster::start`] runs under and listens on.
pub struct Options {
    /// The address this process reaches the server at (default 127.0.0.1).
    pub host: String,
    /// `listen_addresses` (default: `host`).
    pub listen: Option<String>,
    /// Lines added to `pg_hba.conf` (default: none; trust on 127.0.0.1 and the socket).
    pub hba: Vec<String>,
    /// A command to run the server under (e.g. `ip netns exec ns`), before `runuser`.
    pub wrap: Vec<String>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            host: "127.0.0.1".into(),
            listen: None,
            hba: Vec::new(),
            wrap: Vec::new(),
        }
    }
}

impl Cluster {
    /// `initdb` and start a server; `None` (with a message) without binaries, unless
    /// `PONTOON_REQUIRE_PG` is set.
    pub fn start(opts: Options) -> Option<Cluster> {
        let Some(bin) = bin_dir() else {
            if std::env::var_os("PONTOON_REQUIRE_PG").is_some() {
                panic!(
                    "PONTOON_REQUIRE_PG is set but no PostgreSQL binaries were found (apt-get install postgresql, or set PONTOON_PG_BIN)"
                );
            }
            eprintln!(
                "SKIPPED: no PostgreSQL binaries (/usr/lib/postgresql/*/bin); the PostgreSQL tests did not run"
            );
            return None;
        };
        let dir = tempfile::Builder::new()
            .prefix("pontoon-pg-")
            .tempdir()
            .unwrap()
            .keep();
        let mut prefix = opts.wrap.clone();
        if is_root() {
            let (uid, gid) = uid_of("postgres").expect("a postgres user to run the server as");
            std::os::unix::fs::chown(&dir, Some(uid), Some(gid)).unwrap();
            prefix.extend(["runuser", "-u", "postgres", "--"].map(String::from));
        }
        let c = Cluster {
            port: free_port(),
            host: opts.host.clone(),
            dir,
            bin,
            prefix,
        };
        // First, so the folder goes whatever happens next.
        c.watchdog();
        c.run(
            "initdb",
            &[
                "-D",
                c.data().to_str().unwrap(),
                "-A",
                "trust",
                "-U",
                "postgres",
                "-E",
                "UTF8",
                "--no-sync",
            ],
        );
        if !opts.hba.is_empty() {
            let hba = c.data().join("pg_hba.conf");
            let mut text = std::fs::read_to_string(&hba).unwrap();
            for line in &opts.hba {
                text.push_str(line);
                text.push('\n');
            }
            std::fs::write(&hba, text).unwrap();
        }
        let settings = format!(
            "-p {} -c listen_addresses='{}' -k {} -c fsync=off -c synchronous_commit=off \
             -c full_page_writes=off -c max_connections=600 -c shared_buffers=64MB",
            c.port,
            opts.listen.as_deref().unwrap_or(&c.host),
            c.dir.display()
        );
        c.run(
            "pg_ctl",
            &[
                "-D",
                c.data().to_str().unwrap(),
                "-l",
                c.dir.join("server.log").to_str().unwrap(),
                "-w",
                "-t",
                "60",
                "-o",
                &settings,
                "start",
            ],
        );
        Some(c)
    }

    fn data(&self) -> PathBuf {
        self.dir.join("data")
    }

    fn command(&self, tool: &str) -> Command {
        let exe = self.bin.join(tool);
        let mut cmd = match self.prefix.split_first() {
            Some((first, rest)) => {
                let mut c = Command::new(first);
                c.args(rest).arg(&exe);
                c
            }
            None => Command::new(&exe),
        };
        cmd.current_dir(&self.dir);
        cmd
    }

    fn run(&self, tool: &str, args: &[&str]) {
        let out = self.command(tool).args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{tool} failed: {}{}\n{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
            std::fs::read_to_string(self.dir.join("server.log")).unwrap_or_default()
        );
    }

    /// Stop the server and remove its folder once this process is gone.
    fn watchdog(&self) {
        let pg_ctl = self.bin.join("pg_ctl");
        let prefix = self.prefix.join(" ");
        let script = format!(
            "while kill -0 {pid} 2>/dev/null; do sleep 0.5; done; \
             {prefix} {pg_ctl} -D {data} stop -m immediate >/dev/null 2>&1; rm -rf {dir}",
            pid = std::process::id(),
            pg_ctl = pg_ctl.display(),
            data = self.data().display(),
            dir = self.dir.display(),
        );
        // `setsid -f` forks the watchdog into its own session and returns at once.
        let st = Command::new("setsid")
            .args(["-f", "sh", "-c", &script])
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .expect("the watchdog starts");
        assert!(st.success(), "setsid: {st}");
    }

    /// Stop the server now (`immediate`: as a crash would).
    pub fn stop(&self) {
        self.run(
            "pg_ctl",
            &[
                "-D",
                self.data().to_str().unwrap(),
                "stop",
                "-m",
                "immediate",
            ],
        );
    }

    /// The URL of database `db`.
    pub fn url(&self, db: &str) -> String {
        self.url_at(&self.host, db)
    }

    /// The URL of database `db` at another of the server's addresses.
    pub fn url_at(&self, host: &str, db: &str) -> String {
        format!("postgres://postgres@{host}:{}/{db}", self.port)
    }

    /// A new empty database; its URL.
    pub async fn create_database(&self) -> String {
        use sqlx::Connection;
        let name = format!("t_{}", uuid::Uuid::new_v4().simple());
        let mut c = sqlx::PgConnection::connect(&self.url("postgres"))
            .await
            .expect("the test server answers");
        sqlx::raw_sql(sqlx::AssertSqlSafe(format!("CREATE DATABASE {name}")))
            .execute(&mut c)
            .await
            .unwrap();
        c.close().await.unwrap();
        self.url(&name)
    }
}

/// A server a test started itself stops when the test drops it (the shared one lives until the
/// binary exits, and its watchdog stops it).
impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = self
            .command("pg_ctl")
            .args([
                "-D",
                self.data().to_str().unwrap(),
                "stop",
                "-m",
                "immediate",
            ])
            .output();
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// This test binary's server, started on first use.
pub fn shared() -> Option<&'static Cluster> {
    static CLUSTER: OnceLock<Option<Cluster>> = OnceLock::new();
    CLUSTER
        .get_or_init(|| Cluster::start(Options::default()))
        .as_ref()
}

/// A fresh database of this test binary's server (`None`: no PostgreSQL here, see the module
/// docs).
pub async fn fresh_database() -> Option<String> {
    let c = tokio::task::spawn_blocking(shared).await.unwrap()?;
    Some(c.create_database().await)
}
