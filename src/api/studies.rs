//! `/v1/capacity-studies`: submit a study (202 + `Location`), poll it (progress: crossings done
//! of the crossings expected), fetch its result in the same body once succeeded, cancel it,
//! list them; and `/v1/bridges/{id}/card`, the latest succeeded study's card for a bridge. Submission plans
//! and prices every line's most demanding assessments first (`jobs::study::admit`), so a study
//! that cannot run is an immediate 422.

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
use crate::store::{
    Admission, Cursor, IdempotentResponse, NewStudy, Status, StoreError, StudyCancel, StudyFilter,
    StudyRecord, timestamp,
};

const BASE: &str = "/v1/capacity-studies";

pub fn routes() -> Routes {
    Routes::new()
        .add("POST", BASE, post(create))
        .add("GET", BASE, get(list))
        .add("GET", "/v1/capacity-studies/{id}", get(show))
        .add("POST", "/v1/capacity-studies/{id}/cancel", post(cancel))
        .add("GET", "/v1/capacity-studies/{id}/report", get(report))
        .add("GET", "/v1/bridges/{id}/card", get(card))
}

#[derive(Serialize)]
struct Links {
    #[serde(rename = "self")]
    this: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    cancel: Option<String>,
    card: String,
    /// The card as a page (once succeeded).
    #[serde(skip_serializing_if = "Option::is_none")]
    report: Option<String>,
}

/// A study as the API shows it.
#[derive(Serialize)]
struct View {
    id: String,
    status: String,
    /// Crossings done of the crossings expected (`cases_expected`): a finished line counts
    /// its whole estimate, a running line its crossings at its last heartbeat; 1 once
    /// succeeded. (Lines done / lines for a study stored without estimates.)
    progress: f64,
    lines_done: i64,
    line_count: i64,
    /// The crossings the study is expected to take: every grid speed GO, one refinement
    /// bracket per lateral position and speed (`study::expected_cases`; convoys on top).
    cases_expected: i64,
    cancel_requested: bool,
    created_at: String,
    started_at: Option<String>,
    finished_at: Option<String>,
    updated_at: String,
    bridge: String,
    submitted_by: Option<String>,
    request: Value,
    error: Option<String>,
    /// Crossings solved and reused so far (finished lines, and running lines at their last
    /// heartbeat).
    cases_solved: i64,
    cases_reused: i64,
    /// The study's result (`study::StudyResult`) once succeeded.
    result: Option<Value>,
    links: Links,
}

fn view(r: &StudyRecord) -> View {
    let base = format!("{BASE}/{}", r.id);
    View {
        id: r.id.clone(),
        status: r.status.clone(),
        progress: if r.status() == Status::Succeeded {
            1.0
        } else if r.cases_expected > 0 {
            r.cases_progressed as f64 / r.cases_expected as f64
        } else if r.line_count > 0 {
            r.lines_done as f64 / r.line_count as f64
        } else {
            0.0
        },
        lines_done: r.lines_done,
        line_count: r.line_count,
        cases_expected: r.cases_expected,
        cancel_requested: r.cancel_requested,
        created_at: r.created_at.clone(),
        started_at: r.started_at.clone(),
        finished_at: r.finished_at.clone(),
        updated_at: r.updated_at.clone(),
        bridge: r.bridge_key.clone(),
        submitted_by: r.created_by.clone(),
        request: serde_json::from_str(&r.request_json).unwrap_or(Value::Null),
        error: r.error.clone(),
        cases_solved: r.cases_solved,
        cases_reused: r.cases_reused,
        result: r
            .result_json
            .as_deref()
            .and_then(|s| serde_json::from_str(s).ok()),
        links: Links {
            cancel: (!r.status().is_terminal()).then(|| format!("{base}/cancel")),
            card: format!("/v1/bridges/{}/card", r.bridge_key),
            report: (r.status() == Status::Succeeded).then(|| format!("{base}/report")),
            this: base,
        },
    }
}

async fn submission(ctx: &ApiContext, body: &Value, owner: &Principal) -> Result<NewStudy, Error> {
    queue_has_room(ctx).await?;
    let req = crate::study::parse_study(&body.to_string())
        .map_err(|e| Error::Validation(name_root_field(e.errors)))?;
    let snapshot = bridge_snapshot(ctx, &req.bridge).await?;
    // Admission plans every assessment of every line (up to the study's assessment limit:
    // seconds at the extreme, `study::admit`), so it runs off the async runtime, with the
    // first line's plan for the bridge's key as permits name it.
    let snap = snapshot.clone();
    let (study, expected, bridge_key) = tokio::task::spawn_blocking(move || {
        let lookup = crate::input::presets::or_snapshot(snap);
        let (study, expected) = crate::jobs::study::admit(&req, &lookup)?;
        let first = &study.lines[0];
        let p = crate::jobs::assessment::plan(&study.request(first, first.speeds_kmh[0]), &lookup)?;
        Ok::<_, crate::input::request::ValidationErrors>((study, expected, p.bridge_key))
    })
    .await
    .map_err(|e| Error::Internal(format!("study admission: {e}")))?
    .map_err(|e| Error::Validation(e.errors))?;
    let crossings = expected
        .iter()
        .map(|&e| e as i64)
        .fold(0i64, i64::saturating_add);
    within_key_share(ctx, crossings, "vehicle_classes")?;
    Ok(NewStudy {
        id: uuid::Uuid::new_v4().to_string(),
        request_json: body.to_string(),
        bridge_spec_json: snapshot
            .as_ref()
            .map(|s| serde_json::to_string(s).expect("spec serialises")),
        bridge_key,
        line_count: study.lines.len() as i64,
        line_case_estimates: expected,
        created_at: timestamp(Utc::now()),
        created_by: Some(owner.key_id.clone()),
    })
}

fn queued_record(s: &NewStudy) -> StudyRecord {
    StudyRecord {
        id: s.id.clone(),
        status: "queued".into(),
        request_json: s.request_json.clone(),
        bridge_spec_json: s.bridge_spec_json.clone(),
        bridge_key: s.bridge_key.clone(),
        line_count: s.line_count,
        lines_done: 0,
        cancel_requested: false,
        error: None,
        result_json: None,
        cases_solved: 0,
        cases_reused: 0,
        cases_expected: s.line_case_estimates.iter().sum::<u64>() as i64,
        cases_progressed: 0,
        created_at: s.created_at.clone(),
        started_at: None,
        finished_at: None,
        updated_at: s.created_at.clone(),
        created_by: s.created_by.clone(),
    }
}

impl Submitted for NewStudy {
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
        ctx.store.create_study(self, idem, admission).await
    }
    fn log_queued(&self) {
        tracing::info!(study = %self.id, "capacity study queued");
    }
}

async fn create(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    headers: HeaderMap,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    submit::create::<NewStudy>(&ctx, &who, &headers, &body).await
}

async fn find(ctx: &ApiContext, id: &str) -> Result<StudyRecord, Error> {
    ctx.store
        .get_study(id)
        .await?
        .ok_or_else(|| Error::not_found("id", format!("no capacity study with id {id:?}")))
}

async fn show(State(ctx): State<ApiContext>, Path(id): Path<String>) -> Result<Response, Error> {
    let r = find(&ctx, &id).await?;
    let resp = axum::Json(view(&r)).into_response();
    Ok(with_retry_after(resp, &ctx, r.status()))
}

async fn cancel(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    let s = find(&ctx, &id).await?;
    may_cancel(
        &who,
        s.created_by.as_deref(),
        &format!("capacity study {id}"),
    )?;
    match ctx
        .store
        .cancel_study(&id, &timestamp(Utc::now()), &who.key_id)
        .await?
    {
        StudyCancel::NotFound => Err(Error::not_found(
            "id",
            format!("no capacity study with id {id:?}"),
        )),
        StudyCancel::Cancelled(r) => Ok((StatusCode::OK, axum::Json(view(&r))).into_response()),
        StudyCancel::Finished(r) => Err(Error::conflict(
            "id",
            format!(
                "capacity study {id} already {}; nothing to cancel",
                r.status
            ),
        )),
    }
}

async fn list(State(ctx): State<ApiContext>, RawQuery(q): RawQuery) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let statuses: Vec<&str> = Status::ALL.iter().map(|s| s.as_str()).collect();
    let status = p.one_of("status", &statuses);
    let bridge = p.str("bridge");
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    let filters = format!("study|{status:?}|{bridge:?}");
    let after: Option<Cursor> = decode_token(token, &filters)?;
    let rows = ctx
        .store
        .list_studies(&StudyFilter {
            status,
            bridge,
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

/// The latest succeeded study's card for bridge `id` (a preset name or registered bridge id,
/// as studies and permits name it).
async fn card(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
    headers: HeaderMap,
) -> Result<Response, Error> {
    let r = super::offline::current_card_study(&ctx, &id).await?;
    if super::html::wants_html(&headers) {
        return card_page(&ctx, &r);
    }
    let result: Value = r
        .result_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok())
        .ok_or_else(|| Error::Internal(format!("study {} has no readable result", r.id)))?;
    Ok(axum::Json(json!({
        "bridge": id,
        "study_id": r.id,
        "finished_at": r.finished_at,
        "request": serde_json::from_str::<Value>(&r.request_json).unwrap_or(Value::Null),
        "card": result.get("card"),
        "classes": result.get("classes"),
    }))
    .into_response())
}

/// The crossing card of a succeeded study as one self-contained page.
async fn report(State(ctx): State<ApiContext>, Path(id): Path<String>) -> Result<Response, Error> {
    let r = find(&ctx, &id).await?;
    if r.status() != Status::Succeeded {
        return Err(Error::not_found(
            "id",
            format!(
                "study {id} has not succeeded (status {}); its card page exists once it has",
                r.status
            ),
        ));
    }
    card_page(&ctx, &r)
}

fn card_page(ctx: &ApiContext, r: &StudyRecord) -> Result<Response, Error> {
    let result: crate::study::StudyResult = r
        .result_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok())
        .ok_or_else(|| Error::Internal(format!("study {} has no readable result", r.id)))?;
    Ok(super::html::page(
        crate::report::card::render_with_reference(
            &r.id,
            &r.bridge_key,
            &result,
            super::offline::card_reference(ctx, r).as_deref(),
        ),
    ))
}
