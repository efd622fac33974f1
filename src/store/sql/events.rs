//! The event log and the webhooks' outbox in SQL: [`record`], called inside the transaction
//! of every state change it reports, inserts the event and one queued delivery for each
//! subscription to its type (so both commit or roll back with the change); [`EventStore`]
//! reads events, keeps subscriptions and the delivery log.

use super::*;
use crate::store::events::*;

/// Attempts kept per delivery in a listing (the newest).
const ATTEMPTS_SHOWN: i64 = crate::limits::MAX_WEBHOOK_ATTEMPTS as i64;

/// Write event `event_type` about resource `id` of `kind` with `data`, and queue its
/// deliveries, inside the caller's transaction. Call it after the statement that changed the
/// resource's row (which holds the row's lock to commit), so a resource's events take their
/// `seq` in commit order.
pub(crate) async fn record(
    tx: &mut impl Exec,
    now: &str,
    kind: ResourceKind,
    id: &str,
    event_type: &str,
    data: serde_json::Value,
) -> StoreResult<()> {
    debug_assert!(EVENT_TYPES.contains(&event_type), "{event_type}");
    debug_assert!(event_type.starts_with(kind.as_str()), "{event_type}");
    let seq: i64 = tx
        .scalar(
            q(
                "INSERT INTO events (resource_kind, resource_id, type, payload_json, created_at) \
               VALUES ($1, $2, $3, $4, $5) RETURNING seq",
            )
            .bind(kind.as_str())
            .bind(id)
            .bind(event_type)
            .bind(data.to_string().as_str())
            .bind(now),
        )
        .await?;
    // One delivery per subscription to the type (bounded by MAX_WEBHOOKS), its id unique per
    // (event, subscription) and the `webhook-id` of all its attempts.
    let prefix = format!("msg_{seq}_");
    tx.execute(
        q(
            "INSERT INTO webhook_deliveries (id, webhook_id, event_seq, event_type, status, \
           next_attempt_at, created_at) \
           SELECT CAST($1 AS TEXT) || t.webhook_id, t.webhook_id, $2, t.event_type, 'queued', \
           $3, $3 FROM webhook_event_types t WHERE t.event_type = $4",
        )
        .bind(prefix.as_str())
        .bind(seq)
        .bind(now)
        .bind(event_type),
    )
    .await?;
    Ok(())
}

/// The link of an assessment.
pub(crate) fn assessment_link(id: &str) -> String {
    format!("/v1/assessments/{id}")
}

/// The link of a capacity study.
pub(crate) fn study_link(id: &str) -> String {
    format!("/v1/capacity-studies/{id}")
}

/// The link of a permit.
pub(crate) fn permit_link(id: &str) -> String {
    format!("/v1/permits/{id}")
}

/// An assessment's event data with `status` and the fields in `more`.
pub(crate) fn assessment_data(
    id: &str,
    status: &str,
    more: serde_json::Value,
) -> serde_json::Value {
    let mut v = serde_json::json!({
        "assessment_id": id,
        "status": status,
        "links": { "self": assessment_link(id) },
    });
    merge(&mut v, more);
    v
}

/// A capacity study's event data with `status` and the fields in `more`.
pub(crate) fn study_data(id: &str, status: &str, more: serde_json::Value) -> serde_json::Value {
    let mut v = serde_json::json!({
        "study_id": id,
        "status": status,
        "links": { "self": study_link(id) },
    });
    merge(&mut v, more);
    v
}

fn merge(v: &mut serde_json::Value, more: serde_json::Value) {
    if let (Some(o), serde_json::Value::Object(m)) = (v.as_object_mut(), more) {
        o.extend(m);
    }
}

/// `permit.issued`'s data.
pub(crate) fn permit_issued(p: &PermitRecord, assessment_id: &str) -> serde_json::Value {
    serde_json::json!({
        "permit_id": p.id,
        "assessment_id": assessment_id,
        "bridge_key": p.bridge_key,
        "vehicle_id": p.vehicle_id,
        "vehicle_class": p.vehicle_class,
        "freeboard_utilisation": p.freeboard_utilisation,
        "issued_at": p.issued_at,
        "valid_until": p.valid_until,
        "links": { "self": permit_link(&p.id), "assessment": assessment_link(assessment_id) },
    })
}

/// The whole percent a progress `fraction` reports (0–99: 100 % is the terminal event).
pub(crate) fn progress_pct(fraction: f64) -> i64 {
    if !fraction.is_finite() {
        return 0;
    }
    ((fraction * 100.0).floor() as i64).clamp(0, crate::limits::PROGRESS_EVENT_STEPS - 1)
}

/// The summary fields a succeeded assessment's event carries, read from its stored summary
/// (the service's own JSON: the verdict, the governing utilisation and limit, the permit).
pub(crate) fn summary_fields(summary_json: &str, verdict: &str) -> serde_json::Value {
    let s: serde_json::Value = serde_json::from_str(summary_json).unwrap_or_default();
    let pick = |k: &str| s.get(k).cloned().unwrap_or(serde_json::Value::Null);
    let verdict = s
        .get("verdict")
        .and_then(|v| v.as_str())
        .unwrap_or(verdict)
        .to_string();
    serde_json::json!({
        "verdict": verdict,
        "freeboard_utilisation": pick("freeboard_utilisation"),
        "freeboard_limit": pick("freeboard_limit"),
    })
}

const WEBHOOK_COLUMNS: &str = "id, url, description, secret, created_at, created_by, updated_at";
const DELIVERY_COLUMNS: &str = "id, webhook_id, event_seq, event_type, status, attempts, \
    next_attempt_at, created_at, finished_at";

impl<B: Backend> SqlStore<B> {
    async fn webhooks_with_types(&self, rows: Vec<WebhookRecord>) -> StoreResult<Vec<Webhook>> {
        let mut out = Vec::with_capacity(rows.len());
        for record in rows {
            let types: Vec<(String,)> = self
                .db
                .r()
                .all(
                    q(
                        "SELECT event_type FROM webhook_event_types WHERE webhook_id = $1 \
                       ORDER BY event_type",
                    )
                    .bind(&record.id),
                )
                .await?;
            out.push(Webhook {
                record,
                event_types: types.into_iter().map(|t| t.0).collect(),
            });
        }
        Ok(out)
    }
}

#[async_trait]
impl<B: Backend> EventStore for SqlStore<B> {
    async fn events_for(
        &self,
        kind: ResourceKind,
        resource_id: &str,
        after_seq: i64,
        limit: i64,
    ) -> StoreResult<Vec<Event>> {
        self.db
            .r()
            .all(
                q(
                    "SELECT seq, resource_kind, resource_id, type, payload_json, created_at \
                   FROM events WHERE resource_kind = $1 AND resource_id = $2 AND seq > $3 \
                   ORDER BY seq LIMIT $4",
                )
                .bind(kind.as_str())
                .bind(resource_id)
                .bind(after_seq)
                .bind(limit),
            )
            .await
    }

    async fn create_webhook(
        &self,
        w: &Webhook,
        per_key: i64,
        total: i64,
    ) -> StoreResult<WebhookCreated> {
        let r = &w.record;
        let mut tx = self.db.begin().await?;
        // Serialized like admissions, so concurrent creations cannot overshoot the bounds.
        B::serialize_admissions(&mut tx).await?;
        let mine: i64 = tx
            .scalar(q("SELECT COUNT(*) FROM webhooks WHERE created_by = $1").bind(&r.created_by))
            .await?;
        let all: i64 = tx.scalar(q("SELECT COUNT(*) FROM webhooks")).await?;
        let refused = if mine >= per_key {
            Some(WebhookCreated::TooMany {
                held: mine,
                limit: per_key,
                per_key: true,
            })
        } else if all >= total {
            Some(WebhookCreated::TooMany {
                held: all,
                limit: total,
                per_key: false,
            })
        } else {
            None
        };
        if let Some(refused) = refused {
            tx.rollback().await?;
            return Ok(refused);
        }
        tx.execute(
            q(
                "INSERT INTO webhooks (id, url, description, secret, created_at, created_by, \
               updated_at) VALUES ($1, $2, $3, $4, $5, $6, $5)",
            )
            .bind(&r.id)
            .bind(&r.url)
            .bind(&r.description)
            .bind(&r.secret)
            .bind(&r.created_at)
            .bind(&r.created_by),
        )
        .await?;
        for t in &w.event_types {
            tx.execute(
                q("INSERT INTO webhook_event_types (webhook_id, event_type) VALUES ($1, $2)")
                    .bind(&r.id)
                    .bind(t),
            )
            .await?;
        }
        audit(
            &mut tx,
            &r.created_at,
            &r.created_by,
            AuditAction::WebhookCreate,
            AuditTarget::Webhook,
            &r.id,
            Some(&format!("{} for {}", r.url, w.event_types.join(","))),
        )
        .await?;
        tx.commit().await?;
        Ok(WebhookCreated::Created)
    }

    async fn get_webhook(&self, id: &str) -> StoreResult<Option<Webhook>> {
        let row: Option<WebhookRecord> = self
            .db
            .r()
            .optional(
                qf(format!(
                    "SELECT {WEBHOOK_COLUMNS} FROM webhooks WHERE id = $1"
                ))
                .bind(id),
            )
            .await?;
        Ok(self
            .webhooks_with_types(row.into_iter().collect())
            .await?
            .pop())
    }

    async fn list_webhooks(&self, after_id: Option<&str>, limit: i64) -> StoreResult<Vec<Webhook>> {
        let rows: Vec<WebhookRecord> = self
            .db
            .r()
            .all(
                qf(format!(
                    "SELECT {WEBHOOK_COLUMNS} FROM webhooks WHERE ($1 IS NULL OR id > $1) \
                     ORDER BY id LIMIT $2"
                ))
                .bind(after_id)
                .bind(limit),
            )
            .await?;
        self.webhooks_with_types(rows).await
    }

    async fn delete_webhook(&self, id: &str, now: &str, actor: &str) -> StoreResult<bool> {
        let mut tx = self.db.begin().await?;
        let n = tx
            .execute(q("DELETE FROM webhooks WHERE id = $1").bind(id))
            .await?;
        if n == 0 {
            tx.rollback().await?;
            return Ok(false);
        }
        for sql in [
            "DELETE FROM webhook_attempts WHERE delivery_id IN \
             (SELECT id FROM webhook_deliveries WHERE webhook_id = $1)",
            "DELETE FROM webhook_deliveries WHERE webhook_id = $1",
            "DELETE FROM webhook_event_types WHERE webhook_id = $1",
        ] {
            tx.execute(q(sql).bind(id)).await?;
        }
        audit(
            &mut tx,
            now,
            actor,
            AuditAction::WebhookDelete,
            AuditTarget::Webhook,
            id,
            None,
        )
        .await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn rotate_webhook_secret(
        &self,
        id: &str,
        secret: &str,
        now: &str,
        actor: &str,
    ) -> StoreResult<Option<Webhook>> {
        let mut tx = self.db.begin().await?;
        let n = tx
            .execute(
                q("UPDATE webhooks SET secret = $1, updated_at = $2 WHERE id = $3")
                    .bind(secret)
                    .bind(now)
                    .bind(id),
            )
            .await?;
        if n == 0 {
            tx.rollback().await?;
            return Ok(None);
        }
        audit(
            &mut tx,
            now,
            actor,
            AuditAction::WebhookRotateSecret,
            AuditTarget::Webhook,
            id,
            None,
        )
        .await?;
        tx.commit().await?;
        self.get_webhook(id).await
    }

    async fn list_deliveries(
        &self,
        webhook_id: &str,
        before: Option<(&str, &str)>,
        limit: i64,
    ) -> StoreResult<Vec<DeliveryRecord>> {
        let (t, id) = before.unzip();
        self.db
            .r()
            .all(
                qf(format!(
                    "SELECT {DELIVERY_COLUMNS} FROM webhook_deliveries WHERE webhook_id = $1 \
                     AND ($2 IS NULL OR created_at < $2 OR (created_at = $2 AND id < $3)) \
                     ORDER BY created_at DESC, id DESC LIMIT $4"
                ))
                .bind(webhook_id)
                .bind(t)
                .bind(id)
                .bind(limit),
            )
            .await
    }

    async fn get_delivery(
        &self,
        webhook_id: &str,
        delivery_id: &str,
    ) -> StoreResult<Option<DeliveryRecord>> {
        self.db
            .r()
            .optional(
                qf(format!(
                    "SELECT {DELIVERY_COLUMNS} FROM webhook_deliveries \
                     WHERE webhook_id = $1 AND id = $2"
                ))
                .bind(webhook_id)
                .bind(delivery_id),
            )
            .await
    }

    async fn delivery_attempts(
        &self,
        delivery_ids: &[String],
        limit_each: i64,
    ) -> StoreResult<Vec<AttemptRecord>> {
        let mut out = Vec::new();
        for id in delivery_ids {
            let mut rows: Vec<AttemptRecord> = self
                .db
                .r()
                .all(
                    q(
                        "SELECT delivery_id, attempt, at, duration_ms, http_status, error \
                       FROM webhook_attempts WHERE delivery_id = $1 ORDER BY seq DESC LIMIT $2",
                    )
                    .bind(id)
                    .bind(limit_each.min(ATTEMPTS_SHOWN)),
                )
                .await?;
            rows.reverse();
            out.extend(rows);
        }
        Ok(out)
    }

    async fn redeliver(
        &self,
        webhook_id: &str,
        delivery_id: &str,
        now: &str,
        actor: &str,
    ) -> StoreResult<Redelivery> {
        let mut tx = self.db.begin().await?;
        let n = tx
            .execute(
                q(
                    "UPDATE webhook_deliveries SET status = 'queued', attempts = 0, \
                   next_attempt_at = $1, finished_at = NULL \
                   WHERE webhook_id = $2 AND id = $3 AND status <> 'running'",
                )
                .bind(now)
                .bind(webhook_id)
                .bind(delivery_id),
            )
            .await?;
        let row: Option<DeliveryRecord> = tx
            .optional(
                qf(format!(
                    "SELECT {DELIVERY_COLUMNS} FROM webhook_deliveries \
                     WHERE webhook_id = $1 AND id = $2"
                ))
                .bind(webhook_id)
                .bind(delivery_id),
            )
            .await?;
        let Some(row) = row else {
            tx.rollback().await?;
            return Ok(Redelivery::NotFound);
        };
        if n == 0 {
            tx.rollback().await?;
            return Ok(Redelivery::Running(row));
        }
        audit(
            &mut tx,
            now,
            actor,
            AuditAction::WebhookRedeliver,
            AuditTarget::WebhookDelivery,
            delivery_id,
            Some(&format!("webhook {webhook_id}")),
        )
        .await?;
        tx.commit().await?;
        Ok(Redelivery::Queued(row))
    }

    async fn delivery_target(&self, delivery_id: &str) -> StoreResult<Option<DeliveryTarget>> {
        let delivery: Option<DeliveryRecord> = self
            .db
            .r()
            .optional(
                qf(format!(
                    "SELECT {DELIVERY_COLUMNS} FROM webhook_deliveries WHERE id = $1"
                ))
                .bind(delivery_id),
            )
            .await?;
        let Some(delivery) = delivery else {
            return Ok(None);
        };
        let hook: Option<(String, String)> = self
            .db
            .r()
            .optional(
                q("SELECT url, secret FROM webhooks WHERE id = $1").bind(&delivery.webhook_id),
            )
            .await?;
        let event: Option<Event> = self
            .db
            .r()
            .optional(
                q(
                    "SELECT seq, resource_kind, resource_id, type, payload_json, created_at \
                   FROM events WHERE seq = $1",
                )
                .bind(delivery.event_seq),
            )
            .await?;
        Ok(match (hook, event) {
            (Some((url, secret)), Some(event)) => Some(DeliveryTarget {
                delivery,
                url,
                secret,
                event,
            }),
            _ => None,
        })
    }
}
