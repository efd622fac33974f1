//! Upkeep: the queue's housekeeping (and result retention), run once at start and then on a timer.
//!
//! Each step is its own function and its own statement, so each can be tested and reasoned
//! about alone. Order matters only in one place: jobs that used up their attempts are failed
//! *before* the remaining expired leases are requeued, so a job is never requeued a fourth time.

use std::time::Duration;

use chrono::{DateTime, Utc};
use tracing::{info, warn};

use crate::store::{Store, StoreResult, timestamp};

/// In-flight idempotency reservations older than this belong to a request that died.
pub const STALE_RESERVATION: Duration = Duration::from_secs(120);

/// A job whose lease expired after its cancellation was requested is cancelled, not retried.
pub async fn cancel_abandoned(store: &dyn Store, now: DateTime<Utc>) -> StoreResult<u64> {
    let n = store.cancel_expired_requested(&timestamp(now)).await?;
    if n > 0 {
        info!(
            jobs = n,
            "cancelled jobs whose worker was lost after a cancel request"
        );
    }
    Ok(n)
}

/// A job whose lease expired on its last allowed attempt (a worker died with it each time)
/// goes to `failed` with an error saying so: a dead letter, kept for inspection.
pub async fn fail_exhausted(store: &dyn Store, now: DateTime<Utc>) -> StoreResult<u64> {
    let n = store.fail_exhausted_leases(&timestamp(now)).await?;
    if n > 0 {
        warn!(
            jobs = n,
            "failed jobs that lost their worker on every attempt"
        );
    }
    Ok(n)
}

/// A job whose lease expired (its worker crashed or hung) goes back to the queue; the next
/// claim counts attempt + 1.
pub async fn requeue_expired(store: &dyn Store, now: DateTime<Utc>) -> StoreResult<u64> {
    let n = store.requeue_expired_leases(&timestamp(now)).await?;
    if n > 0 {
        warn!(jobs = n, "requeued jobs whose lease expired");
    }
    Ok(n)
}

/// Study lines whose lease expired go back to the queue (their finished lines are kept, and
/// the outcome cache keeps every crossing the lost worker solved); a line that lost its worker
/// on every allowed attempt fails its study.
pub async fn requeue_expired_lines(store: &dyn Store, now: DateTime<Utc>) -> StoreResult<u64> {
    let n = store
        .requeue_expired_lines(&timestamp(now), MAX_LINE_ATTEMPTS)
        .await?;
    if n > 0 {
        warn!(lines = n, "requeued study lines whose lease expired");
    }
    Ok(n)
}

/// Attempts a study line gets before its study fails (as a job's `max_attempts`).
pub const MAX_LINE_ATTEMPTS: i64 = 3;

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

/// All steps, in order.
pub async fn run_all(
    store: &dyn Store,
    now: DateTime<Utc>,
    idempotency_ttl: Duration,
    result_retention: Duration,
) {
    let steps: [(&str, StoreResult<u64>); 7] = [
        ("cancel_abandoned", cancel_abandoned(store, now).await),
        ("fail_exhausted", fail_exhausted(store, now).await),
        ("requeue_expired", requeue_expired(store, now).await),
        (
            "requeue_expired_lines",
            requeue_expired_lines(store, now).await,
        ),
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
