//! `pontoon signing-key`: the permit signing keys every node verifies with.

use super::common::runtime;
use clap::Subcommand;
use std::process::ExitCode;

#[derive(Subcommand)]
pub(super) enum SigningKeyCommand {
    /// List the keys a permit may still be verified with.
    List,
    /// Replace the key in the key file with a new one: the old file is kept beside it as
    /// `<file>.<old key id>.retired`, the old key retired (what it signed still verifies), the
    /// new one registered. Restart the nodes that read this file so they sign with it.
    Rotate,
    /// Revoke a key by id (retired or not): every permit it signed is refused from now on.
    Revoke { key_id: String },
}

pub(super) fn signing_key(
    command: SigningKeyCommand,
    url: &str,
    file: Option<std::path::PathBuf>,
) -> ExitCode {
    let Some(rt) = runtime() else {
        return ExitCode::FAILURE;
    };
    let config = pontoon::config::Config {
        database_url: url.to_string(),
        signing_key_file: file,
        ..Default::default()
    };
    let r = rt.block_on(async {
        let store = pontoon::store::open(url)
            .await
            .map_err(|e| format!("cannot open {url}: {e}"))?;
        let now = pontoon::store::timestamp(chrono::Utc::now());
        let r = match command {
            SigningKeyCommand::List => {
                for k in store
                    .valid_signing_keys(&now, 1000)
                    .await
                    .map_err(|e| e.to_string())?
                {
                    println!(
                        "{}\t{}\tcreated {}{}",
                        k.key_id,
                        k.public_key,
                        k.created_at,
                        k.retired_at
                            .map(|t| format!(", retired {t}"))
                            .unwrap_or_default()
                    );
                }
                Ok(())
            }
            SigningKeyCommand::Rotate => {
                let path = config.signing_key_path()?;
                pontoon::jobs::node::rotate_signing_key(store.as_ref(), &path, "cli")
                    .await
                    .map(|(old, new)| {
                        eprintln!(
                            "signing key rotated: {new} signs from now on (restart the nodes that read {}); {old} is retired and still verifies what it signed",
                            path.display()
                        );
                    })
            }
            SigningKeyCommand::Revoke { key_id } => {
                match store.revoke_signing_key(&key_id, &now, "cli").await {
                    Ok(true) => {
                        eprintln!("revoked {key_id}: permits it signed are refused from now on");
                        Ok(())
                    }
                    Ok(false) => Err(format!("no key {key_id:?}, or it was revoked already")),
                    Err(e) => Err(e.to_string()),
                }
            }
        };
        store.close().await;
        r
    });
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
