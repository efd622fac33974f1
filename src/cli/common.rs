//! Helpers several subcommands share: a current-thread runtime, and the report of an invalid
//! request (exit status 2).

use std::process::ExitCode;

pub(super) fn runtime() -> Option<tokio::runtime::Runtime> {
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

/// Exit 2 after naming every bad field of an invalid `what` on standard error.
pub(super) fn invalid(what: &str, errs: &pontoon::request::ValidationErrors) -> ExitCode {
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
