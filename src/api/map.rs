//! Bridges on a map: a registered bridge's site (`site` on `POST /v1/bridges`, and
//! `PUT /v1/bridges/{id}/site` to set or replace it), `GET /v1/bridges?bbox=…` (registered
//! bridges whose site lies in the box), and `Accept: application/geo+json` on
//! `GET /v1/bridges`: an RFC 7946 FeatureCollection of the sited bridges, each with its
//! current card's heaviest tracked and wheeled class per condition and current.
//!
//! Presets are designs, not places: they have no site, are never in a box and never on the
//! map. Sites are stored beside the immutable bridge rows (`store::SiteStore`).

use axum::Extension;
use axum::extract::{Path, State};
use axum::http::{HeaderMap, HeaderValue, header};
use axum::response::{IntoResponse, Response};
use axum::routing::put;
use chrono::Utc;
use serde::{Deserialize, Serialize};
use serde_json::{Value, json};

use super::error::Error;
use super::extract::{JsonBody, decode_token, keyset_page};
use super::{ApiContext, Routes};
use crate::auth::Principal;
use crate::input::request::FieldError;
use crate::limits::{MAX_SITE_GAP_WIDTH_M, MAX_SITE_LABEL_CHARS, MAX_SITE_RIVER_CHARS};
use crate::store::{Bbox, BridgeRecord, BridgeSite, StudyRecord, timestamp};

/// The GeoJSON media type (RFC 7946 §12).
pub const GEOJSON: &str = "application/geo+json";

pub fn routes() -> Routes {
    Routes::new().add("PUT", "/v1/bridges/{id}/site", put(put_site))
}

/// A site as a client sends it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteSpec {
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    #[serde(default)]
    pub river: Option<String>,
    #[serde(default)]
    pub gap_width_m: Option<f64>,
    #[serde(default)]
    pub label: Option<String>,
}

fn err(field: String, message: impl Into<String>) -> FieldError {
    FieldError {
        field,
        message: message.into(),
    }
}

/// Read and check a site (`value`), its fields' errors named under `prefix` (`"site."` inside
/// a bridge registration, `""` for `PUT …/site`).
pub fn site_from(value: Value, prefix: &str) -> Result<SiteSpec, Vec<FieldError>> {
    let s: SiteSpec = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let msg = e.inner().to_string();
        let field = if path == "." {
            msg.split('`').nth(1).unwrap_or("site").to_string()
        } else {
            path
        };
        vec![err(format!("{prefix}{field}"), msg)]
    })?;
    let mut errors = Vec::new();
    let f = |name: &str| format!("{prefix}{name}");
    if !(-90.0..=90.0).contains(&s.latitude_deg) {
        errors.push(err(
            f("latitude_deg"),
            "must be from -90 to 90 (WGS 84 degrees north)",
        ));
    }
    if !(-180.0..=180.0).contains(&s.longitude_deg) {
        errors.push(err(
            f("longitude_deg"),
            "must be from -180 to 180 (WGS 84 degrees east)",
        ));
    }
    if let Some(g) = s.gap_width_m
        && !(g > 0.0 && g <= MAX_SITE_GAP_WIDTH_M)
    {
        errors.push(err(
            f("gap_width_m"),
            format!("must be > 0 and <= {MAX_SITE_GAP_WIDTH_M} m"),
        ));
    }
    for (name, text, max) in [
        ("river", &s.river, MAX_SITE_RIVER_CHARS),
        ("label", &s.label, MAX_SITE_LABEL_CHARS),
    ] {
        if let Some(t) = text {
            if t.chars().count() > max {
                errors.push(err(f(name), format!("must be at most {max} characters")));
            } else if t.chars().any(char::is_control) {
                errors.push(err(f(name), "must not contain control characters"));
            }
        }
    }
    if errors.is_empty() {
        Ok(s)
    } else {
        Err(errors)
    }
}

/// The stored site of bridge `id` from a checked spec.
pub fn site_record(id: &str, s: SiteSpec) -> BridgeSite {
    BridgeSite {
        bridge_id: id.to_string(),
        latitude_deg: s.latitude_deg,
        longitude_deg: s.longitude_deg,
        river: s.river,
        gap_width_m: s.gap_width_m,
        label: s.label,
        updated_at: timestamp(Utc::now()),
        updated_by: None,
    }
}

/// A site as the API shows it.
pub fn site_view(s: &BridgeSite) -> Value {
    json!({
        "latitude_deg": s.latitude_deg,
        "longitude_deg": s.longitude_deg,
        "river": s.river,
        "gap_width_m": s.gap_width_m,
        "label": s.label,
        "updated_at": s.updated_at,
    })
}

const BBOX_RULE: &str = "four numbers min_lon,min_lat,max_lon,max_lat (RFC 7946 order, WGS 84 degrees): longitudes from -180 to 180, latitudes from -90 to 90, min_lat <= max_lat; min_lon > max_lon is a box across the antimeridian";

/// Parse `bbox` (`min_lon,min_lat,max_lon,max_lat`).
pub fn parse_bbox(text: &str) -> Result<Bbox, FieldError> {
    let bad = |why: &str| {
        err(
            "bbox".into(),
            format!("{why}: must be {BBOX_RULE}; got {text:?}"),
        )
    };
    let parts: Vec<&str> = text.split(',').collect();
    if parts.len() != 4 {
        return Err(bad(&format!("{} value(s)", parts.len())));
    }
    let mut v = [0.0f64; 4];
    for (i, p) in parts.iter().enumerate() {
        v[i] = match p.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => x,
            _ => return Err(bad(&format!("{p:?} is not a number"))),
        };
    }
    let [min_lon, min_lat, max_lon, max_lat] = v;
    if ![min_lon, max_lon]
        .iter()
        .all(|x| (-180.0..=180.0).contains(x))
    {
        return Err(bad("a longitude is outside -180..180"));
    }
    if ![min_lat, max_lat]
        .iter()
        .all(|x| (-90.0..=90.0).contains(x))
    {
        return Err(bad("a latitude is outside -90..90"));
    }
    if min_lat > max_lat {
        return Err(bad("min_lat is above max_lat"));
    }
    Ok(Bbox {
        min_lon,
        min_lat,
        max_lon,
        max_lat,
    })
}

/// The client asked for GeoJSON (`application/geo+json` in `Accept`).
pub fn wants_geojson(headers: &HeaderMap) -> bool {
    headers
        .get(header::ACCEPT)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|a| {
            a.split(',').any(|m| {
                m.split(';')
                    .next()
                    .unwrap_or("")
                    .trim()
                    .eq_ignore_ascii_case(GEOJSON)
            })
        })
}

/// `PUT /v1/bridges/{id}/site`: set or replace a registered bridge's site.
async fn put_site(
    State(ctx): State<ApiContext>,
    Extension(actor): Extension<Principal>,
    Path(id): Path<String>,
    JsonBody(body): JsonBody,
) -> Result<Response, Error> {
    let spec = site_from(body, "").map_err(Error::Validation)?;
    if crate::input::presets::bridge(&id).is_some() {
        return Err(Error::conflict(
            "id",
            format!(
                "{id:?} is a read-only preset (a design, not a place): register the bridge under an id of its own (POST /v1/bridges) and give that a site"
            ),
        ));
    }
    let site = site_record(&id, spec);
    if !ctx.store.put_bridge_site(&site, &actor.key_id).await? {
        return Err(Error::not_found(
            "id",
            format!("no registered bridge {id:?}"),
        ));
    }
    Ok(axum::Json(json!({"id": id, "site": site_view(&site)})).into_response())
}

/// Where a page of sited bridges ends.
#[derive(Serialize, Deserialize)]
struct SitedCursor {
    id: String,
}

/// A page of registered bridges with a site in `bbox` (the whole globe without one): as JSON
/// items (`view` of each), or as a GeoJSON FeatureCollection with each bridge's current card.
pub async fn sited(
    ctx: &ApiContext,
    bbox: Option<&str>,
    limit: usize,
    token: Option<String>,
    geojson: bool,
    view: impl Fn(&BridgeRecord, Option<&BridgeSite>) -> Value,
) -> Result<Response, Error> {
    let bbox = match bbox {
        Some(t) => parse_bbox(t).map_err(|e| Error::Validation(vec![e]))?,
        None => Bbox::WORLD,
    };
    let filters = format!(
        "bridges-sited|{}|{},{},{},{}",
        geojson, bbox.min_lon, bbox.min_lat, bbox.max_lon, bbox.max_lat
    );
    let after: Option<SitedCursor> = decode_token(token, &filters)?;
    let rows = ctx
        .store
        .list_sited_bridges(
            &bbox,
            after.as_ref().map(|c| c.id.as_str()),
            limit as i64 + 1,
        )
        .await?;
    let (shown, next) = keyset_page(&rows, limit as i64, &filters, |(b, _)| SitedCursor {
        id: b.id.clone(),
    });
    if !geojson {
        let items: Vec<Value> = shown.iter().map(|(b, s)| view(b, Some(s))).collect();
        return Ok(axum::Json(json!({"items": items, "next_page_token": next})).into_response());
    }
    // The page's current cards in one query, not one per bridge.
    let ids: Vec<String> = shown.iter().map(|(b, _)| b.id.clone()).collect();
    let studies = ctx.store.latest_studies_for_bridges(&ids).await?;
    let mut features = Vec::with_capacity(shown.len());
    for (b, s) in shown {
        let study = studies.iter().find(|r| r.bridge_key == b.id);
        features.push(feature(b, s, current_card(study)?));
    }
    let body = json!({
        "type": "FeatureCollection",
        "features": features,
        "next_page_token": next,
    });
    let mut r = axum::Json(body).into_response();
    r.headers_mut()
        .insert(header::CONTENT_TYPE, HeaderValue::from_static(GEOJSON));
    r.headers_mut()
        .insert(header::VARY, HeaderValue::from_static("Accept"));
    Ok(r)
}

/// A bridge's current card (its latest succeeded study's) for the map: the study and the
/// card's rows, or `null` without one.
fn current_card(study: Option<&StudyRecord>) -> Result<Value, Error> {
    let Some(r) = study else {
        return Ok(Value::Null);
    };
    let result: crate::study::StudyResult = r
        .result_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok())
        .ok_or_else(|| Error::Internal(format!("study {} has no readable result", r.id)))?;
    Ok(json!({
        "study_id": r.id,
        "finished_at": r.finished_at,
        "rows": result.card,
    }))
}

/// One bridge as an RFC 7946 Feature: a Point at [longitude, latitude].
fn feature(b: &BridgeRecord, s: &BridgeSite, card: Value) -> Value {
    json!({
        "type": "Feature",
        "id": b.id,
        "geometry": {"type": "Point", "coordinates": [s.longitude_deg, s.latitude_deg]},
        "properties": {
            "id": b.id,
            "name": b.name,
            "river": s.river,
            "gap_width_m": s.gap_width_m,
            "label": s.label,
            "card": card,
            "links": {
                "self": format!("/v1/bridges/{}", b.id),
                "card": format!("/v1/bridges/{}/card", b.id),
                "card_document": format!("/v1/bridges/{}/card/document", b.id),
            },
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bbox_is_read_in_rfc_7946_order_and_checked() {
        let b = parse_bbox("10,45,20.5,50").unwrap();
        assert_eq!(
            (b.min_lon, b.min_lat, b.max_lon, b.max_lat),
            (10.0, 45.0, 20.5, 50.0)
        );
        // Across the antimeridian.
        assert!(parse_bbox("170,-20,-170,0").is_ok());
        for bad in [
            "",
            "1,2,3",
            "1,2,3,4,5",
            "a,0,1,1",
            "0,0,181,1",
            "0,-91,1,1",
            "0,10,1,5",
            "NaN,0,1,1",
            "inf,0,1,1",
        ] {
            let e = parse_bbox(bad).unwrap_err();
            assert_eq!(e.field, "bbox");
            assert!(e.message.contains("-180 to 180"), "{bad}: {}", e.message);
        }
    }

    #[test]
    fn sites_are_checked_field_by_field() {
        let ok = json!({"latitude_deg": 50.1, "longitude_deg": 8.6, "river": "Main", "gap_width_m": 120, "label": "B-7"});
        assert!(site_from(ok, "site.").is_ok());
        let bad = json!({"latitude_deg": 91, "longitude_deg": -181, "gap_width_m": 0, "label": "x".repeat(201)});
        let fields: Vec<String> = site_from(bad, "site.")
            .unwrap_err()
            .into_iter()
            .map(|e| e.field)
            .collect();
        assert_eq!(
            fields,
            [
                "site.latitude_deg",
                "site.longitude_deg",
                "site.gap_width_m",
                "site.label"
            ]
        );
        let unknown =
            site_from(json!({"latitude_deg": 1, "longitude_deg": 1, "lat": 2}), "").unwrap_err();
        assert_eq!(unknown[0].field, "lat");
        let missing = site_from(json!({"latitude_deg": 1}), "site.").unwrap_err();
        assert_eq!(missing[0].field, "site.longitude_deg");
    }
}
