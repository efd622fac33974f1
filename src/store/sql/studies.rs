//! [`StudyStore`]: the outcome cache, the summary memo, studies and their completion. The
//! lines' lease protocol is `queue.rs`'s.

use super::events::{permit_issued, record, study_data};
use super::*;

/// The study's columns; its crossing counts are live: the finished lines' totals plus what each
/// running line's heartbeat last reported ([`Queue::renew`]).
const STUDY_COLUMNS: &str = "id, status, request_json, bridge_spec_json, bridge_key, line_count, \
    lines_done, cancel_requested, error, result_json, \
    cases_solved + (SELECT CAST(COALESCE(SUM(l.cases_solved), 0) AS BIGINT) FROM study_lines l \
        WHERE l.study_id = studies.id AND l.status = 'running') AS cases_solved, \
    cases_reused + (SELECT CAST(COALESCE(SUM(l.cases_reused), 0) AS BIGINT) FROM study_lines l \
        WHERE l.study_id = studies.id AND l.status = 'running') AS cases_reused, \
    (SELECT CAST(COALESCE(SUM(l.case_estimate), 0) AS BIGINT) FROM study_lines l \
        WHERE l.study_id = studies.id) AS cases_expected, \
    (SELECT CAST(COALESCE(SUM(CASE WHEN l.status = 'done' THEN l.case_estimate \
        WHEN l.status = 'running' THEN (CASE WHEN l.cases_solved + l.cases_reused < l.case_estimate \
            THEN l.cases_solved + l.cases_reused ELSE l.case_estimate END) \
        ELSE 0 END), 0) AS BIGINT) FROM study_lines l WHERE l.study_id = studies.id) \
        AS cases_progressed, \
    created_at, started_at, finished_at, updated_at, created_by";

fn study_select<'a>(tail: &str) -> Q<'a> {
    qf(format!("SELECT {STUDY_COLUMNS} FROM studies {tail}"))
}

/// Bridges whose latest study one statement reads (one argument each).
const LATEST_PER_SELECT: usize = 100;

/// Lines inserted per statement at submission (4 arguments each).
const LINES_PER_INSERT: usize = 100;

#[async_trait]
impl<B: Backend> StudyStore for SqlStore<B> {
    async fn get_outcome(
        &self,
        key: &str,
        with_detail: bool,
    ) -> StoreResult<Option<(String, Option<String>)>> {
        // A row's detail — most of its size — is not read without it.
        let query = if with_detail {
            q("SELECT outcome_json, detail_json FROM outcome_cache WHERE key = $1")
        } else {
            q("SELECT outcome_json, CAST(NULL AS TEXT) FROM outcome_cache WHERE key = $1")
        };
        self.db.r().optional(query.bind(key)).await
    }

    async fn put_outcome(
        &self,
        key: &str,
        outcome_json: &str,
        detail_json: Option<&str>,
        now: &str,
    ) -> StoreResult<()> {
        self.db
            .w()
            .execute(
                q(
                    "INSERT INTO outcome_cache (key, outcome_json, detail_json, created_at) \
                   VALUES ($1, $2, $3, $4) \
                   ON CONFLICT (key) DO UPDATE SET detail_json = excluded.detail_json \
                   WHERE outcome_cache.detail_json IS NULL AND excluded.detail_json IS NOT NULL",
                )
                .bind(key)
                .bind(outcome_json)
                .bind(detail_json)
                .bind(now),
            )
            .await?;
        Ok(())
    }

    async fn get_summary_memo(&self, key: &str) -> StoreResult<Option<String>> {
        Ok(self
            .db
            .r()
            .optional::<(String,)>(
                q("SELECT summary_json FROM summary_memo WHERE key = $1").bind(key),
            )
            .await?
            .map(|r| r.0))
    }

    async fn put_summary_memo(&self, key: &str, summary_json: &str, now: &str) -> StoreResult<()> {
        self.db
            .w()
            .execute(
                q(
                    "INSERT INTO summary_memo (key, summary_json, created_at) VALUES ($1, $2, $3) \
                   ON CONFLICT (key) DO NOTHING",
                )
                .bind(key)
                .bind(summary_json)
                .bind(now),
            )
            .await?;
        Ok(())
    }

    async fn purge_outcomes(&self, before: &str) -> StoreResult<u64> {
        let mut n = 0;
        for sql in [
            "DELETE FROM outcome_cache WHERE created_at < $1",
            "DELETE FROM summary_memo WHERE created_at < $1",
        ] {
            n += self.db.w().execute(q(sql).bind(before)).await?;
        }
        Ok(n)
    }

    async fn create_study(
        &self,
        s: &NewStudy,
        idempotent: Option<&IdempotentResponse>,
        admission: &Admission,
    ) -> StoreResult<()> {
        let adding = s
            .line_case_estimates
            .iter()
            .map(|&e| i64::try_from(e).unwrap_or(i64::MAX))
            .fold(0i64, i64::saturating_add);
        let mut tx = self.db.begin().await?;
        admit::<B>(&mut tx, admission, s.created_by.as_deref(), adding).await?;
        tx.execute(
            q(
                "INSERT INTO studies (id, status, request_json, bridge_spec_json, bridge_key, \
               line_count, created_at, updated_at, created_by) \
               VALUES ($1, 'queued', $2, $3, $4, $5, $6, $6, $7)",
            )
            .bind(&s.id)
            .bind(&s.request_json)
            .bind(&s.bridge_spec_json)
            .bind(&s.bridge_key)
            .bind(s.line_count)
            .bind(&s.created_at)
            .bind(&s.created_by),
        )
        .await?;
        // One row per line 0 .. line_count (bounded by the study limit), each with its
        // expected crossings (0 where none was given), a hundred rows a statement.
        let estimate = |i: i64| {
            usize::try_from(i)
                .ok()
                .and_then(|i| s.line_case_estimates.get(i))
                .map_or(0, |&e| i64::try_from(e).unwrap_or(i64::MAX))
        };
        let lines: Vec<i64> = (0..s.line_count).collect();
        for chunk in lines.chunks(LINES_PER_INSERT) {
            let values: Vec<String> = (0..chunk.len())
                .map(|k| format!("($1, ${}, 'queued', ${})", 2 * k + 2, 2 * k + 3))
                .collect();
            let mut query = qf(format!(
                "INSERT INTO study_lines (study_id, line_index, status, case_estimate) VALUES {}",
                values.join(", ")
            ))
            .bind(&s.id);
            for &i in chunk {
                query = query.bind(i).bind(estimate(i));
            }
            tx.execute(query).await?;
        }
        audit(
            &mut tx,
            &s.created_at,
            s.created_by.as_deref().unwrap_or("anonymous"),
            AuditAction::StudySubmit,
            AuditTarget::Study,
            &s.id,
            Some(&format!(
                "bridge {} ({} line(s))",
                s.bridge_key, s.line_count
            )),
        )
        .await?;
        if let Some(i) = idempotent
            && !settle_idempotency(&mut tx, &s.id, i).await?
        {
            tx.rollback().await?;
            return Err(no_longer_reserved(i));
        }
        record(
            &mut tx,
            &s.created_at,
            ResourceKind::CapacityStudy,
            &s.id,
            "capacity_study.queued",
            study_data(
                &s.id,
                "queued",
                serde_json::json!({ "line_count": s.line_count }),
            ),
        )
        .await?;
        B::notify_work(&mut tx).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn get_study(&self, id: &str) -> StoreResult<Option<StudyRecord>> {
        self.db
            .r()
            .optional(study_select("WHERE id = $1").bind(id))
            .await
    }

    async fn list_studies(&self, f: &StudyFilter) -> StoreResult<Vec<StudyRecord>> {
        let (t, id) = cursor_parts(&f.after);
        self.db
            .r()
            .all(
                study_select(
                    "WHERE ($1 IS NULL OR status = $1) AND ($2 IS NULL OR bridge_key = $2) \
                     AND ($3 IS NULL OR created_at > $3 OR (created_at = $3 AND id > $4)) \
                     ORDER BY created_at, id LIMIT $5",
                )
                .bind(&f.status)
                .bind(&f.bridge)
                .bind(t)
                .bind(id)
                .bind(f.limit),
            )
            .await
    }

    async fn latest_study_for_bridge(&self, bridge_key: &str) -> StoreResult<Option<StudyRecord>> {
        self.db
            .r()
            .optional(
                study_select(
                    "WHERE bridge_key = $1 AND status = 'succeeded' \
                     ORDER BY finished_at DESC, id DESC LIMIT 1",
                )
                .bind(bridge_key),
            )
            .await
    }

    async fn latest_studies_for_bridges(
        &self,
        bridge_keys: &[String],
    ) -> StoreResult<Vec<StudyRecord>> {
        let mut out = Vec::with_capacity(bridge_keys.len());
        // A statement's bound arguments stay few whatever the caller passes.
        for keys in bridge_keys.chunks(LATEST_PER_SELECT) {
            let list = (1..=keys.len())
                .map(|n| format!("${n}"))
                .collect::<Vec<_>>()
                .join(", ");
            let mut query = study_select(&format!(
                "WHERE id IN (SELECT id FROM (SELECT id, ROW_NUMBER() OVER (PARTITION BY \
                 bridge_key ORDER BY finished_at DESC, id DESC) AS rn FROM studies \
                 WHERE status = 'succeeded' AND bridge_key IN ({list})) latest WHERE rn = 1)"
            ));
            for k in keys {
                query = query.bind(k.as_str());
            }
            out.extend(self.db.r().all::<StudyRecord>(query).await?);
        }
        Ok(out)
    }

    async fn cancel_study(&self, id: &str, now: &str, actor: &str) -> StoreResult<StudyCancel> {
        let mut tx = self.db.begin().await?;
        let status: Option<(String,)> = tx
            .optional(
                qf(format!(
                    "SELECT status FROM studies WHERE id = $1{}",
                    B::FOR_UPDATE
                ))
                .bind(id),
            )
            .await?;
        let Some(status) = status.as_ref().and_then(|s| Status::parse(&s.0)) else {
            tx.rollback().await?;
            return Ok(StudyCancel::NotFound);
        };
        if !status.is_terminal() {
            tx.execute(
                q(
                    "UPDATE studies SET status = 'cancelled', cancel_requested = TRUE, \
                   finished_at = $1, updated_at = $1 WHERE id = $2",
                )
                .bind(now)
                .bind(id),
            )
            .await?;
            audit(
                &mut tx,
                now,
                actor,
                AuditAction::StudyCancel,
                AuditTarget::Study,
                id,
                None,
            )
            .await?;
            record(
                &mut tx,
                now,
                ResourceKind::CapacityStudy,
                id,
                "capacity_study.cancelled",
                study_data(id, "cancelled", serde_json::json!({})),
            )
            .await?;
        }
        let r: StudyRecord = tx.one(study_select("WHERE id = $1").bind(id)).await?;
        tx.commit().await?;
        Ok(if status.is_terminal() {
            StudyCancel::Finished(r)
        } else {
            StudyCancel::Cancelled(r)
        })
    }

    async fn study_awaiting_completion(&self) -> StoreResult<Option<String>> {
        Ok(self
            .db
            .r()
            .optional::<(String,)>(q(
                "SELECT id FROM studies WHERE status = 'running' AND lines_done >= line_count \
                 ORDER BY created_at LIMIT 1",
            ))
            .await?
            .map(|r| r.0))
    }

    async fn line_results(&self, study_id: &str) -> StoreResult<Vec<(i64, String)>> {
        self.db
            .r()
            .all(
                q("SELECT line_index, result_json FROM study_lines \
                   WHERE study_id = $1 AND status = 'done' AND result_json IS NOT NULL \
                   ORDER BY line_index")
                .bind(study_id),
            )
            .await
    }

    async fn complete_study(
        &self,
        id: &str,
        now: &str,
        result_json: &str,
        permits: &[StudyPermitRow],
    ) -> StoreResult<bool> {
        let mut tx = self.db.begin().await?;
        // The row lock this takes (PostgreSQL) makes a second completer wait, then find the
        // study no longer running: one result, one set of permits.
        let owner: Option<(Option<String>, String)> = tx
            .optional(
                q(
                    "UPDATE studies SET status = 'succeeded', result_json = $1, error = NULL, \
                   finished_at = $2, updated_at = $2 WHERE id = $3 AND status = 'running' \
                   RETURNING created_by, bridge_key",
                )
                .bind(result_json)
                .bind(now)
                .bind(id),
            )
            .await?;
        let Some((owner, bridge_key)) = owner else {
            tx.rollback().await?;
            return Ok(false);
        };
        let actor = owner.as_deref().unwrap_or("anonymous");
        for row in permits {
            let (a, p) = (&row.assessment, &row.permit);
            insert_assessment(&mut tx, a, "succeeded", Some(&row.summary_json)).await?;
            insert_permit(&mut tx, p, &a.id).await?;
            audit(
                &mut tx,
                now,
                actor,
                AuditAction::PermitIssue,
                AuditTarget::Permit,
                &p.id,
                Some(&format!(
                    "for study {id} (assessment {}), valid until {}",
                    a.id, p.valid_until
                )),
            )
            .await?;
            record(
                &mut tx,
                now,
                ResourceKind::Permit,
                &p.id,
                "permit.issued",
                permit_issued(p, &a.id),
            )
            .await?;
        }
        record(
            &mut tx,
            now,
            ResourceKind::CapacityStudy,
            id,
            "capacity_study.succeeded",
            study_data(
                id,
                "succeeded",
                serde_json::json!({
                    "bridge_key": bridge_key,
                    "permit_count": permits.len(),
                    "links": {
                        "self": super::events::study_link(id),
                        "card": format!("/v1/bridges/{bridge_key}/card"),
                    },
                }),
            ),
        )
        .await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn fail_study(&self, id: &str, now: &str, error: &str) -> StoreResult<bool> {
        let mut tx = self.db.begin().await?;
        let done = super::queue::fail_study(&mut tx, id, now, error).await?;
        tx.commit().await?;
        Ok(done)
    }
}
