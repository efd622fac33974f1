//! This process as a node of the service: its role, its row in the node table with a
//! heartbeat, and the signing key it brings. Any number of nodes of each role run against one
//! database and join or leave at any time: `pontoon serve` (the API and workers),
//! `pontoon serve --workers 0` (the API only) and `pontoon worker` (workers only, no HTTP).
//! A node's worker loops own leases as `<node id>/w<n>`, so `GET /v1/nodes` can say what each
//! node holds.

use std::sync::Arc;
use std::time::Duration;

use chrono::Utc;
use serde::Serialize;
use tokio::sync::watch;
use tracing::warn;

use crate::signing::Signer;
use crate::store::{NodeRecord, SigningKeyRecord, Store, StoreResult, timestamp};

/// What a node does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Role {
    /// `pontoon serve`: the API and workers.
    #[serde(rename = "api+workers")]
    ApiAndWorkers,
    /// `pontoon serve --workers 0`: the API only.
    #[serde(rename = "api")]
    Api,
    /// `pontoon worker`: workers only, no HTTP port.
    #[serde(rename = "worker")]
    Worker,
}

impl Role {
    pub fn as_str(self) -> &'static str {
        match self {
            Role::ApiAndWorkers => "api+workers",
            Role::Api => "api",
            Role::Worker => "worker",
        }
    }
    /// An HTTP node's role by its worker count.
    pub fn of_server(workers: usize) -> Role {
        if workers == 0 {
            Role::Api
        } else {
            Role::ApiAndWorkers
        }
    }
}

/// This process as a node.
#[derive(Debug, Clone)]
pub struct Node {
    /// 12 hex digits, new at every start.
    pub id: String,
    pub role: Role,
    pub started_at: String,
}

impl Node {
    pub fn new(role: Role) -> Node {
        Node {
            id: uuid::Uuid::new_v4().simple().to_string()[..12].to_string(),
            role,
            started_at: timestamp(Utc::now()),
        }
    }

    /// Record this node in the node table.
    pub async fn register(
        &self,
        store: &dyn Store,
        workers: usize,
        addr: Option<std::net::SocketAddr>,
        signer: &Signer,
    ) -> StoreResult<()> {
        store
            .register_node(&NodeRecord {
                id: self.id.clone(),
                role: self.role.as_str().into(),
                build: super::cache::solver_build().into(),
                hostname: hostname(),
                pid: i64::from(std::process::id()),
                addr: addr.map(|a| a.to_string()),
                workers: workers as i64,
                signing_key_id: Some(signer.key_id().into()),
                started_at: self.started_at.clone(),
                heartbeat_at: self.started_at.clone(),
                stopped_at: None,
            })
            .await
    }
}

/// The host's name (`/proc/sys/kernel/hostname`, `HOSTNAME`), for the node table.
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .map(|h| h.trim().to_string())
        .filter(|h| !h.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// Bring this node's signing key into the keyring every node verifies with, and refuse a key
/// that was retired (rotated away: this node was given an old key file) or revoked.
pub async fn register_signing_key(
    store: &dyn Store,
    signer: &Signer,
    node: &Node,
) -> Result<SigningKeyRecord, String> {
    let k = store
        .register_signing_key(&SigningKeyRecord {
            key_id: signer.key_id().into(),
            public_key: signer.public_b64(),
            created_at: timestamp(Utc::now()),
            created_by: Some(node.id.clone()),
            retired_at: None,
            revoked_at: None,
            revoked_by: None,
        })
        .await
        .map_err(|e| e.to_string())?;
    if k.public_key != signer.public_b64() {
        return Err(format!(
            "the keyring holds another public key under this key's id {}",
            k.key_id
        ));
    }
    if let Some(at) = &k.revoked_at {
        return Err(format!(
            "signing key {} was revoked at {at}; give this node a new key file (pontoon signing-key rotate)",
            k.key_id
        ));
    }
    if let Some(at) = &k.retired_at {
        return Err(format!(
            "signing key {} was retired at {at} (rotated); give this node the current key file",
            k.key_id
        ));
    }
    Ok(k)
}

/// Renew this node's heartbeat every `interval` until `shutdown`, then mark it stopped. A node
/// whose row is gone (forgotten after a long partition) registers nothing again: it keeps its
/// leases' fencing, and `GET /v1/nodes` lists it again after its next restart.
pub async fn heartbeat(
    store: Arc<dyn Store>,
    id: String,
    interval: Duration,
    mut shutdown: watch::Receiver<bool>,
) {
    let mut tick = tokio::time::interval(interval);
    tick.tick().await;
    loop {
        tokio::select! {
            _ = tick.tick() => {
                if let Err(e) = store.heartbeat_node(&id, &timestamp(Utc::now())).await {
                    warn!(error = %e, "node heartbeat failed; retrying");
                }
            }
            _ = shutdown.changed() => break,
        }
    }
    if let Err(e) = store.stop_node(&id, &timestamp(Utc::now())).await {
        warn!(error = %e, "marking the node stopped failed; its heartbeat will age out");
    }
}

/// Valid permits a start looks at for their signing keys (the message names a few).
const KEY_CHECK_PERMITS: i64 = 1000;

/// The signing key: read from `path`, or created there. Every node may bring its own key (its
/// public half goes into the keyring, where what it signs verifies on every node), so a node
/// without a key file creates one — unless its key file was probably lost: permits signed by
/// keys no live node holds are still valid. That start is refused unless
/// `config.new_signing_key` says to create a new key (issue 27: a lost key is not replaced
/// silently). What the lost key signed keeps verifying while the keyring holds its public half;
/// revoke that key (`pontoon signing-key revoke`) if it may have leaked rather than been lost.
async fn load_signer(
    store: &dyn Store,
    config: &crate::config::Config,
    path: &std::path::Path,
) -> Result<(Signer, bool), String> {
    if !path.exists() {
        let now = timestamp(Utc::now());
        let valid = store
            .list_permits(&crate::store::PermitFilter {
                valid_at: Some(now.clone()),
                limit: KEY_CHECK_PERMITS,
                ..Default::default()
            })
            .await
            .map_err(|e| format!("database: {e}"))?;
        // A node's key is held while the node lives (a heartbeat within the lease).
        let since =
            timestamp(Utc::now() - chrono::Duration::from_std(config.lease).unwrap_or_default());
        let held: Vec<String> = store
            .live_nodes(&since, 10_000)
            .await
            .map_err(|e| format!("database: {e}"))?
            .into_iter()
            .filter_map(|n| n.signing_key_id)
            .collect();
        let orphaned: Vec<&crate::store::PermitRecord> = valid
            .iter()
            .filter(|p| {
                p.seal
                    .signing_key_id
                    .as_ref()
                    .is_none_or(|k| !held.contains(k))
            })
            .collect();
        if !orphaned.is_empty() {
            let mut ids: Vec<&str> = orphaned
                .iter()
                .filter_map(|p| p.seal.signing_key_id.as_deref())
                .collect();
            ids.sort_unstable();
            ids.dedup();
            let more = if valid.len() as i64 >= KEY_CHECK_PERMITS {
                " or more"
            } else {
                ""
            };
            if !config.new_signing_key {
                return Err(format!(
                    "signing key: the signing key file {} is missing, but {}{more} permit(s) signed with key {} are still valid and no running node holds that key: restore the key file (PONTOON_SIGNING_KEY_FILE), or start with --new-signing-key (PONTOON_NEW_SIGNING_KEY=1) to create a new key",
                    path.display(),
                    orphaned.len(),
                    ids.join(", ")
                ));
            }
            warn!(path = %path.display(), permits = orphaned.len(), old_keys = %ids.join(", "), "the signing key file is missing: creating a new key as told (PONTOON_NEW_SIGNING_KEY); what the old key signed still verifies while the keyring holds it");
        }
    }
    let (signer, created) = Signer::load_or_create(path)?;
    if created {
        warn!(path = %path.display(), key_id = signer.key_id(), "created a new permit signing key; back it up");
    }
    Ok((signer, created))
}

/// A node brought up: its store, signing key, pool (workers, upkeep, heartbeat).
pub struct Started {
    pub store: Arc<dyn Store>,
    pub signer: Arc<Signer>,
    pub pool: super::Pool,
    /// The signing key's id and whether this start created its file.
    pub signing_key: (String, bool),
}

/// Bring up a node of `role` on `config`'s database: open (and migrate) the store, load or
/// create the signing key and bring it into the keyring, register the node, start its pool.
/// `addr`: where an API node listens.
pub async fn start(
    config: &crate::config::Config,
    role: Role,
    addr: Option<std::net::SocketAddr>,
) -> Result<Started, String> {
    let key_path = config.signing_key_path()?;
    let store = crate::store::open(&config.database_url)
        .await
        .map_err(|e| format!("database: {e}"))?;
    let (signer, created) = match load_signer(store.as_ref(), config, &key_path).await {
        Ok(s) => s,
        Err(e) => {
            store.close().await;
            return Err(e);
        }
    };
    let node = Node::new(role);
    register_signing_key(store.as_ref(), &signer, &node).await?;
    node.register(store.as_ref(), config.workers, addr, &signer)
        .await
        .map_err(|e| format!("database: {e}"))?;
    let signing_key = (signer.key_id().to_string(), created);
    let signer = Arc::new(signer);
    let pool = super::Pool::start(store.clone(), config, signer.clone(), node).await;
    tracing::info!(role = role.as_str(), "node started");
    Ok(Started {
        store,
        signer,
        pool,
        signing_key,
    })
}

/// `pontoon worker`: a node of workers only, no HTTP port, until `shutdown` resolves; then
/// its running units are handed back.
pub async fn run_worker(
    config: crate::config::Config,
    shutdown: impl std::future::Future<Output = ()>,
) -> Result<(), String> {
    config.check()?;
    if config.workers == 0 {
        return Err("a worker node needs at least one worker (--workers)".into());
    }
    let s = start(&config, Role::Worker, None).await?;
    shutdown.await;
    tracing::info!("shutting down");
    s.pool.shutdown().await;
    s.store.close().await;
    Ok(())
}

/// Rotate the key in `path`: keep the old file beside it as `<path>.<old key id>.retired`,
/// write a new key in its place, register the new key and retire the old one (what it signed
/// still verifies). Returns (old key id, new key id).
pub async fn rotate_signing_key(
    store: &dyn Store,
    path: &std::path::Path,
    actor: &str,
) -> Result<(String, String), String> {
    let (old, _) = Signer::load_or_create(path)?;
    let mut kept = path.as_os_str().to_owned();
    kept.push(format!(".{}.retired", old.key_id().replace(':', "-")));
    std::fs::rename(path, &kept).map_err(|e| format!("cannot move {}: {e}", path.display()))?;
    let (new, _) = Signer::load_or_create(path)?;
    let now = timestamp(Utc::now());
    for (k, who) in [(&old, actor), (&new, actor)] {
        store
            .register_signing_key(&SigningKeyRecord {
                key_id: k.key_id().into(),
                public_key: k.public_b64(),
                created_at: now.clone(),
                created_by: Some(who.into()),
                retired_at: None,
                revoked_at: None,
                revoked_by: None,
            })
            .await
            .map_err(|e| e.to_string())?;
    }
    store
        .retire_signing_key(old.key_id(), &now, actor)
        .await
        .map_err(|e| e.to_string())?;
    Ok((old.key_id().into(), new.key_id().into()))
}
