//! `pontoon permits verify`: an exported permit, or the compact signed permit a permit page's
//! QR code holds, checked offline against a public key.

use clap::Subcommand;
use std::process::ExitCode;

#[derive(Subcommand)]
pub(super) enum PermitsCommand {
    /// Verify an exported permit (`GET /v1/permits/{id}/document`) against the service's
    /// public keys (`GET /v1/permit-signing-key` body: the key each signature names is taken
    /// from its list; or one base64 key). FILE ("-" for standard input) holds the exported
    /// JSON or the compact text a permit page's QR code holds (`PNT1.…`). Exit 0 only if the
    /// signature holds, the permit is not revoked and it is valid now.
    Verify {
        file: String,
        /// File holding the public key.
        #[arg(long)]
        key: String,
    },
}

/// Read a file ("-": standard input) of at most [`MAX_FILE_BYTES`].
pub(super) fn read_bounded(p: &str) -> Result<String, String> {
    use std::io::Read;
    let mut text = String::new();
    let read = if p == "-" {
        std::io::stdin()
            .take(MAX_FILE_BYTES + 1)
            .read_to_string(&mut text)
    } else {
        std::fs::File::open(p).and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
    };
    read.map_err(|e| format!("cannot read {p}: {e}"))?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(format!("{p} is larger than {MAX_FILE_BYTES} bytes"));
    }
    Ok(text)
}

/// An exported permit is a few kB; a file far larger is not one (and is not read whole).
const MAX_FILE_BYTES: u64 = 1 << 20;

/// The public keys in file `key`, as a lookup by the key id a signature names: a bare key
/// stands for any; when none is named so, the file's own key (`public_key`, listed last),
/// which the envelope check then holds the named id to.
pub(super) type KeyLookup = Box<dyn Fn(Option<&str>) -> Option<ed25519_dalek::VerifyingKey>>;

pub(super) fn key_lookup(key: &str) -> Result<KeyLookup, String> {
    let keys = pontoon::signing::parse_public_keys(&read_bounded(key)?)
        .map_err(|e| format!("{key}: {e}"))?;
    Ok(Box::new(move |id: Option<&str>| {
        keys.iter()
            .find(|(k, _)| k.is_none() || k.as_deref() == id)
            .or(keys.last())
            .map(|(_, public)| *public)
    }))
}

pub(super) fn verify_permit(file: &str, key: &str) -> ExitCode {
    let text = match read_bounded(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    if text
        .trim_start()
        .starts_with(pontoon::offline::COMPACT_PERMIT_PREFIX)
    {
        return verify_compact(&text, key);
    }
    let result = (|| {
        let lookup = key_lookup(key)?;
        let exported = pontoon::signing::parse_strict(&text)
            .map_err(|e| format!("{file} is not a strictly formed JSON document: {e}"))?;
        pontoon::signing::verify_export_with(&lookup, &exported)
    })();
    match result {
        Ok(v) => {
            let d = &v.document;
            println!(
                "signature valid: permit {} (assessment {}), bridge {}, vehicle {} ({}), speed {}–{} km/h, eccentricity {}–{} m, current {}–{} m/s, valid {} to {}, solver {}",
                d.permit_id,
                d.assessment_id,
                d.bridge.id,
                d.vehicle.id,
                d.vehicle.label,
                d.speed_kmh.min,
                d.speed_kmh.max,
                d.eccentricity_m.min,
                d.eccentricity_m.max,
                d.current_ms.min,
                d.current_ms.max,
                d.issued_at,
                d.valid_until,
                d.solver_version
            );
            if let Some(r) = &v.revoked {
                println!(
                    "REVOKED at {} by {}: {}",
                    r.revoked_at, r.revoked_by, r.reason
                );
                return ExitCode::from(1);
            }
            let now = pontoon::store::timestamp(chrono::Utc::now());
            if !(d.issued_at.as_str() <= now.as_str() && now.as_str() < d.valid_until.as_str()) {
                println!("NOT VALID NOW ({now})");
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: permit does not verify: {e}");
            ExitCode::from(1)
        }
    }
}

/// The compact signed permit (a permit page's QR code): its signature and its validity now.
/// It carries no revocation (a printed code cannot learn of one): `GET /v1/permits/{id}`
/// answers that where there is a network.
fn verify_compact(text: &str, key: &str) -> ExitCode {
    let result =
        key_lookup(key).and_then(|lookup| pontoon::offline::verify_compact_permit(&lookup, text));
    match result {
        Ok(c) => {
            println!(
                "signature valid: compact permit {} (key {}), bridge {} (hash {}), vehicle {}{}, condition {}, speed {}–{} km/h, column of up to {} at {} m, eccentricity {}–{} m, current {}–{} m/s, valid {} to {}",
                c.permit_id,
                c.key_id,
                c.bridge,
                c.bridge_hash.as_deref().unwrap_or("-"),
                c.vehicle,
                c.class
                    .as_deref()
                    .map(|k| format!(" (class {k})"))
                    .unwrap_or_default(),
                c.condition.as_deref().unwrap_or("as assessed"),
                c.speed_kmh[0],
                c.speed_kmh[1],
                c.max_vehicles,
                c.spacing_m,
                c.eccentricity_m[0],
                c.eccentricity_m[1],
                c.current_ms[0],
                c.current_ms[1],
                c.issued_at,
                c.valid_until,
            );
            let now = pontoon::store::timestamp(chrono::Utc::now());
            if !(c.issued_at.as_str() <= now.as_str() && now.as_str() < c.valid_until.as_str()) {
                println!("NOT VALID NOW ({now})");
                return ExitCode::from(1);
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: compact permit does not verify: {e}");
            ExitCode::from(1)
        }
    }
}
