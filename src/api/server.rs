//! The HTTP/1.1 server loop: hyper's connection builder behind an accept loop that bounds what
//! clients can hold (axum::serve exposes none of these):
//! - at most `max_connections` connections served at once, and at most `max_per_peer` of them
//!   from one client address (an IPv4 address, or an IPv6 /64), so one client cannot take the
//!   whole budget;
//! - the probe lane: a connection that finds its client's share or the whole budget spent is
//!   still accepted into a lane of its own (`limits::PROBE_CONNECTIONS`) that answers one
//!   request: `/v1/health` and `/v1/ready` as usual, anything else `503` with `Retry-After`.
//!   Its header must arrive within `limits::PROBE_HEADER_TIMEOUT_S`. A full lane makes room
//!   for a newcomer with a request by closing its oldest connection that has not sent a byte;
//!   a newcomer without one first waits for its first byte (`limits::PROBE_AUDITIONS` of
//!   them at most, `limits::PROBE_AUDITION_MS` each), so idle sockets that reconnect as fast
//!   as they are closed neither keep a probe out nor evict it before its request arrives,
//!   unless there are more of them than the lane and the auditions together; a client with
//!   `limits::PROBE_CONNECTIONS_PER_PEER` lane requests under way gets no more lane;
//! - `header_read_timeout`: from when the server starts waiting for a request — on a new
//!   connection or between requests on a kept-alive one — to the end of its header;
//! - `idle_timeout`: a connection with no byte read or written for this long is shut down
//!   (a client that stops reading its response, for instance);
//! - the body read timeout is the extractor's ([`super::extract::JsonBody`]).
//!
//! The loop never waits for a slot before accepting (a full listen backlog would refuse the
//! probes too); a connection that finds no room anywhere is closed at once. Accept errors
//! (EMFILE) are logged and retried after a pause instead of ending the loop.

use std::collections::{HashMap, VecDeque};
use std::io;
use std::net::{IpAddr, Ipv6Addr};
use std::os::fd::{AsRawFd, RawFd};
use std::pin::Pin;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::Router;
use axum::extract::Request;
use axum::http::{HeaderValue, Method, StatusCode, header};
use axum::middleware::Next;
use axum::response::Response;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{oneshot, watch};
use tokio::task::JoinSet;

use crate::limits::{
    PROBE_AUDITION_MS, PROBE_AUDITIONS, PROBE_CONNECTIONS, PROBE_CONNECTIONS_PER_PEER,
    PROBE_HEADER_TIMEOUT_S,
};

/// What the loop bounds.
#[derive(Debug, Clone, Copy)]
pub struct ConnectionLimits {
    pub max_connections: usize,
    /// Connections one client address may hold of `max_connections` (0: no per-client cap).
    pub max_per_peer: usize,
    pub header_read_timeout: Duration,
    pub idle_timeout: Duration,
    /// How long open connections get to finish at shutdown.
    pub drain: Duration,
}

/// Live connection counts (for tests and diagnostics).
#[derive(Debug, Default)]
pub struct ConnectionStats {
    /// Connections on the main budget, now and at most since start.
    pub open: AtomicU64,
    pub max_open: AtomicU64,
    pub accepted: AtomicU64,
    /// Connections on the probe lane, now and at most since start.
    pub probe_open: AtomicU64,
    pub max_probe_open: AtomicU64,
    /// Probe-lane connections closed to make room for a newer one.
    pub evicted: AtomicU64,
    /// Connections closed at once: no room on the budget or the lane.
    pub refused: AtomicU64,
}

/// The key a client's connections are counted under: its IPv4 address (an IPv4-mapped IPv6
/// address counts as IPv4), or the /64 network of an IPv6 address (one host can hold a whole
/// /64, so counting its single addresses would not bound it).
pub fn peer_key(ip: IpAddr) -> IpAddr {
    match ip {
        IpAddr::V4(v4) => IpAddr::V4(v4),
        IpAddr::V6(v6) => match v6.to_ipv4_mapped() {
            Some(v4) => IpAddr::V4(v4),
            None => IpAddr::V6(Ipv6Addr::from(u128::from(v6) & !((1u128 << 64) - 1))),
        },
    }
}

/// Where a connection was admitted.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Main,
    /// On the probe lane (its entry's id).
    Probe(u64),
}

#[derive(Debug)]
struct ProbeEntry {
    id: u64,
    peer: IpAddr,
    /// Set once the connection has sent a byte: from then on it is not evicted.
    started: Arc<AtomicBool>,
    /// Its socket, to look for a waiting request before evicting it (its task may not have
    /// run yet). Open while the entry exists: the task releases its slot before it drops the
    /// socket, and an evicted entry is removed before its task is told.
    fd: RawFd,
    evict: oneshot::Sender<()>,
}

/// Who holds which connection slots (under one mutex: admission is a few counter updates).
#[derive(Debug, Default)]
struct Admission {
    main: usize,
    /// Per client key: (main-budget connections, probe-lane connections).
    peers: HashMap<IpAddr, (usize, usize)>,
    /// The probe lane, oldest first.
    probes: VecDeque<ProbeEntry>,
    next_id: u64,
    /// Connections waiting for their first byte before they may take a full lane's slot.
    auditions: usize,
}

/// What admission decided for a new connection.
#[derive(Debug)]
enum Admit {
    /// Serve it on `Slot`; a probe-lane slot comes with the receiver that fires when a newer
    /// connection evicts it.
    Serve(Slot, Option<oneshot::Receiver<()>>),
    /// The lane is full and the connection has sent nothing yet: wait for its first byte
    /// (at most `PROBE_AUDITION_MS`), then admit it again as a connection with a request.
    Audition,
    /// No room: close it at once.
    Refuse,
}

impl Admission {
    /// Admit a connection from `peer` (a [`peer_key`]); `None`: no room, close it. `started`
    /// is the connection's "has sent a byte" flag (already set if its request is waiting). A
    /// probe-lane slot comes with the receiver that fires when a newer connection evicts it.
    fn admit(
        &mut self,
        peer: IpAddr,
        fd: RawFd,
        started: Arc<AtomicBool>,
        limits: &ConnectionLimits,
        stats: &ConnectionStats,
    ) -> Admit {
        let held = self.peers.get(&peer).map_or(0, |c| c.0);
        let peer_room = limits.max_per_peer == 0 || held < limits.max_per_peer;
        if self.main < limits.max_connections && peer_room {
            self.main += 1;
            self.peers.entry(peer).or_default().0 += 1;
            return Admit::Serve(Slot::Main, None);
        }
        // The probe lane. A client with its share of the lane's requests under way gets no
        // more; otherwise a full lane makes room by evicting its oldest connection that has
        // sent nothing.
        let busy = self
            .probes
            .iter()
            .filter(|e| e.peer == peer && e.started.load(Ordering::Relaxed))
            .count();
        if busy >= PROBE_CONNECTIONS_PER_PEER {
            stats.refused.fetch_add(1, Ordering::Relaxed);
            return Admit::Refuse;
        }
        if self.probes.len() >= PROBE_CONNECTIONS {
            // Only a connection with a request takes a full lane's slot: were an idle newcomer
            // to evict, closed connections that reconnect at once would turn the lane over
            // faster than a loaded client writes its request after connecting.
            if !started.load(Ordering::Relaxed) {
                if self.auditions < PROBE_AUDITIONS {
                    self.auditions += 1;
                    return Admit::Audition;
                }
                stats.refused.fetch_add(1, Ordering::Relaxed);
                return Admit::Refuse;
            }
            let Some(i) = self.probes.iter().position(|e| {
                if e.started.load(Ordering::Relaxed) {
                    return false;
                }
                let waiting = fd_has_bytes(e.fd);
                e.started.store(waiting, Ordering::Relaxed);
                !waiting
            }) else {
                stats.refused.fetch_add(1, Ordering::Relaxed);
                return Admit::Refuse;
            };
            let e = self.probes.remove(i).expect("index from the lane");
            self.leave_probe(e.peer);
            let _ = e.evict.send(());
            stats.evicted.fetch_add(1, Ordering::Relaxed);
        }
        let (tx, rx) = oneshot::channel();
        let id = self.next_id;
        self.next_id += 1;
        self.probes.push_back(ProbeEntry {
            id,
            peer,
            started,
            fd,
            evict: tx,
        });
        self.peers.entry(peer).or_default().1 += 1;
        Admit::Serve(Slot::Probe(id), Some(rx))
    }

    fn leave_probe(&mut self, peer: IpAddr) {
        if let Some(c) = self.peers.get_mut(&peer) {
            c.1 -= 1;
            if *c == (0, 0) {
                self.peers.remove(&peer);
            }
        }
    }

    /// A connection ended (an evicted one has already left the lane).
    fn release(&mut self, peer: IpAddr, slot: Slot) {
        match slot {
            Slot::Main => {
                self.main -= 1;
                if let Some(c) = self.peers.get_mut(&peer) {
                    c.0 -= 1;
                    if *c == (0, 0) {
                        self.peers.remove(&peer);
                    }
                }
            }
            Slot::Probe(id) => {
                if let Some(i) = self.probes.iter().position(|e| e.id == id) {
                    self.probes.remove(i);
                    self.leave_probe(peer);
                }
            }
        }
    }
}

/// Peek at `fd` without blocking: the bytes waiting (at most 1), 0 if the peer closed,
/// `WouldBlock` if nothing has arrived.
fn peek(fd: RawFd) -> io::Result<usize> {
    let mut b = [0u8; 1];
    // SAFETY: `fd` is the open socket of a `TcpStream` the caller holds; recv with MSG_PEEK
    // and MSG_DONTWAIT reads nothing out of it and never blocks; `b` is a valid 1-byte buffer.
    let n = unsafe {
        libc::recv(
            fd,
            b.as_mut_ptr().cast(),
            1,
            libc::MSG_PEEK | libc::MSG_DONTWAIT,
        )
    };
    if n < 0 {
        Err(io::Error::last_os_error())
    } else {
        Ok(n as usize)
    }
}

/// Whether the client has already sent something (its request waits in the socket).
fn fd_has_bytes(fd: RawFd) -> bool {
    let mut b = [0u8; 1];
    // SAFETY: `fd` is an open socket (see `ProbeEntry::fd`); recv with MSG_PEEK and
    // MSG_DONTWAIT reads nothing out of it and never blocks; `b` is a valid 1-byte buffer.
    let n = unsafe {
        libc::recv(
            fd,
            b.as_mut_ptr().cast(),
            1,
            libc::MSG_PEEK | libc::MSG_DONTWAIT,
        )
    };
    n > 0
}

/// The probe lane's service: `/v1/health` and `/v1/ready` go to the application, anything else
/// is told to come back (503 problem+json, `Retry-After`).
async fn probes_only(req: Request, next: Next) -> Response {
    let probe = matches!(req.uri().path(), "/v1/health" | "/v1/ready")
        && (req.method() == Method::GET || req.method() == Method::HEAD);
    if probe {
        return next.run(req).await;
    }
    let mut r = super::error::problem(
        StatusCode::SERVICE_UNAVAILABLE,
        "too-many-connections",
        "Too many connections",
        "this connection came over the connection limits (PONTOON_MAX_CONNECTIONS_PER_PEER from one client address, PONTOON_MAX_CONNECTIONS in all); only /v1/health and /v1/ready are answered on it. Retry when one of your connections has closed",
        &[],
        None,
    );
    r.headers_mut()
        .insert(header::RETRY_AFTER, HeaderValue::from_static("5"));
    r.headers_mut()
        .insert(header::CONNECTION, HeaderValue::from_static("close"));
    r
}

/// Listen on `addr` with a backlog of 4096 (tokio's `TcpListener::bind` asks for 1024): the
/// accept loop takes every connection at once, but a storm of reconnects from a client whose
/// connections the probe lane closes can outrun it for a moment, and a full backlog drops
/// the next SYN, a probe's included, for a one-second retransmit.
pub fn bind(addr: std::net::SocketAddr) -> io::Result<TcpListener> {
    let socket = if addr.is_ipv4() {
        tokio::net::TcpSocket::new_v4()?
    } else {
        tokio::net::TcpSocket::new_v6()?
    };
    socket.set_reuseaddr(true)?;
    socket.bind(addr)?;
    socket.listen(4096)
}

/// Serve `app` on `listener` until `shutdown` resolves, then let open connections finish
/// (at most `limits.drain`).
pub async fn serve(
    listener: TcpListener,
    app: Router,
    limits: ConnectionLimits,
    stats: Arc<ConnectionStats>,
    shutdown: impl std::future::Future<Output = ()>,
) -> io::Result<()> {
    let admission = Arc::new(Mutex::new(Admission::default()));
    let probe_app = app.clone().layer(axum::middleware::from_fn(probes_only));
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut conns = JoinSet::new();
    tokio::pin!(shutdown);
    loop {
        while conns.try_join_next().is_some() {}
        let (stream, remote) = tokio::select! {
            r = listener.accept() => match r {
                Ok(s) => s,
                Err(e) => {
                    tracing::warn!(error = %e, "accept failed; retrying shortly");
                    tokio::time::sleep(Duration::from_millis(100)).await;
                    continue;
                }
            },
            _ = &mut shutdown => break,
        };
        stats.accepted.fetch_add(1, Ordering::Relaxed);
        let peer = peer_key(remote.ip());
        let fd = stream.as_raw_fd();
        let started = Arc::new(AtomicBool::new(fd_has_bytes(fd)));
        let admitted = admission.lock().expect("admission lock").admit(
            peer,
            fd,
            started.clone(),
            &limits,
            &stats,
        );
        let conn = Conn {
            stream,
            peer,
            started,
            app: app.clone(),
            probe_app: probe_app.clone(),
            limits,
            stats: stats.clone(),
            admission: admission.clone(),
            stop: stop_rx.clone(),
        };
        match admitted {
            Admit::Refuse => drop(conn),
            Admit::Serve(slot, evicted) => {
                conns.spawn(conn.serve(slot, evicted));
            }
            Admit::Audition => {
                conns.spawn(conn.audition());
            }
        }
    }
    let _ = stop_tx.send(true);
    let _ = tokio::time::timeout(limits.drain, async {
        while conns.join_next().await.is_some() {}
    })
    .await;
    conns.abort_all();
    Ok(())
}

/// An accepted connection and what serving it needs.
struct Conn {
    stream: TcpStream,
    peer: IpAddr,
    started: Arc<AtomicBool>,
    app: Router,
    probe_app: Router,
    limits: ConnectionLimits,
    stats: Arc<ConnectionStats>,
    admission: Arc<Mutex<Admission>>,
    stop: watch::Receiver<bool>,
}

impl Conn {
    /// Wait (at most `PROBE_AUDITION_MS`) for the connection's first byte, then admit it again
    /// as a connection with a request; one that sends nothing in time is closed.
    async fn audition(self) {
        let fd = self.stream.as_raw_fd();
        let sent = tokio::time::timeout(Duration::from_millis(PROBE_AUDITION_MS), async {
            loop {
                if self.stream.readable().await.is_err() {
                    return false;
                }
                match self
                    .stream
                    .try_io(tokio::io::Interest::READABLE, || peek(fd))
                {
                    // Bytes waiting, or 0: the peer closed.
                    Ok(n) => return n > 0,
                    Err(e) if e.kind() == io::ErrorKind::WouldBlock => continue,
                    Err(_) => return false,
                }
            }
        })
        .await
        .unwrap_or(false);
        let admitted = {
            let mut a = self.admission.lock().expect("admission lock");
            a.auditions -= 1;
            if sent {
                self.started.store(true, Ordering::Relaxed);
                a.admit(
                    self.peer,
                    fd,
                    self.started.clone(),
                    &self.limits,
                    &self.stats,
                )
            } else {
                Admit::Refuse
            }
        };
        if let Admit::Serve(slot, evicted) = admitted {
            self.serve(slot, evicted).await;
        }
    }

    /// Serve the connection on `slot` until it ends, is evicted from the lane, idles out or the
    /// server stops; then give its slot back.
    async fn serve(self, slot: Slot, evicted: Option<oneshot::Receiver<()>>) {
        let Conn {
            stream,
            peer,
            started,
            app,
            probe_app,
            limits,
            stats,
            admission,
            mut stop,
        } = self;
        let _ = stream.set_nodelay(true);
        let probe = slot != Slot::Main;
        let (open, max_open) = if probe {
            (&stats.probe_open, &stats.max_probe_open)
        } else {
            (&stats.open, &stats.max_open)
        };
        let now = open.fetch_add(1, Ordering::SeqCst) + 1;
        max_open.fetch_max(now, Ordering::SeqCst);
        let app = if probe { probe_app } else { app };
        let io = IdleIo::new(stream, started);
        let last = io.last.clone();
        let t0 = io.started_at;
        let mut builder = hyper::server::conn::http1::Builder::new();
        builder.timer(TokioTimer::new());
        if probe {
            builder
                .keep_alive(false)
                .header_read_timeout(Duration::from_secs(PROBE_HEADER_TIMEOUT_S));
        } else {
            builder.header_read_timeout(limits.header_read_timeout);
        }
        let conn = builder.serve_connection(TokioIo::new(io), TowerToHyperService::new(app));
        tokio::pin!(conn);
        let evicted = async move {
            match evicted {
                Some(rx) => {
                    let _ = rx.await;
                }
                None => std::future::pending().await,
            }
        };
        tokio::pin!(evicted);
        let mut closing = false;
        loop {
            let idle_for = Duration::from_millis(
                (t0.elapsed().as_millis() as u64).saturating_sub(last.load(Ordering::Relaxed)),
            );
            let wait = limits.idle_timeout.saturating_sub(idle_for);
            tokio::select! {
                r = conn.as_mut() => {
                    if let Err(e) = r {
                        tracing::debug!(error = %e, "connection ended with an error");
                    }
                    break;
                }
                _ = &mut evicted => {
                    tracing::debug!("closing an idle probe-lane connection for a newer one");
                    break;
                }
                _ = tokio::time::sleep(wait), if !closing => {
                    let idle_for = (t0.elapsed().as_millis() as u64)
                        .saturating_sub(last.load(Ordering::Relaxed));
                    if idle_for >= limits.idle_timeout.as_millis() as u64 {
                        tracing::debug!("closing an idle connection");
                        conn.as_mut().graceful_shutdown();
                        closing = true;
                    }
                }
                _ = tokio::time::sleep(limits.idle_timeout), if closing => break,
                _ = stop.changed(), if !closing => {
                    conn.as_mut().graceful_shutdown();
                    closing = true;
                }
            }
        }
        open_of(&stats, probe).fetch_sub(1, Ordering::SeqCst);
        admission
            .lock()
            .expect("admission lock")
            .release(peer, slot);
    }
}

fn open_of(stats: &ConnectionStats, probe: bool) -> &AtomicU64 {
    if probe {
        &stats.probe_open
    } else {
        &stats.open
    }
}

/// A TCP stream that records when it last moved a byte, and that it has read one.
struct IdleIo {
    inner: TcpStream,
    started_at: Instant,
    /// Milliseconds since `started_at` of the last read or write.
    last: Arc<AtomicU64>,
    /// Set on the first byte read (the probe lane does not evict such a connection).
    read_any: Arc<AtomicBool>,
}

impl IdleIo {
    fn new(inner: TcpStream, read_any: Arc<AtomicBool>) -> Self {
        Self {
            inner,
            started_at: Instant::now(),
            last: Arc::new(AtomicU64::new(0)),
            read_any,
        }
    }
    fn touch(&self) {
        self.last.store(
            self.started_at.elapsed().as_millis() as u64,
            Ordering::Relaxed,
        );
    }
}

impl AsyncRead for IdleIo {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        let before = buf.filled().len();
        let r = Pin::new(&mut self.inner).poll_read(cx, buf);
        if matches!(r, Poll::Ready(Ok(()))) && buf.filled().len() > before {
            self.touch();
            self.read_any.store(true, Ordering::Relaxed);
        }
        r
    }
}

impl AsyncWrite for IdleIo {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        data: &[u8],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write(cx, data);
        if matches!(r, Poll::Ready(Ok(n)) if n > 0) {
            self.touch();
        }
        r
    }
    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let r = Pin::new(&mut self.inner).poll_write_vectored(cx, bufs);
        if matches!(r, Poll::Ready(Ok(n)) if n > 0) {
            self.touch();
        }
        r
    }
    fn is_write_vectored(&self) -> bool {
        self.inner.is_write_vectored()
    }
    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_flush(cx)
    }
    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        Pin::new(&mut self.inner).poll_shutdown(cx)
    }
}
