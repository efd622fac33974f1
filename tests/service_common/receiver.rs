//! A tiny HTTP/1.1 receiver for the webhook tests, on a loopback address the test picks
//! (127.0.0.x): it answers each request as told and keeps every request with its arrival time;
//! over TLS with a certificate the test made (`start_tls`), or plain.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio_rustls::TlsAcceptor;

/// One request a receiver got.
#[derive(Debug, Clone)]
pub struct Received {
    pub at: Instant,
    pub headers: HashMap<String, String>,
    pub body: String,
}

/// A tiny HTTP/1.1 receiver: answers the n-th request (0-based) with `respond(n)`'s status
/// and extra headers, and keeps every request.
pub struct Receiver {
    pub addr: SocketAddr,
    pub got: Arc<Mutex<Vec<Received>>>,
    secure: bool,
    task: tokio::task::JoinHandle<()>,
}

impl Drop for Receiver {
    fn drop(&mut self) {
        self.task.abort();
    }
}

pub type Respond = dyn Fn(usize) -> (u16, Vec<(String, String)>) + Send + Sync;

impl Receiver {
    pub async fn start(addr: &str, respond: Arc<Respond>) -> Receiver {
        Self::serve(addr, respond, None).await
    }

    /// A receiver that speaks TLS first, with `acceptor`'s certificate; `url()` is `https://`.
    /// A client that refuses the certificate never gets to send a request, so none is kept.
    pub async fn start_tls(addr: &str, respond: Arc<Respond>, acceptor: TlsAcceptor) -> Receiver {
        Self::serve(addr, respond, Some(acceptor)).await
    }

    async fn serve(addr: &str, respond: Arc<Respond>, tls: Option<TlsAcceptor>) -> Receiver {
        let listener = tokio::net::TcpListener::bind(addr).await.unwrap();
        let addr = listener.local_addr().unwrap();
        assert!(addr.ip().is_loopback());
        let got: Arc<Mutex<Vec<Received>>> = Arc::default();
        let g = got.clone();
        let secure = tls.is_some();
        let task = tokio::spawn(async move {
            loop {
                let Ok((s, _)) = listener.accept().await else {
                    return;
                };
                let (g, respond, tls) = (g.clone(), respond.clone(), tls.clone());
                tokio::spawn(async move {
                    match tls {
                        None => answer(s, &g, respond.as_ref()).await,
                        Some(acceptor) => {
                            if let Ok(s) = acceptor.accept(s).await {
                                answer(s, &g, respond.as_ref()).await;
                            }
                        }
                    }
                });
            }
        });
        Receiver {
            addr,
            got,
            secure,
            task,
        }
    }

    pub fn count(&self) -> usize {
        self.got.lock().unwrap().len()
    }

    pub fn requests(&self) -> Vec<Received> {
        self.got.lock().unwrap().clone()
    }

    pub fn url(&self) -> String {
        let scheme = if self.secure { "https" } else { "http" };
        format!("{scheme}://{}/hooks", self.addr)
    }
}

/// Read one request from `s`, keep it, answer it as `respond` says and close.
async fn answer<S: AsyncRead + AsyncWrite + Unpin>(
    mut s: S,
    got: &Mutex<Vec<Received>>,
    respond: &Respond,
) {
    let Some((headers, body)) = read_request(&mut s).await else {
        return;
    };
    let n = {
        let mut got = got.lock().unwrap();
        got.push(Received {
            at: Instant::now(),
            headers,
            body,
        });
        got.len() - 1
    };
    let (status, extra) = respond(n);
    let mut out = format!("HTTP/1.1 {status} X\r\ncontent-length: 0\r\nconnection: close\r\n");
    for (k, v) in extra {
        out.push_str(&format!("{k}: {v}\r\n"));
    }
    out.push_str("\r\n");
    let _ = s.write_all(out.as_bytes()).await;
    let _ = s.shutdown().await;
}

async fn read_request<S: AsyncRead + Unpin>(
    s: &mut S,
) -> Option<(HashMap<String, String>, String)> {
    let mut buf = Vec::new();
    let mut chunk = [0u8; 4096];
    let head_end = loop {
        let n = s.read(&mut chunk).await.ok()?;
        if n == 0 {
            return None;
        }
        buf.extend_from_slice(&chunk[..n]);
        if let Some(i) = buf.windows(4).position(|w| w == b"\r\n\r\n") {
            break i + 4;
        }
        if buf.len() > 1 << 20 {
            return None;
        }
    };
    let head = String::from_utf8_lossy(&buf[..head_end]).to_string();
    let headers: HashMap<String, String> = head
        .lines()
        .skip(1)
        .filter_map(|l| l.split_once(':'))
        .map(|(k, v)| (k.trim().to_ascii_lowercase(), v.trim().to_string()))
        .collect();
    let len: usize = headers
        .get("content-length")
        .and_then(|l| l.parse().ok())
        .unwrap_or(0);
    while buf.len() < head_end + len {
        let n = s.read(&mut chunk).await.ok()?;
        if n == 0 {
            break;
        }
        buf.extend_from_slice(&chunk[..n]);
    }
    let body = String::from_utf8_lossy(&buf[head_end..(head_end + len).min(buf.len())]).to_string();
    Some((headers, body))
}

/// Answer every request with `status`.
pub fn always(status: u16) -> Arc<Respond> {
    Arc::new(move |_| (status, vec![]))
}
