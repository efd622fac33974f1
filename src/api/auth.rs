//! Authentication on every request: the bearer token is hashed and looked up in the store on
//! each request (no cache, so a revoked key is refused from the moment the revoke commits),
//! the route's role comes from [`crate::auth::access`], and the key's token bucket is charged.
//! The [`Principal`] is then available to handlers as an `Extension`.
//!
//! Also the key-management routes (`/v1/keys`, approver only) and the audit (`/v1/audit`).

use std::time::Instant;

use axum::Extension;
use axum::extract::{MatchedPath, Path, RawQuery, Request, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use chrono::Utc;
use serde::Deserialize;
use serde_json::{Value, json};

use super::error::Error;
use super::extract::{JsonBody, Params, decode_token, keyset_page};
use super::{ApiContext, Routes};
use crate::auth::{Access, MAX_TOKEN_LEN, Principal, Role, access, token_hash};
use crate::store::{AuditAction, AuditFilter, AuditRecord, KeyRecord, Store, timestamp};

pub fn routes() -> Routes {
    Routes::new()
        .add("GET", "/v1/keys", get(list_keys))
        .add("POST", "/v1/keys", post(create_key_handler))
        .add("POST", "/v1/keys/{id}/revoke", post(revoke_key))
        .add("GET", "/v1/audit", get(audit))
}

/// The bearer token of a request, if any.
/// More than one `Authorization` header is refused: which one a proxy, a log or this server
/// would read is not agreed (the first won here, an approver key then a viewer key acted as
/// the approver).
fn bearer(headers: &HeaderMap) -> Result<Option<&str>, Error> {
    let Some(v) = headers.get(header::AUTHORIZATION) else {
        return Ok(None);
    };
    let bad = |m: &str| Error::Unauthenticated {
        message: m.into(),
        token_given: true,
    };
    if headers
        .get_all(header::AUTHORIZATION)
        .iter()
        .nth(1)
        .is_some()
    {
        return Err(bad(
            "more than one Authorization header: send exactly one `Authorization: Bearer <key>`",
        ));
    }
    let s = v
        .to_str()
        .map_err(|_| bad("the Authorization header is not ASCII"))?;
    let (scheme, token) = s.split_once(' ').unwrap_or((s, ""));
    if !scheme.eq_ignore_ascii_case("bearer") {
        return Err(bad("use `Authorization: Bearer <key>`"));
    }
    let token = token.trim();
    if token.is_empty() || token.len() > MAX_TOKEN_LEN {
        return Err(bad("the bearer token is empty or too long to be a key"));
    }
    Ok(Some(token))
}

/// The principal a request acts as.
async fn principal(ctx: &ApiContext, headers: &HeaderMap) -> Result<Principal, Error> {
    if !ctx.config.auth {
        return Ok(Principal::local_development());
    }
    let Some(token) = bearer(headers)? else {
        return Err(Error::Unauthenticated {
            message: "this route needs an API key: send `Authorization: Bearer <key>`".into(),
            token_given: false,
        });
    };
    let refused = |m: &str| Error::Unauthenticated {
        message: m.into(),
        token_given: true,
    };
    let key = ctx
        .store
        .key_by_token_hash(&token_hash(token))
        .await?
        .ok_or_else(|| refused("unknown API key"))?;
    if key.revoked_at.is_some() {
        return Err(refused("this API key has been revoked"));
    }
    let role = Role::parse(&key.role)
        .ok_or_else(|| Error::Internal(format!("key {} has unknown role {}", key.id, key.role)))?;
    Ok(Principal {
        key_id: key.id,
        name: key.name,
        role,
    })
}

/// The middleware: authenticate, rate-limit, authorise.
pub async fn authenticate(State(ctx): State<ApiContext>, mut req: Request, next: Next) -> Response {
    let method = req.method().as_str().to_string();
    let pattern = req
        .extensions()
        .get::<MatchedPath>()
        .map(|m| m.as_str().to_string());
    // A method the route does not serve is answered 405 by the router; needing a viewer
    // key for it keeps the policy about routes that exist.
    let table_method = if method == "HEAD" { "GET" } else { &method };
    static TABLE: std::sync::OnceLock<Vec<(&'static str, &'static str)>> =
        std::sync::OnceLock::new();
    let table = TABLE.get_or_init(super::route_table);
    let routed = pattern
        .as_deref()
        .filter(|p| table.iter().any(|(m, q)| *m == table_method && q == p));
    let need = match access(&method, routed) {
        Access::Public => return next.run(req).await,
        Access::Needs(r) => r,
    };
    let p = match principal(&ctx, req.headers()).await {
        Ok(p) => p,
        Err(e) => return e.into_response(),
    };
    if let Err(wait_s) = take_token(&ctx, &p.key_id).await {
        return Error::RateLimited {
            retry_after_s: wait_s.ceil().max(1.0) as u64,
        }
        .into_response();
    }
    if !p.may(need) {
        return Error::Forbidden(format!(
            "{method} {} needs the {} role; key {} ({:?}) is a {}",
            routed.unwrap_or("this path"),
            need.as_str(),
            p.key_id,
            p.name,
            p.role.as_str()
        ))
        .into_response();
    }
    req.extensions_mut().insert(p);
    next.run(req).await
}

/// Charge one request to `key`'s token bucket: the one every node shares where the store keeps
/// it (PostgreSQL), else this process's. A store that cannot be asked fails open to this
/// process's bucket (logged), rather than refusing every request.
async fn take_token(ctx: &ApiContext, key: &str) -> Result<(), f64> {
    let c = &ctx.config;
    if c.rate_limit_per_s > 0.0 {
        let now_s = Utc::now().timestamp_micros() as f64 / 1e6;
        match ctx
            .store
            .take_rate_token(key, c.rate_limit_per_s, c.rate_limit_burst, now_s)
            .await
        {
            Ok(Some(r)) => return r,
            Ok(None) => {}
            Err(e) => tracing::warn!(error = %e, "shared rate limit unavailable; limiting here"),
        }
    }
    ctx.limiter
        .take(key, Instant::now())
        .map_err(|wait| wait.as_secs_f64())
}

/// Create a key in `store` and return its token (shown once). Used by the route, the CLI and
/// the first start.
pub async fn create_key(
    store: &dyn Store,
    name: &str,
    role: Role,
    actor: &str,
) -> Result<(KeyRecord, String), crate::store::StoreError> {
    let (k, token) = new_key(name, role, actor);
    store.insert_key(&k, actor).await?;
    Ok((k, token))
}

/// The first start's approver key, if no key is active yet (created once however many nodes
/// start at once on a fresh database).
pub async fn create_first_key(
    store: &dyn Store,
) -> Result<Option<(KeyRecord, String)>, crate::store::StoreError> {
    let (k, token) = new_key("first approver", Role::Approver, "system");
    Ok(store
        .insert_first_key(&k, "system")
        .await?
        .then_some((k, token)))
}

fn new_key(name: &str, role: Role, actor: &str) -> (KeyRecord, String) {
    let (token, hash, id) = crate::auth::new_token();
    let k = KeyRecord {
        id,
        name: name.to_string(),
        role: role.as_str().to_string(),
        token_hash: hash,
        created_at: timestamp(Utc::now()),
        created_by: Some(actor.to_string()),
        revoked_at: None,
        revoked_by: None,
    };
    (k, token)
}

/// A key's name: at most 100 characters as sent (the length the document states), none a
/// control character, not all whitespace.
pub fn check_key_name(name: &str) -> Result<(), String> {
    if name.trim().is_empty() || name.chars().count() > 100 || name.chars().any(char::is_control) {
        return Err(format!(
            "must be 1 to 100 printable characters, got {:?}",
            name.chars().take(120).collect::<String>()
        ));
    }
    Ok(())
}

fn key_view(k: &KeyRecord) -> Value {
    json!({
        "id": k.id,
        "name": k.name,
        "role": k.role,
        "created_at": k.created_at,
        "created_by": k.created_by,
        "revoked_at": k.revoked_at,
        "revoked_by": k.revoked_by,
        "links": {"revoke": format!("/v1/keys/{}/revoke", k.id)},
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NewKey {
    name: String,
    role: String,
}

async fn create_key_route(
    ctx: &ApiContext,
    actor: &Principal,
    body: Value,
) -> Result<Response, Error> {
    let nk: NewKey = serde_path_to_error::deserialize(body).map_err(|e| {
        let path = e.path().to_string();
        Error::Validation(vec![crate::input::request::FieldError {
            field: if path == "." { "body".into() } else { path },
            message: e.inner().to_string(),
        }])
    })?;
    let mut errors = Vec::new();
    if let Err(m) = check_key_name(&nk.name) {
        errors.push(crate::input::request::FieldError {
            field: "name".into(),
            message: m,
        });
    }
    let role = Role::parse(&nk.role);
    if role.is_none() {
        errors.push(crate::input::request::FieldError {
            field: "role".into(),
            message: format!(
                "must be one of viewer, planner, approver, got {:?}",
                nk.role
            ),
        });
    }
    let Some(role) = role.filter(|_| errors.is_empty()) else {
        return Err(Error::Validation(errors));
    };
    let (k, token) = create_key(ctx.store.as_ref(), nk.name.trim(), role, &actor.key_id).await?;
    tracing::info!(key = %k.id, role = %k.role, by = %actor.key_id, "API key created");
    let mut v = key_view(&k);
    v["token"] = Value::String(token);
    Ok((StatusCode::CREATED, axum::Json(v)).into_response())
}

async fn create_key_handler(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    create_key_route(&ctx, &actor, body).await
}

async fn list_keys(
    State(ctx): State<ApiContext>,
    RawQuery(q): RawQuery,
) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    let after: Option<String> = decode_token(token, "keys")?;
    let rows = ctx.store.list_keys(after.as_deref(), limit + 1).await?;
    let (shown, next) = keyset_page(&rows, limit, "keys", |k| k.id.clone());
    let items: Vec<Value> = shown.iter().map(key_view).collect();
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}

async fn revoke_key(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    let k = ctx
        .store
        .revoke_key(&id, &timestamp(Utc::now()), &actor.key_id)
        .await?
        .ok_or_else(|| Error::not_found("id", format!("no API key with id {id:?}")))?;
    tracing::info!(key = %k.id, by = %actor.key_id, "API key revoked");
    Ok(axum::Json(key_view(&k)).into_response())
}

fn audit_view(a: &AuditRecord) -> Value {
    json!({
        "seq": a.seq,
        "at": a.at,
        "actor": a.actor,
        "action": a.action,
        "target": {"kind": a.target_kind, "id": a.target_id},
        "detail": a.detail,
    })
}

async fn audit(State(ctx): State<ApiContext>, RawQuery(q): RawQuery) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let action = p.one_of("action", &AuditAction::ALL.map(AuditAction::as_str));
    let actor = p.str("actor");
    let target = p.str("target");
    let limit = p.page_size();
    let token = p.str("page_token");
    p.finish()?;
    let filters = format!("{action:?}|{actor:?}|{target:?}");
    let before: Option<i64> = decode_token(token, &filters)?;
    let rows = ctx
        .store
        .list_audit(&AuditFilter {
            action,
            actor,
            target_id: target,
            before_seq: before,
            limit: limit + 1,
        })
        .await?;
    let (shown, next) = keyset_page(&rows, limit, &filters, |a| a.seq);
    let items: Vec<Value> = shown.iter().map(audit_view).collect();
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}
