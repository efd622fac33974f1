//! The `pontoon` command line: `assess` a scenario file, list `bridges` and vehicle `classes`, or
//! `serve` the job service.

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
    },
    /// List the built-in bridge presets.
    Bridges,
    /// List the STANAG 2021 hypothetical vehicle classes of the catalogue.
    Classes {
        /// Print the catalogue as JSON (the `GET /v1/vehicle-classes` body).
        #[arg(long)]
        json: bool,
    },
    /// Run the HTTP job service (API, durable SQLite queue, worker pool).
    Serve(ServeArgs),
}

#[derive(clap::Args)]
struct ServeArgs {
    /// Address to listen on.
    #[arg(long, env = "PONTOON_ADDR", default_value = "127.0.0.1:8080")]
    addr: std::net::SocketAddr,
    /// SQLite database URL; the file is created on first start.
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
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum LogFormat {
    Human,
    Json,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Assess { scenario, summary } => assess(&scenario, summary),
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
        Command::Serve(args) => serve(args),
    }
}

fn serve(args: ServeArgs) -> ExitCode {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,sqlx=warn,tower_http=info"));
    let builder = tracing_subscriber::fmt().with_env_filter(filter);
    match args.log_format {
        LogFormat::Human => builder.init(),
        LogFormat::Json => builder
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .init(),
    }
    let defaults = pontoon::config::Config::default();
    let config = pontoon::config::Config {
        database_url: args.database_url,
        workers: args.workers.unwrap_or(defaults.workers),
        permit_validity: args.permit_validity,
        lease: args.lease,
        heartbeat: defaults.heartbeat.min(args.lease / 3),
        ..defaults
    };
    let rt = match tokio::runtime::Runtime::new() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return ExitCode::FAILURE;
        }
    };
    let result = rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(args.addr).await?;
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

fn assess(path: &str, summary: bool) -> ExitCode {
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
            eprintln!("error: invalid scenario {path}:");
            for e in &errs.errors {
                let f = if e.field.is_empty() {
                    "(body)"
                } else {
                    &e.field
                };
                eprintln!("  {f}: {}", e.message);
            }
            return ExitCode::from(2);
        }
    };
    // The same planner as the service: the bounding cases, refinement, the governing case.
    match pontoon::plan::execute(&plan, &Default::default()) {
        Ok(solved) => {
            let s = pontoon::plan::summarise(&plan, &solved);
            if summary {
                eprintln!(
                    "{} utilisation {:.3} (limit {:.2}) governing case \"{}\" of {} solved; max deflection {:.3} m DAF {} max moment {:.0} kN·m",
                    s.verdict.as_str(),
                    s.freeboard_utilisation,
                    s.freeboard_limit,
                    s.governing_case.label,
                    solved.cases.len(),
                    s.max_deflection_m,
                    s.daf_deflection.map_or("-".into(), |d| format!("{d:.3}")),
                    s.max_moment_knm
                );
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
