//! `pontoon validate`: thesis Chapter 4 re-solved and the validation report written.

use std::process::ExitCode;

pub(super) fn validate(out: &std::path::Path, subset: bool, threads: usize) -> ExitCode {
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
