//! `pontoon backup FILE`: a consistent copy of the live database.

use super::common::runtime;
use std::process::ExitCode;

pub(super) fn backup(file: &std::path::Path, url: &str) -> ExitCode {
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
