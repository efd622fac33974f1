//! The event log and the webhooks' outbox, as the store keeps them: every state change of an
//! assessment, a capacity study or a permit writes one [`Event`] in its own transaction (the
//! SQL is `sql/events.rs`), and with it one queued [`DeliveryRecord`] for every webhook
//! subscribed to its type. A change that rolls back — a fenced completion, a cancelled job's
//! late success — therefore writes neither. Deliveries are units of the one lease protocol
//! (`lease.rs`, `Kind::Delivery`); their attempts are logged per delivery.
//!
//! A supertrait of `Store`, like `StudyStore`, so `Arc<dyn Store>` has these methods too.

use async_trait::async_trait;
use serde::Serialize;

use super::StoreResult;

/// The kinds of resource an event is about (the `resource_kind` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ResourceKind {
    Assessment,
    CapacityStudy,
    Permit,
}

impl ResourceKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ResourceKind::Assessment => "assessment",
            ResourceKind::CapacityStudy => "capacity_study",
            ResourceKind::Permit => "permit",
        }
    }
}

/// Every event type, as a webhook subscription names them (`<resource kind>.<what happened>`).
pub const EVENT_TYPES: [&str; 14] = [
    "assessment.queued",
    "assessment.running",
    "assessment.progress",
    "assessment.succeeded",
    "assessment.failed",
    "assessment.cancelled",
    "capacity_study.queued",
    "capacity_study.running",
    "capacity_study.progress",
    "capacity_study.succeeded",
    "capacity_study.failed",
    "capacity_study.cancelled",
    "permit.issued",
    "permit.revoked",
];

/// One stored event.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct Event {
    /// Global, growing with every insert; a resource's own events in commit order.
    pub seq: i64,
    pub resource_kind: String,
    pub resource_id: String,
    #[sqlx(rename = "type")]
    #[serde(rename = "type")]
    pub event_type: String,
    /// The event's `data` object, as JSON text.
    pub payload_json: String,
    pub created_at: String,
}

impl Event {
    /// The webhook body of this event (the Standard Webhooks payload shape):
    /// `{"type": …, "timestamp": created_at, "data": payload}`. The same bytes every time it is
    /// built from the same row.
    pub fn body(&self) -> String {
        let data: serde_json::Value =
            serde_json::from_str(&self.payload_json).unwrap_or(serde_json::Value::Null);
        serde_json::json!({
            "type": self.event_type,
            "timestamp": self.created_at,
            "data": data,
        })
        .to_string()
    }
}

/// A webhook subscription as stored (its secret included: signing needs it).
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct WebhookRecord {
    pub id: String,
    pub url: String,
    pub description: Option<String>,
    pub secret: String,
    pub created_at: String,
    pub created_by: String,
    pub updated_at: String,
}

/// A subscription with the event types it receives.
#[derive(Debug, Clone, PartialEq)]
pub struct Webhook {
    pub record: WebhookRecord,
    /// Sorted.
    pub event_types: Vec<String>,
}

/// What creating a subscription did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum WebhookCreated {
    Created,
    /// The creating key holds `held` subscriptions already (`limit` per key), or the service
    /// `held` in all (`per_key: false`): nothing written.
    TooMany {
        held: i64,
        limit: i64,
        per_key: bool,
    },
}

/// One delivery of an event to a subscription.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct DeliveryRecord {
    /// The `webhook-id` header of each of its attempts.
    pub id: String,
    pub webhook_id: String,
    pub event_seq: i64,
    pub event_type: String,
    /// `queued` (waiting for `next_attempt_at`), `running`, `succeeded`, `failed` (dead letter).
    pub status: String,
    pub attempts: i64,
    pub next_attempt_at: String,
    pub created_at: String,
    pub finished_at: Option<String>,
}

/// One attempt of a delivery.
#[derive(Debug, Clone, PartialEq, Serialize, sqlx::FromRow)]
pub struct AttemptRecord {
    pub delivery_id: String,
    /// 1 for the first attempt since the delivery was queued (a manual redelivery starts again).
    pub attempt: i64,
    pub at: String,
    pub duration_ms: i64,
    pub http_status: Option<i64>,
    pub error: Option<String>,
}

/// What the dispatcher needs to attempt a claimed delivery.
#[derive(Debug, Clone, PartialEq)]
pub struct DeliveryTarget {
    pub delivery: DeliveryRecord,
    pub url: String,
    pub secret: String,
    pub event: Event,
}

/// What follows an attempt ([`super::Queue::finish_delivery`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DeliveryNext {
    /// The receiver answered 2xx: done.
    Succeeded,
    /// Failed; queued again for this instant.
    RetryAt(String),
    /// Failed on the last attempt: the dead letter.
    Dead,
}

/// What a manual redelivery did.
#[derive(Debug, Clone, PartialEq)]
pub enum Redelivery {
    /// Queued again now, its attempts counted afresh.
    Queued(DeliveryRecord),
    /// Being attempted right now: left alone.
    Running(DeliveryRecord),
    NotFound,
}

#[async_trait]
pub trait EventStore: Send + Sync + 'static {
    /// The events of one resource after `after_seq`, by `seq`, at most `limit`.
    async fn events_for(
        &self,
        kind: ResourceKind,
        resource_id: &str,
        after_seq: i64,
        limit: i64,
    ) -> StoreResult<Vec<Event>>;

    // --- subscriptions -------------------------------------------------------------------
    /// Store a subscription (audited as its `created_by`) unless its key holds `per_key`
    /// already or the service `total`: the count and the insert are one transaction.
    async fn create_webhook(
        &self,
        w: &Webhook,
        per_key: i64,
        total: i64,
    ) -> StoreResult<WebhookCreated>;
    async fn get_webhook(&self, id: &str) -> StoreResult<Option<Webhook>>;
    /// Subscriptions ordered by id, after `after_id`.
    async fn list_webhooks(&self, after_id: Option<&str>, limit: i64) -> StoreResult<Vec<Webhook>>;
    /// Delete a subscription, its deliveries and their attempts (audited); `false` if none.
    async fn delete_webhook(&self, id: &str, now: &str, actor: &str) -> StoreResult<bool>;
    /// Replace the secret (audited); the subscription as it now is, `None` if none.
    async fn rotate_webhook_secret(
        &self,
        id: &str,
        secret: &str,
        now: &str,
        actor: &str,
    ) -> StoreResult<Option<Webhook>>;

    // --- deliveries ----------------------------------------------------------------------
    /// A subscription's deliveries, newest first, before the (created_at, id) `before`.
    async fn list_deliveries(
        &self,
        webhook_id: &str,
        before: Option<(&str, &str)>,
        limit: i64,
    ) -> StoreResult<Vec<DeliveryRecord>>;
    /// One delivery of a subscription.
    async fn get_delivery(
        &self,
        webhook_id: &str,
        delivery_id: &str,
    ) -> StoreResult<Option<DeliveryRecord>>;
    /// The attempts of these deliveries, oldest first, at most `limit_each` per delivery (the
    /// newest ones).
    async fn delivery_attempts(
        &self,
        delivery_ids: &[String],
        limit_each: i64,
    ) -> StoreResult<Vec<AttemptRecord>>;
    /// Queue a delivery that is not running again now, its attempts counted afresh (audited).
    async fn redeliver(
        &self,
        webhook_id: &str,
        delivery_id: &str,
        now: &str,
        actor: &str,
    ) -> StoreResult<Redelivery>;
    /// The subscription and event of a delivery (for its claimed attempt).
    async fn delivery_target(&self, delivery_id: &str) -> StoreResult<Option<DeliveryTarget>>;
}
