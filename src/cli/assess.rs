//! `pontoon assess FILE`: one scenario planned and solved as the service solves it; the summary
//! over the governing outcome on stdout, a one-line summary and the HTML report on request.

use super::common::invalid;
use std::process::ExitCode;

pub(super) fn assess(path: &str, summary: bool, report: Option<&std::path::Path>) -> ExitCode {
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
