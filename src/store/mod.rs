//! Persistence for the job service: a [`Store`] trait, written once in SQL both databases
//! speak ([`sql`], over the query layer [`db`]), with an adapter per database: [`sqlite`]
//! (the embedded default, one file) and [`postgres`] (a deployment of several nodes).
//!
//! The trait speaks in domain records (assessments, results, permits, bridges, idempotency
//! keys), never in SQL. Every state change of a job is one method and one transaction, which
//! also writes its event and the event's webhook deliveries ([`events`]); queued work of every
//! kind follows one lease protocol ([`lease`]).
//!
//! Time is passed in (`now`) rather than read inside, so upkeep and leases are testable.

pub mod db;
pub mod events;
pub mod lease;
pub mod postgres;
pub mod sites;
pub mod sql;
pub mod sqlite;
pub mod studies;

use async_trait::async_trait;
use chrono::{DateTime, Utc};
use serde::{Deserialize, Serialize};

pub use events::{
    AttemptRecord, DeliveryNext, DeliveryRecord, DeliveryTarget, EVENT_TYPES, Event, EventStore,
    Redelivery, ResourceKind, Webhook, WebhookCreated, WebhookRecord,
};
pub use lease::{
    Attempt, Claim, Completed, Expired, Kind, Lease, LineFinished, Progress, Queue, Renewal, Unit,
};
pub use postgres::PgStore;
pub use sql::SqlStore;
pub use sqlite::SqliteStore;

/// Open the store `url` names (`sqlite://…` or `postgres://…`), migrating it.
pub async fn open(url: &str) -> StoreResult<std::sync::Arc<dyn Store>> {
    if is_postgres(url) {
        Ok(std::sync::Arc::new(PgStore::open(url).await?))
    } else {
        Ok(std::sync::Arc::new(SqliteStore::open(url).await?))
    }
}

pub use crate::config::is_postgres;
pub use sites::{Bbox, BridgeSite, SiteStore};
pub use studies::{NewStudy, StudyCancel, StudyFilter, StudyPermitRow, StudyRecord, StudyStore};

/// Timestamps as stored: RFC 3339 UTC with microseconds, which sorts lexically.
pub fn timestamp(t: DateTime<Utc>) -> String {
    t.format("%Y-%m-%dT%H:%M:%S%.6fZ").to_string()
}

#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    #[error("conflict: {0}")]
    Conflict(String),
    #[error("database error: {0}")]
    Database(#[from] sqlx::Error),
    #[error("migration error: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    #[error("corrupt row: {0}")]
    Corrupt(String),
    /// Admission refused: the queue holds `queued` submissions, the limit is `limit`.
    #[error("the queue is full: {queued} submissions queued, the limit is {limit}")]
    QueueFull { queued: i64, limit: i64 },
    /// Admission refused: the submitting key holds `held` crossings queued or running, this
    /// submission would add `adding`, the limit per key is `limit`.
    #[error(
        "the key holds {held} crossings queued or running; this submission adds {adding}; the limit per key is {limit}"
    )]
    KeyQueueFull { held: i64, adding: i64, limit: i64 },
}

/// What a submission must fit, checked in the same transaction that queues it (so concurrent
/// submissions cannot overshoot: the count and the insert are one step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Admission {
    /// Submissions (assessments and studies) waiting in the queue, over every key.
    pub max_queued: i64,
    /// Crossings one key may hold queued or running (its assessments' bounds and its studies'
    /// unfinished lines' estimates), this submission's included.
    pub max_key_crossings: i64,
}

pub type StoreResult<T> = Result<T, StoreError>;

/// Job states (the `status` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl Status {
    pub const ALL: [Status; 5] = [
        Status::Queued,
        Status::Running,
        Status::Succeeded,
        Status::Failed,
        Status::Cancelled,
    ];
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Queued => "queued",
            Status::Running => "running",
            Status::Succeeded => "succeeded",
            Status::Failed => "failed",
            Status::Cancelled => "cancelled",
        }
    }
    pub fn parse(s: &str) -> Option<Status> {
        Status::ALL.into_iter().find(|x| x.as_str() == s)
    }
    pub fn is_terminal(self) -> bool {
        matches!(self, Status::Succeeded | Status::Failed | Status::Cancelled)
    }
}

#[derive(Debug, Clone)]
pub struct BridgeRecord {
    pub id: String,
    pub name: Option<String>,
    pub spec_json: String,
    pub resolved_json: String,
    pub created_at: String,
}

/// A job to enqueue.
#[derive(Debug, Clone)]
pub struct NewAssessment {
    pub id: String,
    pub request_json: String,
    pub bridge_spec_json: Option<String>,
    pub bridge_key: String,
    pub vehicle_id: String,
    pub vehicle_label: String,
    pub vehicle_class: Option<String>,
    pub convoy_count: i64,
    pub spacing_m: f64,
    pub speed_kmh: Option<f64>,
    pub eccentricity_m: f64,
    pub current_ms: f64,
    pub verify_envelope: bool,
    pub case_count: i64,
    pub created_at: String,
    /// The API key id that submitted it (its owner).
    pub created_by: Option<String>,
    /// The most crossings it can solve (its cases and refinement bound): what its owner holds
    /// while it is queued or running.
    pub crossings: i64,
}

/// A stored job.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct AssessmentRecord {
    pub id: String,
    pub status: String,
    pub request_json: String,
    pub bridge_key: String,
    pub vehicle_id: String,
    pub vehicle_label: String,
    pub vehicle_class: Option<String>,
    pub convoy_count: i64,
    pub spacing_m: f64,
    pub speed_kmh: Option<f64>,
    pub eccentricity_m: f64,
    pub current_ms: f64,
    pub verify_envelope: bool,
    pub case_count: i64,
    pub progress: f64,
    pub attempts: i64,
    pub cancel_requested: bool,
    pub error: Option<String>,
    pub verdict: Option<String>,
    pub summary_json: Option<String>,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub updated_at: String,
    /// The API key id that submitted it (its owner).
    pub created_by: Option<String>,
}

impl AssessmentRecord {
    pub fn status(&self) -> Status {
        Status::parse(&self.status).unwrap_or(Status::Failed)
    }
}

/// One solved case, ready to store.
#[derive(Debug, Clone)]
pub struct CaseResult {
    pub case_index: i64,
    pub case_label: String,
    pub governing: bool,
    pub speed_kmh: Option<f64>,
    pub spacing_m: f64,
    pub eccentricity_m: f64,
    pub convoy_count: i64,
    pub current_ms: f64,
    pub verdict: String,
    pub freeboard_utilisation: f64,
    pub freeboard_limit: f64,
    pub max_deflection_m: f64,
    pub daf_deflection: Option<f64>,
    pub daf_moment: Option<f64>,
    pub max_moment_knm: f64,
    pub outcome_json: String,
}

/// A permit to issue with a succeeded job.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct PermitRecord {
    pub id: String,
    pub assessment_id: String,
    pub bridge_key: String,
    pub vehicle_id: String,
    pub vehicle_label: String,
    pub vehicle_class: Option<String>,
    pub min_speed_kmh: f64,
    pub max_speed_kmh: f64,
    pub spacing_m: f64,
    pub max_vehicles: i64,
    pub min_eccentricity_m: f64,
    pub max_eccentricity_m: f64,
    pub min_current_ms: f64,
    pub max_current_ms: f64,
    pub freeboard_utilisation: f64,
    pub freeboard_limit: f64,
    pub coverage_json: String,
    pub issued_at: String,
    pub valid_until: String,
    /// Signature, solver version and revocation (see the `signing` module).
    #[sqlx(flatten)]
    pub seal: PermitSeal,
}

/// A permit's signature and revocation columns.
#[derive(Debug, Clone, Default, PartialEq, sqlx::FromRow)]
pub struct PermitSeal {
    pub solver_version: Option<String>,
    pub signing_key_id: Option<String>,
    pub signature: Option<String>,
    pub revoked_at: Option<String>,
    pub revoked_by: Option<String>,
    pub revocation_reason: Option<String>,
    pub revocation_signature: Option<String>,
    /// The key that signed the revocation (`None`: the permit's own).
    pub revocation_key_id: Option<String>,
}

/// Everything a succeeded job writes, in one transaction.
#[derive(Debug, Clone)]
pub struct Completion {
    pub verdict: String,
    pub summary_json: String,
    pub results: Vec<CaseResult>,
    pub permit: Option<PermitRecord>,
}

/// Result of `POST …/cancel`.
#[derive(Debug, Clone)]
pub enum CancelOutcome {
    /// The job was queued and is now cancelled.
    Cancelled(AssessmentRecord),
    /// The job is running; its worker will stop at its next heartbeat.
    Requested(AssessmentRecord),
    /// The job had already finished.
    Finished(AssessmentRecord),
    NotFound,
}

/// Result of reserving an idempotency key.
#[derive(Debug, Clone, PartialEq)]
pub enum Reservation {
    /// New key: go ahead, then [`Store::create_assessment`] completes it.
    Reserved,
    /// Same key, same body, finished: replay this response.
    Replay { status: u16, body: String },
    /// Same key, different body.
    Mismatch,
    /// Same key, first request still being processed.
    InFlight,
}

/// The stored response for an idempotency key.
#[derive(Debug, Clone)]
pub struct IdempotentResponse {
    pub principal: String,
    pub key: String,
    pub status: u16,
    pub body: String,
}

/// Keyset position for newest-first listings: (created_at, id) of the last row shown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cursor {
    pub t: String,
    pub id: String,
}

#[derive(Debug, Clone, Default)]
pub struct AssessmentFilter {
    pub status: Option<String>,
    pub bridge: Option<String>,
    pub verdict: Option<String>,
    pub after: Option<Cursor>,
    pub limit: i64,
}

#[derive(Debug, Clone, Default)]
pub struct PermitFilter {
    pub bridge: Option<String>,
    pub vehicle: Option<String>,
    pub vehicle_class: Option<String>,
    /// Only permits valid at this instant.
    pub valid_at: Option<String>,
    pub after: Option<Cursor>,
    pub limit: i64,
}

/// A stored case result, for `GET …/result`.
#[derive(Debug, Clone, sqlx::FromRow)]
pub struct StoredCase {
    pub case_index: i64,
    pub case_label: String,
    pub governing: bool,
    pub outcome_json: String,
}

/// What readiness reports about the schema.
#[derive(Debug, Clone, Serialize)]
pub struct SchemaState {
    pub applied_version: Option<i64>,
    pub expected_version: Option<i64>,
}

impl SchemaState {
    pub fn up_to_date(&self) -> bool {
        self.applied_version.is_some() && self.applied_version == self.expected_version
    }
}

/// A permit check's indexed part ([`Store::covering_permits`]).
#[derive(Debug, Clone)]
pub struct PermitQuery {
    pub bridge: String,
    pub vehicle: String,
    pub now: String,
    pub speed_kmh: f64,
    pub eccentricity_m: f64,
    pub current_ms: f64,
    pub vehicle_count: i64,
}

/// An API key as stored: never the token, only its SHA-256.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct KeyRecord {
    pub id: String,
    pub name: String,
    pub role: String,
    pub token_hash: String,
    pub created_at: String,
    pub created_by: Option<String>,
    pub revoked_at: Option<String>,
    pub revoked_by: Option<String>,
}

/// What an audit row records: the one list of actions, written by the store, accepted by
/// `GET /v1/audit?action=` and stated in the API document (checked by `tests/service_openapi.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AuditAction {
    AssessmentSubmit,
    AssessmentCancel,
    StudySubmit,
    StudyCancel,
    PermitIssue,
    PermitRevoke,
    BridgeRegister,
    BridgeSite,
    KeyCreate,
    KeyRevoke,
    SigningKeyRetire,
    SigningKeyRevoke,
    WebhookCreate,
    WebhookDelete,
    WebhookRotateSecret,
    WebhookRedeliver,
}

impl AuditAction {
    pub const ALL: [AuditAction; 16] = [
        AuditAction::AssessmentSubmit,
        AuditAction::AssessmentCancel,
        AuditAction::StudySubmit,
        AuditAction::StudyCancel,
        AuditAction::PermitIssue,
        AuditAction::PermitRevoke,
        AuditAction::BridgeRegister,
        AuditAction::BridgeSite,
        AuditAction::KeyCreate,
        AuditAction::KeyRevoke,
        AuditAction::SigningKeyRetire,
        AuditAction::SigningKeyRevoke,
        AuditAction::WebhookCreate,
        AuditAction::WebhookDelete,
        AuditAction::WebhookRotateSecret,
        AuditAction::WebhookRedeliver,
    ];

    /// The name stored in `audit.action`.
    pub fn as_str(self) -> &'static str {
        match self {
            AuditAction::AssessmentSubmit => "assessment.submit",
            AuditAction::AssessmentCancel => "assessment.cancel",
            AuditAction::StudySubmit => "study.submit",
            AuditAction::StudyCancel => "study.cancel",
            AuditAction::PermitIssue => "permit.issue",
            AuditAction::PermitRevoke => "permit.revoke",
            AuditAction::BridgeRegister => "bridge.register",
            AuditAction::BridgeSite => "bridge.site",
            AuditAction::KeyCreate => "key.create",
            AuditAction::KeyRevoke => "key.revoke",
            AuditAction::SigningKeyRetire => "signing_key.retire",
            AuditAction::SigningKeyRevoke => "signing_key.revoke",
            AuditAction::WebhookCreate => "webhook.create",
            AuditAction::WebhookDelete => "webhook.delete",
            AuditAction::WebhookRotateSecret => "webhook.rotate_secret",
            AuditAction::WebhookRedeliver => "webhook.redeliver",
        }
    }
}

/// What an audit row is about: the one list of target kinds, written by the store and stated
/// in the API document's `AuditEntry.target.kind` (checked by `tests/service_openapi.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AuditTarget {
    Assessment,
    Study,
    Permit,
    Bridge,
    Key,
    SigningKey,
    Webhook,
    WebhookDelivery,
}

impl AuditTarget {
    pub const ALL: [AuditTarget; 8] = [
        AuditTarget::Assessment,
        AuditTarget::Study,
        AuditTarget::Permit,
        AuditTarget::Bridge,
        AuditTarget::Key,
        AuditTarget::SigningKey,
        AuditTarget::Webhook,
        AuditTarget::WebhookDelivery,
    ];

    /// The name stored in `audit.target_kind` and served as `target.kind`.
    pub fn as_str(self) -> &'static str {
        match self {
            AuditTarget::Assessment => "assessment",
            AuditTarget::Study => "study",
            AuditTarget::Permit => "permit",
            AuditTarget::Bridge => "bridge",
            AuditTarget::Key => "key",
            AuditTarget::SigningKey => "signing_key",
            AuditTarget::Webhook => "webhook",
            AuditTarget::WebhookDelivery => "webhook_delivery",
        }
    }
}

/// One audit row.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct AuditRecord {
    pub seq: i64,
    pub at: String,
    pub actor: String,
    pub action: String,
    pub target_kind: String,
    pub target_id: String,
    pub detail: Option<String>,
}

#[derive(Debug, Clone, Default)]
pub struct AuditFilter {
    pub action: Option<String>,
    pub actor: Option<String>,
    pub target_id: Option<String>,
    pub before_seq: Option<i64>,
    pub limit: i64,
}

/// A node of the service as stored: one row per process start.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct NodeRecord {
    pub id: String,
    /// `api+workers` (`pontoon serve`), `api` (`serve --workers 0`), `worker` (`pontoon worker`).
    pub role: String,
    pub build: String,
    pub hostname: String,
    pub pid: i64,
    pub addr: Option<String>,
    pub workers: i64,
    pub signing_key_id: Option<String>,
    pub started_at: String,
    pub heartbeat_at: String,
    pub stopped_at: Option<String>,
}

/// A unit a node's worker holds a lease on.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct HeldUnit {
    /// `assessment` or `line`.
    pub kind: String,
    /// The assessment's id, or the line's study id.
    pub id: String,
    pub line_index: Option<i64>,
    pub lease_owner: String,
    pub lease_expires_at: String,
    pub attempts: i64,
}

/// A permit signing key's public half as stored.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct SigningKeyRecord {
    pub key_id: String,
    /// Base64 of the 32-byte Ed25519 public key.
    pub public_key: String,
    pub created_at: String,
    /// The node that registered it first.
    pub created_by: Option<String>,
    pub retired_at: Option<String>,
    pub revoked_at: Option<String>,
    pub revoked_by: Option<String>,
}

/// The service's persistence.
#[async_trait]
pub trait Store: Queue + StudyStore + EventStore + SiteStore + Send + Sync + 'static {
    /// The database answers and the schema is at the version this build expects.
    async fn schema_state(&self) -> StoreResult<SchemaState>;
    /// Close the connections (SQLite: checkpoints the WAL).
    async fn close(&self);
    /// Wake `wake`'s waiters whenever any node queues work, from a background task (`None`
    /// where workers find new work by polling alone).
    fn listen_for_work(
        &self,
        wake: std::sync::Arc<tokio::sync::Notify>,
    ) -> Option<tokio::task::JoinHandle<()>>;

    // --- bridges -------------------------------------------------------------------------
    /// Register a bridge (audited as `actor`); `Conflict` if the id is taken.
    async fn insert_bridge(&self, b: &BridgeRecord, actor: &str) -> StoreResult<()>;
    async fn get_bridge(&self, id: &str) -> StoreResult<Option<BridgeRecord>>;
    /// Registered bridges ordered by id, after `after_id`.
    async fn list_bridges(
        &self,
        after_id: Option<&str>,
        limit: i64,
    ) -> StoreResult<Vec<BridgeRecord>>;

    // --- submission ----------------------------------------------------------------------
    async fn reserve_idempotency_key(
        &self,
        principal: &str,
        key: &str,
        request_hash: &str,
        now: &str,
    ) -> StoreResult<Reservation>;
    /// Forget an in-flight reservation (the request was rejected, nothing was created).
    async fn release_idempotency_key(&self, principal: &str, key: &str) -> StoreResult<()>;
    /// Enqueue a job if it fits `admission` (else [`StoreError::QueueFull`], nothing
    /// written), completing its idempotency reservation in the same transaction.
    async fn create_assessment(
        &self,
        a: &NewAssessment,
        idempotent: Option<&IdempotentResponse>,
        admission: &Admission,
    ) -> StoreResult<()>;

    // --- reads ---------------------------------------------------------------------------
    async fn get_assessment(&self, id: &str) -> StoreResult<Option<AssessmentRecord>>;
    /// Newest first.
    async fn list_assessments(&self, f: &AssessmentFilter) -> StoreResult<Vec<AssessmentRecord>>;
    /// One case (the governing one when `case` is `None`) of a succeeded job.
    async fn get_case(&self, id: &str, case: Option<i64>) -> StoreResult<Option<StoredCase>>;
    async fn get_permit(&self, id: &str) -> StoreResult<Option<PermitRecord>>;
    async fn permit_for_assessment(&self, assessment_id: &str)
    -> StoreResult<Option<PermitRecord>>;
    /// Newest first.
    async fn list_permits(&self, f: &PermitFilter) -> StoreResult<Vec<PermitRecord>>;
    /// Permits for a bridge and vehicle valid at `now`, longest-valid first, at most `limit`.
    async fn valid_permits(
        &self,
        bridge: &str,
        vehicle: &str,
        now: &str,
        limit: i64,
    ) -> StoreResult<Vec<PermitRecord>>;
    /// Valid permits for a bridge and vehicle whose indexed coverage box contains the crossing
    /// (speed, eccentricity, current, vehicle count), longest-valid first, at most `limit`.
    /// The exact rules (speed grid, spacing) are [`crate::permit::Coverage::check`]'s.
    async fn covering_permits(&self, q: &PermitQuery, limit: i64)
    -> StoreResult<Vec<PermitRecord>>;
    /// Submissions (assessments and studies) waiting in the queue.
    async fn queued_count(&self) -> StoreResult<i64>;
    /// Result retention: drop the stored results of jobs finished before `finished_before`,
    /// and the whole row of such jobs that never issued a permit. A job whose permit is still
    /// valid at `now` (not revoked) keeps everything.
    async fn purge_results(&self, finished_before: &str, now: &str) -> StoreResult<u64>;
    /// The request JSON of the newest assessment of this vehicle (to suggest a POST body).
    async fn latest_request_for_vehicle(&self, vehicle: &str) -> StoreResult<Option<String>>;

    /// `POST …/cancel`.
    async fn cancel(&self, id: &str, now: &str, actor: &str) -> StoreResult<CancelOutcome>;

    // --- upkeep (see jobs::upkeep; lease expiry is `Queue::expire`) ---------------------
    /// Drop finished idempotency records created before `done_before` and in-flight
    /// reservations (a crashed request) created before `in_flight_before`.
    async fn purge_idempotency_keys(
        &self,
        done_before: &str,
        in_flight_before: &str,
    ) -> StoreResult<u64>;

    // --- access: API keys, audit, revocation -------------------------------------------
    /// Store a new key (its token only as a hash), audited as `actor`.
    async fn insert_key(&self, k: &KeyRecord, actor: &str) -> StoreResult<()>;
    /// Store `k` only if no key is active yet (the first start's approver key: of several
    /// nodes starting at once on a fresh database, one creates it). `true` if stored.
    async fn insert_first_key(&self, k: &KeyRecord, actor: &str) -> StoreResult<bool>;
    /// The key whose token hashes to `token_hash`, revoked or not.
    async fn key_by_token_hash(&self, token_hash: &str) -> StoreResult<Option<KeyRecord>>;
    /// Keys ordered by id, after `after_id`.
    async fn list_keys(&self, after_id: Option<&str>, limit: i64) -> StoreResult<Vec<KeyRecord>>;
    /// Keys not revoked.
    async fn count_active_keys(&self) -> StoreResult<i64>;
    /// Revoke a key (audited); `None` if there is no such key. Revoking twice keeps the first time.
    async fn revoke_key(&self, id: &str, now: &str, actor: &str) -> StoreResult<Option<KeyRecord>>;
    /// Audit rows, newest first, before `before_seq`.
    async fn list_audit(&self, f: &AuditFilter) -> StoreResult<Vec<AuditRecord>>;
    /// Mark a permit revoked with its signed revocation (audited); `false` if it was already
    /// revoked or does not exist.
    async fn revoke_permit(&self, p: &PermitRecord, actor: &str) -> StoreResult<bool>;
    /// Take one request token of `key` at `now_s` (seconds since the epoch) from the rate
    /// limit shared by every node: `Some(Ok)` taken, `Some(Err(wait_s))` refused for that
    /// long, `None` if this store keeps no rate-limit state (SQLite: the process limits).
    async fn take_rate_token(
        &self,
        key: &str,
        per_s: f64,
        burst: f64,
        now_s: f64,
    ) -> StoreResult<Option<Result<(), f64>>>;

    // --- nodes and signing keys (several nodes on one database) --------------------------
    /// Record a node that just started.
    async fn register_node(&self, n: &NodeRecord) -> StoreResult<()>;
    /// The node's heartbeat; `false` if it has no row (forgotten by upkeep) or was stopped.
    async fn heartbeat_node(&self, id: &str, now: &str) -> StoreResult<bool>;
    /// The node stopped cleanly.
    async fn stop_node(&self, id: &str, now: &str) -> StoreResult<()>;
    /// Nodes not stopped whose heartbeat is at or after `since`, oldest first, at most `limit`.
    async fn live_nodes(&self, since: &str, limit: i64) -> StoreResult<Vec<NodeRecord>>;
    /// The units whose lease owner is one of node `id`'s workers (`<id>/…`).
    async fn held_units(&self, node_id: &str) -> StoreResult<Vec<HeldUnit>>;
    /// Upkeep: forget nodes whose heartbeat is older than `before`.
    async fn purge_nodes(&self, before: &str) -> StoreResult<u64>;
    /// Record a signing key's public half (once; a second registration of one key id keeps
    /// the first row) and return the stored row.
    async fn register_signing_key(&self, k: &SigningKeyRecord) -> StoreResult<SigningKeyRecord>;
    /// The signing key `key_id`, if known.
    async fn signing_key(&self, key_id: &str) -> StoreResult<Option<SigningKeyRecord>>;
    /// Keys a permit may still be verified with at `now`: not revoked, and not retired or
    /// with a permit signed by it still valid. Newest first, at most `limit`.
    async fn valid_signing_keys(&self, now: &str, limit: i64)
    -> StoreResult<Vec<SigningKeyRecord>>;
    /// Retire a key (it signs no new permit; what it signed still verifies), audited.
    async fn retire_signing_key(&self, key_id: &str, now: &str, actor: &str) -> StoreResult<bool>;
    /// Revoke a key: permits signed by it no longer verify. Audited.
    async fn revoke_signing_key(&self, key_id: &str, now: &str, actor: &str) -> StoreResult<bool>;
}
