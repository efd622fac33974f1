//! `/v1/webhooks`: subscriptions to the event log (approver only), each with its secret shown
//! once (at creation and rotation), and its delivery log with every attempt and manual
//! redelivery. A subscription's `url` is checked here against the allow-list and, when it is
//! an address, the classifier (`webhook::target`); a name's addresses are checked at each
//! attempt (`webhook::http`).

use axum::Extension;
use axum::extract::{Path, RawQuery, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use chrono::Utc;
use serde::Deserialize;
use serde_json::{Value, json};

use super::error::Error;
use super::extract::{JsonBody, Params, decode_token, keyset_page};
use super::{ApiContext, Routes};
use crate::auth::Principal;
use crate::input::request::FieldError;
use crate::limits::{
    MAX_WEBHOOK_ATTEMPTS, MAX_WEBHOOK_DESCRIPTION_CHARS, MAX_WEBHOOKS, MAX_WEBHOOKS_PER_KEY,
};
use crate::store::{
    DeliveryRecord, EVENT_TYPES, Redelivery, Webhook, WebhookCreated, WebhookRecord, timestamp,
};
use crate::webhook::{sign, target};

pub fn routes() -> Routes {
    Routes::new()
        .add("POST", "/v1/webhooks", post(create))
        .add("GET", "/v1/webhooks", get(list))
        .add("GET", "/v1/webhooks/{id}", get(show))
        .add("DELETE", "/v1/webhooks/{id}", axum::routing::delete(delete))
        .add("POST", "/v1/webhooks/{id}/rotate-secret", post(rotate))
        .add("GET", "/v1/webhooks/{id}/deliveries", get(deliveries))
        .add(
            "POST",
            "/v1/webhooks/{id}/deliveries/{delivery_id}/redeliver",
            post(redeliver),
        )
}

fn field(f: &str, m: impl Into<String>) -> FieldError {
    FieldError {
        field: f.into(),
        message: m.into(),
    }
}

fn view(w: &Webhook) -> Value {
    let r = &w.record;
    json!({
        "id": r.id,
        "url": r.url,
        "event_types": w.event_types,
        "description": r.description,
        "created_at": r.created_at,
        "created_by": r.created_by,
        "updated_at": r.updated_at,
        "links": {
            "self": format!("/v1/webhooks/{}", r.id),
            "deliveries": format!("/v1/webhooks/{}/deliveries", r.id),
            "rotate_secret": format!("/v1/webhooks/{}/rotate-secret", r.id),
        },
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NewWebhook {
    url: String,
    event_types: Vec<String>,
    #[serde(default)]
    description: Option<String>,
}

/// The subscription a body asks for, or every field's error.
fn validate(ctx: &ApiContext, body: Value) -> Result<NewWebhook, Error> {
    let mut nw: NewWebhook = serde_path_to_error::deserialize(body).map_err(|e| {
        let path = e.path().to_string();
        Error::Validation(vec![field(
            if path == "." { "body" } else { &path },
            e.inner().to_string(),
        )])
    })?;
    let mut errors = Vec::new();
    match target::parse(&nw.url) {
        Err(m) => errors.push(field("url", m)),
        Ok(d) => match target::AllowList::new(&ctx.config.webhooks.allowed_hosts) {
            Err(m) => return Err(Error::Internal(m)),
            Ok(allow) => {
                if let Some(m) = allow.refusal(&d) {
                    errors.push(field("url", m));
                }
            }
        },
    }
    if nw.event_types.is_empty() || nw.event_types.len() > EVENT_TYPES.len() {
        errors.push(field(
            "event_types",
            format!(
                "give 1 to {} event types, of: {}",
                EVENT_TYPES.len(),
                EVENT_TYPES.join(", ")
            ),
        ));
    }
    for (i, t) in nw.event_types.iter().enumerate() {
        if !EVENT_TYPES.contains(&t.as_str()) {
            errors.push(field(
                &format!("event_types[{i}]"),
                format!("must be one of {}, got {t:?}", EVENT_TYPES.join(", ")),
            ));
        }
    }
    nw.event_types.sort();
    nw.event_types.dedup();
    if let Some(d) = &nw.description
        && d.chars().count() > MAX_WEBHOOK_DESCRIPTION_CHARS
    {
        errors.push(field(
            "description",
            format!(
                "at most {MAX_WEBHOOK_DESCRIPTION_CHARS} characters, got {}",
                d.chars().count()
            ),
        ));
    }
    if errors.is_empty() {
        Ok(nw)
    } else {
        Err(Error::Validation(errors))
    }
}

async fn create(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    let nw = validate(&ctx, body)?;
    let now = timestamp(Utc::now());
    let secret = sign::new_secret();
    let w = Webhook {
        record: WebhookRecord {
            id: format!("wh_{}", uuid::Uuid::new_v4().simple()),
            url: nw.url,
            description: nw.description,
            secret: secret.clone(),
            created_at: now.clone(),
            created_by: actor.key_id.clone(),
            updated_at: now,
        },
        event_types: nw.event_types,
    };
    match ctx
        .store
        .create_webhook(&w, MAX_WEBHOOKS_PER_KEY, MAX_WEBHOOKS)
        .await?
    {
        WebhookCreated::Created => {}
        WebhookCreated::TooMany {
            held,
            limit,
            per_key,
        } => {
            let whose = if per_key {
                "this key holds"
            } else {
                "the service holds"
            };
            return Err(Error::Validation(vec![field(
                "url",
                format!(
                    "{whose} {held} webhook subscriptions, the most allowed ({limit}); delete one first"
                ),
            )]));
        }
    }
    tracing::info!(webhook = %w.record.id, by = %actor.key_id, "webhook subscription created");
    let mut v = view(&w);
    v["secret"] = Value::String(secret);
    let location = format!("/v1/webhooks/{}", w.record.id);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        axum::Json(v),
    )
        .into_response())
}

async fn find(ctx: &ApiContext, id: &str) -> Result<Webhook, Error> {
    ctx.store
        .get_webhook(id)
        .await?
        .ok_or_else(|| Error::not_found("id", format!("no webhook subscription with id {id:?}")))
}

async fn show(State(ctx): State<ApiContext>, Path(id): Path<String>) -> Result<Response, Error> {
    Ok(axum::Json(view(&find(&ctx, &id).await?)).into_response())
}

async fn list(State(ctx): State<ApiContext>, RawQuery(q): RawQuery) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    let after: Option<String> = decode_token(token, "webhooks")?;
    let rows = ctx.store.list_webhooks(after.as_deref(), limit + 1).await?;
    let (shown, next) = keyset_page(&rows, limit, "webhooks", |w| w.record.id.clone());
    let items: Vec<Value> = shown.iter().map(view).collect();
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}

async fn delete(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    if !ctx
        .store
        .delete_webhook(&id, &timestamp(Utc::now()), &actor.key_id)
        .await?
    {
        return Err(Error::not_found(
            "id",
            format!("no webhook subscription with id {id:?}"),
        ));
    }
    Ok(StatusCode::NO_CONTENT.into_response())
}

async fn rotate(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    let secret = sign::new_secret();
    let w = ctx
        .store
        .rotate_webhook_secret(&id, &secret, &timestamp(Utc::now()), &actor.key_id)
        .await?
        .ok_or_else(|| Error::not_found("id", format!("no webhook subscription with id {id:?}")))?;
    let mut v = view(&w);
    v["secret"] = Value::String(secret);
    Ok(axum::Json(v).into_response())
}

fn delivery_view(d: &DeliveryRecord, attempts: Vec<Value>) -> Value {
    json!({
        "id": d.id,
        "webhook_id": d.webhook_id,
        "event_seq": d.event_seq,
        "event_type": d.event_type,
        "status": d.status,
        "attempt_count": d.attempts,
        "next_attempt_at": (d.status == "queued").then_some(&d.next_attempt_at),
        "created_at": d.created_at,
        "finished_at": d.finished_at,
        "attempts": attempts,
        "links": {
            "redeliver": format!("/v1/webhooks/{}/deliveries/{}/redeliver", d.webhook_id, d.id),
        },
    })
}

async fn with_attempts(ctx: &ApiContext, rows: &[DeliveryRecord]) -> Result<Vec<Value>, Error> {
    let ids: Vec<String> = rows.iter().map(|d| d.id.clone()).collect();
    let attempts = ctx
        .store
        .delivery_attempts(&ids, i64::from(MAX_WEBHOOK_ATTEMPTS))
        .await?;
    Ok(rows
        .iter()
        .map(|d| {
            let mine = attempts
                .iter()
                .filter(|a| a.delivery_id == d.id)
                .map(|a| {
                    json!({
                        "attempt": a.attempt,
                        "at": a.at,
                        "duration_ms": a.duration_ms,
                        "http_status": a.http_status,
                        "error": a.error,
                    })
                })
                .collect();
            delivery_view(d, mine)
        })
        .collect())
}

async fn deliveries(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
    RawQuery(q): RawQuery,
) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    find(&ctx, &id).await?;
    let filters = format!("deliveries|{id}");
    let before: Option<(String, String)> = decode_token(token, &filters)?;
    let rows = ctx
        .store
        .list_deliveries(
            &id,
            before.as_ref().map(|(t, i)| (t.as_str(), i.as_str())),
            limit + 1,
        )
        .await?;
    let (shown, next) = keyset_page(&rows, limit, &filters, |d| {
        (d.created_at.clone(), d.id.clone())
    });
    let items = with_attempts(&ctx, shown).await?;
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}

async fn redeliver(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    Path((id, delivery_id)): Path<(String, String)>,
) -> Result<Response, Error> {
    find(&ctx, &id).await?;
    match ctx
        .store
        .redeliver(&id, &delivery_id, &timestamp(Utc::now()), &actor.key_id)
        .await?
    {
        Redelivery::Queued(d) => {
            let v = with_attempts(&ctx, std::slice::from_ref(&d)).await?;
            Ok((StatusCode::ACCEPTED, axum::Json(v[0].clone())).into_response())
        }
        Redelivery::Running(_) => Err(Error::conflict(
            "delivery_id",
            "this delivery is being attempted right now; redeliver it once the attempt is logged",
        )),
        Redelivery::NotFound => Err(Error::not_found(
            "delivery_id",
            format!("no delivery {delivery_id:?} of webhook {id:?}"),
        )),
    }
}
