//! The `pontoon` command line: `assess` a scenario file, list `bridges` and vehicle `classes`,
//! `serve` the job service, manage API `keys`, `permits verify` an exported permit offline,
//! `backup` the live database, and run a capacity study for a bridge's crossing `card`.
//!
//! One file per subcommand: `assess`, `bridges`, `classes`, `serve` (and `worker`), `keys`,
//! `signing_key`, `permits` (`permits verify`), `backup`, `validate`, `card`; `common` holds
//! the two helpers several share (a current-thread runtime, the report of an invalid
//! request). This file holds the command line's shape (`Cli`, `Command`) and the dispatch.

mod assess;
mod backup;
mod bridges;
mod card;
mod classes;
mod common;
mod keys;
mod permits;
mod serve;
mod signing_key;
mod validate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use assess::assess;
use backup::backup;
use bridges::bridges;
use card::{CardArgs, card};
use classes::classes;
use keys::{KeysCommand, keys};
use permits::{PermitsCommand, verify_permit};
use serve::{ServeArgs, serve, worker};
use signing_key::{SigningKeyCommand, signing_key};
use validate::validate;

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
struct DbArgs {
    /// Database URL: `sqlite://FILE` or `postgres://…`.
    #[arg(
        long,
        env = "PONTOON_DATABASE_URL",
        default_value = "sqlite://pontoon.db"
    )]
    database_url: String,
}

/// Parse the command line and run the subcommand.
pub fn run() -> ExitCode {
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
        Command::Bridges => bridges(),
        Command::Classes { json } => classes(json),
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
