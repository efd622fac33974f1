//! The store, written once: [`Store`], [`StudyStore`] (`studies.rs`) and the lease protocol
//! [`Queue`] (`queue.rs`) and the event log with the webhooks' outbox [`EventStore`]
//! (`events.rs`: every state change's event is written by its own transaction) over any
//! [`Backend`], in the SQL both SQLite and PostgreSQL speak
//! (`super::db`). Where a transaction reads a row before it changes it, the read carries the
//! backend's `FOR_UPDATE` (nothing on SQLite, whose write transaction holds the database).

mod cluster;
mod events;
mod queue;
mod sites;
mod studies;

use super::db::{Backend, Exec, FromRows, Q, Tx, q, qf};
use super::*;

/// The store over backend `B`.
pub struct SqlStore<B> {
    pub(crate) db: B,
}

impl<B: Backend> SqlStore<B> {
    pub fn new(db: B) -> Self {
        Self { db }
    }
    /// The backend (its pools, for tools and tests).
    pub fn backend(&self) -> &B {
        &self.db
    }
    /// Close the connections.
    pub async fn close(&self) {
        self.db.close().await;
    }
}

pub(crate) const ASSESSMENT_COLUMNS: &str = "id, status, request_json, bridge_key, vehicle_id, \
    vehicle_label, vehicle_class, convoy_count, spacing_m, speed_kmh, eccentricity_m, current_ms, \
    verify_envelope, case_count, progress, attempts, cancel_requested, error, verdict, \
    summary_json, created_at, started_at, finished_at, updated_at, created_by";

fn assessment_select<'a>(tail: &str) -> Q<'a> {
    qf(format!(
        "SELECT {ASSESSMENT_COLUMNS} FROM assessments {tail}"
    ))
}

#[async_trait]
impl<B: Backend> Store for SqlStore<B> {
    async fn schema_state(&self) -> StoreResult<SchemaState> {
        let applied: Option<i64> = self
            .db
            .r()
            .scalar(q("SELECT MAX(version) FROM _sqlx_migrations WHERE success"))
            .await?;
        Ok(SchemaState {
            applied_version: applied,
            expected_version: B::expected_schema_version(),
        })
    }

    async fn close(&self) {
        SqlStore::close(self).await;
    }

    fn listen_for_work(
        &self,
        wake: std::sync::Arc<tokio::sync::Notify>,
    ) -> Option<tokio::task::JoinHandle<()>> {
        self.db.listen(wake)
    }

    async fn insert_bridge(&self, b: &BridgeRecord, actor: &str) -> StoreResult<()> {
        let mut tx = self.db.begin().await?;
        insert_bridge_in(&mut tx, b, actor).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn get_bridge(&self, id: &str) -> StoreResult<Option<BridgeRecord>> {
        let row = self
            .db
            .r()
            .optional(
                q(
                    "SELECT id, name, spec_json, resolved_json, created_at FROM bridges \
                   WHERE id = $1",
                )
                .bind(id),
            )
            .await?;
        Ok(row.map(bridge_from_row))
    }

    async fn list_bridges(
        &self,
        after_id: Option<&str>,
        limit: i64,
    ) -> StoreResult<Vec<BridgeRecord>> {
        let rows = self
            .db
            .r()
            .all(
                q(
                    "SELECT id, name, spec_json, resolved_json, created_at FROM bridges \
                   WHERE ($1 IS NULL OR id > $1) ORDER BY id LIMIT $2",
                )
                .bind(after_id)
                .bind(limit),
            )
            .await?;
        Ok(rows.into_iter().map(bridge_from_row).collect())
    }

    async fn reserve_idempotency_key(
        &self,
        principal: &str,
        key: &str,
        request_hash: &str,
        now: &str,
    ) -> StoreResult<Reservation> {
        // Insert-or-nothing first: of two concurrent first requests with one key (on any
        // backend), exactly one inserts the reservation; the other reads it below.
        let mut tx = self.db.begin().await?;
        let inserted = tx
            .execute(
                q("INSERT INTO idempotency_keys (principal, key, request_hash, state, created_at) \
                   VALUES ($1, $2, $3, 'in_flight', $4) ON CONFLICT (principal, key) DO NOTHING")
                .bind(principal)
                .bind(key)
                .bind(request_hash)
                .bind(now),
            )
            .await?;
        let out = if inserted == 1 {
            Reservation::Reserved
        } else {
            let row: Option<(String, String, Option<i64>, Option<String>)> = tx
                .optional(
                    q(
                        "SELECT request_hash, state, response_status, response_body \
                       FROM idempotency_keys WHERE principal = $1 AND key = $2",
                    )
                    .bind(principal)
                    .bind(key),
                )
                .await?;
            match row {
                // Purged between the two statements: as good as in flight; retry.
                None => Reservation::InFlight,
                Some((hash, _, _, _)) if hash != request_hash => Reservation::Mismatch,
                Some((_, state, Some(status), Some(body))) if state == "done" => {
                    Reservation::Replay {
                        status: u16::try_from(status).unwrap_or(202),
                        body,
                    }
                }
                Some(_) => Reservation::InFlight,
            }
        };
        tx.commit().await?;
        Ok(out)
    }

    async fn release_idempotency_key(&self, principal: &str, key: &str) -> StoreResult<()> {
        self.db
            .w()
            .execute(
                q(
                    "DELETE FROM idempotency_keys WHERE principal = $1 AND key = $2 \
                   AND state = 'in_flight'",
                )
                .bind(principal)
                .bind(key),
            )
            .await?;
        Ok(())
    }

    async fn create_assessment(
        &self,
        a: &NewAssessment,
        idempotent: Option<&IdempotentResponse>,
        admission: &Admission,
    ) -> StoreResult<()> {
        let mut tx = self.db.begin().await?;
        admit::<B>(&mut tx, admission, a.created_by.as_deref(), a.crossings).await?;
        insert_assessment(&mut tx, a, "queued", None).await?;
        audit(
            &mut tx,
            &a.created_at,
            a.created_by.as_deref().unwrap_or("anonymous"),
            AuditAction::AssessmentSubmit,
            AuditTarget::Assessment,
            &a.id,
            Some(&format!(
                "bridge {} vehicle {} ({} case(s))",
                a.bridge_key, a.vehicle_id, a.case_count
            )),
        )
        .await?;
        if let Some(i) = idempotent
            && !settle_idempotency(&mut tx, &a.id, i).await?
        {
            // The reservation vanished (purged as stale): do not enqueue unrecorded work.
            tx.rollback().await?;
            return Err(no_longer_reserved(i));
        }
        events::record(
            &mut tx,
            &a.created_at,
            ResourceKind::Assessment,
            &a.id,
            "assessment.queued",
            events::assessment_data(&a.id, "queued", serde_json::json!({})),
        )
        .await?;
        B::notify_work(&mut tx).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn get_assessment(&self, id: &str) -> StoreResult<Option<AssessmentRecord>> {
        self.db
            .r()
            .optional(assessment_select("WHERE id = $1").bind(id))
            .await
    }

    async fn list_assessments(&self, f: &AssessmentFilter) -> StoreResult<Vec<AssessmentRecord>> {
        let (t, id) = cursor_parts(&f.after);
        self.db
            .r()
            .all(
                assessment_select(
                    "WHERE ($1 IS NULL OR status = $1) AND ($2 IS NULL OR bridge_key = $2) \
                     AND ($3 IS NULL OR verdict = $3) \
                     AND ($4 IS NULL OR created_at < $4 OR (created_at = $4 AND id < $5)) \
                     ORDER BY created_at DESC, id DESC LIMIT $6",
                )
                .bind(&f.status)
                .bind(&f.bridge)
                .bind(&f.verdict)
                .bind(t)
                .bind(id)
                .bind(f.limit),
            )
            .await
    }

    async fn get_case(&self, id: &str, case: Option<i64>) -> StoreResult<Option<StoredCase>> {
        self.db
            .r()
            .optional(
                q(
                    "SELECT case_index, case_label, governing, outcome_json FROM results \
                   WHERE assessment_id = $1 AND (($2 IS NULL AND governing) OR case_index = $2)",
                )
                .bind(id)
                .bind(case),
            )
            .await
    }

    async fn get_permit(&self, id: &str) -> StoreResult<Option<PermitRecord>> {
        self.db
            .r()
            .optional(q("SELECT * FROM permits WHERE id = $1").bind(id))
            .await
    }

    async fn permit_for_assessment(
        &self,
        assessment_id: &str,
    ) -> StoreResult<Option<PermitRecord>> {
        self.db
            .r()
            .optional(q("SELECT * FROM permits WHERE assessment_id = $1").bind(assessment_id))
            .await
    }

    async fn list_permits(&self, f: &PermitFilter) -> StoreResult<Vec<PermitRecord>> {
        let (t, id) = cursor_parts(&f.after);
        self.db
            .r()
            .all(
                q("SELECT * FROM permits \
                   WHERE ($1 IS NULL OR bridge_key = $1) AND ($2 IS NULL OR vehicle_id = $2) \
                   AND ($3 IS NULL OR vehicle_class = $3) \
                   AND ($4 IS NULL OR (issued_at <= $4 AND valid_until > $4 AND revoked_at IS NULL)) \
                   AND ($5 IS NULL OR issued_at < $5 OR (issued_at = $5 AND id < $6)) \
                   ORDER BY issued_at DESC, id DESC LIMIT $7")
                .bind(&f.bridge)
                .bind(&f.vehicle)
                .bind(&f.vehicle_class)
                .bind(&f.valid_at)
                .bind(t)
                .bind(id)
                .bind(f.limit),
            )
            .await
    }

    async fn valid_permits(
        &self,
        bridge: &str,
        vehicle: &str,
        now: &str,
        limit: i64,
    ) -> StoreResult<Vec<PermitRecord>> {
        self.db
            .r()
            .all(
                q("SELECT * FROM permits WHERE bridge_key = $1 \
                   AND (vehicle_id = $2 OR vehicle_class = $2) \
                   AND issued_at <= $3 AND valid_until > $3 AND revoked_at IS NULL \
                   ORDER BY valid_until DESC, id LIMIT $4")
                .bind(bridge)
                .bind(vehicle)
                .bind(now)
                .bind(limit),
            )
            .await
    }

    async fn covering_permits(
        &self,
        pq: &PermitQuery,
        limit: i64,
    ) -> StoreResult<Vec<PermitRecord>> {
        // Both arms use the coverage indexes (bridge, vehicle or class, speed range); the
        // tolerance matches permit::TOLERANCE so the exact check decides borderline cases.
        let tol = crate::plan::cases::TOLERANCE;
        let arm = |col: &str| {
            format!(
                "SELECT * FROM permits WHERE bridge_key = $1 AND {col} = $2 \
                 AND max_speed_kmh >= $4 - {tol} AND min_speed_kmh <= $4 + {tol} \
                 AND min_eccentricity_m <= $5 + {tol} AND max_eccentricity_m >= $5 - {tol} \
                 AND min_current_ms <= $6 + {tol} AND max_current_ms >= $6 - {tol} \
                 AND max_vehicles >= $7 \
                 AND issued_at <= $3 AND valid_until > $3 AND revoked_at IS NULL"
            )
        };
        let sql = format!(
            "SELECT * FROM ({} UNION {}) AS covering ORDER BY valid_until DESC, id LIMIT $8",
            arm("vehicle_id"),
            arm("vehicle_class")
        );
        self.db
            .r()
            .all(
                qf(sql)
                    .bind(&pq.bridge)
                    .bind(&pq.vehicle)
                    .bind(&pq.now)
                    .bind(pq.speed_kmh)
                    .bind(pq.eccentricity_m)
                    .bind(pq.current_ms)
                    .bind(pq.vehicle_count)
                    .bind(limit),
            )
            .await
    }

    async fn queued_count(&self) -> StoreResult<i64> {
        self.db
            .r()
            .scalar(q(
                "SELECT COUNT(*) FROM assessments WHERE status = 'queued'",
            ))
            .await
    }

    async fn purge_results(&self, finished_before: &str, now: &str) -> StoreResult<u64> {
        let mut tx = self.db.begin().await?;
        // Jobs past retention whose permit (if any) is no longer valid.
        let expired = "SELECT a.id FROM assessments a WHERE a.finished_at IS NOT NULL \
             AND a.finished_at < $1 AND NOT EXISTS (SELECT 1 FROM permits p \
             WHERE p.assessment_id = a.id AND p.valid_until > $2 AND p.revoked_at IS NULL)";
        let results = tx
            .execute(
                qf(format!(
                    "DELETE FROM results WHERE assessment_id IN ({expired})"
                ))
                .bind(finished_before)
                .bind(now),
            )
            .await?;
        let jobs = tx
            .execute(
                qf(format!(
                    "DELETE FROM assessments WHERE id IN ({expired}) \
                     AND NOT EXISTS (SELECT 1 FROM permits p \
                     WHERE p.assessment_id = assessments.id)"
                ))
                .bind(finished_before)
                .bind(now),
            )
            .await?;
        tx.commit().await?;
        Ok(results + jobs)
    }

    async fn latest_request_for_vehicle(&self, vehicle: &str) -> StoreResult<Option<String>> {
        Ok(self
            .db
            .r()
            .optional::<(String,)>(
                q(
                    "SELECT request_json FROM assessments WHERE vehicle_id = $1 \
                   OR vehicle_class = $1 ORDER BY created_at DESC, id DESC LIMIT 1",
                )
                .bind(vehicle),
            )
            .await?
            .map(|r| r.0))
    }

    async fn cancel(&self, id: &str, now: &str, actor: &str) -> StoreResult<CancelOutcome> {
        let mut tx = self.db.begin().await?;
        let status: Option<(String,)> = tx
            .optional(
                qf(format!(
                    "SELECT status FROM assessments WHERE id = $1{}",
                    B::FOR_UPDATE
                ))
                .bind(id),
            )
            .await?;
        let kind = match status.as_ref().and_then(|s| Status::parse(&s.0)) {
            None => {
                tx.rollback().await?;
                return Ok(CancelOutcome::NotFound);
            }
            Some(Status::Queued) => {
                tx.execute(
                    q(
                        "UPDATE assessments SET status = 'cancelled', cancel_requested = TRUE, \
                       finished_at = $1, updated_at = $1 WHERE id = $2",
                    )
                    .bind(now)
                    .bind(id),
                )
                .await?;
                events::record(
                    &mut tx,
                    now,
                    ResourceKind::Assessment,
                    id,
                    "assessment.cancelled",
                    events::assessment_data(id, "cancelled", serde_json::json!({})),
                )
                .await?;
                0
            }
            Some(Status::Running) => {
                tx.execute(
                    q(
                        "UPDATE assessments SET cancel_requested = TRUE, updated_at = $1 \
                       WHERE id = $2",
                    )
                    .bind(now)
                    .bind(id),
                )
                .await?;
                1
            }
            Some(_) => 2,
        };
        if kind < 2 {
            let what = if kind == 0 {
                "queued job cancelled"
            } else {
                "cancellation requested while running"
            };
            audit(
                &mut tx,
                now,
                actor,
                AuditAction::AssessmentCancel,
                AuditTarget::Assessment,
                id,
                Some(what),
            )
            .await?;
        }
        let rec: AssessmentRecord = tx.one(assessment_select("WHERE id = $1").bind(id)).await?;
        tx.commit().await?;
        Ok(match kind {
            0 => CancelOutcome::Cancelled(rec),
            1 => CancelOutcome::Requested(rec),
            _ => CancelOutcome::Finished(rec),
        })
    }

    async fn purge_idempotency_keys(
        &self,
        done_before: &str,
        in_flight_before: &str,
    ) -> StoreResult<u64> {
        self.db
            .w()
            .execute(
                q(
                    "DELETE FROM idempotency_keys WHERE (state = 'done' AND created_at < $1) \
                   OR (state = 'in_flight' AND created_at < $2)",
                )
                .bind(done_before)
                .bind(in_flight_before),
            )
            .await
    }

    async fn insert_key(&self, k: &KeyRecord, actor: &str) -> StoreResult<()> {
        let mut tx = self.db.begin().await?;
        insert_key(&mut tx, k, actor).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn insert_first_key(&self, k: &KeyRecord, actor: &str) -> StoreResult<bool> {
        let mut tx = self.db.begin().await?;
        B::serialize_admissions(&mut tx).await?;
        let active: i64 = tx
            .scalar(q("SELECT COUNT(*) FROM api_keys WHERE revoked_at IS NULL"))
            .await?;
        if active > 0 {
            tx.rollback().await?;
            return Ok(false);
        }
        insert_key(&mut tx, k, actor).await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn key_by_token_hash(&self, token_hash: &str) -> StoreResult<Option<KeyRecord>> {
        // Every request reads the key afresh: a revoke is refused from its commit on.
        self.db
            .r()
            .optional(q("SELECT * FROM api_keys WHERE token_hash = $1").bind(token_hash))
            .await
    }

    async fn list_keys(&self, after_id: Option<&str>, limit: i64) -> StoreResult<Vec<KeyRecord>> {
        self.db
            .r()
            .all(
                q("SELECT * FROM api_keys WHERE ($1 IS NULL OR id > $1) ORDER BY id LIMIT $2")
                    .bind(after_id)
                    .bind(limit),
            )
            .await
    }

    async fn count_active_keys(&self) -> StoreResult<i64> {
        self.db
            .w()
            .scalar(q("SELECT COUNT(*) FROM api_keys WHERE revoked_at IS NULL"))
            .await
    }

    async fn revoke_key(&self, id: &str, now: &str, actor: &str) -> StoreResult<Option<KeyRecord>> {
        let mut tx = self.db.begin().await?;
        let n = tx
            .execute(
                q("UPDATE api_keys SET revoked_at = $1, revoked_by = $2 \
                   WHERE id = $3 AND revoked_at IS NULL")
                .bind(now)
                .bind(actor)
                .bind(id),
            )
            .await?;
        if n == 1 {
            audit(
                &mut tx,
                now,
                actor,
                AuditAction::KeyRevoke,
                AuditTarget::Key,
                id,
                None,
            )
            .await?;
        }
        let k: Option<KeyRecord> = tx
            .optional(q("SELECT * FROM api_keys WHERE id = $1").bind(id))
            .await?;
        tx.commit().await?;
        Ok(k)
    }

    async fn list_audit(&self, f: &AuditFilter) -> StoreResult<Vec<AuditRecord>> {
        self.db
            .r()
            .all(
                q("SELECT * FROM audit WHERE ($1 IS NULL OR action = $1) \
                   AND ($2 IS NULL OR actor = $2) AND ($3 IS NULL OR target_id = $3) \
                   AND ($4 IS NULL OR seq < $4) ORDER BY seq DESC LIMIT $5")
                .bind(&f.action)
                .bind(&f.actor)
                .bind(&f.target_id)
                .bind(f.before_seq)
                .bind(f.limit),
            )
            .await
    }

    async fn revoke_permit(&self, p: &PermitRecord, actor: &str) -> StoreResult<bool> {
        let mut tx = self.db.begin().await?;
        let n = tx
            .execute(
                q(
                    "UPDATE permits SET revoked_at = $1, revoked_by = $2, revocation_reason = $3, \
                   revocation_signature = $4 WHERE id = $5 AND revoked_at IS NULL",
                )
                .bind(&p.seal.revoked_at)
                .bind(&p.seal.revoked_by)
                .bind(&p.seal.revocation_reason)
                .bind(&p.seal.revocation_signature)
                .bind(&p.id),
            )
            .await?;
        let done = n == 1;
        if done {
            audit(
                &mut tx,
                p.seal.revoked_at.as_deref().unwrap_or_default(),
                actor,
                AuditAction::PermitRevoke,
                AuditTarget::Permit,
                &p.id,
                p.seal.revocation_reason.as_deref(),
            )
            .await?;
            events::record(
                &mut tx,
                p.seal.revoked_at.as_deref().unwrap_or_default(),
                ResourceKind::Permit,
                &p.id,
                "permit.revoked",
                serde_json::json!({
                    "permit_id": p.id,
                    "assessment_id": p.assessment_id,
                    "revoked_at": p.seal.revoked_at,
                    "reason": p.seal.revocation_reason,
                    "links": { "self": events::permit_link(&p.id) },
                }),
            )
            .await?;
        }
        tx.commit().await?;
        Ok(done)
    }

    async fn take_rate_token(
        &self,
        key: &str,
        per_s: f64,
        burst: f64,
        now_s: f64,
    ) -> StoreResult<Option<Result<(), f64>>> {
        self.db.take_rate_token(key, per_s, burst, now_s).await
    }

    async fn register_node(&self, n: &NodeRecord) -> StoreResult<()> {
        self.register_node_row(n).await
    }
    async fn heartbeat_node(&self, id: &str, now: &str) -> StoreResult<bool> {
        self.heartbeat_node_row(id, now).await
    }
    async fn stop_node(&self, id: &str, now: &str) -> StoreResult<()> {
        self.stop_node_row(id, now).await
    }
    async fn live_nodes(&self, since: &str, limit: i64) -> StoreResult<Vec<NodeRecord>> {
        self.live_node_rows(since, limit).await
    }
    async fn held_units(&self, node_id: &str) -> StoreResult<Vec<HeldUnit>> {
        self.held_unit_rows(node_id).await
    }
    async fn purge_nodes(&self, before: &str) -> StoreResult<u64> {
        self.purge_node_rows(before).await
    }
    async fn register_signing_key(&self, k: &SigningKeyRecord) -> StoreResult<SigningKeyRecord> {
        self.register_key_row(k).await
    }
    async fn signing_key(&self, key_id: &str) -> StoreResult<Option<SigningKeyRecord>> {
        self.key_row(key_id).await
    }
    async fn valid_signing_keys(
        &self,
        now: &str,
        limit: i64,
    ) -> StoreResult<Vec<SigningKeyRecord>> {
        self.valid_key_rows(now, limit).await
    }
    async fn retire_signing_key(&self, key_id: &str, now: &str, actor: &str) -> StoreResult<bool> {
        self.mark_key(
            key_id,
            now,
            actor,
            "retired_at",
            AuditAction::SigningKeyRetire,
        )
        .await
    }
    async fn revoke_signing_key(&self, key_id: &str, now: &str, actor: &str) -> StoreResult<bool> {
        self.mark_key(
            key_id,
            now,
            actor,
            "revoked_at",
            AuditAction::SigningKeyRevoke,
        )
        .await
    }
}

/// Submissions waiting in the queue.
const QUEUED: &str = "SELECT (SELECT COUNT(*) FROM assessments WHERE status = 'queued') \
    + (SELECT COUNT(*) FROM studies WHERE status = 'queued')";

/// The admission check, inside the transaction that then queues the submission: no other
/// admission runs between this count and that insert (SQLite: the write transaction holds
/// the database; PostgreSQL: an advisory lock held to commit).
/// `owner` (the submitting key, if any) adds `adding` crossings.
pub(crate) async fn admit<B: Backend>(
    tx: &mut B::Tx,
    a: &Admission,
    owner: Option<&str>,
    adding: i64,
) -> StoreResult<()> {
    B::serialize_admissions(tx).await?;
    let queued: i64 = tx.scalar(q(QUEUED)).await?;
    if queued >= a.max_queued {
        return Err(StoreError::QueueFull {
            queued,
            limit: a.max_queued,
        });
    }
    let Some(owner) = owner else {
        return Ok(());
    };
    let held: i64 = tx
        .scalar(
            q(
                "SELECT (SELECT CAST(COALESCE(SUM(crossings), 0) AS BIGINT) FROM assessments \
               WHERE created_by = $1 AND status IN ('queued', 'running')) \
               + (SELECT CAST(COALESCE(SUM(l.case_estimate), 0) AS BIGINT) FROM study_lines l \
               JOIN studies s ON s.id = l.study_id WHERE s.created_by = $1 \
               AND s.status IN ('queued', 'running') AND l.status <> 'done')",
            )
            .bind(owner),
        )
        .await?;
    if held + adding > a.max_key_crossings {
        return Err(StoreError::KeyQueueFull {
            held,
            adding,
            limit: a.max_key_crossings,
        });
    }
    Ok(())
}

/// One assessment row in `status` (`queued` for a submission; `succeeded` with its summary for
/// the assessment a study's permit rests on), inside the caller's transaction.
pub(crate) async fn insert_assessment(
    tx: &mut impl Exec,
    a: &NewAssessment,
    status: &str,
    summary_json: Option<&str>,
) -> StoreResult<()> {
    let done = status == "succeeded";
    tx.execute(
        q(
            "INSERT INTO assessments (id, status, request_json, bridge_spec_json, bridge_key, \
           vehicle_id, vehicle_label, vehicle_class, convoy_count, spacing_m, speed_kmh, \
           eccentricity_m, current_ms, verify_envelope, case_count, progress, verdict, \
           summary_json, created_at, started_at, finished_at, updated_at, created_by, \
           crossings) \
           VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, \
           $18, $19, $20, $20, $19, $21, $22)",
        )
        .bind(&a.id)
        .bind(status)
        .bind(&a.request_json)
        .bind(&a.bridge_spec_json)
        .bind(&a.bridge_key)
        .bind(&a.vehicle_id)
        .bind(&a.vehicle_label)
        .bind(&a.vehicle_class)
        .bind(a.convoy_count)
        .bind(a.spacing_m)
        .bind(a.speed_kmh)
        .bind(a.eccentricity_m)
        .bind(a.current_ms)
        .bind(a.verify_envelope)
        .bind(a.case_count)
        .bind(if done { 1.0 } else { 0.0 })
        .bind(done.then_some("GO"))
        .bind(summary_json)
        .bind(&a.created_at)
        .bind(done.then_some(a.created_at.as_str()))
        .bind(&a.created_by)
        .bind(a.crossings),
    )
    .await?;
    Ok(())
}

/// One key row and its audit row, inside the caller's transaction.
async fn insert_key(tx: &mut impl Exec, k: &KeyRecord, actor: &str) -> StoreResult<()> {
    tx.execute(
        q(
            "INSERT INTO api_keys (id, name, role, token_hash, created_at, created_by) \
           VALUES ($1, $2, $3, $4, $5, $6)",
        )
        .bind(&k.id)
        .bind(&k.name)
        .bind(&k.role)
        .bind(&k.token_hash)
        .bind(&k.created_at)
        .bind(&k.created_by),
    )
    .await?;
    let detail = format!("role {} name {:?}", k.role, k.name);
    audit(
        tx,
        &k.created_at,
        actor,
        AuditAction::KeyCreate,
        AuditTarget::Key,
        &k.id,
        Some(&detail),
    )
    .await
}

/// One permit row for assessment `id`, inside the caller's transaction.
pub(crate) async fn insert_permit(
    tx: &mut impl Exec,
    p: &PermitRecord,
    id: &str,
) -> StoreResult<()> {
    tx.execute(
        q(
            "INSERT INTO permits (id, assessment_id, bridge_key, vehicle_id, vehicle_label, \
           vehicle_class, min_speed_kmh, max_speed_kmh, spacing_m, max_vehicles, \
           min_eccentricity_m, max_eccentricity_m, min_current_ms, max_current_ms, \
           freeboard_utilisation, freeboard_limit, coverage_json, issued_at, valid_until, \
           solver_version, signing_key_id, signature) \
           VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, $16, $17, \
           $18, $19, $20, $21, $22)",
        )
        .bind(&p.id)
        .bind(id)
        .bind(&p.bridge_key)
        .bind(&p.vehicle_id)
        .bind(&p.vehicle_label)
        .bind(&p.vehicle_class)
        .bind(p.min_speed_kmh)
        .bind(p.max_speed_kmh)
        .bind(p.spacing_m)
        .bind(p.max_vehicles)
        .bind(p.min_eccentricity_m)
        .bind(p.max_eccentricity_m)
        .bind(p.min_current_ms)
        .bind(p.max_current_ms)
        .bind(p.freeboard_utilisation)
        .bind(p.freeboard_limit)
        .bind(&p.coverage_json)
        .bind(&p.issued_at)
        .bind(&p.valid_until)
        .bind(&p.seal.solver_version)
        .bind(&p.seal.signing_key_id)
        .bind(&p.seal.signature),
    )
    .await?;
    Ok(())
}

/// Record the response of a submission under its idempotency key, inside the caller's
/// transaction; `false` when the key's reservation vanished (purged as stale), so the caller
/// rolls back rather than enqueue unrecorded work ([`no_longer_reserved`]).
pub(crate) async fn settle_idempotency(
    tx: &mut impl Exec,
    id: &str,
    i: &IdempotentResponse,
) -> StoreResult<bool> {
    let n = tx
        .execute(
            q(
                "UPDATE idempotency_keys SET state = 'done', assessment_id = $1, \
               response_status = $2, response_body = $3 \
               WHERE principal = $4 AND key = $5 AND state = 'in_flight'",
            )
            .bind(id)
            .bind(i64::from(i.status))
            .bind(&i.body)
            .bind(&i.principal)
            .bind(&i.key),
        )
        .await?;
    Ok(n == 1)
}

pub(crate) fn no_longer_reserved(i: &IdempotentResponse) -> StoreError {
    StoreError::Conflict(format!("idempotency key {:?} is no longer reserved", i.key))
}

/// One audit row, inside the caller's transaction.
pub(crate) async fn audit(
    tx: &mut impl Exec,
    at: &str,
    actor: &str,
    action: AuditAction,
    target: AuditTarget,
    target_id: &str,
    detail: Option<&str>,
) -> StoreResult<()> {
    tx.execute(
        q(
            "INSERT INTO audit (at, actor, action, target_kind, target_id, detail) \
           VALUES ($1, $2, $3, $4, $5, $6)",
        )
        .bind(at)
        .bind(actor)
        .bind(action.as_str())
        .bind(target.as_str())
        .bind(target_id)
        .bind(detail),
    )
    .await?;
    Ok(())
}

/// Insert a bridge row and its audit row in `tx`; `Conflict` if the id is taken (the caller
/// drops the transaction, which rolls it back).
pub(crate) async fn insert_bridge_in(
    tx: &mut impl Exec,
    b: &BridgeRecord,
    actor: &str,
) -> StoreResult<()> {
    let r = tx
        .execute(
            q(
                "INSERT INTO bridges (id, name, spec_json, resolved_json, created_at, created_by) \
               VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(&b.id)
            .bind(&b.name)
            .bind(&b.spec_json)
            .bind(&b.resolved_json)
            .bind(&b.created_at)
            .bind(actor),
        )
        .await;
    match r {
        Ok(_) => {
            audit(
                tx,
                &b.created_at,
                actor,
                AuditAction::BridgeRegister,
                AuditTarget::Bridge,
                &b.id,
                None,
            )
            .await
        }
        Err(StoreError::Database(sqlx::Error::Database(e))) if e.is_unique_violation() => Err(
            StoreError::Conflict(format!("a bridge with id {:?} is already registered", b.id)),
        ),
        Err(e) => Err(e),
    }
}

type BridgeRow = (String, Option<String>, String, String, String);

fn bridge_from_row(r: BridgeRow) -> BridgeRecord {
    BridgeRecord {
        id: r.0,
        name: r.1,
        spec_json: r.2,
        resolved_json: r.3,
        created_at: r.4,
    }
}

pub(crate) fn cursor_parts(c: &Option<Cursor>) -> (Option<&str>, Option<&str>) {
    match c {
        Some(c) => (Some(c.t.as_str()), Some(c.id.as_str())),
        None => (None, None),
    }
}

/// Decode helper for the places a row is a record type read in a transaction.
#[allow(dead_code)]
fn _assert_records_decode()
where
    AssessmentRecord: FromRows,
    PermitRecord: FromRows,
    KeyRecord: FromRows,
    AuditRecord: FromRows,
    StoredCase: FromRows,
{
}
