//! Issue 27, item 1: one client holding connections must not stop the service. The built
//! `pontoon` binary on a free loopback port with its default connection limits (512 in all,
//! 64 per client address, header timeout 10 s); one client (127.0.0.1) holds 600 idle TCP
//! connections and reopens each one the server closes, for a few seconds, while
//! - `/v1/health` is probed every 50 ms on a fresh connection from the flooding address and
//!   from another (127.0.0.3): every probe is answered 200, within 100 ms in all but a few,
//!   and none slower than 1 s (the finding: 3 of 9 probes timed out at 5 s);
//! - a second client (127.0.0.2, its socket bound to that loopback address) is served an
//!   authenticated `GET /v1/assessments`;
//! - the flooding address's own extra connection is told 503 with `Retry-After` (its share is
//!   spent), which is how the per-client cap shows from outside.
//!
//! The numbers 600 and 100 ms are the issue's; 64 and 512 are the documented defaults
//! (docs/service.md, *Limits*).

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use tokio::io::AsyncReadExt;
use tokio::net::{TcpSocket, TcpStream};

mod service_common;
use service_common::raw_exchange;

const BIN: &str = env!("CARGO_BIN_EXE_pontoon");
const FLOOD: usize = 600;

struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The flood needs 600 descriptors in this process: raise the soft limit towards the hard one.
fn raise_fd_limit(want: libc::rlim_t) {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit/setrlimit with a valid pointer to an rlimit.
    unsafe {
        assert_eq!(libc::getrlimit(libc::RLIMIT_NOFILE, &mut r), 0);
        if r.rlim_cur < want {
            r.rlim_cur = want.min(r.rlim_max);
            assert_eq!(libc::setrlimit(libc::RLIMIT_NOFILE, &r), 0);
        }
        assert_eq!(libc::getrlimit(libc::RLIMIT_NOFILE, &mut r), 0);
    }
    assert!(
        r.rlim_cur >= want,
        "this test needs {want} file descriptors; the hard limit is {}",
        r.rlim_max
    );
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn create_key(db: &Path) -> String {
    let out = Command::new(BIN)
        .args(["keys", "create", "--role", "viewer", "--name", "flood test"])
        .env("PONTOON_DATABASE_URL", format!("sqlite://{}", db.display()))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap().trim().to_string()
}

async fn connect_from(local: Ipv4Addr, addr: SocketAddr) -> std::io::Result<TcpStream> {
    let s = TcpSocket::new_v4()?;
    s.bind(SocketAddr::new(IpAddr::V4(local), 0))?;
    s.connect(addr).await
}

/// One request on a fresh connection from `local`; the status line's code and the time from
/// connecting to the end of the response.
async fn request(
    local: Ipv4Addr,
    addr: SocketAddr,
    path: &str,
    key: Option<&str>,
) -> (u16, Duration, String) {
    let t0 = Instant::now();
    let s = connect_from(local, addr).await.unwrap();
    let auth = key.map_or(String::new(), |k| format!("Authorization: Bearer {k}\r\n"));
    let (code, text) = raw_exchange(
        s,
        &format!("GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{auth}Connection: close\r\n\r\n"),
    )
    .await;
    (code, t0.elapsed(), text)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_client_holding_600_connections_does_not_stop_the_service() {
    raise_fd_limit(FLOOD as libc::rlim_t + 256);
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("pontoon.db");
    let key = create_key(&db);
    let port = free_port();
    let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let _server = Server(
        Command::new(BIN)
            .args(["serve", "--addr", &addr.to_string(), "--workers", "1"])
            .env("PONTOON_DATABASE_URL", format!("sqlite://{}", db.display()))
            .env_remove("PONTOON_MAX_CONNECTIONS")
            .env_remove("PONTOON_MAX_CONNECTIONS_PER_PEER")
            .env_remove("PONTOON_HEADER_TIMEOUT")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let t0 = Instant::now();
    while TcpStream::connect(addr).await.is_err() {
        assert!(
            t0.elapsed() < Duration::from_secs(30),
            "server did not come up"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    // The flood: 600 idle connections from 127.0.0.1, each reopened when the server closes it.
    let stop = Arc::new(AtomicBool::new(false));
    let opened = Arc::new(AtomicU64::new(0));
    let flooder = Ipv4Addr::LOCALHOST;
    let mut holders = Vec::new();
    for _ in 0..FLOOD {
        let (stop, opened) = (stop.clone(), opened.clone());
        holders.push(tokio::spawn(async move {
            let mut buf = [0u8; 512];
            while !stop.load(Ordering::Relaxed) {
                let Ok(mut s) = connect_from(flooder, addr).await else {
                    tokio::time::sleep(Duration::from_millis(20)).await;
                    continue;
                };
                opened.fetch_add(1, Ordering::Relaxed);
                // Hold it, sending nothing, until the server closes it (or the test ends).
                loop {
                    tokio::select! {
                        r = s.read(&mut buf) => if matches!(r, Ok(0) | Err(_)) { break },
                        _ = tokio::time::sleep(Duration::from_millis(200)) => {
                            if stop.load(Ordering::Relaxed) { return; }
                        }
                    }
                }
            }
        }));
    }
    let t0 = Instant::now();
    while opened.load(Ordering::Relaxed) < FLOOD as u64 {
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "could not open the flood"
        );
        tokio::time::sleep(Duration::from_millis(10)).await;
    }

    // Probes for 4 s, from the flooding address and from another one.
    let mut probes = Vec::new();
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(4) {
        for from in [flooder, Ipv4Addr::new(127, 0, 0, 3)] {
            let (code, took, text) = request(from, addr, "/v1/health", None).await;
            assert_eq!(code, 200, "health from {from} during the flood: {text}");
            probes.push(took);
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // Another client is served a real route.
    let (code, _, text) = request(
        Ipv4Addr::new(127, 0, 0, 2),
        addr,
        "/v1/assessments",
        Some(&key),
    )
    .await;
    assert_eq!(code, 200, "a second client during the flood: {text}");
    // The flooding address has spent its share: told to come back, not left hanging.
    let (code, _, text) = request(flooder, addr, "/v1/assessments", Some(&key)).await;
    assert_eq!(code, 503, "{text}");
    assert!(
        text.to_ascii_lowercase().contains("retry-after: 5"),
        "{text}"
    );
    assert!(text.contains("application/problem+json"), "{text}");
    stop.store(true, Ordering::Relaxed);

    probes.sort();
    let n = probes.len();
    let within = probes
        .iter()
        .filter(|t| **t <= Duration::from_millis(100))
        .count();
    let worst = probes[n - 1];
    eprintln!(
        "{n} health probes during a {FLOOD}-connection flood ({} connections opened): median {:?}, worst {worst:?}, {within} within 100 ms",
        opened.load(Ordering::Relaxed),
        probes[n / 2],
    );
    assert!(n >= 40, "probes ran throughout: {n}");
    assert!(
        within * 100 >= n * 95,
        "{within} of {n} probes within 100 ms"
    );
    assert!(worst < Duration::from_secs(1), "worst probe {worst:?}");
    for h in holders {
        h.await.unwrap();
    }
}
