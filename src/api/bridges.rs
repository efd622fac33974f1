//! `/v1/bridges`: the read-only presets and registered custom bridges. Registered bridges are
//! validated with the same rules as inline ones and are immutable (permits refer to them by
//! id), so there is no PUT or DELETE of a bridge; its site (where it stands) is another
//! matter, set on registration or by `PUT /v1/bridges/{id}/site` (`super::map`, which also
//! serves `?bbox=` and the GeoJSON listing).

use axum::extract::{Path, RawQuery, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use chrono::Utc;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::error::Error;
use super::extract::{JsonBody, Params, decode_token, encode_token};
use super::{ApiContext, Routes};
use crate::input::request::{BridgeSpec, FieldError};
use crate::input::resolve::validate_bridge;
use crate::store::{BridgeRecord, BridgeSite, timestamp};

pub fn routes() -> Routes {
    Routes::new()
        .add("GET", "/v1/bridges", get(list))
        .add("POST", "/v1/bridges", post(create))
        .add("GET", "/v1/bridges/{id}", get(show))
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NewBridge {
    #[serde(default)]
    id: Option<String>,
    bridge: BridgeSpec,
    /// Where it stands (`super::map::SiteSpec`), read after the bridge.
    #[serde(default)]
    site: Option<Value>,
}

fn preset_view(name: &str, spec: &BridgeSpec) -> Value {
    let resolved = validate_bridge(spec, "bridge").ok();
    json!({
        "id": name,
        "source": "preset",
        "read_only": true,
        "bridge": spec,
        "resolved": resolved,
        "created_at": null,
        "site": null,
        "links": {"self": format!("/v1/bridges/{name}")},
    })
}

fn registered_view(b: &BridgeRecord, site: Option<&BridgeSite>) -> Value {
    json!({
        "id": b.id,
        "source": "registered",
        "read_only": false,
        "bridge": serde_json::from_str::<Value>(&b.spec_json).unwrap_or(Value::Null),
        "resolved": serde_json::from_str::<Value>(&b.resolved_json).unwrap_or(Value::Null),
        "created_at": b.created_at,
        "site": site.map(super::map::site_view),
        "links": {"self": format!("/v1/bridges/{}", b.id)},
    })
}

fn valid_id(id: &str) -> bool {
    let b = id.as_bytes();
    !b.is_empty()
        && b.len() <= 64
        && (b[0].is_ascii_lowercase() || b[0].is_ascii_digit())
        && b.iter().all(|c| {
            c.is_ascii_lowercase() || c.is_ascii_digit() || matches!(c, b'-' | b'_' | b'.')
        })
}

async fn create(
    State(ctx): State<ApiContext>,
    axum::Extension(actor): axum::Extension<crate::auth::Principal>,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    let de: NewBridge = serde_path_to_error::deserialize(body).map_err(|e| {
        let path = e.path().to_string();
        let msg = e.inner().to_string();
        let field = if path == "." {
            msg.split('`').nth(1).unwrap_or("body").to_string()
        } else {
            path
        };
        Error::Validation(vec![FieldError {
            field,
            message: msg,
        }])
    })?;
    let mut errors = Vec::new();
    let id = de
        .id
        .clone()
        .unwrap_or_else(|| format!("br-{}", &uuid::Uuid::new_v4().simple().to_string()[..12]));
    if !valid_id(&id) {
        errors.push(FieldError {
            field: "id".into(),
            message: "must be 1 to 64 characters: lower-case letters, digits, '-', '_' or '.', starting with a letter or digit".into(),
        });
    } else if id.starts_with("inline-") {
        errors.push(FieldError {
            field: "id".into(),
            message: "ids starting with \"inline-\" name inline bridges; choose another".into(),
        });
    }
    let resolved = match validate_bridge(&de.bridge, "bridge") {
        Ok(b) => Some(b),
        Err(e) => {
            errors.extend(e.errors);
            None
        }
    };
    let site = match de.site.map(|v| super::map::site_from(v, "site.")) {
        Some(Ok(s)) => Some(super::map::site_record(&id, s)),
        Some(Err(e)) => {
            errors.extend(e);
            None
        }
        None => None,
    };
    if !errors.is_empty() {
        return Err(Error::Validation(errors));
    }
    if crate::input::presets::bridge(&id).is_some() {
        return Err(Error::conflict(
            "id",
            format!("{id:?} is a read-only preset; register under another id"),
        ));
    }
    let rec = BridgeRecord {
        id: id.clone(),
        name: de.bridge.name.clone(),
        spec_json: serde_json::to_string(&de.bridge).expect("spec serialises"),
        resolved_json: serde_json::to_string(&resolved).expect("bridge serialises"),
        created_at: timestamp(Utc::now()),
    };
    match &site {
        Some(s) => {
            ctx.store
                .insert_bridge_with_site(&rec, s, &actor.key_id)
                .await?
        }
        None => ctx.store.insert_bridge(&rec, &actor.key_id).await?,
    }
    let mut resp = (
        StatusCode::CREATED,
        axum::Json(registered_view(&rec, site.as_ref())),
    )
        .into_response();
    if let Ok(v) = HeaderValue::from_str(&format!("/v1/bridges/{id}")) {
        resp.headers_mut().insert(header::LOCATION, v);
    }
    Ok(resp)
}

async fn show(State(ctx): State<ApiContext>, Path(id): Path<String>) -> Result<Response, Error> {
    if let Some(spec) = crate::input::presets::bridge(&id) {
        return Ok(axum::Json(preset_view(&id, &spec)).into_response());
    }
    let b = ctx.store.get_bridge(&id).await?.ok_or_else(|| {
        Error::not_found(
            "id",
            format!(
                "no bridge {id:?}: presets are {}",
                crate::input::presets::names().join(", ")
            ),
        )
    })?;
    let site = ctx.store.get_bridge_site(&id).await?;
    Ok(axum::Json(registered_view(&b, site.as_ref())).into_response())
}

/// Where a listing page ends: presets come first (by position), then registered bridges by id.
#[derive(Serialize, Deserialize)]
struct BridgeCursor {
    preset: Option<usize>,
    id: Option<String>,
}

/// Presets, then registered bridges; with `bbox`, or `Accept: application/geo+json`, only
/// the registered bridges with a site (in the box), from `super::map`.
async fn list(
    State(ctx): State<ApiContext>,
    headers: HeaderMap,
    RawQuery(q): RawQuery,
) -> Result<Response, Error> {
    let mut p = Params::parse(q.as_deref())?;
    let limit = p.page_size() as usize;
    let token = p.str("page_token");
    let bbox = p.str("bbox");
    p.finish()?;
    let geojson = super::map::wants_geojson(&headers);
    if bbox.is_some() || geojson {
        return super::map::sited(
            &ctx,
            bbox.as_deref(),
            limit,
            token,
            geojson,
            registered_view,
        )
        .await;
    }
    let after: Option<BridgeCursor> = decode_token(token, "bridges")?;
    let presets = crate::input::presets::all();
    let start = match &after {
        None => 0,
        Some(BridgeCursor {
            preset: Some(i), ..
        }) => i + 1,
        Some(_) => presets.len(),
    };
    let mut items: Vec<Value> = Vec::new();
    let mut last: Option<BridgeCursor> = None;
    for (i, (name, spec)) in presets.iter().enumerate().skip(start).take(limit) {
        items.push(preset_view(name, spec));
        last = Some(BridgeCursor {
            preset: Some(i),
            id: None,
        });
    }
    let mut more = start + items.len() < presets.len();
    if items.len() < limit {
        let after_id = after.as_ref().and_then(|c| c.id.clone());
        let want = limit - items.len();
        let rows = ctx
            .store
            .list_bridges(after_id.as_deref(), want as i64 + 1)
            .await?;
        more = rows.len() > want;
        let page = &rows[..rows.len().min(want)];
        let sites = match (page.first(), page.last()) {
            (Some(a), Some(z)) => ctx.store.sites_between(&a.id, &z.id).await?,
            _ => Vec::new(),
        };
        for b in page {
            let site = sites.iter().find(|s| s.bridge_id == b.id);
            items.push(registered_view(b, site));
            last = Some(BridgeCursor {
                preset: None,
                id: Some(b.id.clone()),
            });
        }
    } else if !more {
        // The page ended on the last preset: is there a registered bridge after it?
        more = !ctx.store.list_bridges(None, 1).await?.is_empty();
    }
    let next = if more {
        last.map(|c| encode_token(&c, "bridges"))
    } else {
        None
    };
    Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response())
}
