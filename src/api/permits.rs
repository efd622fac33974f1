//! `/v1/permits`: the crossing permits GO assessments issued, and `check`, which answers
//! whether a valid permit covers a crossing (using [`crate::permit::Coverage::check`]) or
//! what to POST to get one assessed.
//!
//! Every permit is signed ([`crate::signing`]); `check` verifies the signature of a permit
//! before honouring it, and refuses with a reason one whose row was altered or inserted
//! without a valid signature. `GET /v1/permits/{id}/document` exports the signed document,
//! `GET /v1/permit-signing-key` publishes the public key, and `POST /v1/permits/{id}/revoke`
//! (approver) records a signed revocation.

use axum::Extension;
use axum::extract::{Path, RawQuery, State};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use chrono::Utc;
use serde_json::{Value, json};

use super::error::Error;
use super::extract::{JsonBody, Params, decode_token, keyset_page};
use super::{ApiContext, Routes};
use crate::auth::Principal;
use crate::input::request::MAX_SPEED_KMH;
use crate::permit::{Crossing, Held};
use crate::signing::{Keyring, KnownKey};
use crate::store::{Cursor, PermitFilter, PermitQuery, PermitRecord, timestamp};

pub fn routes() -> Routes {
    Routes::new()
        .add("GET", "/v1/permits", get(list))
        .add("GET", "/v1/permits/check", get(check))
        .add("GET", "/v1/permits/{id}", get(show))
        .add("GET", "/v1/permits/{id}/document", get(document))
        .add("GET", "/v1/permits/{id}/page", get(page))
        .add("POST", "/v1/permits/{id}/revoke", post(revoke))
        .add("GET", "/v1/permit-signing-key", get(signing_key))
}

/// The keys `permits` (and their revocations) name, from the keyring every node registers its
/// signing key in: read afresh for each request, so a revoked key is refused from its commit.
pub(super) async fn keyring<'a>(
    ctx: &ApiContext,
    permits: impl IntoIterator<Item = &'a PermitRecord>,
) -> Result<Keyring, Error> {
    let mut ids: Vec<&str> = permits
        .into_iter()
        .flat_map(|p| [&p.seal.signing_key_id, &p.seal.revocation_key_id])
        .filter_map(|k| k.as_deref())
        .collect();
    ids.sort_unstable();
    ids.dedup();
    let mut ring = Keyring::default();
    for id in ids {
        let Some(k) = ctx.store.signing_key(id).await? else {
            continue;
        };
        let Ok(public) = crate::signing::parse_public_key(&k.public_key) else {
            tracing::warn!(key = %id, "a stored signing key is not a public key");
            continue;
        };
        ring.keys.insert(
            k.key_id,
            KnownKey {
                public,
                revoked_at: k.revoked_at,
            },
        );
    }
    Ok(ring)
}

fn view(keys: &Keyring, p: &PermitRecord, now: &str) -> Value {
    let signature = match keys.verify(p) {
        Ok(()) => json!({"key_id": p.seal.signing_key_id, "valid": true}),
        Err(why) => json!({"key_id": p.seal.signing_key_id, "valid": false, "problem": why}),
    };
    let coverage: Value = serde_json::from_str(&p.coverage_json).unwrap_or(Value::Null);
    json!({
        "id": p.id,
        "bridge": p.bridge_key,
        "vehicle": {"id": p.vehicle_id, "label": p.vehicle_label, "class": p.vehicle_class},
        "min_speed_kmh": p.min_speed_kmh,
        "max_speed_kmh": p.max_speed_kmh,
        "speed_grid_kmh": coverage.get("speed_grid_kmh"),
        "min_spacing_m": p.spacing_m,
        "spacing_m": p.spacing_m,
        "spacing_rule": "a column of more than one vehicle is covered at exactly spacing_m, and only with one of vehicle_counts repetitions",
        "max_vehicles": p.max_vehicles,
        "vehicle_counts": coverage.get("vehicle_counts"),
        "min_eccentricity_m": p.min_eccentricity_m,
        "max_eccentricity_m": p.max_eccentricity_m,
        "min_current_ms": p.min_current_ms,
        "max_current_ms": p.max_current_ms,
        "condition": coverage.get("condition"),
        "freeboard_utilisation": p.freeboard_utilisation,
        "freeboard_limit": p.freeboard_limit,
        "robust": coverage.get("robust"),
        "assessment_id": p.assessment_id,
        "issued_at": p.issued_at,
        "valid_until": p.valid_until,
        "valid_now": valid_now(p, now),
        "revoked_at": p.seal.revoked_at,
        "revocation_reason": p.seal.revocation_reason,
        "solver_version": p.seal.solver_version,
        "signature": signature,
        "links": {
            "self": format!("/v1/permits/{}", p.id),
            "document": format!("/v1/permits/{}/document", p.id),
            "page": format!("/v1/permits/{}/page", p.id),
            "assessment": format!("/v1/assessments/{}", p.assessment_id),
        },
    })
}

/// Issued, not expired, not revoked at `now` (the signature is checked separately).
fn valid_now(p: &PermitRecord, now: &str) -> bool {
    crate::permit::valid_at(
        &p.issued_at,
        &p.valid_until,
        p.seal.revoked_at.is_some(),
        now,
    )
}

async fn find(ctx: &ApiContext, id: &str) -> Result<PermitRecord, Error> {
    ctx.store
        .get_permit(id)
        .await?
        .ok_or_else(|| Error::not_found("id", format!("no permit with id {id:?}")))
}

async fn show(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
    headers: axum::http::HeaderMap,
) -> Result<Response, Error> {
    let p = find(&ctx, &id).await?;
    if super::html::wants_html(&headers) {
        return page_of(&ctx, &p).await;
    }
    let keys = keyring(&ctx, [&p]).await?;
    Ok(axum::Json(view(&keys, &p, &timestamp(Utc::now()))).into_response())
}

/// The printable permit (one A4 sheet) with its verification data.
async fn page(State(ctx): State<ApiContext>, Path(id): Path<String>) -> Result<Response, Error> {
    let p = find(&ctx, &id).await?;
    page_of(&ctx, &p).await
}

async fn page_of(ctx: &ApiContext, p: &PermitRecord) -> Result<Response, Error> {
    let doc = crate::signing::PermitDocument::from_record(p)
        .map_err(|e| Error::Internal(format!("permit {} cannot be rendered: {e}", p.id)))?;
    let keys = keyring(ctx, [p]).await?;
    // The key that signed it, as the keyring knows it (this node's own if it names none known).
    let (key_id, public) = p
        .seal
        .signing_key_id
        .as_ref()
        .and_then(|id| keys.keys.get(id).map(|k| (id.clone(), k.public)))
        .unwrap_or_else(|| (ctx.signer.key_id().to_string(), ctx.signer.public()));
    let v = crate::report::permit::Verification {
        key_id,
        fingerprint_sha256: crate::permit::short_hash(public.as_bytes(), 32),
        public_key_b64: base64::Engine::encode(
            &base64::engine::general_purpose::STANDARD,
            public.as_bytes(),
        ),
        signature_b64: p.seal.signature.clone(),
        compact: super::offline::compact_permit(ctx, &keys, p, &doc),
        signature: keys.verify(p),
        valid_now: valid_now(p, &timestamp(Utc::now())),
        revoked_at: p.seal.revoked_at.clone(),
        revocation_reason: p.seal.revocation_reason.clone(),
        document_href: format!("/v1/permits/{}/document", p.id),
    };
    Ok(super::html::page(crate::report::permit::render(&doc, &v)))
}

/// The signed permit document (and its signed revocation), for `pontoon permits verify`.
async fn document(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    let p = find(&ctx, &id).await?;
    let v = crate::signing::export(&p)
        .map_err(|e| Error::Internal(format!("permit {id} cannot be exported: {e}")))?;
    Ok(axum::Json(v).into_response())
}

/// Keys listed at most by `GET /v1/permit-signing-key`.
const MAX_KEYS_LISTED: i64 = 100;

/// The key this node signs with, and every key a permit may still be verified with: each
/// node's current key, and retired keys while a permit they signed is valid (revoked keys are
/// not listed).
async fn signing_key(State(ctx): State<ApiContext>) -> Result<Response, Error> {
    let now = timestamp(Utc::now());
    let keys = ctx.store.valid_signing_keys(&now, MAX_KEYS_LISTED).await?;
    let keys: Vec<Value> = keys
        .into_iter()
        .map(|k| {
            json!({"key_id": k.key_id, "public_key": k.public_key, "algorithm": "Ed25519",
                   "created_at": k.created_at, "retired_at": k.retired_at})
        })
        .collect();
    Ok(axum::Json(json!({
        "algorithm": "Ed25519",
        "key_id": ctx.signer.key_id(),
        "public_key": ctx.signer.public_b64(),
        "encoding": "base64 of the 32-byte public key (RFC 8032)",
        "keys": keys,
    }))
    .into_response())
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Revoke {
    reason: String,
}

async fn revoke(
    State(ctx): State<ApiContext>,
    Extension(who): Extension<Principal>,
    Path(id): Path<String>,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    let r: Revoke = serde_path_to_error::deserialize(body).map_err(|e| {
        let path = e.path().to_string();
        Error::Validation(vec![crate::input::request::FieldError {
            field: if path == "." { "reason".into() } else { path },
            message: e.inner().to_string(),
        }])
    })?;
    // The length as sent (what the document's maxLength counts), then stored without the
    // whitespace around it.
    let reason = r.reason.trim();
    if reason.is_empty() || r.reason.chars().count() > 500 {
        return Err(Error::Validation(vec![crate::input::request::FieldError {
            field: "reason".into(),
            message: format!(
                "must be 1 to 500 characters as sent, not all whitespace, got {} ({} without the whitespace around it)",
                r.reason.chars().count(),
                reason.chars().count()
            ),
        }]));
    }
    let mut p = find(&ctx, &id).await?;
    if let Some(at) = &p.seal.revoked_at {
        return Err(Error::conflict(
            "id",
            format!("permit {id} was already revoked at {at}"),
        ));
    }
    p.seal.revoked_at = Some(timestamp(Utc::now()));
    p.seal.revoked_by = Some(who.key_id.clone());
    p.seal.revocation_reason = Some(reason.to_string());
    p.seal.revocation_signature = ctx.signer.sign_revocation(&p);
    p.seal.revocation_key_id = Some(ctx.signer.key_id().to_string());
    if !ctx.store.revoke_permit(&p, &who.key_id).await? {
        return Err(Error::conflict(
            "id",
            format!("permit {id} was revoked by a concurrent request"),
        ));
    }
    tracing::info!(permit = %id, by = %who.key_id, "permit revoked");
    let p = find(&ctx, &id).await?;
    let keys = keyring(&ctx, [&p]).await?;
    Ok(axum::Json(view(&keys, &p, &timestamp(Utc::now()))).into_response())
}

async fn list(State(ctx): State<ApiContext>, RawQuery(q): RawQuery) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let bridge = p.str("bridge");
    let vehicle = p.str("vehicle");
    let vehicle_class = p.str("vehicle_class");
    let valid_now = p.bool("valid_now").unwrap_or(false);
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    let filters = format!("{bridge:?}|{vehicle:?}|{vehicle_class:?}|{valid_now}");
    let after: Option<Cursor> = decode_token(token, &filters)?;
    let now = timestamp(Utc::now());
    let rows = ctx
        .store
        .list_permits(&PermitFilter {
            bridge,
            vehicle,
            vehicle_class,
            valid_at: valid_now.then(|| now.clone()),
            after,
            limit: limit + 1,
        })
        .await?;
    let (shown, next) = keyset_page(&rows, limit, &filters, |r| Cursor {
        t: r.issued_at.clone(),
        id: r.id.clone(),
    });
    let keys = keyring(&ctx, shown).await?;
    let items: Vec<Value> = shown.iter().map(|p| view(&keys, p, &now)).collect();
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}

async fn check(State(ctx): State<ApiContext>, RawQuery(q): RawQuery) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let bridge = p.required(
        "bridge",
        "a preset name, registered bridge id or inline-… key",
    );
    let vehicle = p.required(
        "vehicle",
        "a vehicle id (veh-…) as shown on assessments and permits",
    );
    let speed = p.f64_above("speed_kmh", 0.0, MAX_SPEED_KMH, true);
    let spacing = p.f64_in("spacing_m", 0.0, 1000.0, false);
    let current = p.f64_in("current_ms", 0.0, 10.0, false).unwrap_or(0.0);
    let ecc = p
        .f64_in("eccentricity_m", -50.0, 50.0, false)
        .unwrap_or(0.0);
    let count = p.int_in("vehicle_count", 1, 50).unwrap_or(1);
    let condition = p.one_of("condition", &["normal", "caution", "risk"]);
    p.finish()?;
    let (Some(bridge), Some(vehicle), Some(speed)) = (bridge, vehicle, speed) else {
        unreachable!("finish() reports missing required parameters");
    };
    let crossing = Crossing {
        speed_kmh: speed,
        eccentricity_m: ecc,
        current_ms: current,
        vehicle_count: count as usize,
        spacing_m: spacing,
        condition,
    };
    let now = timestamp(Utc::now());
    // Bounded: the store returns at most CHECK_CANDIDATES permits whose indexed coverage box
    // contains the crossing; the exact rules decide among them. A "not covered" answer gives
    // reasons for at most CHECK_REASONS permits, however many are stored.
    let query = PermitQuery {
        bridge: bridge.clone(),
        vehicle: vehicle.clone(),
        now: now.clone(),
        speed_kmh: speed,
        eccentricity_m: ecc,
        current_ms: current,
        vehicle_count: count,
    };
    let candidates = ctx.store.covering_permits(&query, CHECK_CANDIDATES).await?;
    let nearest = ctx
        .store
        .valid_permits(&bridge, &vehicle, &now, CHECK_REASONS)
        .await?;
    let keys = keyring(&ctx, candidates.iter().chain(&nearest)).await?;
    let mut reasons = Vec::new();
    let mut listed = std::collections::HashSet::new();
    for permit in &candidates {
        let why = refusal(&keys, permit, &bridge, &crossing)?;
        if why.is_empty() {
            return Ok(axum::Json(json!({
                "covered": true,
                "crossing": crossing,
                "permit": view(&keys, permit, &now),
            }))
            .into_response());
        }
        if reasons.len() < CHECK_REASONS as usize {
            listed.insert(permit.id.clone());
            reasons.push(format!("permit {}: {}", permit.id, why.join("; ")));
        }
    }
    if candidates.is_empty() && nearest.is_empty() {
        reasons.push(format!(
            "no valid permit for bridge {bridge:?} and vehicle {vehicle:?}"
        ));
    }
    for permit in &nearest {
        if reasons.len() >= CHECK_REASONS as usize {
            break;
        }
        if listed.insert(permit.id.clone()) {
            let why = refusal(&keys, permit, &bridge, &crossing)?;
            reasons.push(format!("permit {}: {}", permit.id, why.join("; ")));
        }
    }
    if reasons.len() >= CHECK_REASONS as usize {
        reasons.push(format!(
            "reasons are listed for at most {CHECK_REASONS} valid permits (the longest-valid ones)"
        ));
    }
    let (assess, note) = assess_body(&ctx, &bridge, &vehicle, &crossing).await?;
    if let Some(n) = note {
        reasons.push(n);
    }
    Ok(axum::Json(json!({
        "covered": false,
        "crossing": crossing,
        "permit": null,
        "reasons": reasons,
        "assess": assess.map(|body| json!({"method": "POST", "href": "/v1/assessments", "body": body})),
    }))
    .into_response())
}

/// Candidate permits a check examines (whose indexed coverage contains the crossing).
const CHECK_CANDIDATES: i64 = 16;
/// Permits a "not covered" answer gives reasons for.
const CHECK_REASONS: i64 = 5;

/// Why `permit` does not cover `crossing` (empty: it covers it): [`crate::permit::refusal`] on
/// the signature's verdict of this service's keys.
fn refusal(
    keys: &Keyring,
    permit: &PermitRecord,
    bridge: &str,
    crossing: &Crossing,
) -> Result<Vec<String>, Error> {
    // Honour only what this service's keys signed, unchanged since.
    let signature = keys.verify(permit);
    if let Err(why) = &signature {
        tracing::warn!(permit = %permit.id, problem = %why, "permit refused: signature");
    }
    let held = Held {
        signature: signature.as_ref().map(|_| ()).map_err(String::as_str),
        coverage_json: &permit.coverage_json,
        bridge,
    };
    crate::permit::refusal(&held, crossing)
        .map_err(|e| Error::Internal(format!("permit {} {e}", permit.id)))
}

/// The POST body that would assess this crossing: the vehicles of the newest assessment of
/// this vehicle, on this bridge, at this speed, eccentricity and column.
async fn assess_body(
    ctx: &ApiContext,
    bridge: &str,
    vehicle: &str,
    c: &Crossing,
) -> Result<(Option<Value>, Option<String>), Error> {
    let Some(text) = ctx.store.latest_request_for_vehicle(vehicle).await? else {
        return Ok((
            None,
            Some(format!(
                "vehicle {vehicle:?} was never assessed: POST /v1/assessments with its description in \"vehicles\""
            )),
        ));
    };
    let Ok(Value::Object(old)) = serde_json::from_str::<Value>(&text) else {
        return Ok((None, None));
    };
    let bridge_value = if bridge.starts_with("inline-") {
        // Inline bridges are named by a hash; reuse the earlier request's bridge only if it
        // is this bridge.
        match crate::input::request::request_from_value(Value::Object(old.clone()))
            .ok()
            .and_then(|r| {
                let s = r.validate().ok()?;
                (crate::permit::bridge_key(&r, &s.bridge) == bridge).then(|| old["bridge"].clone())
            }) {
            Some(b) => b,
            None => {
                return Ok((
                    None,
                    Some(format!(
                        "bridge {bridge:?} is an inline bridge; give its description in \"bridge\""
                    )),
                ));
            }
        }
    } else {
        Value::String(bridge.to_string())
    };
    let mut body = serde_json::Map::new();
    body.insert("bridge".into(), bridge_value);
    body.insert(
        "vehicles".into(),
        old.get("vehicles").cloned().unwrap_or(json!([])),
    );
    let units_with_several = old
        .get("vehicles")
        .and_then(Value::as_array)
        .is_some_and(|v| v.len() > 1);
    if c.vehicle_count > 1 || units_with_several {
        body.insert(
            "convoy".into(),
            json!({"count": c.vehicle_count, "spacing_m": c.spacing_m.unwrap_or(crate::input::request::DEFAULT_SPACING_M)}),
        );
    }
    body.insert("speed_kmh".into(), json!(c.speed_kmh));
    if c.eccentricity_m != 0.0 {
        body.insert("eccentricity_m".into(), json!(c.eccentricity_m));
    }
    if c.current_ms > 0.0 {
        // Keep the site's current description (profile, channel) from the earlier request.
        let mut current = old
            .get("current")
            .and_then(Value::as_object)
            .cloned()
            .unwrap_or_default();
        current.remove("drag_coefficient");
        current.remove("friction_coefficient");
        current.insert("velocity_ms".into(), json!(c.current_ms));
        body.insert("current".into(), Value::Object(current));
    }
    if let Some(a) = old.get("analysis") {
        body.insert("analysis".into(), a.clone());
    }
    Ok((Some(Value::Object(body)), None))
}
