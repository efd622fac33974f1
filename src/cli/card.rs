//! `pontoon card`: a capacity study of one bridge run here, printed as the crossing card; and
//! `pontoon card verify`, a signed card document (or the card page's QR reference) checked
//! offline against a public key.

use super::common::invalid;
use super::permits::{key_lookup, read_bounded};
use std::process::ExitCode;

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub(super) struct CardArgs {
    #[command(subcommand)]
    command: Option<CardCommand>,
    /// A preset name (`pontoon bridges`).
    #[arg(long, required = true)]
    bridge: Option<String>,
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

#[derive(clap::Subcommand)]
enum CardCommand {
    /// Verify a signed card document (`GET /v1/bridges/{id}/card/document`) or the card page's
    /// QR text (`PNC1.…`) offline against the service's public keys (the
    /// `GET /v1/permit-signing-key` body, or one base64 key). FILE "-" reads standard input.
    /// Exit 0 only if the signature holds and the card is valid now.
    Verify {
        file: String,
        /// File holding the public key(s).
        #[arg(long)]
        key: String,
    },
}

/// `pontoon card`: the study request from the flags, validated and priced like a submission,
/// run on `--workers` threads through the outcome cache.
pub(super) fn card(a: CardArgs) -> ExitCode {
    if let Some(CardCommand::Verify { file, key }) = &a.command {
        return verify_card(file, key);
    }
    let Some(bridge) = &a.bridge else {
        eprintln!("error: --bridge is required");
        return ExitCode::from(2);
    };
    let mut body = serde_json::json!({"bridge": bridge});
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

/// Whether `[issued_at, valid_until)` holds now; prints why not.
fn valid_now(issued_at: &str, valid_until: &str) -> bool {
    let now = pontoon::store::timestamp(chrono::Utc::now());
    let ok = issued_at <= now.as_str() && now.as_str() < valid_until;
    if !ok {
        println!("NOT VALID NOW ({now})");
    }
    ok
}

fn verify_card(file: &str, key: &str) -> ExitCode {
    let result = (|| -> Result<bool, String> {
        let text = read_bounded(file)?;
        let lookup = key_lookup(key)?;
        if text
            .trim_start()
            .starts_with(pontoon::offline::CARD_REFERENCE_PREFIX)
        {
            let r = pontoon::offline::verify_card_reference(&lookup, &text)
                .map_err(|e| format!("card reference does not verify: {e}"))?;
            println!(
                "signature valid: card reference (key {}): bridge {}, study {}, card document SHA-256 {}, valid {} to {}",
                r.key_id, r.bridge, r.study_id, r.document_sha256, r.issued_at, r.valid_until
            );
            return Ok(valid_now(&r.issued_at, &r.valid_until));
        }
        let exported = pontoon::signing::parse_strict(&text)
            .map_err(|e| format!("{file} is not a strictly formed JSON document: {e}"))?;
        let d = pontoon::offline::verify_card(&lookup, &exported)
            .map_err(|e| format!("card does not verify: {e}"))?;
        println!(
            "signature valid: card of bridge {} (hash {}), study {} (key {}), valid {} to {}, document SHA-256 {}",
            d.bridge.id,
            d.bridge.hash.as_deref().unwrap_or("-"),
            d.study_id,
            d.key_id,
            d.issued_at,
            d.valid_until,
            d.digest()
        );
        for row in &d.card {
            let h = |c: &Option<pontoon::offline::CardHeaviest>| match c {
                Some(c) => format!("{} up to {} km/h", c.vehicle_class, c.max_speed_kmh),
                None => "none".into(),
            };
            println!(
                "  {} at {} m/s: tracked {}, wheeled {}",
                row.condition,
                row.current_ms,
                h(&row.heaviest_tracked),
                h(&row.heaviest_wheeled)
            );
        }
        Ok(valid_now(&d.issued_at, &d.valid_until))
    })();
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
