//! The HTTP API (`/v1`): one router per resource, merged in [`routes`]; shared state in
//! [`ApiContext`]; one [`Error`](error::Error) type rendering RFC 9457 problems.
//!
//! [`start`] opens the store (migrating it), starts the worker pool and serves on a listener;
//! [`serve`] does the same until a shutdown signal. Tests call [`start`] with a listener bound
//! to `127.0.0.1:0` and a fresh database file.

pub mod assessments;
pub mod auth;
pub mod bridges;
pub mod error;
pub mod events;
pub mod extract;
pub mod health;
pub mod html;
pub mod hygiene;
pub mod map;
pub mod offline;
pub mod openapi;
pub mod permits;
pub mod server;
pub mod studies;
pub mod submit;
pub mod vehicle_classes;
pub mod webhooks;

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::http::Request;
use axum::routing::MethodRouter;
use tokio::net::TcpListener;
use tokio::task::JoinHandle;
use tower::ServiceBuilder;
use tower_http::catch_panic::CatchPanicLayer;
use tower_http::request_id::{MakeRequestUuid, PropagateRequestIdLayer, SetRequestIdLayer};
use tower_http::trace::TraceLayer;

use crate::config::Config;
use crate::jobs::{JobsHandle, Pool};
use crate::store::Store;

/// State every handler gets.
#[derive(Clone)]
pub struct ApiContext {
    pub store: Arc<dyn Store>,
    pub jobs: Arc<JobsHandle>,
    pub config: Arc<Config>,
    pub openapi: Arc<serde_json::Value>,
    /// Signs permits and revocations; verifies them before `check` honours one.
    pub signer: Arc<crate::signing::Signer>,
    pub limiter: Arc<crate::auth::RateLimiter>,
    /// Open event streams per key (`events`).
    pub streams: Arc<events::StreamCounts>,
    /// Becomes `true` when the service begins to shut down (event streams end).
    pub shutdown: tokio::sync::watch::Receiver<bool>,
}

/// A router that remembers which (method, path) pairs it serves, so the OpenAPI drift test
/// compares the document with the routes actually registered.
pub struct Routes {
    router: Router<ApiContext>,
    table: Vec<(&'static str, &'static str)>,
}

impl Routes {
    pub fn new() -> Self {
        Self {
            router: Router::new(),
            table: Vec::new(),
        }
    }
    /// Register `handler` for `method` (upper case) on `path`.
    pub fn add(
        mut self,
        method: &'static str,
        path: &'static str,
        handler: MethodRouter<ApiContext>,
    ) -> Self {
        self.table.push((method, path));
        self.router = self.router.route(path, handler);
        self
    }
    pub fn merge(mut self, other: Routes) -> Self {
        self.table.extend(other.table);
        self.router = self.router.merge(other.router);
        self
    }
}

impl Default for Routes {
    fn default() -> Self {
        Self::new()
    }
}

/// Every resource's routes, merged in one place.
pub fn routes() -> Routes {
    Routes::new()
        .merge(assessments::routes())
        .merge(events::routes())
        .merge(studies::routes())
        .merge(bridges::routes())
        .merge(permits::routes())
        .merge(offline::routes())
        .merge(map::routes())
        .merge(vehicle_classes::routes())
        .merge(health::routes())
        .merge(auth::routes())
        .merge(webhooks::routes())
        .merge(openapi::routes())
}

/// (METHOD, path) of every route served.
pub fn route_table() -> Vec<(&'static str, &'static str)> {
    routes().table
}

/// The application for a server listening on `addr`: routes, fallbacks and middleware
/// (Host check, CORS when origins are configured, body read timeout).
pub fn app_for(ctx: ApiContext, addr: SocketAddr) -> Router {
    let config = ctx.config.clone();
    let hosts = Arc::new(hygiene::HostPolicy::new(addr, &config.allowed_hosts));
    let body_timeout = extract::BodyTimeout(config.body_read_timeout);
    let mut router = app(ctx)
        .layer(axum::middleware::from_fn(
            move |mut req: Request<axum::body::Body>, next: axum::middleware::Next| {
                req.extensions_mut().insert(body_timeout);
                next.run(req)
            },
        ))
        .layer(axum::middleware::from_fn_with_state(
            hosts,
            hygiene::check_host,
        ));
    if let Some(cors) = hygiene::cors(&config.cors_origins) {
        router = router.layer(cors);
    }
    router
}

/// The application: routes, fallbacks and middleware.
pub fn app(ctx: ApiContext) -> Router {
    let request_id = axum::http::HeaderName::from_static("x-request-id");
    let trace = TraceLayer::new_for_http().make_span_with(|req: &Request<_>| {
        let id = req
            .headers()
            .get("x-request-id")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("-");
        tracing::info_span!("request", method = %req.method(), path = %req.uri().path(), request_id = %id)
    });
    routes()
        .router
        .fallback(error::route_not_found)
        .layer(axum::middleware::from_fn_with_state(
            ctx.clone(),
            auth::authenticate,
        ))
        .with_state(ctx)
        .layer(
            ServiceBuilder::new()
                .layer(SetRequestIdLayer::new(request_id.clone(), MakeRequestUuid))
                .layer(trace)
                .layer(PropagateRequestIdLayer::new(request_id))
                .layer(axum::middleware::from_fn(error::problem_middleware))
                .layer(CatchPanicLayer::new())
                .layer(DefaultBodyLimit::max(2 << 20)),
        )
}

#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error("configuration: {0}")]
    Config(String),
    #[error("database: {0}")]
    Store(#[from] crate::store::StoreError),
    #[error("openapi document: {0}")]
    OpenApi(String),
    #[error("server: {0}")]
    Io(#[from] std::io::Error),
    #[error("signing key: {0}")]
    Signing(String),
    #[error("{0}")]
    Node(String),
}

/// A running service.
pub struct Running {
    pub addr: SocketAddr,
    /// Open connections now and at most since start.
    pub connections: Arc<server::ConnectionStats>,
    /// The approver key created on a first start with no keys (shown once).
    pub bootstrap_key: Option<String>,
    /// The permit signing key's id and whether this start created its file.
    pub signing_key: (String, bool),
    stop: tokio::sync::oneshot::Sender<()>,
    /// Tells open event streams to end before the connections drain.
    shutdown: tokio::sync::watch::Sender<bool>,
    http: JoinHandle<std::io::Result<()>>,
    pool: Pool,
    store: Arc<dyn Store>,
}

impl Running {
    /// The pool's live counters.
    pub fn stats(&self) -> crate::jobs::StatsView {
        self.pool.handle.stats.view()
    }

    /// Stop accepting requests, hand running jobs back to the queue, close the database.
    pub async fn stop(self) -> Result<(), ServeError> {
        let _ = self.shutdown.send(true);
        let _ = self.stop.send(());
        let r = self.http.await.map_err(std::io::Error::other);
        self.pool.shutdown().await;
        self.store.close().await;
        r??;
        Ok(())
    }
}

/// Authentication may be off only on a loopback address.
pub fn check_auth_address(auth: bool, addr: SocketAddr) -> Result<(), String> {
    if !auth && !addr.ip().is_loopback() {
        return Err(format!(
            "authentication is off (PONTOON_AUTH=off), which is allowed only on a loopback address, not {addr}"
        ));
    }
    Ok(())
}

/// Open the store, start the workers and serve on `listener` in the background.
pub async fn start(config: Config, listener: TcpListener) -> Result<Running, ServeError> {
    config.check().map_err(ServeError::Config)?;
    let addr = listener.local_addr()?;
    check_auth_address(config.auth, addr).map_err(ServeError::Config)?;
    if !config.auth {
        tracing::warn!(%addr, "AUTHENTICATION IS OFF: every request acts as an approver. Local development only.");
    }
    let openapi = Arc::new(openapi::document().map_err(ServeError::OpenApi)?);
    let started = crate::jobs::node::start(
        &config,
        crate::jobs::node::Role::of_server(config.workers),
        Some(addr),
    )
    .await
    .map_err(ServeError::Node)?;
    let (shared, signer, pool, signing_key) = (
        started.store,
        started.signer,
        started.pool,
        started.signing_key,
    );
    let store = shared.clone();
    let bootstrap_key = match config.auth {
        true => auth::create_first_key(shared.as_ref()).await?.map(|(k, token)| {
            tracing::warn!(key = %k.id, "no API keys: created an approver key (shown once on stderr)");
            token
        }),
        false => None,
    };
    let limiter = Arc::new(crate::auth::RateLimiter::new(
        config.rate_limit_per_s,
        config.rate_limit_burst,
    ));
    let (shutdown_tx, shutdown_rx) = tokio::sync::watch::channel(false);
    let ctx = ApiContext {
        store: shared,
        jobs: pool.handle.clone(),
        config: Arc::new(config),
        openapi,
        signer,
        limiter,
        streams: Arc::default(),
        shutdown: shutdown_rx,
    };
    let (tx, rx) = tokio::sync::oneshot::channel::<()>();
    let limits = server::ConnectionLimits {
        max_connections: ctx.config.max_connections,
        max_per_peer: ctx.config.max_connections_per_peer,
        header_read_timeout: ctx.config.header_read_timeout,
        idle_timeout: ctx.config.idle_timeout,
        drain: std::time::Duration::from_secs(10),
    };
    let connections = Arc::new(server::ConnectionStats::default());
    let app = app_for(ctx, addr);
    let conn_stats = connections.clone();
    let http = tokio::spawn(async move {
        server::serve(listener, app, limits, conn_stats, async {
            let _ = rx.await;
        })
        .await
    });
    tracing::info!(%addr, "pontoon service listening");
    Ok(Running {
        addr,
        connections,
        bootstrap_key,
        signing_key,
        stop: tx,
        shutdown: shutdown_tx,
        http,
        pool,
        store,
    })
}

/// Serve until `shutdown` resolves.
pub async fn serve(
    config: Config,
    listener: TcpListener,
    shutdown: impl Future<Output = ()>,
) -> Result<(), ServeError> {
    if !config.auth {
        eprintln!(
            "\n    WARNING: AUTHENTICATION IS OFF (PONTOON_AUTH=off). Every request acts as an approver.\n    For local development on a loopback address only.\n"
        );
    }
    let running = start(config, listener).await?;
    if let Some(token) = &running.bootstrap_key {
        // Printed, not logged: like a notebook server's token, shown once to whoever started it.
        eprintln!(
            "\n    No API keys existed, so an approver key was created. It is shown only now:\n\n        export PONTOON_KEY={token}\n\n    Send it as `Authorization: Bearer $PONTOON_KEY`. Create more with `pontoon keys create`.\n"
        );
    }
    shutdown.await;
    tracing::info!("shutting down");
    running.stop().await
}
