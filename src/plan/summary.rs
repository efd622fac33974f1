//! What a verdict reports: the governing case's numbers, which case governs, every case solved
//! and the warnings — the shape `GET /v1/assessments/{id}` stores and `pontoon assess` prints.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::cases::Case;
use super::{Plan, Solved, refine};
use crate::fem::{Outcome, Verdict};
use crate::input::conditions::Applied;

/// One case in a summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    pub index: usize,
    pub label: String,
    pub speed_kmh: Option<f64>,
    pub eccentricity_m: f64,
    pub convoy_count: usize,
    pub with_current: bool,
    pub verdict: Verdict,
    pub freeboard_utilisation: f64,
    pub max_deflection_m: f64,
    pub daf_deflection: Option<f64>,
    pub daf_moment: Option<f64>,
    pub max_moment_knm: f64,
    /// When set, this case was not solved on its own: its outcome is the mirror image of the
    /// case with that `index` (the same crossing at the opposite eccentricity in still water,
    /// `fem::mirror`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mirror_of: Option<usize>,
}

impl CaseSummary {
    pub fn of(c: &Case, o: &Outcome, mirror_of: Option<usize>) -> Self {
        CaseSummary {
            mirror_of,
            index: c.index,
            label: c.label.clone(),
            speed_kmh: c.speed_kmh,
            eccentricity_m: c.eccentricity_m,
            convoy_count: c.convoy_count,
            with_current: c.with_current,
            verdict: o.verdict,
            freeboard_utilisation: o.freeboard_utilisation,
            max_deflection_m: o.max_deflection_m,
            daf_deflection: o.daf_deflection,
            daf_moment: o.daf_moment,
            max_moment_knm: o.max_moment_knm,
        }
    }
}

/// How the speed axis was refined between grid points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refinement {
    /// The widest interval either side of a refined peak speed when its search stops [km/h].
    pub tolerance_kmh: f64,
    /// Refinement solves made.
    pub solves: usize,
    /// The most the plan could have needed (bounded before solving).
    pub max_solves: usize,
}

/// The verdict of a planned request: the governing case's numbers, the case that governs,
/// every case solved, and (service only) the permit or why there is none.
///
/// `verdict` and `verdict_reason` are the final verdict: the robust one where the box was
/// searched (`robust`), else the nominal one. The numbers beside them (utilisation,
/// deflections, DAFs, the governing case) are the nominal plan's governing case; the robust
/// search's worst point and utilisation are in `robust`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub verdict: Verdict,
    pub verdict_reason: String,
    /// The verdict at the nominal inputs (the governing case's).
    #[serde(default = "go")]
    pub nominal_verdict: Verdict,
    /// The robust verdict over the uncertain inputs' box; `None` when it was not searched
    /// (`uncertainty.nominal_only`, or a stored summary from before robust verdicts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<super::robust::Robust>,
    /// The crossing condition (normal, caution, risk) the request was assessed under.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
    /// What the condition set and why: its rules, the speed and spacing used, the lateral
    /// positions assessed, what was filled in, its warnings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition_applied: Option<Applied>,
    pub freeboard_utilisation: f64,
    pub freeboard_limit: f64,
    pub freeboard_margin: f64,
    pub max_deflection_m: f64,
    pub max_edge_deflection_m: f64,
    pub static_max_deflection_m: f64,
    pub daf_deflection: Option<f64>,
    pub max_moment_knm: f64,
    pub static_max_moment_knm: f64,
    pub daf_moment: Option<f64>,
    pub governing_position_m: f64,
    pub governing_time_s: Option<f64>,
    /// The condition's warnings first, then the governing case's, then the other bounding
    /// cases' (each once).
    pub warnings: Vec<String>,
    pub governing_case: CaseSummary,
    /// The bounding cases, in plan order.
    pub cases: Vec<CaseSummary>,
    /// The speeds solved between grid points around local maxima ([`refine`]).
    #[serde(default)]
    pub refined_cases: Vec<CaseSummary>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refinement: Option<Refinement>,
    pub permit_id: Option<String>,
    pub no_permit_reason: Option<String>,
}

fn go() -> Verdict {
    Verdict::Go
}

impl Summary {
    /// The utilisation the verdict rests on: the robust one where the box was searched, else
    /// the nominal governing case's.
    pub fn robust_utilisation(&self) -> f64 {
        self.robust
            .as_ref()
            .map_or(self.freeboard_utilisation, |r| r.freeboard_utilisation)
    }
}

/// The summary of a solved plan (no permit: the service adds it).
pub fn summarise(plan: &Plan, solved: &Solved) -> Summary {
    let g = solved.governing;
    let gov = &solved.governing().outcome;
    let all: Vec<CaseSummary> = solved
        .cases
        .iter()
        .map(|c| CaseSummary::of(&c.case, &c.outcome, c.mirror_of))
        .collect();
    let mut warnings: Vec<String> = Vec::new();
    let condition_warnings = plan.applied.iter().flat_map(|a| a.warnings.iter());
    // The governing case's, then the bounding cases' (a refinement solve's own warnings stay
    // with its stored result: they repeat its neighbours' with other numbers).
    let case_warnings = std::iter::once(gov)
        .chain(solved.cases[..solved.bounding].iter().map(|c| &c.outcome))
        .flat_map(|o| o.warnings.iter());
    for w in condition_warnings.chain(case_warnings) {
        if !warnings.contains(w) {
            warnings.push(w.clone());
        }
    }
    let condition = plan.condition.map(|c| c.as_str().to_string());
    let mut verdict_reason = match &condition {
        Some(c) => format!("{c} crossing: {}", gov.verdict_reason),
        None => gov.verdict_reason.clone(),
    };
    if g != 0 {
        verdict_reason = format!(
            "{verdict_reason} (governing case \"{}\")",
            solved.cases[g].case.label
        );
    }
    let verdict = match &solved.robust {
        // A NO-GO at the nominal inputs is its own reason (the box was not searched).
        Some(r) if r.verdict == super::robust::RobustVerdict::NoGo => gov.verdict,
        Some(r) => {
            verdict_reason = format!("{}; at the nominal inputs: {verdict_reason}", r.reason);
            r.verdict.verdict()
        }
        None => gov.verdict,
    };
    Summary {
        verdict,
        verdict_reason,
        nominal_verdict: gov.verdict,
        robust: solved.robust.clone(),
        condition,
        condition_applied: plan.applied.clone(),
        freeboard_utilisation: gov.freeboard_utilisation,
        freeboard_limit: gov.freeboard_limit,
        freeboard_margin: gov.freeboard_margin,
        max_deflection_m: gov.max_deflection_m,
        max_edge_deflection_m: gov.max_edge_deflection_m,
        static_max_deflection_m: gov.static_max_deflection_m,
        daf_deflection: gov.daf_deflection,
        max_moment_knm: gov.max_moment_knm,
        static_max_moment_knm: gov.static_max_moment_knm,
        daf_moment: gov.daf_moment,
        governing_position_m: gov.governing_position_m,
        governing_time_s: gov.governing_time_s,
        warnings,
        governing_case: all[g].clone(),
        cases: all[..solved.bounding].to_vec(),
        refined_cases: all[solved.bounding..].to_vec(),
        refinement: (solved.max_refinement_solves > 0).then(|| Refinement {
            tolerance_kmh: refine::SPEED_TOLERANCE_KMH,
            solves: solved.cases.len() - solved.bounding,
            max_solves: solved.max_refinement_solves,
        }),
        permit_id: None,
        no_permit_reason: None,
    }
}

/// What `pontoon assess` prints: the governing case's full result (envelopes, histories,
/// placements) with the summary's fields over it — so every field of the stored summary is
/// there with the same value, and the detail a command-line user reads too.
pub fn printed(summary: &Summary, governing: &Outcome) -> Value {
    let mut v = serde_json::to_value(governing).expect("outcome serialises");
    let s = serde_json::to_value(summary).expect("summary serialises");
    if let (Value::Object(m), Value::Object(s)) = (&mut v, s) {
        for (k, x) in s {
            m.insert(k, x);
        }
    }
    v
}
