//! An assessment job's pure steps, from its stored request to what it stores: the planner's
//! plan with the names permits will use ([`AssessmentPlan`]), and from the solved cases to the
//! summary, per-case results and permit. No I/O: the API uses [`plan`] to validate a
//! submission, the worker uses it again on the stored request, then the planner's `execute`
//! and [`completion`]. (The planner itself is the top-level `plan`; a study's job steps are
//! `jobs::study`.)

use chrono::{DateTime, Utc};

use crate::fem::Verdict;
use crate::input::request::{BridgeSpec, ScenarioRequest, ValidationErrors};
use crate::permit::{self, VehicleIdentity};
use crate::plan::{Solved, summarise};
use crate::store::{CaseResult, Completion, NewAssessment, PermitRecord, timestamp};

/// A validated job: the planner's cases and the names permits will use.
#[derive(Debug, Clone)]
pub struct AssessmentPlan {
    pub plan: crate::plan::Plan,
    /// [`permit::bridge_hash`] of the bridge as assessed.
    pub bridge_hash: String,
    pub bridge_key: String,
    pub vehicle: VehicleIdentity,
}

impl std::ops::Deref for AssessmentPlan {
    type Target = crate::plan::Plan;
    fn deref(&self) -> &crate::plan::Plan {
        &self.plan
    }
}

/// Validate `request` (named bridges resolved by `lookup`) and plan every case it implies.
pub fn plan(
    request: &ScenarioRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<AssessmentPlan, ValidationErrors> {
    let plan = crate::plan::plan_with(request, lookup)?;
    let scenario = plan.requested();
    let unit = &scenario.vehicles[..plan.request.vehicles.len().min(scenario.vehicles.len())];
    Ok(AssessmentPlan {
        bridge_key: permit::bridge_key(&plan.request, &scenario.bridge),
        vehicle: permit::vehicle_identity(unit),
        bridge_hash: permit::bridge_hash(&scenario.bridge),
        plan,
    })
}

/// Everything a succeeded job stores.
pub fn completion(
    plan: &AssessmentPlan,
    solved: &Solved,
    assessment_id: &str,
    permit_id: String,
    now: DateTime<Utc>,
    validity: std::time::Duration,
) -> Completion {
    let g = solved.governing;
    let gov = &solved.governing().outcome;
    let mut summary = summarise(plan, solved);
    let coverage = permit::coverage(&plan.request).map(|c| permit::Coverage {
        condition: plan.condition.map(|c| c.as_str().to_string()),
        bridge_hash: Some(plan.bridge_hash.clone()),
        robust: permit::RobustCoverage::of(&summary),
        ..c
    });
    let (permit, no_permit_reason) = if summary.verdict == Verdict::NoGo {
        let reason = match &solved.robust {
            Some(r) if gov.verdict == Verdict::Go => r.reason.clone(),
            _ if g == 0 => format!("NO-GO: {}", gov.verdict_reason),
            _ => format!(
                "NO-GO in bounding case \"{}\": {}",
                solved.cases[g].case.label, gov.verdict_reason
            ),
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
            Some(cov) if cov.robust.is_none() => (
                None,
                Some("the verdict was not checked across the uncertain inputs (no input of the box varies), so no permit can rest on it".into()),
            ),
            Some(cov) => (
                Some(permit_record(
                    plan,
                    cov,
                    (summary.robust_utilisation(), gov.freeboard_limit),
                    assessment_id,
                    permit_id,
                    now,
                    validity,
                )),
                None,
            ),
        }
    };
    summary.permit_id = permit.as_ref().map(|p| p.id.clone());
    summary.no_permit_reason = no_permit_reason;
    let results = solved
        .cases
        .iter()
        .map(|sc| {
            let (c, o) = (&sc.case, &sc.outcome);
            CaseResult {
                case_index: c.index as i64,
                case_label: c.label.clone(),
                governing: c.index == g,
                speed_kmh: c.speed_kmh,
                spacing_m: sc.spacing_m,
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
            }
        })
        .collect();
    Completion {
        verdict: gov.verdict.as_str().to_string(),
        summary_json: serde_json::to_string(&summary).expect("summary serialises"),
        results,
        permit,
    }
}

/// The permit row for a GO of `plan` covering `cov`, with the governing `(utilisation, limit)`
/// — for an assessment job, and for each permit a capacity study issues.
pub fn permit_record(
    plan: &AssessmentPlan,
    cov: permit::Coverage,
    (utilisation, limit): (f64, f64),
    assessment_id: &str,
    permit_id: String,
    now: DateTime<Utc>,
    validity: std::time::Duration,
) -> PermitRecord {
    let valid_until =
        now + chrono::Duration::from_std(validity).unwrap_or_else(|_| chrono::Duration::hours(72));
    let max_vehicles = cov.vehicle_counts.iter().copied().max().unwrap_or(1);
    PermitRecord {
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
        freeboard_utilisation: utilisation,
        freeboard_limit: limit,
        coverage_json: serde_json::to_string(&cov).expect("coverage serialises"),
        issued_at: timestamp(now),
        valid_until: timestamp(valid_until),
        seal: Default::default(),
    }
}

/// The queue row of an assessment of `req` planned as `p` (`request_json`: the body as
/// submitted); `created_by` is left for the caller.
pub fn new_assessment(
    p: &AssessmentPlan,
    req: &ScenarioRequest,
    id: String,
    bridge_spec_json: Option<String>,
    created_at: String,
) -> NewAssessment {
    let requested = p.requested();
    NewAssessment {
        id,
        request_json: serde_json::to_string(req).expect("request serialises"),
        bridge_spec_json,
        bridge_key: p.bridge_key.clone(),
        vehicle_id: p.vehicle.id.clone(),
        vehicle_label: p.vehicle.label.clone(),
        vehicle_class: p.vehicle.class.clone(),
        convoy_count: req.convoy.map_or(1, |c| c.count.max(1)) as i64,
        spacing_m: requested.spacing_m,
        // The requested case's speed as given (or as its condition filled it), not m/s · 3.6.
        speed_kmh: (requested.mode == crate::fem::model::Mode::Dynamic)
            .then(|| p.cases[0].0.speed_kmh.unwrap_or(requested.speed_ms * 3.6)),
        eccentricity_m: requested.eccentricity_m,
        current_ms: permit::current_ms(req),
        verify_envelope: permit::verifies_envelope(req),
        case_count: p.cases.len() as i64,
        created_at,
        created_by: None,
        crossings: (p.cases.len() + p.refinement_bound().iter().map(|r| r.1).sum::<usize>()) as i64,
    }
}
