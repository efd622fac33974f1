//! Offline checking: what a field tool checks at the bridge with no network, against the
//! service's public key alone.
//!
//! - The **compact permit** (`PNT1.`): the fields of a permit a bridge needs (which permit,
//!   bridge, vehicle, condition, speed, column, lateral position, current, validity, the key)
//!   as canonical JSON, and an Ed25519 signature over exactly those bytes (domain tag
//!   [`COMPACT_PERMIT_TAG`]), in one line of text small enough for a QR code:
//!   `PNT1.` + canonical JSON + `.` + base64url(signature, no padding).
//! - The **card document** ([`CARD_FORMAT`]): a bridge's current crossing card (every class ×
//!   condition × current's verdict and limit, the heaviest tracked and wheeled class per row),
//!   the bridge's id and hash, the study it came from, its validity and key, signed as a
//!   permit is ([`crate::signing::signed_bytes`] with its own tag) and exported in the same
//!   envelope (`format`, `algorithm`, `key_id`, `document`, `signature`).
//! - The **card reference** (`PNC1.`): the card page's QR code, a compact signed statement
//!   naming the card document by its SHA-256 (the whole card does not fit a scannable code).
//!
//! The compact forms and the card document are signed by the node that serves them, after the
//! permit they restate has verified under the key the keyring holds for it (a permit that
//! does not verify gets no compact form); Ed25519 is deterministic, so the same node serves the
//! same bytes every time. Every reader parses with [`crate::signing::parse_strict`] and refuses
//! JSON that is not in its canonical form, so the bytes read are the bytes signed.

use base64::Engine;
use ed25519_dalek::{Signature, VerifyingKey};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use sha2::{Digest, Sha256};

use crate::signing::{
    ALGORITHM, BridgeId, PermitDocument, Signer, canonical_json, key_id, only_fields, parse_strict,
    signed_bytes, verify_value,
};
use crate::study::StudyResult;

/// The compact permit's domain tag (its signature can pass for no other document's).
pub const COMPACT_PERMIT_TAG: &str = "pontoon-permit-compact/1";
/// What a compact permit's text starts with.
pub const COMPACT_PERMIT_PREFIX: &str = "PNT1.";
/// The card document's format and domain tag.
pub const CARD_FORMAT: &str = "pontoon-card/1";
/// The card reference's domain tag.
pub const CARD_REFERENCE_TAG: &str = "pontoon-card-reference/1";
/// What a card reference's text starts with.
pub const CARD_REFERENCE_PREFIX: &str = "PNC1.";
/// The longest compact text a reader accepts (a version-40 QR code holds 2,953 bytes).
pub const MAX_COMPACT_BYTES: usize = 4096;

const B64URL: base64::engine::GeneralPurpose = base64::engine::general_purpose::URL_SAFE_NO_PAD;
const B64: base64::engine::GeneralPurpose = base64::engine::general_purpose::STANDARD;

/// What the compact permit promises, as signed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompactPermit {
    pub permit_id: String,
    /// The key that signed this compact form.
    pub key_id: String,
    pub bridge: String,
    /// [`crate::permit::bridge_hash`] of the bridge as assessed.
    pub bridge_hash: Option<String>,
    /// The vehicle identity's id and its catalogue class, if any.
    pub vehicle: String,
    pub class: Option<String>,
    pub condition: Option<String>,
    /// [min, max].
    pub speed_kmh: [f64; 2],
    pub spacing_m: f64,
    pub max_vehicles: i64,
    pub eccentricity_m: [f64; 2],
    pub current_ms: [f64; 2],
    pub issued_at: String,
    pub valid_until: String,
}

impl CompactPermit {
    pub fn from_document(d: &PermitDocument, key_id: &str) -> Self {
        Self {
            permit_id: d.permit_id.clone(),
            key_id: key_id.to_string(),
            bridge: d.bridge.id.clone(),
            bridge_hash: d.bridge.hash.clone(),
            vehicle: d.vehicle.id.clone(),
            class: d.vehicle.class.clone(),
            condition: d.condition.clone(),
            speed_kmh: [d.speed_kmh.min, d.speed_kmh.max],
            spacing_m: d.spacing_m,
            max_vehicles: d.max_vehicles,
            eccentricity_m: [d.eccentricity_m.min, d.eccentricity_m.max],
            current_ms: [d.current_ms.min, d.current_ms.max],
            issued_at: d.issued_at.clone(),
            valid_until: d.valid_until.clone(),
        }
    }
}

/// `prefix` + canonical JSON + `.` + base64url(signature under `tag`).
fn compact_text(signer: &Signer, prefix: &str, tag: &str, v: &Value) -> String {
    let sig = signer.sign_tagged(tag, v);
    format!("{prefix}{}.{}", canonical_json(v), B64URL.encode(sig))
}

/// Open a compact text: its JSON (strict and canonical) and its signature under `tag` by the
/// key its `key_id` names, looked up by `key`.
fn open_compact(
    key: &dyn Fn(Option<&str>) -> Option<VerifyingKey>,
    prefix: &str,
    tag: &str,
    text: &str,
) -> Result<Value, String> {
    let text = text.trim();
    if text.len() > MAX_COMPACT_BYTES {
        return Err(format!("longer than {MAX_COMPACT_BYTES} bytes"));
    }
    let rest = text
        .strip_prefix(prefix)
        .ok_or_else(|| format!("does not start with {prefix:?}"))?;
    let (json, sig) = rest
        .rsplit_once('.')
        .ok_or("has no \".\" before its signature")?;
    let v = parse_strict(json).map_err(|e| format!("its JSON: {e}"))?;
    if canonical_json(&v) != json {
        return Err(
            "its JSON is not in canonical form (sorted keys, no whitespace): the signature covers the canonical bytes"
                .into(),
        );
    }
    let named = v.get("key_id").and_then(Value::as_str);
    let public = key(named)
        .ok_or_else(|| format!("no public key given for key {}", named.unwrap_or("(none)")))?;
    let ours = key_id(&public);
    if named != Some(ours.as_str()) {
        return Err(format!(
            "it names key {named:?}, not the key given ({ours}): verify with the key that signed it"
        ));
    }
    let bytes = B64URL
        .decode(sig)
        .map_err(|_| "its signature is not base64url".to_string())?;
    let sig = Signature::from_slice(&bytes)
        .map_err(|_| "its signature is not an Ed25519 signature".to_string())?;
    public
        .verify_strict(&signed_bytes(tag, &v), &sig)
        .map_err(|_| {
            "its signature does not match its contents (altered, or not signed with this key)"
                .to_string()
        })?;
    Ok(v)
}

/// The compact permit's text (what the permit page's QR code holds), signed by `signer`.
pub fn compact_permit(signer: &Signer, d: &PermitDocument) -> String {
    let c = CompactPermit::from_document(d, signer.key_id());
    let v = serde_json::to_value(&c).expect("compact permit serialises");
    compact_text(signer, COMPACT_PERMIT_PREFIX, COMPACT_PERMIT_TAG, &v)
}

/// Verify a compact permit's text with the key it names (looked up by `key`).
pub fn verify_compact_permit(
    key: &dyn Fn(Option<&str>) -> Option<VerifyingKey>,
    text: &str,
) -> Result<CompactPermit, String> {
    let v = open_compact(key, COMPACT_PERMIT_PREFIX, COMPACT_PERMIT_TAG, text)?;
    serde_json::from_value(v).map_err(|e| format!("it is not a compact permit: {e}"))
}

/// The heaviest permitted class of one kind in a card row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardHeaviest {
    pub vehicle_class: String,
    pub mlc: u32,
    pub max_speed_kmh: f64,
}

/// One row of the card: a condition and current, the heaviest tracked and wheeled class
/// permitted (`null`: none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardRow {
    pub condition: String,
    pub current_ms: f64,
    pub heaviest_tracked: Option<CardHeaviest>,
    pub heaviest_wheeled: Option<CardHeaviest>,
}

/// One class × condition × current's verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardVerdict {
    pub vehicle_class: String,
    /// `tracked` or `wheeled`.
    pub kind: String,
    pub mlc: u32,
    pub condition: String,
    pub current_ms: f64,
    /// Permitted at some speed (`max_speed_kmh` set) or not.
    pub permitted: bool,
    pub max_speed_kmh: Option<f64>,
    /// The governing utilisation at `max_speed_kmh` (at the failing speed when not permitted).
    pub utilisation: Option<f64>,
    pub freeboard_limit: Option<f64>,
}

/// A crossing card as signed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardDocument {
    pub format: String,
    pub bridge: BridgeId,
    pub study_id: String,
    /// When the study finished (the card's time).
    pub issued_at: String,
    /// `issued_at` plus the service's permit validity.
    pub valid_until: String,
    pub key_id: String,
    pub card: Vec<CardRow>,
    pub classes: Vec<CardVerdict>,
}

impl CardDocument {
    /// The card document of a succeeded study's result.
    pub fn new(
        bridge: BridgeId,
        study_id: &str,
        issued_at: &str,
        valid_until: &str,
        key_id: &str,
        r: &StudyResult,
    ) -> Self {
        let heaviest = |c: &Option<crate::study::CardClass>| {
            c.as_ref().map(|c| CardHeaviest {
                vehicle_class: c.vehicle_class.clone(),
                mlc: c.mlc,
                max_speed_kmh: c.max_speed_kmh,
            })
        };
        Self {
            format: CARD_FORMAT.into(),
            bridge,
            study_id: study_id.into(),
            issued_at: issued_at.into(),
            valid_until: valid_until.into(),
            key_id: key_id.into(),
            card: r
                .card
                .iter()
                .map(|e| CardRow {
                    condition: e.condition.as_str().into(),
                    current_ms: e.current_ms,
                    heaviest_tracked: heaviest(&e.heaviest_tracked),
                    heaviest_wheeled: heaviest(&e.heaviest_wheeled),
                })
                .collect(),
            classes: r
                .classes
                .iter()
                .map(|c| CardVerdict {
                    vehicle_class: c.vehicle_class.clone(),
                    kind: match c.kind {
                        crate::input::catalogue::Kind::Tracked => "tracked",
                        crate::input::catalogue::Kind::Wheeled => "wheeled",
                    }
                    .into(),
                    mlc: c.mlc,
                    condition: c.condition.as_str().into(),
                    current_ms: c.current_ms,
                    permitted: c.max_speed_kmh.is_some(),
                    max_speed_kmh: c.max_speed_kmh,
                    utilisation: c.utilisation.filter(|u| u.is_finite()),
                    freeboard_limit: c.freeboard_limit.filter(|u| u.is_finite()),
                })
                .collect(),
        }
    }

    /// SHA-256 (hex) of the bytes the card's signature covers: what a card reference names.
    pub fn digest(&self) -> String {
        let v = serde_json::to_value(self).expect("card serialises");
        hex(&Sha256::digest(signed_bytes(CARD_FORMAT, &v)))
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

/// The exported, signed card (what `GET /v1/bridges/{id}/card/document` returns and
/// `pontoon card verify` reads).
pub fn export_card(signer: &Signer, d: &CardDocument) -> Value {
    let v = serde_json::to_value(d).expect("card serialises");
    serde_json::json!({
        "format": CARD_FORMAT,
        "algorithm": ALGORITHM,
        "key_id": d.key_id,
        "document": v,
        "signature": B64.encode(signer.sign_tagged(CARD_FORMAT, &v)),
    })
}

/// Verify an exported card (read with `parse_strict`) with the key it names. Fails on any
/// changed, added or removed field, and on an envelope other than [`export_card`]'s.
pub fn verify_card(
    key: &dyn Fn(Option<&str>) -> Option<VerifyingKey>,
    exported: &Value,
) -> Result<CardDocument, String> {
    only_fields(
        exported,
        "the file",
        &["format", "algorithm", "key_id", "document", "signature"],
    )?;
    if exported.get("format").and_then(Value::as_str) != Some(CARD_FORMAT) {
        return Err(format!(
            "unknown format {:?} (expected {CARD_FORMAT:?})",
            exported.get("format")
        ));
    }
    if exported.get("algorithm").and_then(Value::as_str) != Some(ALGORITHM) {
        return Err(format!(
            "unknown signature algorithm {:?} (expected {ALGORITHM:?})",
            exported.get("algorithm")
        ));
    }
    let named = exported.get("key_id").and_then(Value::as_str);
    let public = key(named)
        .ok_or_else(|| format!("no public key given for key {}", named.unwrap_or("(none)")))?;
    let ours = key_id(&public);
    if named != Some(ours.as_str()) {
        return Err(format!(
            "key_id {named:?} is not the id of the key given ({ours}): verify with the key that signed it"
        ));
    }
    let doc_value = exported
        .get("document")
        .ok_or("the file has no \"document\"")?;
    let document: CardDocument = serde_json::from_value(doc_value.clone())
        .map_err(|e| format!("the document is not a card document: {e}"))?;
    if document.format != CARD_FORMAT || document.key_id != ours {
        return Err(format!(
            "the document's format {:?} or key {:?} is not the envelope's",
            document.format, document.key_id
        ));
    }
    verify_value(
        &public,
        CARD_FORMAT,
        doc_value,
        exported.get("signature").and_then(Value::as_str),
    )
    .map_err(|e| format!("card of bridge {}: {e}", document.bridge.id))?;
    Ok(document)
}

/// What the card page's QR code states, as signed: which card document, by its digest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardReference {
    pub bridge: String,
    pub study_id: String,
    /// [`CardDocument::digest`] of the document referred to.
    pub document_sha256: String,
    pub issued_at: String,
    pub valid_until: String,
    pub key_id: String,
}

/// The card reference's text (`PNC1.`…) for document `d`, signed by `signer`.
pub fn card_reference(signer: &Signer, d: &CardDocument) -> String {
    let r = CardReference {
        bridge: d.bridge.id.clone(),
        study_id: d.study_id.clone(),
        document_sha256: d.digest(),
        issued_at: d.issued_at.clone(),
        valid_until: d.valid_until.clone(),
        key_id: signer.key_id().to_string(),
    };
    let v = serde_json::to_value(&r).expect("reference serialises");
    compact_text(signer, CARD_REFERENCE_PREFIX, CARD_REFERENCE_TAG, &v)
}

/// Verify a card reference's text with the key it names.
pub fn verify_card_reference(
    key: &dyn Fn(Option<&str>) -> Option<VerifyingKey>,
    text: &str,
) -> Result<CardReference, String> {
    let v = open_compact(key, CARD_REFERENCE_PREFIX, CARD_REFERENCE_TAG, text)?;
    serde_json::from_value(v).map_err(|e| format!("it is not a card reference: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signing::{Band, SOLVER_VERSION};

    fn document() -> PermitDocument {
        PermitDocument {
            format: crate::signing::PERMIT_FORMAT.into(),
            permit_id: "3f2c7a9e-1b4d-4e8a-9c1f-2a6b8d0e4f17".into(),
            assessment_id: "a-1".into(),
            bridge: BridgeId {
                id: "ribbon-84-hinged-steel".into(),
                hash: Some("0123456789abcdef".into()),
            },
            vehicle: crate::permit::VehicleIdentity {
                id: "veh-0123456789abcdef".into(),
                label: "MLC 70 tracked".into(),
                class: Some("MLC70T".into()),
            },
            condition: Some("caution".into()),
            speed_kmh: Band {
                min: 2.5,
                max: 12.5,
            },
            spacing_m: 30.5,
            max_vehicles: 1,
            eccentricity_m: Band {
                min: -0.5,
                max: 0.5,
            },
            current_ms: Band { min: 0.0, max: 1.5 },
            freeboard_utilisation: 0.6,
            freeboard_limit: 0.8,
            coverage: serde_json::json!({}),
            issued_at: "2026-01-01T00:00:00.000000Z".into(),
            valid_until: "2026-01-04T00:00:00.000000Z".into(),
            solver_version: SOLVER_VERSION.into(),
        }
    }

    fn any(s: &Signer) -> impl Fn(Option<&str>) -> Option<VerifyingKey> + '_ {
        move |_| Some(s.public())
    }

    /// Every byte of the compact text is covered: flipping any one of them fails (or, in the
    /// prefix, is refused as another format).
    #[test]
    fn every_byte_of_a_compact_permit_is_covered() {
        let s = Signer::generate();
        let text = compact_permit(&s, &document());
        let ok = verify_compact_permit(&any(&s), &text).unwrap();
        assert_eq!(ok, CompactPermit::from_document(&document(), s.key_id()));
        for i in 0..text.len() {
            let mut b = text.clone().into_bytes();
            b[i] = if b[i] == b'A' { b'B' } else { b'A' };
            let t = String::from_utf8(b).unwrap();
            assert!(verify_compact_permit(&any(&s), &t).is_err(), "byte {i}");
        }
        let other = Signer::generate();
        assert!(verify_compact_permit(&any(&other), &text).is_err());
        // Re-spaced JSON is refused even though it means the same.
        let spaced = text.replacen("{\"bridge\"", "{ \"bridge\"", 1);
        assert!(
            verify_compact_permit(&any(&s), &spaced)
                .unwrap_err()
                .contains("canonical")
        );
    }

    #[test]
    fn card_documents_and_references_verify_and_bind() {
        let s = Signer::generate();
        let d = CardDocument {
            format: CARD_FORMAT.into(),
            bridge: BridgeId {
                id: "br-1".into(),
                hash: Some("ab".into()),
            },
            study_id: "st-1".into(),
            issued_at: "2026-01-01T00:00:00.000000Z".into(),
            valid_until: "2026-01-04T00:00:00.000000Z".into(),
            key_id: s.key_id().into(),
            card: vec![],
            classes: vec![],
        };
        let e = export_card(&s, &d);
        assert_eq!(verify_card(&any(&s), &e).unwrap(), d);
        let mut changed = e.clone();
        changed["document"]["valid_until"] = "2027-01-04T00:00:00.000000Z".into();
        assert!(verify_card(&any(&s), &changed).is_err());
        assert!(verify_card(&any(&Signer::generate()), &e).is_err());
        let r = card_reference(&s, &d);
        let back = verify_card_reference(&any(&s), &r).unwrap();
        assert_eq!(back.document_sha256, d.digest());
        // A compact permit is not a card reference, nor the other way round.
        assert!(verify_compact_permit(&any(&s), &r).is_err());
    }
}
