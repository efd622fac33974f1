//! `pontoon bridges`: the built-in bridge presets, one a line (name, tab, its JSON).

use std::process::ExitCode;

pub(super) fn bridges() -> ExitCode {
    for (name, spec) in pontoon::presets::all() {
        println!(
            "{name}\t{}",
            serde_json::to_string(&spec).unwrap_or_default()
        );
    }
    ExitCode::SUCCESS
}
