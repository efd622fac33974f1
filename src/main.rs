//! The `pontoon` command line: `assess` a scenario file, list `bridges` and vehicle `classes`,
//! `serve` the job service, manage API `keys`, `permits verify` an exported permit offline,
//! `backup` the live database, and run a capacity study for a bridge's crossing `card`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "pontoon",
    version,
    about = "Floating-bridge crossing assessment"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate one crossing described by a scenario JSON file ("-" for stdin) and print the result.
    Assess {
        scenario: String,
        /// Print a one-line summary to stderr as well.
        #[arg(long)]
        summary: bool,
        /// Also write the HTML report (the page `GET /v1/assessments/{id}/report` serves) to FILE.
        #[arg(long, value_name = "FILE")]
        report: Option<std::path::PathBuf>,
    },
    /// List the built-in bridge presets.
    Bridges,
    /// List the STANAG 2021 hypothetical vehicle classes of the catalogue.
    Classes {
        /// Print the catalogue as JSON (the `GET /v1/vehicle-classes` body).
        #[arg(long)]
        json: bool,
    },
    /// Run a node of the HTTP job service: the API and a worker pool (`--workers 0`: the API
    /// only), on a SQLite file or a PostgreSQL database shared with other nodes.
    Serve(Box<ServeArgs>),
    /// Run a worker node: a worker pool and upkeep on the service's database, no HTTP port
    /// (takes `serve`'s flags; those of the HTTP side do nothing here).
    Worker(Box<ServeArgs>),
    /// Manage the permit signing keys every node verifies with.
    SigningKey {
        #[command(subcommand)]
        command: SigningKeyCommand,
        #[command(flatten)]
        db: DbArgs,
        /// The signing key file (default: beside a SQLite database).
        #[arg(long, env = "PONTOON_SIGNING_KEY_FILE")]
        signing_key_file: Option<std::path::PathBuf>,
    },
    /// Manage API keys in the service's database.
    Keys {
        #[command(subcommand)]
        command: KeysCommand,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Work with exported permits.
    Permits {
        #[command(subcommand)]
        command: PermitsCommand,
    },
    /// Rerun thesis Chapter 4 (Tables 4.2–4.39) with linear and lift-off water and write the
    /// validation report (README.md, results.json, one SVG per table) into DIR.
    Validate {
        #[arg(long, value_name = "DIR", default_value = "docs/validation")]
        out: std::path::PathBuf,
        /// Only the few rows the drift test regenerates.
        #[arg(long)]
        subset: bool,
        /// Solver threads.
        #[arg(long, default_value_t = 2)]
        threads: usize,
    },
    /// Run a capacity study of a bridge here and print its crossing card (the same study as
    /// `POST /v1/capacity-studies`).
    Card(Box<CardArgs>),
    /// Copy the live database consistently into a new FILE (safe while the server runs).
    Backup {
        file: std::path::PathBuf,
        #[command(flatten)]
        db: DbArgs,
    },
}

#[derive(clap::Args)]
struct CardArgs {
    /// A preset name (`pontoon bridges`).
    #[arg(long)]
    bridge: String,
    /// Current velocity [m/s]; repeat for several (default: still water).
    #[arg(long = "current")]
    currents_ms: Vec<f64>,
    /// Catalogue class ids, comma-separated (default: the whole catalogue).
    #[arg(long, value_delimiter = ',')]
    classes: Vec<String>,
    /// Crossing conditions, comma-separated (default: normal,caution,risk).
    #[arg(long, value_delimiter = ',')]
    conditions: Vec<String>,
    /// Grid step [km/h] (default 2.5).
    #[arg(long)]
    speed_step_kmh: Option<f64>,
    /// Top speed [km/h] (default 45).
    #[arg(long)]
    max_speed_kmh: Option<f64>,
    /// Convoy spacings [m], comma-separated (normal condition).
    #[arg(long, value_delimiter = ',')]
    spacings_m: Vec<f64>,
    /// Threads solving lines in parallel.
    #[arg(long, default_value_t = 2)]
    workers: usize,
    /// Keep the outcome cache in this SQLite database (e.g. `sqlite://card.db`), so a repeat
    /// reuses every crossing; without it the cache lives for this run only.
    #[arg(long)]
    database_url: Option<String>,
    /// Print the study result as JSON (the service's `result`).
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct DbArgs {
    /// Database URL: `sqlite://FILE` or `postgres://…`.
    #[arg(
        long,
        env = "PONTOON_DATABASE_URL",
        default_value = "sqlite://pontoon.db"
    )]
    database_url: String,
}

#[derive(Subcommand)]
enum KeysCommand {
    /// Create a key and print it once (stdout); only its hash is stored.
    Create {
        /// viewer (read), planner (also submit, register bridges, cancel own jobs) or
        /// approver (also revoke permits, manage keys, cancel any job, read the audit).
        #[arg(long)]
        role: String,
        /// Who or what the key is for.
        #[arg(long)]
        name: String,
    },
    /// List keys (never their tokens).
    List,
    /// Revoke a key by id; it is refused from now on.
    Revoke { id: String },
}

#[derive(Subcommand)]
enum SigningKeyCommand {
    /// List the keys a permit may still be verified with.
    List,
    /// Replace the key in the key file with a new one: the old file is kept beside it as
    /// `<file>.<old key id>.retired`, the old key retired (what it signed still verifies), the
    /// new one registered. Restart the nodes that read this file so they sign with it.
    Rotate,
    /// Revoke a key by id (retired or not): every permit it signed is refused from now on.
    Revoke { key_id: String },
}

#[derive(Subcommand)]
enum PermitsCommand {
    /// Verify an exported permit (`GET /v1/permits/{id}/document`) against the service's
    /// public keys (`GET /v1/permit-signing-key` body: the key each signature names is taken
    /// from its list; or one base64 key). Exit 0 only if the signature holds, the permit is not
    /// revoked and it is valid now.
    Verify {
        file: String,
        /// File holding the public key.
        #[arg(long)]
        key: String,
    },
}

#[derive(clap::Args)]
struct ServeArgs {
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
struct LimitArgs {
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
}

#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum OnOff {
    On,
    Off,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum LogFormat {
    Human,
    Json,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Validate {
            out,
            subset,
            threads,
        } => validate(&out, subset, threads),
        Command::Assess {
            scenario,
            summary,
            report,
        } => assess(&scenario, summary, report.as_deref()),
        Command::Bridges => {
            for (name, spec) in pontoon::presets::all() {
                println!(
                    "{name}\t{}",
                    serde_json::to_string(&spec).unwrap_or_default()
                );
            }
            ExitCode::SUCCESS
        }
        Command::Classes { json } => {
            if json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(pontoon::catalogue::all())
                        .expect("catalogue serialises")
                );
            } else {
                print!("{}", classes_table());
            }
            ExitCode::SUCCESS
        }
        Command::Serve(args) => serve(*args),
        Command::Worker(args) => worker(*args),
        Command::SigningKey {
            command,
            db,
            signing_key_file,
        } => signing_key(command, &db.database_url, signing_key_file),
        Command::Keys { command, db } => keys(command, &db.database_url),
        Command::Permits {
            command: PermitsCommand::Verify { file, key },
        } => verify_permit(&file, &key),
        Command::Backup { file, db } => backup(&file, &db.database_url),
        Command::Card(args) => card(*args),
    }
}

fn runtime() -> Option<tokio::runtime::Runtime> {
    match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(rt) => Some(rt),
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            None
        }
    }
}

fn keys(command: KeysCommand, url: &str) -> ExitCode {
    let Some(rt) = runtime() else {
        return ExitCode::FAILURE;
    };
    rt.block_on(async {
        let store = match pontoon::store::open(url).await {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: cannot open {url}: {e}");
                return ExitCode::FAILURE;
            }
        };
        let code = match command {
            KeysCommand::Create { role, name } => {
                let Some(role) = pontoon::auth::Role::parse(&role) else {
                    eprintln!("error: --role must be viewer, planner or approver, got {role:?}");
                    return ExitCode::from(2);
                };
                if let Err(m) = pontoon::api::auth::check_key_name(&name) {
                    eprintln!("error: --name {m}");
                    return ExitCode::from(2);
                }
                match pontoon::api::auth::create_key(store.as_ref(), name.trim(), role, "cli").await
                {
                    Ok((k, token)) => {
                        eprintln!(
                            "created {} key {} ({:?}); the key is shown only now:",
                            k.role, k.id, k.name
                        );
                        println!("{token}");
                        ExitCode::SUCCESS
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                }
            }
            KeysCommand::List => {
                let mut after: Option<String> = None;
                println!(
                    "{:<16} {:<9} {:<28} {:<28} name",
                    "id", "role", "created_at", "revoked_at"
                );
                loop {
                    let page = match store.list_keys(after.as_deref(), 500).await {
                        Ok(p) => p,
                        Err(e) => {
                            eprintln!("error: {e}");
                            return ExitCode::FAILURE;
                        }
                    };
                    for k in &page {
                        println!(
                            "{:<16} {:<9} {:<28} {:<28} {}",
                            k.id,
                            k.role,
                            k.created_at,
                            k.revoked_at.as_deref().unwrap_or("-"),
                            k.name
                        );
                    }
                    if page.len() < 500 {
                        break ExitCode::SUCCESS;
                    }
                    after = page.last().map(|k| k.id.clone());
                }
            }
            KeysCommand::Revoke { id } => {
                let now = pontoon::store::timestamp(chrono::Utc::now());
                match store.revoke_key(&id, &now, "cli").await {
                    Ok(Some(k)) => {
                        eprintln!(
                            "key {} revoked at {}",
                            k.id,
                            k.revoked_at.unwrap_or_default()
                        );
                        ExitCode::SUCCESS
                    }
                    Ok(None) => {
                        eprintln!("error: no key with id {id:?}");
                        ExitCode::from(2)
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                }
            }
        };
        store.close().await;
        code
    })
}

fn verify_permit(file: &str, key: &str) -> ExitCode {
    // An exported permit is a few kB; a file far larger is not one (and is not read whole).
    const MAX_FILE_BYTES: u64 = 1 << 20;
    let read = |p: &str| {
        use std::io::Read;
        let mut text = String::new();
        std::fs::File::open(p)
            .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
            .map_err(|e| format!("cannot read {p}: {e}"))?;
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(format!("{p} is larger than {MAX_FILE_BYTES} bytes"));
        }
        Ok(text)
    };
    let result = (|| {
        let keys =
            pontoon::signing::parse_public_keys(&read(key)?).map_err(|e| format!("{key}: {e}"))?;
        let exported = pontoon::signing::parse_strict(&read(file)?)
            .map_err(|e| format!("{file} is not a strictly formed JSON document: {e}"))?;
        // The key each signature names, from the keys given (a bare key stands for any);
        // when none is named so, the file's own key (`public_key`, listed last), which the
        // envelope check then holds the named id to.
        let lookup = |id: Option<&str>| {
            keys.iter()
                .find(|(k, _)| k.is_none() || k.as_deref() == id)
                .or(keys.last())
                .map(|(_, public)| *public)
        };
        pontoon::signing::verify_export_with(&lookup, &exported)
    })();
    match result {
        Ok(v) => {
            let d = &v.document;
            println!(
                "signature valid: permit {} (assessment {}), bridge {}, vehicle {} ({}), speed {}–{} km/h, eccentricity {}–{} m, current {}–{} m/s, valid {} to {}, solver {}",
                d.permit_id,
                d.assessment_id,
                d.bridge.id,
                d.vehicle.id,
                d.vehicle.label,
                d.speed_kmh.min,
                d.speed_kmh.max,
                d.eccentricity_m.min,
                d.eccentricity_m.max,
                d.current_ms.min,
                d.current_ms.max,
                d.issued_at,
                d.valid_until,
                d.solver_version
            );
            if let Some(r) = &v.revoked {
                println!(
                    "REVOKED at {} by {}: {}",
                    r.revoked_at, r.revoked_by, r.reason
                );
                return ExitCode::from(1);
            }
            let now = pontoon::store::timestamp(chrono::Utc::now());
            if !(d.issued_at.as_str() <= now.as_str() && now.as_str() < d.valid_until.as_str()) {
                println!("NOT VALID NOW ({now})");
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: permit does not verify: {e}");
            ExitCode::from(1)
        }
    }
}

fn backup(file: &std::path::Path, url: &str) -> ExitCode {
    if pontoon::store::is_postgres(url) {
        eprintln!(
            "error: `pontoon backup` copies a SQLite file; back up a PostgreSQL database with its own tools (pg_dump, or continuous archiving)"
        );
        return ExitCode::from(2);
    }
    let Some(rt) = runtime() else {
        return ExitCode::FAILURE;
    };
    match rt.block_on(pontoon::store::sqlite::backup(url, file)) {
        Ok(r) => {
            eprintln!(
                "backup written to {} ({} bytes, {} assessments, {} permits, integrity ok)",
                file.display(),
                r.bytes,
                r.assessments,
                r.permits
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: backup failed: {e}");
            ExitCode::FAILURE
        }
    }
}

fn init_logging(format: LogFormat) {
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

fn config_of(args: ServeArgs) -> pontoon::config::Config {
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
        max_connections: args.limits.max_connections,
        max_connections_per_peer: args.limits.max_connections_per_peer,
        result_retention: args.limits.result_retention,
        cors_origins: pontoon::config::parse_list(&args.limits.cors_origins),
        allowed_hosts: pontoon::config::parse_list(&args.limits.allowed_hosts),
        upkeep_interval: args.upkeep_interval,
        auth: args.auth == OnOff::On,
        signing_key_file: args.signing_key_file,
        new_signing_key: args.new_signing_key,
        rate_limit_per_s: args.rate_limit_per_s,
        rate_limit_burst: args.rate_limit_burst,
        ..defaults
    }
}

fn multi_thread_runtime() -> Option<tokio::runtime::Runtime> {
    match tokio::runtime::Runtime::new() {
        Ok(rt) => Some(rt),
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            None
        }
    }
}

fn serve(args: ServeArgs) -> ExitCode {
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

fn worker(args: ServeArgs) -> ExitCode {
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

fn signing_key(
    command: SigningKeyCommand,
    url: &str,
    file: Option<std::path::PathBuf>,
) -> ExitCode {
    let Some(rt) = runtime() else {
        return ExitCode::FAILURE;
    };
    let config = pontoon::config::Config {
        database_url: url.to_string(),
        signing_key_file: file,
        ..Default::default()
    };
    let r = rt.block_on(async {
        let store = pontoon::store::open(url)
            .await
            .map_err(|e| format!("cannot open {url}: {e}"))?;
        let now = pontoon::store::timestamp(chrono::Utc::now());
        let r = match command {
            SigningKeyCommand::List => {
                for k in store
                    .valid_signing_keys(&now, 1000)
                    .await
                    .map_err(|e| e.to_string())?
                {
                    println!(
                        "{}\t{}\tcreated {}{}",
                        k.key_id,
                        k.public_key,
                        k.created_at,
                        k.retired_at
                            .map(|t| format!(", retired {t}"))
                            .unwrap_or_default()
                    );
                }
                Ok(())
            }
            SigningKeyCommand::Rotate => {
                let path = config.signing_key_path()?;
                pontoon::jobs::node::rotate_signing_key(store.as_ref(), &path, "cli")
                    .await
                    .map(|(old, new)| {
                        eprintln!(
                            "signing key rotated: {new} signs from now on (restart the nodes that read {}); {old} is retired and still verifies what it signed",
                            path.display()
                        );
                    })
            }
            SigningKeyCommand::Revoke { key_id } => {
                match store.revoke_signing_key(&key_id, &now, "cli").await {
                    Ok(true) => {
                        eprintln!("revoked {key_id}: permits it signed are refused from now on");
                        Ok(())
                    }
                    Ok(false) => Err(format!("no key {key_id:?}, or it was revoked already")),
                    Err(e) => Err(e.to_string()),
                }
            }
        };
        store.close().await;
        r
    });
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Ctrl-C or SIGTERM (what `docker stop` sends).
async fn shutdown_signal() {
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

/// The catalogue as a text table; `*` marks values interpolated or extrapolated from
/// neighbouring classes.
fn classes_table() -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<8} {:>4} {:<8} {:>8} {:>5} {:>9} {:>8}  {:<40} spacings (m)",
        "id",
        "MLC",
        "kind",
        "mass_t",
        "axles",
        "length_m",
        "width_m",
        "axle loads (t), front to rear",
    );
    for c in pontoon::catalogue::all() {
        let mark = |f: &str| {
            if c.interpolated.iter().any(|x| x == f) {
                "*"
            } else {
                " "
            }
        };
        let (len, len_field) = match c.track_contact_length_m {
            Some(l) => (l, "track_contact_length_m"),
            None => (c.wheelbase_m, "axle_spacings_m"),
        };
        let loads = if c.kind == pontoon::catalogue::Kind::Tracked {
            format!(
                "{} stations × {:.3}",
                c.axle_loads_t.len(),
                c.axle_loads_t[0]
            )
        } else {
            c.axle_loads_t
                .iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let spacings = if c.kind == pontoon::catalogue::Kind::Tracked {
            format!("pitch {:.3}", c.axle_spacings_m[0])
        } else {
            c.axle_spacings_m
                .iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            out,
            "{:<8} {:>4} {:<8} {:>8.2} {:>5} {:>8.3}{} {:>7.3}{}  {:<40} {}{}",
            c.id,
            c.mlc,
            c.kind.as_str(),
            c.mass_t,
            c.axle_loads_t.len(),
            len,
            mark(len_field),
            c.overall_width_m,
            mark("overall_width_m"),
            loads,
            spacings,
            mark("axle_spacings_m"),
        );
    }
    let _ = writeln!(
        out,
        "\nlength: track contact length (tracked) or first to last axle (wheeled).\n* interpolated or extrapolated from neighbouring classes (see docs/vehicles.md).\nTracked masses are the class in short tons (0.9072 t) expressed in tonnes."
    );
    out
}

fn validate(out: &std::path::Path, subset: bool, threads: usize) -> ExitCode {
    let report = match pontoon::validate::run(subset, threads) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let command = format!(
        "pontoon validate --out {}{}",
        out.display(),
        if subset { " --subset" } else { "" }
    );
    let write = || -> std::io::Result<()> {
        std::fs::create_dir_all(out)?;
        std::fs::write(
            out.join("README.md"),
            pontoon::validate::markdown(&report, &command),
        )?;
        std::fs::write(
            out.join("results.json"),
            serde_json::to_string_pretty(&report).expect("report serialises") + "\n",
        )?;
        for (name, svg) in pontoon::validate::plots(&report) {
            std::fs::write(out.join(name), svg)?;
        }
        Ok(())
    };
    if let Err(e) = write() {
        eprintln!("error: cannot write the report into {}: {e}", out.display());
        return ExitCode::from(2);
    }
    eprintln!(
        "{} crossings in {:.1} s; report in {}",
        report.crossings,
        report.wall_s,
        out.join("README.md").display()
    );
    ExitCode::SUCCESS
}

fn assess(path: &str, summary: bool, report: Option<&std::path::Path>) -> ExitCode {
    let text = if path == "-" {
        let mut s = String::new();
        if let Err(e) = std::io::Read::read_to_string(&mut std::io::stdin(), &mut s) {
            eprintln!("error: cannot read stdin: {e}");
            return ExitCode::from(2);
        }
        s
    } else {
        match std::fs::read_to_string(path) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: cannot read {path}: {e}");
                return ExitCode::from(2);
            }
        }
    };
    let plan = match pontoon::request::parse_request(&text).and_then(|r| pontoon::plan::plan(&r)) {
        Ok(p) => p,
        Err(errs) => {
            return invalid(&format!("scenario {path}"), &errs);
        }
    };
    // The same planner as the service: the bounding cases, refinement, the governing case.
    match pontoon::plan::execute(&plan, &Default::default()) {
        Ok(solved) => {
            let s = pontoon::plan::summarise(&plan, &solved);
            if summary {
                let robust = s.robust.as_ref().map_or(String::new(), |r| {
                    format!(
                        "robust {} {:.3} ({}, {} box solves; worst: {}); nominal ",
                        r.verdict.as_str(),
                        r.freeboard_utilisation,
                        if r.screened { "screened" } else { "searched" },
                        r.solves,
                        pontoon::plan::robust::describe_point(&r.worst)
                    )
                });
                eprintln!(
                    "{} {robust}{} utilisation {:.3} (limit {:.2}) governing case \"{}\" of {} solved; max deflection {:.3} m DAF {} max moment {:.0} kN·m",
                    s.verdict.as_str(),
                    s.nominal_verdict.as_str(),
                    s.freeboard_utilisation,
                    s.freeboard_limit,
                    s.governing_case.label,
                    solved.cases.len(),
                    s.max_deflection_m,
                    s.daf_deflection.map_or("-".into(), |d| format!("{d:.3}")),
                    s.max_moment_knm
                );
            }
            if let Some(file) = report {
                let html =
                    pontoon::report::assessment::render(&pontoon::report::assessment::Assessment {
                        id: None,
                        summary: &s,
                        governing: &solved.governing().outcome,
                    });
                if let Err(e) = std::fs::write(file, html) {
                    eprintln!("error: cannot write the report to {}: {e}", file.display());
                    return ExitCode::from(2);
                }
            }
            let printed = pontoon::plan::summary::printed(&s, &solved.governing().outcome);
            println!(
                "{}",
                serde_json::to_string_pretty(&printed).expect("result serialises")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: solver failed: {e}");
            ExitCode::from(1)
        }
    }
}

/// `pontoon card`: the study request from the flags, validated and priced like a submission,
/// run on `--workers` threads through the outcome cache.
fn card(a: CardArgs) -> ExitCode {
    let mut body = serde_json::json!({"bridge": a.bridge});
    if !a.currents_ms.is_empty() {
        body["currents_ms"] = serde_json::json!(a.currents_ms);
    }
    if !a.classes.is_empty() {
        body["vehicle_classes"] = serde_json::json!(a.classes);
    }
    if !a.conditions.is_empty() {
        body["conditions"] = serde_json::json!(a.conditions);
    }
    if let Some(v) = a.speed_step_kmh {
        body["speed_step_kmh"] = serde_json::json!(v);
    }
    if let Some(v) = a.max_speed_kmh {
        body["max_speed_kmh"] = serde_json::json!(v);
    }
    if !a.spacings_m.is_empty() {
        body["spacings_m"] = serde_json::json!(a.spacings_m);
    }
    let lookup = |name: &str| pontoon::presets::bridge(name);
    let (study, expected) = match pontoon::study::parse_study(&body.to_string())
        .and_then(|r| pontoon::jobs::study::admit(&r, &lookup))
    {
        Ok(admitted) => admitted,
        Err(errs) => {
            return invalid("study", &errs);
        }
    };
    // A multi-thread runtime: the solving threads' cache lookups block on it from outside.
    let rt = match tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
    {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let cache = match &a.database_url {
        None => pontoon::jobs::cache::Cache::memory(),
        Some(url) => match rt.block_on(pontoon::store::open(url)) {
            Ok(s) => pontoon::jobs::cache::Cache::store(s, rt.handle().clone()),
            Err(e) => {
                eprintln!("error: cannot open {url}: {e}");
                return ExitCode::FAILURE;
            }
        },
    };
    eprintln!(
        "studying {} line(s) (class × condition × current) on {} thread(s)…",
        study.lines.len(),
        a.workers
    );
    let progress = |done: usize, total: usize| eprint!("\r{done}/{total} lines done");
    match pontoon::jobs::study::run_local(&study, &expected, &lookup, a.workers, &cache, &progress)
    {
        Ok(r) if a.json => {
            println!(
                "{}",
                serde_json::to_string_pretty(&r).expect("result serialises")
            );
            ExitCode::SUCCESS
        }
        Ok(r) => {
            print!("{}", pontoon::study::table(&r));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: the study failed: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Exit 2 after naming every bad field of an invalid `what` on standard error.
fn invalid(what: &str, errs: &pontoon::request::ValidationErrors) -> ExitCode {
    eprintln!("error: invalid {what}:");
    for e in &errs.errors {
        let f = if e.field.is_empty() {
            "(body)"
        } else {
            &e.field
        };
        eprintln!("  {f}: {}", e.message);
    }
    ExitCode::from(2)
}
