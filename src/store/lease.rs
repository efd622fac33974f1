//! The one lease protocol for every unit of queued work: an assessment, a capacity study's
//! line, a webhook delivery. A unit is claimed with a lease — an owner (one worker loop
//! of one node), a deadline, and a generation — renewed by heartbeats, and ended by exactly one
//! of: complete (the unit's own result, [`Queue::complete`], [`Queue::finish_line`]), fail,
//! cancelled (the worker saw a cancel request), release (handed back at shutdown, the attempt
//! not counted), or expiry (upkeep: the worker stopped renewing).
//!
//! **Fencing.** Every claim adds one to the unit's `lease_generation`; every write a worker
//! makes presents its [`Lease`] and changes the row only while the row is still `running`
//! under that owner *and* generation, and the deadline has not passed. So a worker whose
//! lease expired — killed, paused, or cut off from the database — and that comes back later
//! writes nothing: neither over the result of the worker that claimed the unit after it, nor a
//! second permit. Each write checks this in the same statement or transaction that writes.
//!
//! **Attempts.** A claim counts an attempt; a release gives it back. Upkeep ([`Queue::expire`])
//! fails a unit whose lease expired on its last allowed attempt (`max_attempts`), cancels an
//! expired assessment whose cancellation was requested, and puts every other expired unit
//! back in the queue.
//!
//! The trait speaks in units and leases; each adapter implements it once for every kind
//! (`store::sql`).

use async_trait::async_trait;

use super::events::DeliveryNext;
use super::{Completion, StoreResult};

/// The kinds of queued work. A job worker takes an assessment (one request waiting) before a
/// line of a study (one of many); the webhook dispatcher takes deliveries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Assessment,
    Line,
    /// A webhook delivery (`store::events`), due once its `next_attempt_at` has come.
    Delivery,
}

impl Kind {
    /// The solving work a job worker claims, in order.
    pub const JOBS: [Kind; 2] = [Kind::Assessment, Kind::Line];
}

/// One unit of work.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Unit {
    Assessment(String),
    Line {
        study: String,
        index: i64,
    },
    /// A webhook delivery by its id.
    Delivery(String),
}

impl Unit {
    pub fn kind(&self) -> Kind {
        match self {
            Unit::Assessment(_) => Kind::Assessment,
            Unit::Line { .. } => Kind::Line,
            Unit::Delivery(_) => Kind::Delivery,
        }
    }
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Unit::Assessment(id) => write!(f, "assessment {id}"),
            Unit::Line { study, index } => write!(f, "study {study} line {index}"),
            Unit::Delivery(id) => write!(f, "webhook delivery {id}"),
        }
    }
}

/// A held lease: the fencing token every write of the unit presents.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Lease {
    pub unit: Unit,
    /// The worker loop that holds it (`<node id>/w<n>`).
    pub owner: String,
    /// The claim's generation (the unit's `lease_generation` after this claim).
    pub generation: i64,
}

/// What a claim hands the worker.
#[derive(Debug, Clone)]
pub struct Claim {
    pub lease: Lease,
    /// Claims of this unit so far, this one included.
    pub attempts: i64,
    /// The stored request: the assessment's, or the line's study's (a delivery: empty; its
    /// target is `EventStore::delivery_target`'s).
    pub request_json: String,
    /// The snapshot of a registered bridge taken at submission.
    pub bridge_spec_json: Option<String>,
}

/// What a heartbeat reports: an assessment stores the fraction, a line its crossings so far.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Progress {
    pub fraction: f64,
    pub solved: i64,
    pub reused: i64,
}

/// Whether a worker still holds its lease after a heartbeat.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Renewal {
    /// Still ours; `cancel_requested` when the unit (or a line's study) is to stop.
    Held { cancel_requested: bool },
    /// Expired, claimed by another worker, or ended: stop and write nothing.
    Lost,
}

/// How a completion attempt ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Completed {
    Succeeded,
    /// A cancellation was requested while the job ran: nothing stored, job cancelled.
    Cancelled,
    /// The lease is no longer ours (expired, or another worker claimed the unit): nothing
    /// written.
    LeaseLost,
}

/// What storing a finished line did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineFinished {
    /// The lease was gone or the study no longer running: nothing written.
    Lost,
    /// Stored; the study has `remaining` lines not done.
    Done { remaining: i64 },
}

/// One attempt of a webhook delivery, as its log keeps it.
#[derive(Debug, Clone, PartialEq)]
pub struct Attempt {
    pub at: String,
    pub duration_ms: i64,
    /// The receiver's HTTP status, if it answered.
    pub http_status: Option<i64>,
    /// Why the attempt failed (refused address, connection, timeout, status, redirect).
    pub error: Option<String>,
}

/// What one upkeep pass over the expired leases did, over every kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Expired {
    /// Assessments whose cancellation was requested: cancelled.
    pub cancelled: u64,
    /// Units that used their last attempt: failed (a line fails its study).
    pub failed: u64,
    /// Put back in the queue.
    pub requeued: u64,
}

/// The protocol.
#[async_trait]
pub trait Queue: Send + Sync + 'static {
    /// Claim the next queued unit of the first of `kinds` that has one (oldest first; a
    /// study's lines longest first): attempts + 1, generation + 1, deadline `until`.
    async fn claim(
        &self,
        kinds: &[Kind],
        owner: &str,
        now: &str,
        until: &str,
    ) -> StoreResult<Option<Claim>>;
    /// Heartbeat: move the deadline to `until` and store `progress`, if the lease holds.
    async fn renew(
        &self,
        lease: &Lease,
        now: &str,
        until: &str,
        progress: Progress,
    ) -> StoreResult<Renewal>;
    /// Give the unit back to the queue without counting the attempt (shutdown).
    async fn release(&self, lease: &Lease, now: &str) -> StoreResult<bool>;
    /// The unit failed (an assessment with `error`; a line fails its study): `false` if the
    /// lease no longer holds.
    async fn fail(&self, lease: &Lease, now: &str, error: &str) -> StoreResult<bool>;
    /// The worker stopped on a cancel request: an assessment is cancelled, a line (whose
    /// study is already cancelled) leaves its lease.
    async fn cancelled(&self, lease: &Lease, now: &str) -> StoreResult<bool>;
    /// An assessment's results, summary and permit, in one transaction, if the lease holds.
    async fn complete(&self, lease: &Lease, now: &str, c: &Completion) -> StoreResult<Completed>;
    /// A line's result, if the lease holds and its study still runs.
    async fn finish_line(
        &self,
        lease: &Lease,
        now: &str,
        result_json: &str,
        solved: i64,
        reused: i64,
    ) -> StoreResult<LineFinished>;
    /// A delivery's attempt and what follows it (done, queued again, dead letter), logged in
    /// one transaction, if the lease holds: `false` (nothing written) otherwise.
    async fn finish_delivery(
        &self,
        lease: &Lease,
        attempt: &Attempt,
        next: &DeliveryNext,
    ) -> StoreResult<bool>;
    /// Upkeep over every kind's leases whose deadline passed before `now` (an expired
    /// delivery is queued again at once: delivery is at least once).
    async fn expire(&self, now: &str) -> StoreResult<Expired>;
}
