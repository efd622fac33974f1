//! What every submitted resource (an assessment, a capacity study) shares: the one create
//! path ([`create`]: `Idempotency-Key` reserved, the submission validated and priced, queued
//! with its 202 stored for replay in the same transaction, the key released on any error), the
//! admission limits a store applies as it queues, the 202 with `Location` and `Retry-After`,
//! a poll's `Retry-After`, and who may cancel. A resource file says only what it submits
//! ([`Submitted`]); neither resource file imports the other.

use std::future::Future;

use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use chrono::Utc;
use serde_json::Value;

use super::ApiContext;
use super::error::Error;
use crate::auth::{Principal, Role};
use crate::input::request::{BridgeRef, BridgeSpec, FieldError};
use crate::permit::short_hash;
use crate::store::{Admission, IdempotentResponse, Reservation, Status, StoreError, timestamp};

/// A resource a client submits: how its body becomes the row to queue, how the queued row
/// shows in the 202 (and in a replay of it), and how the store queues it.
pub(super) trait Submitted: Sized + Send + Sync {
    /// The collection's path; the 202's `Location` is `{BASE}/{id}`.
    const BASE: &'static str;
    /// Validate and price `body` into the row to queue (every error a 4xx, before queueing).
    fn validate(
        ctx: &ApiContext,
        body: &Value,
        owner: &Principal,
    ) -> impl Future<Output = Result<Self, Error>> + Send;
    fn id(&self) -> &str;
    /// The 202's body: the resource as a poll shows it, queued.
    fn queued_view(&self) -> String;
    /// Queue it, with the 202 to replay for its key (if any), within `admission`.
    fn queue(
        &self,
        ctx: &ApiContext,
        idem: Option<&IdempotentResponse>,
        admission: &Admission,
    ) -> impl Future<Output = Result<(), StoreError>> + Send;
    /// The log line once it is queued.
    fn log_queued(&self);
}

/// The one create path of every submitted resource: an `Idempotency-Key` is reserved first
/// (a replay answers with the stored 202; the same key with another body is a 422, one still
/// in flight a 409), then the submission is validated and queued, its 202 stored with the key
/// in the same transaction; on any error the key is released.
pub(super) async fn create<S: Submitted>(
    ctx: &ApiContext,
    who: &Principal,
    headers: &HeaderMap,
    body: &Value,
) -> Result<Response, Error> {
    let key = idempotency_key(headers)?;
    if let Some(replay) = reserve(ctx, who, key.as_deref(), body, S::BASE).await? {
        return Ok(replay);
    }
    let outcome = async {
        let new = S::validate(ctx, body, who).await?;
        let text = new.queued_view();
        let idem = key.as_ref().map(|k| IdempotentResponse {
            principal: who.key_id.clone(),
            key: k.clone(),
            status: 202,
            body: text.clone(),
        });
        new.queue(ctx, idem.as_ref(), &admission(ctx))
            .await
            .map_err(|e| refused(ctx, e))?;
        Ok::<_, Error>((new, text))
    }
    .await;
    match outcome {
        Ok((new, text)) => {
            ctx.jobs.wake();
            new.log_queued();
            Ok(accepted(ctx, S::BASE, new.id(), text, false))
        }
        Err(e) => {
            if let Some(key) = &key {
                ctx.store.release_idempotency_key(&who.key_id, key).await?;
            }
            Err(e)
        }
    }
}

/// `Retry-After` on a poll's answer while the job may still change.
pub(super) fn with_retry_after(mut resp: Response, ctx: &ApiContext, status: Status) -> Response {
    if !status.is_terminal() {
        resp.headers_mut().insert(
            header::RETRY_AFTER,
            HeaderValue::from(ctx.config.retry_after_s),
        );
    }
    resp
}

/// 202 Accepted with `Location: {base}/{id}` and `Retry-After` (assessments and studies).
fn accepted(ctx: &ApiContext, base: &str, id: &str, body: String, replayed: bool) -> Response {
    let mut r = (StatusCode::ACCEPTED, body).into_response();
    let h = r.headers_mut();
    h.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    if let Ok(v) = HeaderValue::from_str(&format!("{base}/{id}")) {
        h.insert(header::LOCATION, v);
    }
    h.insert(
        header::RETRY_AFTER,
        HeaderValue::from(ctx.config.retry_after_s),
    );
    if replayed {
        h.insert("idempotent-replayed", HeaderValue::from_static("true"));
    }
    r
}

/// Root-level serde errors have no path; name the field from the message when it does.
pub(super) fn name_root_field(mut errs: Vec<FieldError>) -> Vec<FieldError> {
    for e in &mut errs {
        if e.field.is_empty() {
            let quoted = e.message.split('`').nth(1).map(str::to_string);
            e.field = match quoted {
                Some(f)
                    if e.message.starts_with("missing field")
                        || e.message.starts_with("unknown field") =>
                {
                    f
                }
                _ => "body".into(),
            };
        }
    }
    errs
}

/// The longest `Idempotency-Key` header value accepted, in bytes as sent (openapi.yaml's
/// `maxLength`).
const MAX_IDEMPOTENCY_KEY_LEN: usize = 255;

fn idempotency_key(headers: &HeaderMap) -> Result<Option<String>, Error> {
    let Some(v) = headers.get("idempotency-key") else {
        return Ok(None);
    };
    let bad = || {
        Error::bad_param(
            "Idempotency-Key",
            format!(
                "must be 1 to {MAX_IDEMPOTENCY_KEY_LEN} characters as sent: visible ASCII, optionally in double quotes"
            ),
        )
    };
    let s = v.to_str().map_err(|_| bad())?;
    // The published limit (openapi.yaml: minLength 1, maxLength 255) is on the value as
    // received, so it is checked before the quotes come off: a 257-character `"…"` is refused,
    // not accepted as the 255 characters inside it. (Whitespace around the value is not part
    // of it, RFC 9110 section 5.5; hyper has already dropped it.)
    if s.is_empty() || s.len() > MAX_IDEMPOTENCY_KEY_LEN {
        return Err(bad());
    }
    // Structured-header form `"key"` or a bare token; both accepted.
    let s = s.trim().trim_matches('"');
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(bad());
    }
    Ok(Some(s.to_string()))
}

/// Reserve an `Idempotency-Key` for `body` (none: nothing to do). `Some(response)`: the
/// stored 202 of the first request with this key and body, replayed (under `base`).
async fn reserve(
    ctx: &ApiContext,
    who: &Principal,
    key: Option<&str>,
    body: &Value,
    base: &str,
) -> Result<Option<Response>, Error> {
    let Some(key) = key else {
        return Ok(None);
    };
    // serde_json's maps are ordered by key, so this string is canonical.
    let hash = short_hash(body.to_string().as_bytes(), 16);
    match ctx
        .store
        .reserve_idempotency_key(&who.key_id, key, &hash, &timestamp(Utc::now()))
        .await?
    {
        Reservation::Reserved => Ok(None),
        Reservation::Replay { body, .. } => {
            let id = serde_json::from_str::<Value>(&body)
                .ok()
                .and_then(|v| v.get("id").and_then(Value::as_str).map(str::to_string))
                .unwrap_or_default();
            Ok(Some(accepted(ctx, base, &id, body, true)))
        }
        Reservation::Mismatch => Err(Error::KeyReused(format!(
            "key {key:?} was used with a different body; use a new key for a new request"
        ))),
        Reservation::InFlight => Err(Error::conflict(
            "Idempotency-Key",
            format!("a request with key {key:?} is still being processed; retry later"),
        )),
    }
}

/// Back-pressure: a full queue refuses new work before any of it is planned. (The store
/// checks again in the transaction that queues it, [`admission`]: this early check only spares
/// the planning.)
pub(super) async fn queue_has_room(ctx: &ApiContext) -> Result<(), Error> {
    let queued = ctx.store.queued_count().await?;
    if queued >= ctx.config.max_queued as i64 {
        return Err(queue_full(ctx, queued));
    }
    Ok(())
}

fn queue_full(ctx: &ApiContext, queued: i64) -> Error {
    Error::Overloaded {
        message: format!(
            "{queued} jobs are queued; the queue-depth limit is {} (PONTOON_MAX_QUEUED): retry later",
            ctx.config.max_queued
        ),
        retry_after_s: ctx.config.queue_full_retry_after_s,
    }
}

/// What a submission must fit when the store queues it.
fn admission(ctx: &ApiContext) -> Admission {
    Admission {
        max_queued: i64::try_from(ctx.config.max_queued).unwrap_or(i64::MAX),
        max_key_crossings: i64::try_from(ctx.config.max_key_crossings).unwrap_or(i64::MAX),
    }
}

/// A store error of a submission as the API answers it: a full queue is a 503, a key that
/// holds its share a 429, both with `Retry-After`.
fn refused(ctx: &ApiContext, e: StoreError) -> Error {
    match e {
        StoreError::QueueFull { queued, .. } => queue_full(ctx, queued),
        StoreError::KeyQueueFull {
            held,
            adding,
            limit,
        } => Error::KeyQueueFull {
            message: format!(
                "this key holds {held} crossings queued or running and this submission adds up to {adding}; one key may hold {limit} (PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY): retry when some of its work has finished"
            ),
            retry_after_s: ctx.config.queue_full_retry_after_s,
        },
        e => e.into(),
    }
}

/// A submission that alone needs more crossings than one key may hold can never be admitted:
/// a 422 naming `field`, before it is queued.
pub(super) fn within_key_share(ctx: &ApiContext, crossings: i64, field: &str) -> Result<(), Error> {
    let limit = ctx.config.max_key_crossings;
    if u64::try_from(crossings).unwrap_or(u64::MAX) > limit {
        return Err(Error::Validation(vec![crate::input::request::FieldError {
            field: field.into(),
            message: format!(
                "the submission needs up to {crossings} crossings; one key may hold at most {limit} queued or running (PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY)"
            ),
        }]));
    }
    Ok(())
}

/// A named bridge that is not a preset may be a registered one: its stored spec (snapshotted
/// with the job), fetched before the synchronous validation.
pub(super) async fn bridge_snapshot(
    ctx: &ApiContext,
    bridge: &BridgeRef,
) -> Result<Option<BridgeSpec>, Error> {
    if let BridgeRef::Named(name) = bridge
        && crate::input::presets::bridge(name).is_none()
        && let Some(b) = ctx.store.get_bridge(name).await?
    {
        return Ok(Some(serde_json::from_str(&b.spec_json).map_err(|e| {
            Error::Internal(format!("stored bridge {name} unreadable: {e}"))
        })?));
    }
    Ok(None)
}

/// Planners cancel their own jobs; approvers any.
pub(super) fn may_cancel(who: &Principal, owner: Option<&str>, what: &str) -> Result<(), Error> {
    if !who.may(Role::Approver) && owner != Some(who.key_id.as_str()) {
        return Err(Error::Forbidden(format!(
            "{what} was submitted by another key; a planner may cancel only its own jobs (an approver may cancel any)"
        )));
    }
    Ok(())
}
