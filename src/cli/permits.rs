//! `pontoon permits verify`: an exported permit checked offline against a public key.

use clap::Subcommand;
use std::process::ExitCode;

#[derive(Subcommand)]
pub(super) enum PermitsCommand {
    /// Verify an exported permit (`GET /v1/permits/{id}/document`) against the service's
    /// public keys (`GET /v1/permit-signing-key` body: the key each signature names is taken
    /// from its list; or one base64 key). Exit 0 only if the signature holds, the permit is not
    /// revoked and it is valid now.
    Verify {
        file: String,
        /// File holding the public key.
        #[arg(long)]
        key: String,
    },
}

pub(super) fn verify_permit(file: &str, key: &str) -> ExitCode {
    // An exported permit is a few kB; a file far larger is not one (and is not read whole).
    const MAX_FILE_BYTES: u64 = 1 << 20;
    let read = |p: &str| {
        use std::io::Read;
        let mut text = String::new();
        std::fs::File::open(p)
            .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
            .map_err(|e| format!("cannot read {p}: {e}"))?;
        if text.len() as u64 > MAX_FILE_BYTES {
            return Err(format!("{p} is larger than {MAX_FILE_BYTES} bytes"));
        }
        Ok(text)
    };
    let result = (|| {
        let keys =
            pontoon::signing::parse_public_keys(&read(key)?).map_err(|e| format!("{key}: {e}"))?;
        let exported = pontoon::signing::parse_strict(&read(file)?)
            .map_err(|e| format!("{file} is not a strictly formed JSON document: {e}"))?;
        // The key each signature names, from the keys given (a bare key stands for any);
        // when none is named so, the file's own key (`public_key`, listed last), which the
        // envelope check then holds the named id to.
        let lookup = |id: Option<&str>| {
            keys.iter()
                .find(|(k, _)| k.is_none() || k.as_deref() == id)
                .or(keys.last())
                .map(|(_, public)| *public)
        };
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
