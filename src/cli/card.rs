//! `pontoon card`: a capacity study of one bridge run here, printed as the crossing card.

use super::common::invalid;
use std::process::ExitCode;

#[derive(clap::Args)]
pub(super) struct CardArgs {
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

/// `pontoon card`: the study request from the flags, validated and priced like a submission,
/// run on `--workers` threads through the outcome cache.
pub(super) fn card(a: CardArgs) -> ExitCode {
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
