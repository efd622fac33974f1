//! `/v1/vehicle-classes`: the STANAG 2021 hypothetical vehicles the catalogue resolves
//! (read-only), so planning tools can see what `"vehicle_class": "MLC70T"` means.

use axum::Json;
use axum::extract::Path;
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use serde_json::json;

use super::Routes;
use super::error::Error;

pub fn routes() -> Routes {
    Routes::new()
        .add("GET", "/v1/vehicle-classes", get(list))
        .add("GET", "/v1/vehicle-classes/{id}", get(show))
}

async fn list() -> Response {
    Json(json!({"items": crate::input::catalogue::all()})).into_response()
}

async fn show(Path(id): Path<String>) -> Result<Response, Error> {
    let class = crate::input::catalogue::get(&id).ok_or_else(|| {
        Error::not_found(
            "id",
            format!("no vehicle class {id:?}; classes are MLC<n>T (tracked) or MLC<n>W (wheeled), see /v1/vehicle-classes"),
        )
    })?;
    Ok(Json(class).into_response())
}
