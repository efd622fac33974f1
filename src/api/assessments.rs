//! `/v1/assessments`: submit a crossing (202 + `Location`), poll it, fetch its result,
//! cancel it, list them. Submission validates everything up front (every case the permit
//! will need), so errors that prevent a job from starting are immediate 4xx responses.

use axum::Extension;
use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use chrono::Utc;
use serde::Serialize;
use serde_json::{Value, json};

use super::error::Error;
use super::extract::{JsonBody, Params, decode_token, keyset_page};
use super::submit::{
    self, Submitted, bridge_snapshot, may_cancel, name_root_field, queue_has_room,
    with_retry_after, within_key_share,
};
use super::{ApiContext, Routes};
use crate::auth::Principal;
use crate::input::request::request_from_value;
use crate::permit::VehicleIdentity;
use crate::store::{
    Admission, AssessmentFilter, AssessmentRecord, CancelOutcome, Cursor, IdempotentResponse,
    NewAssessment, Status, StoreError, timestamp,
};

pub fn routes() -> Routes {
    Routes::new()
        .add("POST", "/v1/assessments", post(create))
        .add("GET", "/v1/assessments", get(list))
        .add("GET", "/v1/assessments/{id}", get(show))
        .add("GET", "/v1/assessments/{id}/result", get(result))
        .add("GET", "/v1/assessments/{id}/report", get(report))
        .add("POST", "/v1/assessments/{id}/cancel", post(cancel))
}

#[derive(Serialize)]
struct Links {
    #[serde(rename = "self")]
    this: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    result: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cancel: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    permit: Option<String>,
}

/// An assessment as the API shows it.
#[derive(Serialize)]
struct View {
    id: String,
    status: String,
    progress: f64,
    attempts: i64,
    cancel_requested: bool,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    updated_at: String,
    bridge: String,
    vehicle: VehicleIdentity,
    speed_kmh: Option<f64>,
    eccentricity_m: f64,
    convoy_count: i64,
    spacing_m: f64,
    current_ms: f64,
    verify_envelope: bool,
    case_count: i64,
    /// The API key id that submitted it.
    submitted_by: Option<String>,
    request: Value,
    error: Option<String>,
    summary: Option<Value>,
    /// The HTML report (once succeeded); `GET` this route, or this resource with
    /// `Accept: text/html`.
    report_href: Option<String>,
    links: Links,
}

fn view(r: &AssessmentRecord) -> View {
    let status = r.status();
    let summary: Option<Value> = r
        .summary_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok());
    let permit = summary
        .as_ref()
        .and_then(|s| s.get("permit_id"))
        .and_then(Value::as_str)
        .map(|p| format!("/v1/permits/{p}"));
    let base = format!("/v1/assessments/{}", r.id);
    View {
        id: r.id.clone(),
        status: r.status.clone(),
        progress: r.progress,
        attempts: r.attempts,
        cancel_requested: r.cancel_requested,
        created_at: r.created_at.clone(),
        started_at: r.started_at.clone(),
        finished_at: r.finished_at.clone(),
        updated_at: r.updated_at.clone(),
        bridge: r.bridge_key.clone(),
        vehicle: VehicleIdentity {
            id: r.vehicle_id.clone(),
            label: r.vehicle_label.clone(),
            class: r.vehicle_class.clone(),
        },
        speed_kmh: r.speed_kmh,
        eccentricity_m: r.eccentricity_m,
        convoy_count: r.convoy_count,
        spacing_m: r.spacing_m,
        current_ms: r.current_ms,
        verify_envelope: r.verify_envelope,
        case_count: r.case_count,
        submitted_by: r.created_by.clone(),
        request: serde_json::from_str(&r.request_json).unwrap_or(Value::Null),
        error: r.error.clone(),
        summary,
        report_href: (status == Status::Succeeded).then(|| format!("{base}/report")),
        links: Links {
            result: (status == Status::Succeeded).then(|| format!("{base}/result")),
            cancel: (!status.is_terminal()).then(|| format!("{base}/cancel")),
            permit,
            this: base,
        },
    }
}

const BASE: &str = "/v1/assessments";

/// Validate a submission into the row to enqueue.
async fn submission(
    ctx: &ApiContext,
    body: &Value,
    owner: &Principal,
) -> Result<NewAssessment, Error> {
    queue_has_room(ctx).await?;
    let req = request_from_value(body.clone())
        .map_err(|e| Error::Validation(name_root_field(e.errors)))?;
    let snapshot = bridge_snapshot(ctx, &req.bridge).await?;
    let lookup = crate::input::presets::or_snapshot(snapshot.clone());
    // Work bounded before a job is queued (crate::limits).
    let p = crate::jobs::admit(&req, &lookup).map_err(|e| Error::Validation(e.errors))?;
    let new = NewAssessment {
        // The body as submitted (the idempotency hash and the view show it).
        request_json: body.to_string(),
        created_by: Some(owner.key_id.clone()),
        ..crate::jobs::assessment::new_assessment(
            &p,
            &req,
            uuid::Uuid::new_v4().to_string(),
            snapshot
                .as_ref()
                .map(|s| serde_json::to_string(s).expect("spec serialises")),
            timestamp(Utc::now()),
        )
    };
    within_key_share(ctx, new.crossings, "verify_envelope")?;
    Ok(new)
}

fn queued_record(a: &NewAssessment) -> AssessmentRecord {
    AssessmentRecord {
        id: a.id.clone(),
        status: "queued".into(),
        request_json: a.request_json.clone(),
        bridge_key: a.bridge_key.clone(),
        vehicle_id: a.vehicle_id.clone(),
        vehicle_label: a.vehicle_label.clone(),
        vehicle_class: a.vehicle_class.clone(),
        convoy_count: a.convoy_count,
        spacing_m: a.spacing_m,
        speed_kmh: a.speed_kmh,
        eccentricity_m: a.eccentricity_m,
        current_ms: a.current_ms,
        verify_envelope: a.verify_envelope,
        case_count: a.case_count,
        progress: 0.0,
        attempts: 0,
        cancel_requested: false,
        error: None,
        verdict: None,
        summary_json: None,
        created_at: a.created_at.clone(),
        started_at: None,
        finished_at: None,
        updated_at: a.created_at.clone(),
        created_by: a.created_by.clone(),
    }
}

impl Submitted for NewAssessment {
    const BASE: &'static str = BASE;
    async fn validate(ctx: &ApiContext, body: &Value, owner: &Principal) -> Result<Self, Error> {
        submission(ctx, body, owner).await
    }
    fn id(&self) -> &str {
        &self.id
    }
    fn queued_view(&self) -> String {
        serde_json::to_string(&view(&queued_record(self))).expect("view serialises")
    }
    async fn queue(
        &self,
        ctx: &ApiContext,
        idem: Option<&IdempotentResponse>,
        admission: &Admission,
    ) -> Result<(), StoreError> {
        ctx.store.create_assessment(self, idem, admission).await
    }
    fn log_queued(&self) {
        tracing::info!(assessment = %self.id, "assessment queued");
    }
}

async fn create(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    headers: HeaderMap,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    submit::create::<NewAssessment>(&ctx, &who, &headers, &body).await
}

async fn find(ctx: &ApiContext, id: &str) -> Result<AssessmentRecord, Error> {
    ctx.store
        .get_assessment(id)
        .await?
        .ok_or_else(|| Error::not_found("id", format!("no assessment with id {id:?}")))
}

async fn show(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, Error> {
    let r = find(&ctx, &id).await?;
    if super::html::wants_html(&headers) && r.status() == Status::Succeeded {
        return report_of(&ctx, &r).await;
    }
    let resp = axum::Json(view(&r)).into_response();
    Ok(with_retry_after(resp, &ctx, r.status()))
}

/// 404 (with `Retry-After` while it may still succeed) unless the job succeeded.
fn require_succeeded(ctx: &ApiContext, r: &AssessmentRecord) -> Result<(), Response> {
    let status = r.status();
    if status == Status::Succeeded {
        return Ok(());
    }
    let id = &r.id;
    let message = if status.is_terminal() {
        format!("assessment {id} ended {}; it has no result", r.status)
    } else {
        format!(
            "assessment {id} is {}; poll GET /v1/assessments/{id} until it succeeded",
            r.status
        )
    };
    let resp = Error::not_found("id", message).into_response();
    Err(with_retry_after(resp, ctx, status))
}

/// The HTML report of a succeeded assessment: its summary and its governing case's outcome.
async fn report(State(ctx): State<ApiContext>, Path(id): Path<String>) -> Result<Response, Error> {
    let r = find(&ctx, &id).await?;
    report_of(&ctx, &r).await
}

async fn report_of(ctx: &ApiContext, r: &AssessmentRecord) -> Result<Response, Error> {
    if let Err(resp) = require_succeeded(ctx, r) {
        return Ok(resp);
    }
    let unreadable = |what: &str, e: serde_json::Error| {
        Error::Internal(format!("stored {what} of {} unreadable: {e}", r.id))
    };
    let summary: crate::plan::Summary =
        serde_json::from_str(r.summary_json.as_deref().unwrap_or("null"))
            .map_err(|e| unreadable("summary", e))?;
    let stored = ctx
        .store
        .get_case(&r.id, None)
        .await?
        .ok_or_else(|| Error::Internal(format!("assessment {} has no governing case", r.id)))?;
    let governing: crate::fem::Outcome =
        serde_json::from_str(&stored.outcome_json).map_err(|e| unreadable("outcome", e))?;
    let html = crate::report::assessment::render(&crate::report::assessment::Assessment {
        id: Some(&r.id),
        summary: &summary,
        governing: &governing,
    });
    Ok(super::html::page(html))
}

async fn result(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
    RawQuery(q): RawQuery,
) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let case = p.int_in("case", 0, 10_000);
    p.finish()?;
    let r = find(&ctx, &id).await?;
    if let Err(resp) = require_succeeded(&ctx, &r) {
        return Ok(resp);
    }
    let stored = ctx.store.get_case(&id, case).await?.ok_or_else(|| {
        Error::not_found(
            "case",
            format!(
                "assessment {id} has cases 0 to {}",
                (r.case_count - 1).max(0)
            ),
        )
    })?;
    let mut v: Value = serde_json::from_str(&stored.outcome_json)
        .map_err(|e| Error::Internal(format!("stored outcome unreadable: {e}")))?;
    if let Value::Object(m) = &mut v {
        m.insert("assessment_id".into(), Value::String(id.clone()));
        m.insert(
            "case".into(),
            json!({"index": stored.case_index, "label": stored.case_label, "governing": stored.governing}),
        );
    }
    Ok(axum::Json(v).into_response())
}

async fn cancel(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    // Planners cancel their own jobs; approvers any. The owner never changes, so checking
    // before the cancel is not racy.
    let job = find(&ctx, &id).await?;
    may_cancel(&who, job.created_by.as_deref(), &format!("assessment {id}"))?;
    match ctx
        .store
        .cancel(&id, &timestamp(Utc::now()), &who.key_id)
        .await?
    {
        CancelOutcome::NotFound => Err(Error::not_found(
            "id",
            format!("no assessment with id {id:?}"),
        )),
        CancelOutcome::Cancelled(r) => Ok(axum::Json(view(&r)).into_response()),
        CancelOutcome::Requested(r) => {
            ctx.jobs.cancel_local(&id);
            let resp = (StatusCode::ACCEPTED, axum::Json(view(&r))).into_response();
            Ok(with_retry_after(resp, &ctx, r.status()))
        }
        CancelOutcome::Finished(r) => Err(Error::conflict(
            "id",
            format!("assessment {id} already {}; nothing to cancel", r.status),
        )),
    }
}

async fn list(State(ctx): State<ApiContext>, RawQuery(q): RawQuery) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let statuses: Vec<&str> = Status::ALL.iter().map(|s| s.as_str()).collect();
    let status = p.one_of("status", &statuses);
    let bridge = p.str("bridge");
    let verdict = p.one_of("verdict", &["GO", "NO-GO"]);
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    let filters = format!("{status:?}|{bridge:?}|{verdict:?}");
    let after: Option<Cursor> = decode_token(token, &filters)?;
    let rows = ctx
        .store
        .list_assessments(&AssessmentFilter {
            status,
            bridge,
            verdict,
            after,
            limit: limit + 1,
        })
        .await?;
    let (shown, next) = keyset_page(&rows, limit, &filters, |r| Cursor {
        t: r.created_at.clone(),
        id: r.id.clone(),
    });
    let items: Vec<View> = shown.iter().map(view).collect();
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}
