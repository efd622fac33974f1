//! From a stored request to the scenarios a job solves, and from their outcomes to what the
//! job stores (summary, per-case results, permit). No I/O: the API uses [`plan`] to validate a
//! submission, the worker uses it again on the stored request and then [`completion`].

use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

use crate::fem::{Outcome, Verdict};
use crate::permit::{self, Case, VehicleIdentity};
use crate::scenario::{BridgeSpec, FieldError, Scenario, ScenarioRequest, ValidationErrors};
use crate::store::{CaseResult, Completion, PermitRecord, timestamp};

/// A validated job: the cases to solve and the names permits will use.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The request with any crossing condition made explicit ([`permit::explicit_request`]).
    pub request: ScenarioRequest,
    /// The crossing condition it was assessed under.
    pub condition: Option<String>,
    /// [`permit::bridge_hash`] of the bridge as assessed.
    pub bridge_hash: String,
    pub cases: Vec<(Case, Scenario)>,
    pub bridge_key: String,
    pub vehicle: VehicleIdentity,
}

impl Plan {
    pub fn requested(&self) -> &Scenario {
        &self.cases[0].1
    }
}

/// Validate `request` (named bridges resolved by `lookup`) and every case it implies.
pub fn plan(
    request: &ScenarioRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<Plan, ValidationErrors> {
    // Condition rules first (they refuse what a condition forbids), then the explicit request.
    let cplan = crate::conditions::plan_with(request, lookup)?;
    if cplan.condition.is_some() && request.verify_envelope == Some(false) {
        // A condition is a promise about every lateral position and speed it allows.
        return Err(ValidationErrors::single(
            "verify_envelope",
            "must not be false with a `condition`: a condition is assessed over every speed and lateral position it allows",
        ));
    }
    let condition = cplan.condition.map(|c| c.as_str().to_string());
    let request = &permit::explicit_request(request, &cplan);
    let scenario = request.validate_with(lookup)?;
    let mut cases = Vec::new();
    for case in permit::cases(request) {
        let s = case
            .request
            .validate_with(lookup)
            .map_err(|e| ValidationErrors {
                errors: e
                    .errors
                    .into_iter()
                    .map(|f| FieldError {
                        field: f.field,
                        message: format!("in bounding case \"{}\": {}", case.label, f.message),
                    })
                    .collect(),
            })?;
        cases.push((case, s));
    }
    let unit = &scenario.vehicles[..request.vehicles.len().min(scenario.vehicles.len())];
    Ok(Plan {
        bridge_key: permit::bridge_key(request, &scenario.bridge),
        vehicle: permit::vehicle_identity(unit),
        request: request.clone(),
        condition,
        bridge_hash: permit::bridge_hash(&scenario.bridge),
        cases,
    })
}

/// One case in a job's summary.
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
}

/// What `GET /v1/assessments/{id}` shows once a job succeeded: the governing case's numbers,
/// the case that governs, every case solved, and the permit (or why there is none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub verdict: Verdict,
    pub verdict_reason: String,
    /// The crossing condition (normal, caution, risk) the request was assessed under.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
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
    pub warnings: Vec<String>,
    pub governing_case: CaseSummary,
    pub cases: Vec<CaseSummary>,
    pub permit_id: Option<String>,
    pub no_permit_reason: Option<String>,
}

fn case_summary(c: &Case, o: &Outcome) -> CaseSummary {
    CaseSummary {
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

/// Everything a succeeded job stores. `outcomes[i]` belongs to `plan.cases[i]`.
pub fn completion(
    plan: &Plan,
    outcomes: &[Outcome],
    assessment_id: &str,
    permit_id: String,
    now: DateTime<Utc>,
    validity: std::time::Duration,
) -> Completion {
    assert_eq!(plan.cases.len(), outcomes.len(), "one outcome per case");
    let refs: Vec<&Outcome> = outcomes.iter().collect();
    let g = permit::governing(&refs).expect("at least one case");
    let gov = &outcomes[g];
    let cases: Vec<CaseSummary> = plan
        .cases
        .iter()
        .zip(outcomes)
        .map(|((c, _), o)| case_summary(c, o))
        .collect();
    let mut warnings: Vec<String> = Vec::new();
    for o in std::iter::once(gov).chain(outcomes.iter()) {
        for w in &o.warnings {
            if !warnings.contains(w) {
                warnings.push(w.clone());
            }
        }
    }
    let coverage = permit::coverage(&plan.request).map(|c| permit::Coverage {
        condition: plan.condition.clone(),
        bridge_hash: Some(plan.bridge_hash.clone()),
        ..c
    });
    let (permit, no_permit_reason) = if gov.verdict == Verdict::NoGo {
        let reason = if g == 0 {
            format!("NO-GO: {}", gov.verdict_reason)
        } else {
            format!(
                "NO-GO in bounding case \"{}\": {}",
                plan.cases[g].0.label, gov.verdict_reason
            )
        };
        (None, Some(reason))
    } else {
        match coverage {
            None => (
                None,
                Some(
                    permit::permit_obstacle(&plan.request)
                        .unwrap_or_else(|| "the request cannot be covered by a permit".into()),
                ),
            ),
            Some(cov) => {
                let valid_until = now
                    + chrono::Duration::from_std(validity)
                        .unwrap_or_else(|_| chrono::Duration::hours(72));
                let max_vehicles = cov.vehicle_counts.iter().copied().max().unwrap_or(1);
                (
                    Some(PermitRecord {
                        id: permit_id,
                        assessment_id: assessment_id.to_string(),
                        bridge_key: plan.bridge_key.clone(),
                        vehicle_id: plan.vehicle.id.clone(),
                        vehicle_label: plan.vehicle.label.clone(),
                        vehicle_class: plan.vehicle.class.clone(),
                        min_speed_kmh: cov.min_speed_kmh,
                        max_speed_kmh: cov.max_speed_kmh,
                        spacing_m: cov.spacing_m,
                        max_vehicles: max_vehicles as i64,
                        min_eccentricity_m: cov.min_eccentricity_m,
                        max_eccentricity_m: cov.max_eccentricity_m,
                        min_current_ms: cov.min_current_ms,
                        max_current_ms: cov.max_current_ms,
                        freeboard_utilisation: gov.freeboard_utilisation,
                        freeboard_limit: gov.freeboard_limit,
                        coverage_json: serde_json::to_string(&cov).expect("coverage serialises"),
                        issued_at: timestamp(now),
                        valid_until: timestamp(valid_until),
                        seal: Default::default(),
                    }),
                    None,
                )
            }
        }
    };
    let summary = Summary {
        verdict: gov.verdict,
        verdict_reason: match &plan.condition {
            Some(c) => format!("{} crossing: {}", c, gov.verdict_reason),
            None => gov.verdict_reason.clone(),
        },
        condition: plan.condition.clone(),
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
        governing_case: cases[g].clone(),
        cases: cases.clone(),
        permit_id: permit.as_ref().map(|p| p.id.clone()),
        no_permit_reason,
    };
    let results = plan
        .cases
        .iter()
        .zip(outcomes)
        .map(|((c, s), o)| CaseResult {
            case_index: c.index as i64,
            case_label: c.label.clone(),
            governing: c.index == g,
            speed_kmh: c.speed_kmh,
            spacing_m: s.spacing_m,
            eccentricity_m: c.eccentricity_m,
            convoy_count: c.convoy_count as i64,
            current_ms: c.current_ms,
            verdict: o.verdict.as_str().to_string(),
            freeboard_utilisation: o.freeboard_utilisation,
            freeboard_limit: o.freeboard_limit,
            max_deflection_m: o.max_deflection_m,
            daf_deflection: o.daf_deflection,
            daf_moment: o.daf_moment,
            max_moment_knm: o.max_moment_knm,
            outcome_json: serde_json::to_string(o).expect("outcome serialises"),
        })
        .collect();
    Completion {
        verdict: gov.verdict.as_str().to_string(),
        summary_json: serde_json::to_string(&summary).expect("summary serialises"),
        results,
        permit,
    }
}
