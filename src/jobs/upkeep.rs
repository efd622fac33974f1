//! Upkeep: the queue's housekeeping (and result retention), run once at start and then on a timer.
//!
//! Each step is its own function, so each can be tested and reasoned about alone; lease expiry
//! is one step for every kind of unit (the one lease protocol, `store::lease`).

use std::time::Duration;

use chrono::{DateTime, Utc};
use tracing::{info, warn};

use crate::store::{Store, StoreResult, timestamp};

/// In-flight idempotency reservations older than this belong to a request that died.
pub const STALE_RESERVATION: Duration = Duration::from_secs(120);

/// Leases whose deadline passed (their worker crashed, hung or was cut off), over every kind
/// of unit, in one pass ([`crate::store::Queue::expire`]): an assessment whose cancellation
/// was requested is cancelled; a unit that lost its worker on its last allowed attempt is
/// failed (a dead letter kept for inspection; a line fails its study) *before* the rest go back
/// to the queue, so nothing is requeued past its last attempt; the next claim counts attempt + 1.
/// A line's finished siblings are kept, and so is every crossing the lost worker put in the
/// outcome cache.
pub async fn expire_leases(store: &dyn Store, now: DateTime<Utc>) -> StoreResult<u64> {
    let e = store.expire(&timestamp(now)).await?;
    if e.cancelled > 0 {
        info!(
            units = e.cancelled,
            "cancelled jobs whose worker was lost after a cancel request"
        );
    }
    if e.failed > 0 {
        warn!(
            units = e.failed,
            "failed units that lost their worker on every attempt"
        );
    }
    if e.requeued > 0 {
        warn!(units = e.requeued, "requeued units whose lease expired");
    }
    Ok(e.cancelled + e.failed + e.requeued)
}

/// Forget idempotency keys older than `ttl` and reservations of requests that died.
pub async fn expire_idempotency_keys(
    store: &dyn Store,
    now: DateTime<Utc>,
    ttl: Duration,
) -> StoreResult<u64> {
    let ago = |d: Duration| timestamp(now - chrono::Duration::from_std(d).unwrap_or_default());
    store
        .purge_idempotency_keys(&ago(ttl), &ago(STALE_RESERVATION))
        .await
}

/// Result retention: results of jobs finished more than `retention` ago are deleted (and the
/// whole job when it issued no permit); a job whose permit is still valid keeps its evidence.
pub async fn expire_results(
    store: &dyn Store,
    now: DateTime<Utc>,
    retention: Duration,
) -> StoreResult<u64> {
    let before = timestamp(now - chrono::Duration::from_std(retention).unwrap_or_default());
    let n = store.purge_results(&before, &timestamp(now)).await?;
    if n > 0 {
        info!(rows = n, "deleted results past their retention");
    }
    Ok(n)
}

/// The outcome cache keeps crossings for as long as results are kept (`retention`).
pub async fn expire_outcomes(
    store: &dyn Store,
    now: DateTime<Utc>,
    retention: Duration,
) -> StoreResult<u64> {
    let before = timestamp(now - chrono::Duration::from_std(retention).unwrap_or_default());
    let n = store.purge_outcomes(&before).await?;
    if n > 0 {
        info!(
            outcomes = n,
            "forgot cached outcomes past the result retention"
        );
    }
    Ok(n)
}

/// Nodes forget their row a day after their last heartbeat (the table stays small however
/// often nodes come and go).
pub async fn expire_nodes(store: &dyn Store, now: DateTime<Utc>) -> StoreResult<u64> {
    store
        .purge_nodes(&timestamp(now - chrono::Duration::days(1)))
        .await
}

/// All steps, in order.
pub async fn run_all(
    store: &dyn Store,
    now: DateTime<Utc>,
    idempotency_ttl: Duration,
    result_retention: Duration,
) {
    let steps: [(&str, StoreResult<u64>); 5] = [
        ("expire_leases", expire_leases(store, now).await),
        ("expire_nodes", expire_nodes(store, now).await),
        (
            "expire_idempotency_keys",
            expire_idempotency_keys(store, now, idempotency_ttl).await,
        ),
        (
            "expire_results",
            expire_results(store, now, result_retention).await,
        ),
        (
            "expire_outcomes",
            expire_outcomes(store, now, result_retention).await,
        ),
    ];
    for (name, r) in steps {
        if let Err(e) = r {
            warn!(step = name, error = %e, "upkeep step failed; will retry");
        }
    }
}
