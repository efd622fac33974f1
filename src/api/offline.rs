//! Offline checking through the API: `GET /v1/bridges/{id}/card/document`, the bridge's
//! current crossing card as one signed document (`crate::offline::CardDocument`), and the
//! compact signed forms the printable pages carry as QR codes (the permit page's compact
//! permit, the card page's card reference). This node signs them with its own key after the
//! permit has verified under the key the keyring holds for it.

use axum::extract::{Path, State};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use chrono::{DateTime, Utc};

use super::error::Error;
use super::{ApiContext, Routes};
use crate::offline::CardDocument;
use crate::signing::{BridgeId, Keyring, PermitDocument};
use crate::store::{PermitRecord, StudyRecord, timestamp};

pub fn routes() -> Routes {
    Routes::new().add("GET", "/v1/bridges/{id}/card/document", get(card_document))
}

/// The compact signed permit for the permit page's QR code: only for a permit that verifies
/// under its key and is not revoked.
pub(super) fn compact_permit(
    ctx: &ApiContext,
    keys: &Keyring,
    p: &PermitRecord,
    doc: &PermitDocument,
) -> Option<String> {
    (keys.verify(p).is_ok() && p.seal.revoked_at.is_none())
        .then(|| crate::offline::compact_permit(&ctx.signer, doc))
}

/// The card document of a succeeded study: its bridge's id and hash (the bridge as studied:
/// a preset, or the registered bridge's snapshot stored with the study), valid for the
/// service's permit validity from the study's end.
pub(super) fn card_of(ctx: &ApiContext, r: &StudyRecord) -> Result<CardDocument, Error> {
    let result: crate::study::StudyResult = r
        .result_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok())
        .ok_or_else(|| Error::Internal(format!("study {} has no readable result", r.id)))?;
    let snapshot = r
        .bridge_spec_json
        .as_deref()
        .and_then(|s| serde_json::from_str(s).ok());
    let hash = crate::input::presets::or_snapshot(snapshot)(&r.bridge_key)
        .and_then(|spec| crate::input::resolve::validate_bridge(&spec, "bridge").ok())
        .map(|b| crate::permit::bridge_hash(&b));
    let finished = r
        .finished_at
        .as_deref()
        .ok_or_else(|| Error::Internal(format!("study {} has no finish time", r.id)))?;
    let at: DateTime<Utc> = DateTime::parse_from_rfc3339(finished)
        .map_err(|e| Error::Internal(format!("study {}: finish time {finished:?}: {e}", r.id)))?
        .with_timezone(&Utc);
    let validity = chrono::Duration::from_std(ctx.config.permit_validity)
        .map_err(|e| Error::Internal(format!("permit validity: {e}")))?;
    Ok(CardDocument::new(
        BridgeId {
            id: r.bridge_key.clone(),
            hash,
        },
        &r.id,
        finished,
        &timestamp(at + validity),
        ctx.signer.key_id(),
        &result,
    ))
}

/// The card page's QR text: a signed reference to the card document of study `r`.
pub(super) fn card_reference(ctx: &ApiContext, r: &StudyRecord) -> Option<String> {
    card_of(ctx, r)
        .ok()
        .map(|d| crate::offline::card_reference(&ctx.signer, &d))
}

/// The study whose card is bridge `id`'s current one (its latest succeeded study), as the card
/// page and the signed card document both show it; a 404 naming `id` without one.
pub(super) async fn current_card_study(ctx: &ApiContext, id: &str) -> Result<StudyRecord, Error> {
    ctx.store
        .latest_study_for_bridge(id)
        .await?
        .ok_or_else(|| {
            Error::not_found(
                "id",
                format!(
                    "no succeeded capacity study for bridge {id:?}; submit one to POST /v1/capacity-studies"
                ),
            )
        })
}

/// The current card (the latest succeeded study's) of bridge `id`, signed.
async fn card_document(
    State(ctx): State<ApiContext>,
    Path(id): Path<String>,
) -> Result<Response, Error> {
    let r = current_card_study(&ctx, &id).await?;
    let d = card_of(&ctx, &r)?;
    Ok(axum::Json(crate::offline::export_card(&ctx.signer, &d)).into_response())
}
