//! [`Queue`], the lease protocol, once for every kind of unit. Each kind's table carries the
//! same lease columns (`status`, `attempts`, `max_attempts`, `lease_owner`,
//! `lease_generation`, `lease_expires_at`); [`held`] is the one fencing predicate every
//! worker write shares, and a unit's kind decides only its key and what its writes set.

use super::events::{
    assessment_data, permit_issued, progress_pct, record, study_data, summary_fields,
};
use super::*;
use crate::store::events::{DeliveryNext, ResourceKind};

/// The table of a unit's kind.
fn table(unit: &Unit) -> &'static str {
    match unit {
        Unit::Assessment(_) => "assessments",
        Unit::Line { .. } => "study_lines",
        Unit::Delivery(_) => "webhook_deliveries",
    }
}

/// `WHERE` text naming `lease`'s unit and holding its lease: still running, the same owner
/// and generation, the deadline not passed. Its placeholders start at `$n`; bind them with
/// [`bind_held`] after the statement's first `n - 1` arguments.
fn held(unit: &Unit, n: usize) -> String {
    let (key, m) = match unit {
        Unit::Assessment(_) | Unit::Delivery(_) => (format!("id = ${n}"), n + 1),
        Unit::Line { .. } => (
            format!("study_id = ${n} AND line_index = ${}", n + 1),
            n + 2,
        ),
    };
    format!(
        "{key} AND status = 'running' AND lease_owner = ${m} AND lease_generation = ${} \
         AND lease_expires_at >= ${}",
        m + 1,
        m + 2
    )
}

fn bind_held<'a>(mut query: Q<'a>, lease: &'a Lease, now: &'a str) -> Q<'a> {
    query = match &lease.unit {
        Unit::Assessment(id) | Unit::Delivery(id) => query.bind(id),
        Unit::Line { study, index } => query.bind(study).bind(*index),
    };
    query.bind(&lease.owner).bind(lease.generation).bind(now)
}

/// The lease columns a unit leaving `running` clears.
const CLEAR: &str = "lease_owner = NULL, lease_expires_at = NULL";

/// `attempts - 1`, not below zero (a release does not count the claim).
const GIVE_BACK: &str = "attempts = CASE WHEN attempts > 0 THEN attempts - 1 ELSE 0 END";

impl<B: Backend> SqlStore<B> {
    async fn claim_assessment(
        &self,
        owner: &str,
        now: &str,
        until: &str,
    ) -> StoreResult<Option<Claim>> {
        let mut tx = self.db.begin().await?;
        let row: Option<(String, String, Option<String>, i64, i64)> = tx
            .optional(
                qf(format!(
                    "UPDATE assessments SET status = 'running', lease_owner = $1, \
                     lease_expires_at = $2, lease_generation = lease_generation + 1, \
                     attempts = attempts + 1, started_at = $3, updated_at = $3, progress = 0 \
                     WHERE status = 'queued' AND id = (SELECT id FROM assessments \
                     WHERE status = 'queued' ORDER BY created_at, id LIMIT 1{}) \
                     RETURNING id, request_json, bridge_spec_json, attempts, lease_generation",
                    B::skip_locked("assessments")
                ))
                .bind(owner)
                .bind(until)
                .bind(now),
            )
            .await?;
        let Some(row) = row else {
            tx.rollback().await?;
            return Ok(None);
        };
        record(
            &mut tx,
            now,
            ResourceKind::Assessment,
            &row.0,
            "assessment.running",
            assessment_data(&row.0, "running", serde_json::json!({ "attempt": row.3 })),
        )
        .await?;
        tx.commit().await?;
        Ok(Some(row).map(
            |(id, request_json, bridge_spec_json, attempts, generation)| Claim {
                lease: Lease {
                    unit: Unit::Assessment(id),
                    owner: owner.to_string(),
                    generation,
                },
                attempts,
                request_json,
                bridge_spec_json,
            },
        ))
    }

    async fn claim_line(&self, owner: &str, now: &str, until: &str) -> StoreResult<Option<Claim>> {
        let mut tx = self.db.begin().await?;
        let next: Option<(String, i64)> = tx
            .optional(qf(format!(
                "SELECT l.study_id, l.line_index FROM study_lines l \
                 JOIN studies s ON s.id = l.study_id \
                 WHERE l.status = 'queued' AND s.status IN ('queued', 'running') \
                 ORDER BY s.created_at, s.id, l.case_estimate DESC, l.line_index LIMIT 1{}",
                B::skip_locked("l")
            )))
            .await?;
        let Some((study, index)) = next else {
            tx.rollback().await?;
            return Ok(None);
        };
        let (attempts, generation): (i64, i64) = tx
            .one(
                q(
                    "UPDATE study_lines SET status = 'running', lease_owner = $1, \
                   lease_expires_at = $2, lease_generation = lease_generation + 1, \
                   attempts = attempts + 1, cases_solved = 0, cases_reused = 0 \
                   WHERE study_id = $3 AND line_index = $4 \
                   RETURNING attempts, lease_generation",
                )
                .bind(owner)
                .bind(until)
                .bind(&study)
                .bind(index),
            )
            .await?;
        // Only the study's first claim writes its row (concurrent claims of its other lines
        // do not queue behind one row lock).
        let started = tx
            .execute(
                q(
                    "UPDATE studies SET status = 'running', started_at = COALESCE(started_at, $1), \
               updated_at = $1 WHERE id = $2 AND status = 'queued'",
                )
                .bind(now)
                .bind(&study),
            )
            .await?;
        if started == 1 {
            record(
                &mut tx,
                now,
                ResourceKind::CapacityStudy,
                &study,
                "capacity_study.running",
                study_data(&study, "running", serde_json::json!({})),
            )
            .await?;
        }
        let (request_json, bridge_spec_json): (String, Option<String>) = tx
            .one(q("SELECT request_json, bridge_spec_json FROM studies WHERE id = $1").bind(&study))
            .await?;
        tx.commit().await?;
        Ok(Some(Claim {
            lease: Lease {
                unit: Unit::Line { study, index },
                owner: owner.to_string(),
                generation,
            },
            attempts,
            request_json,
            bridge_spec_json,
        }))
    }
    async fn claim_delivery(
        &self,
        owner: &str,
        now: &str,
        until: &str,
    ) -> StoreResult<Option<Claim>> {
        // Idle dispatchers poll: ask the read pool first, so polling writes nothing.
        let due: Option<(String,)> = self
            .db
            .r()
            .optional(
                q("SELECT id FROM webhook_deliveries WHERE status = 'queued' \
                   AND next_attempt_at <= $1 LIMIT 1")
                .bind(now),
            )
            .await?;
        if due.is_none() {
            return Ok(None);
        }
        let row: Option<(String, i64, i64)> = self
            .db
            .w()
            .optional(
                qf(format!(
                    "UPDATE webhook_deliveries SET status = 'running', lease_owner = $1, \
                     lease_expires_at = $2, lease_generation = lease_generation + 1, \
                     attempts = attempts + 1 \
                     WHERE status = 'queued' AND id = (SELECT id FROM webhook_deliveries \
                     WHERE status = 'queued' AND next_attempt_at <= $3 \
                     ORDER BY next_attempt_at, id LIMIT 1{}) \
                     RETURNING id, attempts, lease_generation",
                    B::skip_locked("webhook_deliveries")
                ))
                .bind(owner)
                .bind(until)
                .bind(now),
            )
            .await?;
        Ok(row.map(|(id, attempts, generation)| Claim {
            lease: Lease {
                unit: Unit::Delivery(id),
                owner: owner.to_string(),
                generation,
            },
            attempts,
            request_json: String::new(),
            bridge_spec_json: None,
        }))
    }

    /// A line's heartbeat moved its study's progress past the last step reported: the
    /// study's progress event (once per step, however many lines beat at once).
    async fn study_progress_event(tx: &mut B::Tx, study: &str, now: &str) -> StoreResult<()> {
        let (expected, progressed): (i64, i64) = tx
            .one(
                q("SELECT CAST(COALESCE(SUM(case_estimate), 0) AS BIGINT), \
                   CAST(COALESCE(SUM(CASE WHEN status = 'done' THEN case_estimate \
                   WHEN status = 'running' THEN (CASE WHEN cases_solved + cases_reused \
                   < case_estimate THEN cases_solved + cases_reused ELSE case_estimate END) \
                   ELSE 0 END), 0) AS BIGINT) FROM study_lines WHERE study_id = $1")
                .bind(study),
            )
            .await?;
        if expected <= 0 {
            return Ok(());
        }
        let fraction = progressed as f64 / expected as f64;
        let pct = progress_pct(fraction);
        let moved = tx
            .execute(
                q("UPDATE studies SET progress_event_pct = $1 WHERE id = $2 \
                   AND status = 'running' AND progress_event_pct < $1")
                .bind(pct)
                .bind(study),
            )
            .await?;
        if moved == 1 {
            record(
                tx,
                now,
                ResourceKind::CapacityStudy,
                study,
                "capacity_study.progress",
                study_data(
                    study,
                    "running",
                    serde_json::json!({
                        "progress": fraction,
                        "progress_pct": pct,
                        "cases_expected": expected,
                        "cases_progressed": progressed,
                    }),
                ),
            )
            .await?;
        }
        Ok(())
    }
}

/// An assessment's terminal event other than success (`failed` with its error, `cancelled`).
async fn assessment_ended(
    tx: &mut impl Exec,
    now: &str,
    id: &str,
    status: &str,
    error: Option<&str>,
) -> StoreResult<()> {
    let more = match error {
        Some(e) => serde_json::json!({ "error": e }),
        None => serde_json::json!({}),
    };
    let event_type = if status == "failed" {
        "assessment.failed"
    } else {
        "assessment.cancelled"
    };
    record(
        tx,
        now,
        ResourceKind::Assessment,
        id,
        event_type,
        assessment_data(id, status, more),
    )
    .await
}

#[async_trait]
impl<B: Backend> Queue for SqlStore<B> {
    async fn claim(
        &self,
        kinds: &[Kind],
        owner: &str,
        now: &str,
        until: &str,
    ) -> StoreResult<Option<Claim>> {
        for kind in kinds {
            let c = match kind {
                Kind::Assessment => self.claim_assessment(owner, now, until).await?,
                Kind::Line => self.claim_line(owner, now, until).await?,
                Kind::Delivery => self.claim_delivery(owner, now, until).await?,
            };
            if c.is_some() {
                return Ok(c);
            }
        }
        Ok(None)
    }

    async fn renew(
        &self,
        lease: &Lease,
        now: &str,
        until: &str,
        p: Progress,
    ) -> StoreResult<Renewal> {
        let mut tx = self.db.begin().await?;
        let cancel_requested: Option<(bool,)> = match &lease.unit {
            Unit::Assessment(id) => {
                let row: Option<(bool, f64, i64)> = tx
                    .optional(bind_held(
                        qf(format!(
                            "UPDATE assessments SET lease_expires_at = $1, \
                             progress = CASE WHEN progress > $2 THEN progress ELSE $2 END, \
                             updated_at = $3 WHERE {} \
                             RETURNING cancel_requested, progress, progress_event_pct",
                            held(&lease.unit, 4)
                        ))
                        .bind(until)
                        .bind(p.fraction)
                        .bind(now),
                        lease,
                        now,
                    ))
                    .await?;
                if let Some((_, progress, reported)) = row {
                    let pct = progress_pct(progress);
                    if pct > reported {
                        tx.execute(
                            q("UPDATE assessments SET progress_event_pct = $1 WHERE id = $2")
                                .bind(pct)
                                .bind(id),
                        )
                        .await?;
                        record(
                            &mut tx,
                            now,
                            ResourceKind::Assessment,
                            id,
                            "assessment.progress",
                            assessment_data(
                                id,
                                "running",
                                serde_json::json!({ "progress": progress, "progress_pct": pct }),
                            ),
                        )
                        .await?;
                    }
                }
                row.map(|r| (r.0,))
            }
            Unit::Line { study, .. } => {
                let row: Option<(bool,)> = tx
                    .optional(bind_held(
                        qf(format!(
                            "UPDATE study_lines SET lease_expires_at = $1, cases_solved = $2, \
                             cases_reused = $3 WHERE {} RETURNING \
                             (SELECT status <> 'running' FROM studies s \
                              WHERE s.id = study_lines.study_id)",
                            held(&lease.unit, 4)
                        ))
                        .bind(until)
                        .bind(p.solved)
                        .bind(p.reused),
                        lease,
                        now,
                    ))
                    .await?;
                if matches!(row, Some((false,))) {
                    Self::study_progress_event(&mut tx, study, now).await?;
                }
                row
            }
            Unit::Delivery(_) => {
                tx.optional(bind_held(
                    qf(format!(
                        "UPDATE webhook_deliveries SET lease_expires_at = $1 WHERE {} \
                         RETURNING FALSE",
                        held(&lease.unit, 2)
                    ))
                    .bind(until),
                    lease,
                    now,
                ))
                .await?
            }
        };
        tx.commit().await?;
        Ok(match cancel_requested {
            Some((cancel_requested,)) => Renewal::Held { cancel_requested },
            None => Renewal::Lost,
        })
    }

    async fn release(&self, lease: &Lease, now: &str) -> StoreResult<bool> {
        let release = |set: &str, n: usize| {
            format!(
                "UPDATE {} SET status = 'queued', {CLEAR}, {GIVE_BACK}, {set} WHERE {}",
                table(&lease.unit),
                held(&lease.unit, n)
            )
        };
        let query = match lease.unit {
            Unit::Assessment(_) => qf(release(
                "progress = 0, started_at = NULL, updated_at = $1",
                2,
            ))
            .bind(now),
            Unit::Line { .. } => qf(release("cases_solved = 0, cases_reused = 0", 1)),
            Unit::Delivery(_) => qf(release("next_attempt_at = $1", 2)).bind(now),
        };
        let mut tx = self.db.begin().await?;
        let n = tx.execute(bind_held(query, lease, now)).await?;
        if n == 1 {
            if let Unit::Assessment(id) = &lease.unit {
                requeued(&mut tx, now, id, "released").await?;
            }
            B::notify_work(&mut tx).await?;
        }
        tx.commit().await?;
        Ok(n == 1)
    }

    async fn fail(&self, lease: &Lease, now: &str, error: &str) -> StoreResult<bool> {
        match &lease.unit {
            Unit::Assessment(id) => {
                let mut tx = self.db.begin().await?;
                let n = tx
                    .execute(bind_held(
                        qf(format!(
                            "UPDATE assessments SET status = 'failed', error = $1, {CLEAR}, \
                             finished_at = $2, updated_at = $2 WHERE {}",
                            held(&lease.unit, 3)
                        ))
                        .bind(error)
                        .bind(now),
                        lease,
                        now,
                    ))
                    .await?;
                if n == 1 {
                    assessment_ended(&mut tx, now, id, "failed", Some(error)).await?;
                }
                tx.commit().await?;
                Ok(n == 1)
            }
            Unit::Line { study, .. } => {
                let mut tx = self.db.begin().await?;
                let n = tx
                    .execute(bind_held(
                        qf(format!(
                            "UPDATE study_lines SET status = 'queued', {CLEAR} WHERE {}",
                            held(&lease.unit, 1)
                        )),
                        lease,
                        now,
                    ))
                    .await?;
                if n == 1 {
                    fail_study(&mut tx, study, now, error).await?;
                }
                tx.commit().await?;
                Ok(n == 1)
            }
            // A delivery that cannot be attempted at all: its dead letter.
            Unit::Delivery(_) => Ok(self
                .db
                .w()
                .execute(bind_held(
                    qf(format!(
                        "UPDATE webhook_deliveries SET status = 'failed', {CLEAR}, \
                         finished_at = $1 WHERE {}",
                        held(&lease.unit, 2)
                    ))
                    .bind(now),
                    lease,
                    now,
                ))
                .await?
                == 1),
        }
    }

    async fn cancelled(&self, lease: &Lease, now: &str) -> StoreResult<bool> {
        let query = match &lease.unit {
            Unit::Assessment(_) => qf(format!(
                "UPDATE assessments SET status = 'cancelled', {CLEAR}, finished_at = $1, \
                 updated_at = $1 WHERE {}",
                held(&lease.unit, 2)
            ))
            .bind(now),
            // The line's study is cancelled already: the line only leaves its lease.
            Unit::Line { .. } => qf(format!(
                "UPDATE study_lines SET status = 'queued', {CLEAR} WHERE {}",
                held(&lease.unit, 1)
            )),
            Unit::Delivery(_) => {
                return Err(StoreError::Corrupt(format!(
                    "{} cannot be cancelled",
                    lease.unit
                )));
            }
        };
        let mut tx = self.db.begin().await?;
        let n = tx.execute(bind_held(query, lease, now)).await?;
        if n == 1
            && let Unit::Assessment(id) = &lease.unit
        {
            assessment_ended(&mut tx, now, id, "cancelled", None).await?;
        }
        tx.commit().await?;
        Ok(n == 1)
    }

    async fn complete(&self, lease: &Lease, now: &str, c: &Completion) -> StoreResult<Completed> {
        let Unit::Assessment(id) = &lease.unit else {
            return Err(StoreError::Corrupt(format!(
                "{} has no assessment completion",
                lease.unit
            )));
        };
        let mut tx = self.db.begin().await?;
        let row: Option<(bool, String, String, Option<String>)> = tx
            .optional(bind_held(
                qf(format!(
                    "SELECT cancel_requested, bridge_key, vehicle_id, created_by FROM assessments \
                     WHERE {}{}",
                    held(&lease.unit, 1),
                    B::FOR_UPDATE
                )),
                lease,
                now,
            ))
            .await?;
        let Some((cancel_requested, bridge_key, vehicle_id, owner_key)) = row else {
            tx.rollback().await?;
            return Ok(Completed::LeaseLost);
        };
        if cancel_requested {
            tx.execute(
                qf(format!(
                    "UPDATE assessments SET status = 'cancelled', {CLEAR}, finished_at = $1, \
                     updated_at = $1 WHERE id = $2"
                ))
                .bind(now)
                .bind(id),
            )
            .await?;
            assessment_ended(&mut tx, now, id, "cancelled", None).await?;
            tx.commit().await?;
            return Ok(Completed::Cancelled);
        }
        tx.execute(
            qf(format!(
                "UPDATE assessments SET status = 'succeeded', progress = 1, verdict = $1, \
                 summary_json = $2, {CLEAR}, error = NULL, finished_at = $3, updated_at = $3 \
                 WHERE id = $4"
            ))
            .bind(&c.verdict)
            .bind(&c.summary_json)
            .bind(now)
            .bind(id),
        )
        .await?;
        for r in &c.results {
            tx.execute(
                q(
                    "INSERT INTO results (assessment_id, case_index, case_label, governing, \
                   bridge_key, vehicle_id, speed_kmh, spacing_m, eccentricity_m, convoy_count, \
                   current_ms, verdict, freeboard_utilisation, freeboard_limit, max_deflection_m, \
                   daf_deflection, daf_moment, max_moment_knm, outcome_json, created_at) \
                   VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10, $11, $12, $13, $14, $15, \
                   $16, $17, $18, $19, $20)",
                )
                .bind(id)
                .bind(r.case_index)
                .bind(&r.case_label)
                .bind(r.governing)
                .bind(&bridge_key)
                .bind(&vehicle_id)
                .bind(r.speed_kmh)
                .bind(r.spacing_m)
                .bind(r.eccentricity_m)
                .bind(r.convoy_count)
                .bind(r.current_ms)
                .bind(&r.verdict)
                .bind(r.freeboard_utilisation)
                .bind(r.freeboard_limit)
                .bind(r.max_deflection_m)
                .bind(r.daf_deflection)
                .bind(r.daf_moment)
                .bind(r.max_moment_knm)
                .bind(&r.outcome_json)
                .bind(now),
            )
            .await?;
        }
        if let Some(p) = &c.permit {
            insert_permit(&mut tx, p, id).await?;
            // Issued on behalf of the key that submitted the assessment.
            audit(
                &mut tx,
                now,
                owner_key.as_deref().unwrap_or("anonymous"),
                AuditAction::PermitIssue,
                AuditTarget::Permit,
                &p.id,
                Some(&format!(
                    "for assessment {id}, valid until {}",
                    p.valid_until
                )),
            )
            .await?;
            record(
                &mut tx,
                now,
                ResourceKind::Permit,
                &p.id,
                "permit.issued",
                permit_issued(p, id),
            )
            .await?;
        }
        let mut more = summary_fields(&c.summary_json, &c.verdict);
        more["permit_id"] = c.permit.as_ref().map(|p| p.id.clone()).into();
        more["links"] = serde_json::json!({
            "self": super::events::assessment_link(id),
            "result": format!("{}/result", super::events::assessment_link(id)),
            "permit": c.permit.as_ref().map(|p| super::events::permit_link(&p.id)),
        });
        record(
            &mut tx,
            now,
            ResourceKind::Assessment,
            id,
            "assessment.succeeded",
            assessment_data(id, "succeeded", more),
        )
        .await?;
        tx.commit().await?;
        Ok(Completed::Succeeded)
    }

    async fn finish_line(
        &self,
        lease: &Lease,
        now: &str,
        result_json: &str,
        solved: i64,
        reused: i64,
    ) -> StoreResult<LineFinished> {
        let Unit::Line { study, .. } = &lease.unit else {
            return Err(StoreError::Corrupt(format!("{} is not a line", lease.unit)));
        };
        let mut tx = self.db.begin().await?;
        let n = tx
            .execute(bind_held(
                qf(format!(
                    "UPDATE study_lines SET status = 'done', {CLEAR}, result_json = $1, \
                     cases_solved = $2, cases_reused = $3, finished_at = $4 WHERE {} \
                     AND (SELECT s.status FROM studies s WHERE s.id = study_lines.study_id) \
                     = 'running'",
                    held(&lease.unit, 5)
                ))
                .bind(result_json)
                .bind(solved)
                .bind(reused)
                .bind(now),
                lease,
                now,
            ))
            .await?;
        if n != 1 {
            tx.rollback().await?;
            return Ok(LineFinished::Lost);
        }
        let (done, count): (i64, i64) = tx
            .one(
                q("UPDATE studies SET lines_done = lines_done + 1, \
                   cases_solved = cases_solved + $1, cases_reused = cases_reused + $2, \
                   updated_at = $3 WHERE id = $4 RETURNING lines_done, line_count")
                .bind(solved)
                .bind(reused)
                .bind(now)
                .bind(study),
            )
            .await?;
        tx.commit().await?;
        Ok(LineFinished::Done {
            remaining: count - done,
        })
    }

    async fn finish_delivery(
        &self,
        lease: &Lease,
        a: &Attempt,
        next: &DeliveryNext,
    ) -> StoreResult<bool> {
        let Unit::Delivery(id) = &lease.unit else {
            return Err(StoreError::Corrupt(format!(
                "{} is not a delivery",
                lease.unit
            )));
        };
        let (status, next_at, finished) = match next {
            DeliveryNext::Succeeded => ("succeeded", a.at.as_str(), Some(a.at.as_str())),
            DeliveryNext::RetryAt(t) => ("queued", t.as_str(), None),
            DeliveryNext::Dead => ("failed", a.at.as_str(), Some(a.at.as_str())),
        };
        let mut tx = self.db.begin().await?;
        let attempt: Option<(i64,)> = tx
            .optional(bind_held(
                qf(format!(
                    "UPDATE webhook_deliveries SET status = $1, {CLEAR}, next_attempt_at = $2, \
                     finished_at = $3 WHERE {} RETURNING attempts",
                    held(&lease.unit, 4)
                ))
                .bind(status)
                .bind(next_at)
                .bind(finished),
                lease,
                &a.at,
            ))
            .await?;
        let Some((attempt,)) = attempt else {
            tx.rollback().await?;
            return Ok(false);
        };
        tx.execute(
            q(
                "INSERT INTO webhook_attempts (delivery_id, attempt, at, duration_ms, http_status, \
               error) VALUES ($1, $2, $3, $4, $5, $6)",
            )
            .bind(id)
            .bind(attempt)
            .bind(&a.at)
            .bind(a.duration_ms)
            .bind(a.http_status)
            .bind(&a.error),
        )
        .await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn expire(&self, now: &str) -> StoreResult<Expired> {
        let mut tx = self.db.begin().await?;
        if !B::try_lock_upkeep(&mut tx).await? {
            // Another node's upkeep is expiring leases right now.
            tx.rollback().await?;
            return Ok(Expired::default());
        }
        let expired = "status = 'running' AND lease_expires_at < $1";
        let cancelled: Vec<(String,)> = tx
            .all(
                qf(format!(
                    "UPDATE assessments SET status = 'cancelled', {CLEAR}, finished_at = $1, \
                     updated_at = $1 WHERE {expired} AND cancel_requested RETURNING id"
                ))
                .bind(now),
            )
            .await?;
        for (id,) in &cancelled {
            assessment_ended(&mut tx, now, id, "cancelled", None).await?;
        }
        let mut out = Expired {
            cancelled: cancelled.len() as u64,
            ..Expired::default()
        };
        // Failed before the rest is requeued, so no unit is requeued past its last attempt.
        let failed: Vec<(String, Option<String>)> = tx
            .all(
                qf(format!(
                    "UPDATE assessments SET status = 'failed', {CLEAR}, \
                     error = 'the worker running this job stopped responding on each of its ' \
                     || attempts || ' attempts', finished_at = $1, updated_at = $1 \
                     WHERE {expired} AND attempts >= max_attempts RETURNING id, error"
                ))
                .bind(now),
            )
            .await?;
        for (id, error) in &failed {
            assessment_ended(&mut tx, now, id, "failed", error.as_deref()).await?;
        }
        out.failed = failed.len() as u64;
        let failed: Vec<(String, Option<String>)> = tx
            .all(
                qf(format!(
                    "UPDATE studies SET status = 'failed', finished_at = $1, updated_at = $1, \
                     error = 'the worker running one of its lines stopped responding on each \
                     of its attempts' WHERE status = 'running' AND id IN \
                     (SELECT study_id FROM study_lines WHERE {expired} \
                     AND attempts >= max_attempts) RETURNING id, error"
                ))
                .bind(now),
            )
            .await?;
        for (id, error) in &failed {
            study_failed(&mut tx, now, id, error.as_deref().unwrap_or_default()).await?;
        }
        out.failed += failed.len() as u64;
        let requeued_ids: Vec<(String,)> = tx
            .all(
                qf(format!(
                    "UPDATE assessments SET status = 'queued', {CLEAR}, progress = 0, \
                     updated_at = $1 WHERE {expired} RETURNING id"
                ))
                .bind(now),
            )
            .await?;
        for (id,) in &requeued_ids {
            requeued(&mut tx, now, id, "lease_expired").await?;
        }
        out.requeued = requeued_ids.len() as u64;
        out.requeued += tx
            .execute(
                qf(format!(
                    "UPDATE study_lines SET status = 'queued', {CLEAR} WHERE {expired}"
                ))
                .bind(now),
            )
            .await?;
        // A delivery whose attempt's lease expired (its dispatcher stopped) is due at once: it
        // may have reached the receiver, so it may arrive twice (at least once, same id).
        out.requeued += tx
            .execute(
                qf(format!(
                    "UPDATE webhook_deliveries SET status = 'queued', {CLEAR}, \
                     next_attempt_at = $1 WHERE {expired}"
                ))
                .bind(now),
            )
            .await?;
        if out.requeued > 0 {
            B::notify_work(&mut tx).await?;
        }
        tx.commit().await?;
        Ok(out)
    }
}

/// The event of a running assessment put back in the queue (`reason`: `released` by a
/// stopping node, or its `lease_expired`), inside the caller's transaction.
async fn requeued(tx: &mut impl Exec, now: &str, id: &str, reason: &str) -> StoreResult<()> {
    record(
        tx,
        now,
        ResourceKind::Assessment,
        id,
        "assessment.queued",
        assessment_data(
            id,
            "queued",
            serde_json::json!({ "requeued": true, "reason": reason }),
        ),
    )
    .await
}

/// A queued or running study → failed with `error`, inside the caller's transaction.
pub(super) async fn fail_study(
    tx: &mut impl Exec,
    id: &str,
    now: &str,
    error: &str,
) -> StoreResult<bool> {
    let n = tx
        .execute(
            q(
                "UPDATE studies SET status = 'failed', error = $1, finished_at = $2, \
               updated_at = $2 WHERE id = $3 AND status IN ('queued', 'running')",
            )
            .bind(error)
            .bind(now)
            .bind(id),
        )
        .await?;
    if n == 1 {
        study_failed(tx, now, id, error).await?;
    }
    Ok(n == 1)
}

/// A study's `capacity_study.failed` event.
async fn study_failed(tx: &mut impl Exec, now: &str, id: &str, error: &str) -> StoreResult<()> {
    record(
        tx,
        now,
        ResourceKind::CapacityStudy,
        id,
        "capacity_study.failed",
        study_data(id, "failed", serde_json::json!({ "error": error })),
    )
    .await
}
