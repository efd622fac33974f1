//! The printable permit: one A4 sheet a bridge commander can post or hand over, with what the
//! permit allows (bridge, vehicle, condition, speed band, spacing, current, validity) and how
//! to verify it offline (the signing key's fingerprint and the signature over the canonical
//! document the signing module rebuilds from the stored row).

use std::fmt::Write;

use super::html::{esc, facts, page};
use crate::signing::PermitDocument;

/// How a reader checks the permit, and its state now.
#[derive(Debug, Clone)]
pub struct Verification {
    /// `ed25519:` and the first 8 bytes of SHA-256 of the public key (the key id).
    pub key_id: String,
    /// SHA-256 of the 32-byte public key, hex.
    pub fingerprint_sha256: String,
    pub public_key_b64: String,
    pub signature_b64: Option<String>,
    /// `Err(why)` when the stored row no longer verifies under the service's key.
    pub signature: Result<(), String>,
    pub valid_now: bool,
    pub revoked_at: Option<String>,
    pub revocation_reason: Option<String>,
    /// Where the signed document is served (`/v1/permits/{id}/document`).
    pub document_href: String,
    /// The compact signed permit (`crate::offline::compact_permit`) the page's QR code holds;
    /// `None` for a permit that is revoked or does not verify (no code is printed).
    pub compact: Option<String>,
}

/// A4 portrait, one sheet: fixed margins, a compact type size, nothing that breaks a page.
const PRINT_STYLE: &str = r#"
@page{size:A4 portrait;margin:14mm}
body.permit{max-width:760px}
.permit h1{font-size:1.5em}
.permit .big{font-size:1.15em}
.permit .state{border:2px solid currentColor;padding:.4em .7em;border-radius:6px;font-weight:700;display:inline-block}
.permit .state.ok{color:var(--go)}.permit .state.bad{color:var(--nogo)}
.permit .sig{font-size:.8em}
.permit .qr{display:flex;gap:1em;align-items:flex-start;break-inside:avoid}
.permit .qr svg{width:42mm;height:42mm;flex:none}
.permit .qr p{font-size:.8em;margin:0}
@media print{body.permit{font-size:11pt;max-width:none}.permit h2{margin:.8em 0 .3em}}
"#;

fn band(min: f64, max: f64, unit: &str, digits: usize) -> String {
    if (max - min).abs() < 1e-9 {
        format!("exactly {min:.digits$} {unit}")
    } else {
        format!("{min:.digits$} to {max:.digits$} {unit}")
    }
}

/// The QR code of the compact signed permit, with its size and how to check it.
fn qr_block(text: &str) -> String {
    match super::qr::render(text) {
        Ok(q) => format!(
            "<h2>Check offline</h2><div class=\"qr\" id=\"permit-qr\">{}<p>The code holds the compact signed permit ({} bytes; QR version {}, error correction {}). Scan it and run <code>pontoon permits verify - --key KEY</code> with the text on standard input; no network is needed.</p></div>",
            q.svg, q.bytes, q.version, q.ecc
        ),
        Err(e) => format!("<p>No QR code: {}</p>", esc(&e)),
    }
}

/// The permit page.
pub fn render(d: &PermitDocument, v: &Verification) -> String {
    let state = if v.revoked_at.is_some() {
        ("bad", "REVOKED".to_string())
    } else if v.signature.is_err() {
        ("bad", "SIGNATURE DOES NOT VERIFY".to_string())
    } else if v.valid_now {
        ("ok", "VALID".to_string())
    } else {
        ("bad", "NOT VALID NOW (outside its validity)".to_string())
    };
    let grid = d
        .coverage
        .get("speed_grid_kmh")
        .and_then(|g| g.as_f64())
        .map_or(String::new(), |g| {
            format!(" (every {g:.1} km/h grid speed and the peaks between them solved)")
        });
    let counts: Vec<String> = d
        .coverage
        .get("vehicle_counts")
        .and_then(|c| c.as_array())
        .map(|a| a.iter().map(|x| x.to_string()).collect())
        .unwrap_or_default();
    let vehicle = match &d.vehicle.class {
        Some(c) => format!("{} — class {c}", d.vehicle.label),
        None => d.vehicle.label.clone(),
    };
    let mut body = String::new();
    let _ = write!(
        body,
        "<h1>Crossing permit</h1><p class=\"mono\" id=\"permit-id\">{}</p><p><span class=\"state {}\" id=\"state\">{}</span></p>",
        esc(&d.permit_id),
        state.0,
        esc(&state.1)
    );
    if let (Some(at), reason) = (&v.revoked_at, &v.revocation_reason) {
        let _ = write!(
            body,
            "<p>Revoked at {}: {}</p>",
            esc(at),
            esc(reason.as_deref().unwrap_or("no reason given"))
        );
    }
    if let Err(why) = &v.signature {
        let _ = write!(body, "<p>Not to be honoured: {}.</p>", esc(why));
    }
    body.push_str("<h2>What may cross</h2><div class=\"big\">");
    body.push_str(&facts(&[
        ("Bridge", d.bridge.id.clone()),
        ("Vehicle", vehicle),
        (
            "Condition",
            d.condition.clone().unwrap_or_else(|| "as assessed".into()),
        ),
        (
            "Speed",
            format!(
                "{}{grid}",
                band(d.speed_kmh.min, d.speed_kmh.max, "km/h", 1)
            ),
        ),
        (
            "Column",
            if d.max_vehicles > 1 {
                format!(
                    "up to {} vehicles ({} repetitions solved), clear gap exactly {:.1} m",
                    d.max_vehicles,
                    counts.join(", "),
                    d.spacing_m
                )
            } else {
                "one vehicle at a time".to_string()
            },
        ),
        (
            "Lateral position",
            band(
                d.eccentricity_m.min,
                d.eccentricity_m.max,
                "m off the centreline",
                2,
            ),
        ),
        (
            "Current",
            band(d.current_ms.min, d.current_ms.max, "m/s", 2),
        ),
        (
            "Valid",
            format!("from {} until {}", d.issued_at, d.valid_until),
        ),
    ]));
    body.push_str("</div><h2>Basis</h2>");
    body.push_str(&facts(&[
        ("Assessment", d.assessment_id.clone()),
        (
            "Freeboard utilisation",
            format!(
                "{:.4} (limit {:.4})",
                d.freeboard_utilisation, d.freeboard_limit
            ),
        ),
        (
            "Bridge as assessed",
            d.bridge.hash.clone().unwrap_or_else(|| "–".into()),
        ),
        ("Solver version", d.solver_version.clone()),
    ]));
    if let Some(text) = &v.compact {
        body.push_str(&qr_block(text));
    }
    body.push_str("<h2>Verification</h2><div class=\"sig\">");
    body.push_str(&facts(&[
        ("Algorithm", "Ed25519 (RFC 8032)".into()),
        ("Key id", v.key_id.clone()),
        ("Key fingerprint (SHA-256)", v.fingerprint_sha256.clone()),
        ("Public key (base64)", v.public_key_b64.clone()),
        (
            "Signature (base64)",
            v.signature_b64.clone().unwrap_or_else(|| "none".into()),
        ),
        ("Signed document", v.document_href.clone()),
    ]));
    let _ = write!(
        body,
        "<p>Verify offline: fetch the signed document and run <code>pontoon permits verify DOCUMENT.json --key KEY</code> with the service's public key (<code>GET /v1/permit-signing-key</code>); its fingerprint must equal the one above. Format {}.</p></div>",
        esc(&d.format)
    );
    page(
        &format!("Permit {}", d.permit_id),
        "permit",
        PRINT_STYLE,
        &body,
    )
}
