//! `pontoon serve` and `pontoon worker`: a node of the job service (the API and a worker pool,
//! or a worker pool alone) on its typed configuration, with logging and graceful shutdown.

use std::process::ExitCode;

#[derive(clap::Args)]
pub(super) struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "PONTOON_ADDR", default_value = "127.0.0.1:8080")]
    addr: std::net::SocketAddr,
    /// Database URL: `sqlite://FILE` (created on first start) or `postgres://USER@HOST/DB`
    /// (a deployment of several nodes; the database must exist).
    #[arg(
        long,
        env = "PONTOON_DATABASE_URL",
        default_value = "sqlite://pontoon.db"
    )]
    database_url: String,
    /// Worker tasks solving jobs (default: the number of cores).
    #[arg(long, env = "PONTOON_WORKERS")]
    workers: Option<usize>,
    /// How long a permit stays valid (e.g. 72h, 30m).
    #[arg(long, env = "PONTOON_PERMIT_VALIDITY", default_value = "72h", value_parser = pontoon::config::parse_duration)]
    permit_validity: std::time::Duration,
    /// Lease of a claimed job without a heartbeat (e.g. 30s).
    #[arg(long, env = "PONTOON_LEASE", default_value = "30s", value_parser = pontoon::config::parse_duration)]
    lease: std::time::Duration,
    /// Log format.
    #[arg(long, env = "PONTOON_LOG_FORMAT", value_enum, default_value_t = LogFormat::Human)]
    log_format: LogFormat,
    /// API keys on every route but health/readiness; `off` only for local development on a
    /// loopback address.
    #[arg(long, env = "PONTOON_AUTH", value_enum, default_value_t = OnOff::On)]
    auth: OnOff,
    /// Permit signing key file (created, mode 0600, on first start); default beside the
    /// database file.
    #[arg(long, env = "PONTOON_SIGNING_KEY_FILE")]
    signing_key_file: Option<std::path::PathBuf>,
    /// Create a new signing key although the key file is missing and permits signed by the
    /// lost key are still valid (they are refused from then on). Without it such a start fails.
    #[arg(long, env = "PONTOON_NEW_SIGNING_KEY")]
    new_signing_key: bool,
    /// Requests a second per API key, on average (0: unlimited).
    #[arg(long, env = "PONTOON_RATE_LIMIT_PER_S", default_value_t = 50.0)]
    rate_limit_per_s: f64,
    /// Requests an API key may make in a burst.
    #[arg(long, env = "PONTOON_RATE_LIMIT_BURST", default_value_t = 200.0)]
    rate_limit_burst: f64,
    /// How often expired leases are requeued (e.g. 10s).
    #[arg(long, env = "PONTOON_UPKEEP_INTERVAL", default_value = "10s", value_parser = pontoon::config::parse_duration)]
    upkeep_interval: std::time::Duration,
    #[command(flatten)]
    limits: LimitArgs,
}

/// Limits on work and connections (docs/service.md, "Limits").
#[derive(clap::Args)]
pub(super) struct LimitArgs {
    /// Wall time one job may solve before it is failed (e.g. 1h, 20m).
    #[arg(long, env = "PONTOON_JOB_TIMEOUT", default_value = "1h", value_parser = pontoon::config::parse_duration)]
    job_timeout: std::time::Duration,
    /// Queued submissions (assessments and studies) beyond which submissions get 503 +
    /// Retry-After.
    #[arg(long, env = "PONTOON_MAX_QUEUED", default_value_t = pontoon::limits::DEFAULT_MAX_QUEUED)]
    max_queued: u64,
    /// Crossings one API key may hold queued or running; past it its submissions get 429 +
    /// Retry-After.
    #[arg(long, env = "PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY", default_value_t = pontoon::limits::DEFAULT_MAX_KEY_CROSSINGS)]
    max_queued_crossings_per_key: u64,
    /// Time to receive a request's header, from when the server waits for it.
    #[arg(long, env = "PONTOON_HEADER_TIMEOUT", default_value = "10s", value_parser = pontoon::config::parse_duration)]
    header_timeout: std::time::Duration,
    /// Time to receive a request body.
    #[arg(long, env = "PONTOON_BODY_TIMEOUT", default_value = "30s", value_parser = pontoon::config::parse_duration)]
    body_timeout: std::time::Duration,
    /// A connection that moves no byte for this long is closed.
    #[arg(long, env = "PONTOON_IDLE_TIMEOUT", default_value = "60s", value_parser = pontoon::config::parse_duration)]
    idle_timeout: std::time::Duration,
    /// How often an open event stream sends a heartbeat comment (at most half the idle timeout).
    #[arg(long, env = "PONTOON_EVENT_HEARTBEAT", default_value = "15s", value_parser = pontoon::config::parse_duration)]
    event_heartbeat: std::time::Duration,
    /// Open connections served at once.
    #[arg(long, env = "PONTOON_MAX_CONNECTIONS", default_value_t = 512)]
    max_connections: usize,
    /// Connections one client address may hold of them (0: no per-client cap, e.g. behind a
    /// reverse proxy that is the only client).
    #[arg(long, env = "PONTOON_MAX_CONNECTIONS_PER_PEER", default_value_t = pontoon::limits::DEFAULT_MAX_CONNECTIONS_PER_PEER)]
    max_connections_per_peer: usize,
    /// How long finished jobs' results are kept (a valid permit's evidence is kept while it is valid).
    #[arg(long, env = "PONTOON_RESULT_RETENTION", default_value = "30d", value_parser = pontoon::config::parse_duration)]
    result_retention: std::time::Duration,
    /// Origins allowed by CORS, comma-separated (default: none, CORS off).
    #[arg(long, env = "PONTOON_CORS_ORIGINS", default_value = "")]
    cors_origins: String,
    /// Host names accepted besides IP literals, localhost and the listening address, comma-separated.
    #[arg(long, env = "PONTOON_ALLOWED_HOSTS", default_value = "")]
    allowed_hosts: String,
    /// Hosts webhooks may be sent to (host or host:port, comma-separated; default: any public host).
    #[arg(long, env = "PONTOON_WEBHOOK_ALLOWED_HOSTS", default_value = "")]
    webhook_allowed_hosts: String,
    /// Attempts of a webhook delivery before its dead letter.
    #[arg(long, env = "PONTOON_WEBHOOK_MAX_ATTEMPTS", default_value_t = 10)]
    webhook_max_attempts: u32,
    /// The wait after a delivery's first failed attempt (doubling, with jitter).
    #[arg(long, env = "PONTOON_WEBHOOK_RETRY_BASE", default_value = "30s", value_parser = pontoon::config::parse_duration)]
    webhook_retry_base: std::time::Duration,
    /// The longest wait between a delivery's attempts.
    #[arg(long, env = "PONTOON_WEBHOOK_RETRY_MAX", default_value = "6h", value_parser = pontoon::config::parse_duration)]
    webhook_retry_max: std::time::Duration,
    /// Connecting to a webhook receiver.
    #[arg(long, env = "PONTOON_WEBHOOK_CONNECT_TIMEOUT", default_value = "5s", value_parser = pontoon::config::parse_duration)]
    webhook_connect_timeout: std::time::Duration,
    /// A webhook receiver's answer.
    #[arg(long, env = "PONTOON_WEBHOOK_TIMEOUT", default_value = "10s", value_parser = pontoon::config::parse_duration)]
    webhook_timeout: std::time::Duration,
    /// PEM certificates trusted for https webhook receivers besides the built-in Mozilla roots.
    #[arg(long, env = "PONTOON_WEBHOOK_CA_FILE")]
    webhook_ca_file: Option<std::path::PathBuf>,
}

#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
pub(super) enum OnOff {
    On,
    Off,
}

#[derive(Clone, Copy, clap::ValueEnum)]
pub(super) enum LogFormat {
    Human,
    Json,
}

pub(super) fn init_logging(format: LogFormat) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn,tower_http=info"));
    let builder = tracing_subscriber::fmt().with_env_filter(filter);
    match format {
        LogFormat::Human => builder.init(),
        LogFormat::Json => builder
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .init(),
    }
}

pub(super) fn config_of(args: ServeArgs) -> pontoon::config::Config {
    let defaults = pontoon::config::Config::default();
    pontoon::config::Config {
        database_url: args.database_url,
        workers: args.workers.unwrap_or(defaults.workers),
        permit_validity: args.permit_validity,
        lease: args.lease,
        heartbeat: defaults.heartbeat.min(args.lease / 3),
        job_timeout: args.limits.job_timeout,
        max_queued: args.limits.max_queued,
        max_key_crossings: args.limits.max_queued_crossings_per_key,
        header_read_timeout: args.limits.header_timeout,
        body_read_timeout: args.limits.body_timeout,
        idle_timeout: args.limits.idle_timeout,
        event_heartbeat: args.limits.event_heartbeat,
        max_connections: args.limits.max_connections,
        max_connections_per_peer: args.limits.max_connections_per_peer,
        result_retention: args.limits.result_retention,
        cors_origins: pontoon::config::parse_list(&args.limits.cors_origins),
        allowed_hosts: pontoon::config::parse_list(&args.limits.allowed_hosts),
        webhooks: pontoon::config::WebhookConfig {
            allowed_hosts: pontoon::config::parse_list(&args.limits.webhook_allowed_hosts),
            max_attempts: args.limits.webhook_max_attempts,
            retry_base: args.limits.webhook_retry_base,
            retry_max: args.limits.webhook_retry_max,
            connect_timeout: args.limits.webhook_connect_timeout,
            response_timeout: args.limits.webhook_timeout,
            ca_file: args.limits.webhook_ca_file,
            ..defaults.webhooks.clone()
        },
        upkeep_interval: args.upkeep_interval,
        auth: args.auth == OnOff::On,
        signing_key_file: args.signing_key_file,
        new_signing_key: args.new_signing_key,
        rate_limit_per_s: args.rate_limit_per_s,
        rate_limit_burst: args.rate_limit_burst,
        ..defaults
    }
}

pub(super) fn multi_thread_runtime() -> Option<tokio::runtime::Runtime> {
    match tokio::runtime::Runtime::new() {
        Ok(rt) => Some(rt),
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            None
        }
    }
}

pub(super) fn serve(args: ServeArgs) -> ExitCode {
    init_logging(args.log_format);
    let addr = args.addr;
    let config = config_of(args);
    let Some(rt) = multi_thread_runtime() else {
        return ExitCode::FAILURE;
    };
    let result = rt.block_on(async move {
        let listener = pontoon::api::server::bind(addr)?;
        pontoon::api::serve(config, listener, shutdown_signal())
            .await
            .map_err(std::io::Error::other)
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(error = %e, "pontoon serve failed");
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

pub(super) fn worker(args: ServeArgs) -> ExitCode {
    init_logging(args.log_format);
    let config = config_of(args);
    let Some(rt) = multi_thread_runtime() else {
        return ExitCode::FAILURE;
    };
    match rt.block_on(pontoon::jobs::node::run_worker(config, shutdown_signal())) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            tracing::error!(error = %e, "pontoon worker failed");
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Ctrl-C or SIGTERM (what `docker stop` sends).
pub(super) async fn shutdown_signal() {
    let ctrl_c = async {
        let _ = tokio::signal::ctrl_c().await;
    };
    #[cfg(unix)]
    let term = async {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut s) => {
                s.recv().await;
            }
            Err(_) => std::future::pending::<()>().await,
        }
    };
    #[cfg(not(unix))]
    let term = std::future::pending::<()>();
    tokio::select! {
        _ = ctrl_c => {}
        _ = term => {}
    }
}
