//! `pontoon keys`: API keys in the service's database (create, list, revoke).

use super::common::runtime;
use clap::Subcommand;
use std::process::ExitCode;

#[derive(Subcommand)]
pub(super) enum KeysCommand {
    /// Create a key and print it once (stdout); only its hash is stored.
    Create {
        /// viewer (read), planner (also submit, register bridges, cancel own jobs) or
        /// approver (also revoke permits, manage keys, cancel any job, read the audit).
        #[arg(long)]
        role: String,
        /// Who or what the key is for.
        #[arg(long)]
        name: String,
    },
    /// List keys (never their tokens).
    List,
    /// Revoke a key by id; it is refused from now on.
    Revoke { id: String },
}

pub(super) fn keys(command: KeysCommand, url: &str) -> ExitCode {
    let Some(rt) = runtime() else {
        return ExitCode::FAILURE;
    };
    rt.block_on(async {
        let store = match pontoon::store::open(url).await {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: cannot open {url}: {e}");
                return ExitCode::FAILURE;
            }
        };
        let code = match command {
            KeysCommand::Create { role, name } => {
                let Some(role) = pontoon::auth::Role::parse(&role) else {
                    eprintln!("error: --role must be viewer, planner or approver, got {role:?}");
                    return ExitCode::from(2);
                };
                if let Err(m) = pontoon::api::auth::check_key_name(&name) {
                    eprintln!("error: --name {m}");
                    return ExitCode::from(2);
                }
                match pontoon::api::auth::create_key(store.as_ref(), name.trim(), role, "cli").await
                {
                    Ok((k, token)) => {
                        eprintln!(
                            "created {} key {} ({:?}); the key is shown only now:",
                            k.role, k.id, k.name
                        );
                        println!("{token}");
                        ExitCode::SUCCESS
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                }
            }
            KeysCommand::List => {
                let mut after: Option<String> = None;
                println!(
                    "{:<16} {:<9} {:<28} {:<28} name",
                    "id", "role", "created_at", "revoked_at"
                );
                loop {
                    let page = match store.list_keys(after.as_deref(), 500).await {
                        Ok(p) => p,
                        Err(e) => {
                            eprintln!("error: {e}");
                            return ExitCode::FAILURE;
                        }
                    };
                    for k in &page {
                        println!(
                            "{:<16} {:<9} {:<28} {:<28} {}",
                            k.id,
                            k.role,
                            k.created_at,
                            k.revoked_at.as_deref().unwrap_or("-"),
                            k.name
                        );
                    }
                    if page.len() < 500 {
                        break ExitCode::SUCCESS;
                    }
                    after = page.last().map(|k| k.id.clone());
                }
            }
            KeysCommand::Revoke { id } => {
                let now = pontoon::store::timestamp(chrono::Utc::now());
                match store.revoke_key(&id, &now, "cli").await {
                    Ok(Some(k)) => {
                        eprintln!(
                            "key {} revoked at {}",
                            k.id,
                            k.revoked_at.unwrap_or_default()
                        );
                        ExitCode::SUCCESS
                    }
                    Ok(None) => {
                        eprintln!("error: no key with id {id:?}");
                        ExitCode::from(2)
                    }
                    Err(e) => {
                        eprintln!("error: {e}");
                        ExitCode::FAILURE
                    }
                }
            }
        };
        store.close().await;
        code
    })
}
