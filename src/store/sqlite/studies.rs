//! [`StudyStore`] on SQLite: the same single writer, `BEGIN IMMEDIATE` for read-then-write.

use super::*;

/// The study's columns; its crossing counts are live: the finished lines' totals plus what each
/// running line's heartbeat last reported ([`StudyStore::renew_line`]).
const STUDY_COLUMNS: &str = "id, status, request_json, bridge_spec_json, bridge_key, line_count, \
    lines_done, cancel_requested, error, result_json, \
    cases_solved + (SELECT COALESCE(SUM(l.cases_solved), 0) FROM study_lines l \
        WHERE l.study_id = studies.id AND l.status = 'running') AS cases_solved, \
    cases_reused + (SELECT COALESCE(SUM(l.cases_reused), 0) FROM study_lines l \
        WHERE l.study_id = studies.id AND l.status = 'running') AS cases_reused, \
    (SELECT COALESCE(SUM(l.case_estimate), 0) FROM study_lines l \
        WHERE l.study_id = studies.id) AS cases_expected, \
    (SELECT COALESCE(SUM(CASE WHEN l.status = 'done' THEN l.case_estimate \
        WHEN l.status = 'running' THEN MIN(l.cases_solved + l.cases_reused, l.case_estimate) \
        ELSE 0 END), 0) FROM study_lines l WHERE l.study_id = studies.id) AS cases_progressed, \
    created_at, started_at, finished_at, updated_at, created_by";

fn study_select(tail: &'static str) -> sqlx::AssertSqlSafe<String> {
    sqlx::AssertSqlSafe(format!("SELECT {STUDY_COLUMNS} FROM studies {tail}"))
}

#[async_trait]
impl StudyStore for SqliteStore {
    async fn get_outcome(
        &self,
        key: &str,
        with_detail: bool,
    ) -> StoreResult<Option<(String, Option<String>)>> {
        // SQLite decodes a row's columns in order and stops at the last one asked for: the
        // detail, the row's last column and most of its size, is not read without it.
        let q = if with_detail {
            "SELECT outcome_json, detail_json FROM outcome_cache WHERE key = ?"
        } else {
            "SELECT outcome_json, NULL FROM outcome_cache WHERE key = ?"
        };
        Ok(sqlx::query_as(q)
            .bind(key)
            .fetch_optional(&self.readers)
            .await?)
    }

    async fn put_outcome(
        &self,
        key: &str,
        outcome_json: &str,
        detail_json: Option<&str>,
        now: &str,
    ) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO outcome_cache (key, outcome_json, detail_json, created_at) \
             VALUES (?, ?, ?, ?) \
             ON CONFLICT (key) DO UPDATE SET detail_json = excluded.detail_json \
             WHERE outcome_cache.detail_json IS NULL AND excluded.detail_json IS NOT NULL",
        )
        .bind(key)
        .bind(outcome_json)
        .bind(detail_json)
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    async fn get_summary_memo(&self, key: &str) -> StoreResult<Option<String>> {
        Ok(
            sqlx::query_scalar("SELECT summary_json FROM summary_memo WHERE key = ?")
                .bind(key)
                .fetch_optional(&self.readers)
                .await?,
        )
    }

    async fn put_summary_memo(&self, key: &str, summary_json: &str, now: &str) -> StoreResult<()> {
        sqlx::query(
            "INSERT INTO summary_memo (key, summary_json, created_at) VALUES (?, ?, ?) \
             ON CONFLICT (key) DO NOTHING",
        )
        .bind(key)
        .bind(summary_json)
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    async fn purge_outcomes(&self, before: &str) -> StoreResult<u64> {
        let mut n = 0;
        for q in [
            "DELETE FROM outcome_cache WHERE created_at < ?",
            "DELETE FROM summary_memo WHERE created_at < ?",
        ] {
            n += sqlx::query(q)
                .bind(before)
                .execute(&self.writer)
                .await?
                .rows_affected();
        }
        Ok(n)
    }

    async fn create_study(
        &self,
        s: &NewStudy,
        idempotent: Option<&IdempotentResponse>,
    ) -> StoreResult<()> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        sqlx::query(
            "INSERT INTO studies (id, status, request_json, bridge_spec_json, bridge_key, \
             line_count, created_at, updated_at, created_by) \
             VALUES (?1, 'queued', ?2, ?3, ?4, ?5, ?6, ?6, ?7)",
        )
        .bind(&s.id)
        .bind(&s.request_json)
        .bind(&s.bridge_spec_json)
        .bind(&s.bridge_key)
        .bind(s.line_count)
        .bind(&s.created_at)
        .bind(&s.created_by)
        .execute(&mut *tx)
        .await?;
        // One row per line: 0 .. line_count (a recursive counter, bounded by the study limit),
        // each with its expected crossings (0 where none was given).
        let estimates = serde_json::to_string(&s.line_case_estimates).expect("integers serialise");
        sqlx::query(
            "WITH RECURSIVE n(i) AS (SELECT 0 UNION ALL SELECT i + 1 FROM n WHERE i + 1 < ?2) \
             INSERT INTO study_lines (study_id, line_index, status, case_estimate) \
             SELECT ?1, i, 'queued', COALESCE(json_extract(?3, '$[' || i || ']'), 0) FROM n",
        )
        .bind(&s.id)
        .bind(s.line_count)
        .bind(estimates)
        .execute(&mut *tx)
        .await?;
        audit(
            &mut tx,
            &s.created_at,
            s.created_by.as_deref().unwrap_or("anonymous"),
            "study.submit",
            "study",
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
        tx.commit().await?;
        Ok(())
    }

    async fn get_study(&self, id: &str) -> StoreResult<Option<StudyRecord>> {
        Ok(sqlx::query_as(study_select("WHERE id = ?"))
            .bind(id)
            .fetch_optional(&self.readers)
            .await?)
    }

    async fn list_studies(&self, f: &StudyFilter) -> StoreResult<Vec<StudyRecord>> {
        let (t, id) = cursor_parts(&f.after);
        Ok(sqlx::query_as(study_select(
            "WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR bridge_key = ?2) \
             AND (?3 IS NULL OR created_at > ?3 OR (created_at = ?3 AND id > ?4)) \
             ORDER BY created_at, id LIMIT ?5",
        ))
        .bind(&f.status)
        .bind(&f.bridge)
        .bind(t)
        .bind(id)
        .bind(f.limit)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn latest_study_for_bridge(&self, bridge_key: &str) -> StoreResult<Option<StudyRecord>> {
        Ok(sqlx::query_as(study_select(
            "WHERE bridge_key = ? AND status = 'succeeded' ORDER BY finished_at DESC, id DESC LIMIT 1",
        ))
        .bind(bridge_key)
        .fetch_optional(&self.readers)
        .await?)
    }

    async fn cancel_study(&self, id: &str, now: &str, actor: &str) -> StoreResult<StudyCancel> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let status: Option<String> = sqlx::query_scalar("SELECT status FROM studies WHERE id = ?")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
        let Some(status) = status.as_deref().and_then(Status::parse) else {
            tx.rollback().await?;
            return Ok(StudyCancel::NotFound);
        };
        if !status.is_terminal() {
            sqlx::query(
                "UPDATE studies SET status = 'cancelled', cancel_requested = 1, finished_at = ?1, \
                 updated_at = ?1 WHERE id = ?2",
            )
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
            audit(&mut tx, now, actor, "study.cancel", "study", id, None).await?;
        }
        let r: StudyRecord = sqlx::query_as(study_select("WHERE id = ?"))
            .bind(id)
            .fetch_one(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(if status.is_terminal() {
            StudyCancel::Finished(r)
        } else {
            StudyCancel::Cancelled(r)
        })
    }

    async fn claim_line(
        &self,
        owner: &str,
        now: &str,
        lease_until: &str,
    ) -> StoreResult<Option<ClaimedLine>> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let next: Option<(String, i64)> = sqlx::query_as(
            "SELECT l.study_id, l.line_index FROM study_lines l JOIN studies s ON s.id = l.study_id \
             WHERE l.status = 'queued' AND s.status IN ('queued', 'running') \
             ORDER BY s.created_at, s.id, l.case_estimate DESC, l.line_index LIMIT 1",
        )
        .fetch_optional(&mut *tx)
        .await?;
        let Some((study_id, line)) = next else {
            tx.rollback().await?;
            return Ok(None);
        };
        let attempts: i64 = sqlx::query_scalar(
            "UPDATE study_lines SET status = 'running', lease_owner = ?1, lease_expires_at = ?2, \
             attempts = attempts + 1, cases_solved = 0, cases_reused = 0 WHERE study_id = ?3 AND line_index = ?4 RETURNING attempts",
        )
        .bind(owner)
        .bind(lease_until)
        .bind(&study_id)
        .bind(line)
        .fetch_one(&mut *tx)
        .await?;
        let (request_json, bridge_spec_json): (String, Option<String>) = sqlx::query_as(
            "UPDATE studies SET status = 'running', started_at = COALESCE(started_at, ?1), \
             updated_at = ?1 WHERE id = ?2 RETURNING request_json, bridge_spec_json",
        )
        .bind(now)
        .bind(&study_id)
        .fetch_one(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(Some(ClaimedLine {
            study_id,
            line_index: line,
            request_json,
            bridge_spec_json,
            attempts,
        }))
    }

    async fn renew_line(
        &self,
        study_id: &str,
        line: i64,
        owner: &str,
        now: &str,
        lease_until: &str,
        (solved, reused): (i64, i64),
    ) -> StoreResult<Lease> {
        let row: Option<(String,)> = sqlx::query_as(
            "UPDATE study_lines SET lease_expires_at = ?1, cases_solved = ?5, cases_reused = ?6 \
             WHERE study_id = ?2 AND line_index = ?3 AND lease_owner = ?4 AND status = 'running' \
             RETURNING (SELECT status FROM studies WHERE id = ?2)",
        )
        .bind(lease_until)
        .bind(study_id)
        .bind(line)
        .bind(owner)
        .bind(solved)
        .bind(reused)
        .fetch_optional(&self.writer)
        .await?;
        let _ = now;
        Ok(match row {
            Some((status,)) => Lease::Held {
                cancel_requested: status != "running",
            },
            None => Lease::Lost,
        })
    }

    async fn finish_line(
        &self,
        study_id: &str,
        line: i64,
        owner: &str,
        now: &str,
        result_json: &str,
        solved: i64,
        reused: i64,
    ) -> StoreResult<LineFinished> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let r = sqlx::query(
            "UPDATE study_lines SET status = 'done', lease_owner = NULL, lease_expires_at = NULL, \
             result_json = ?1, cases_solved = ?2, cases_reused = ?3, finished_at = ?4 \
             WHERE study_id = ?5 AND line_index = ?6 AND lease_owner = ?7 AND status = 'running' \
             AND (SELECT status FROM studies WHERE id = ?5) = 'running'",
        )
        .bind(result_json)
        .bind(solved)
        .bind(reused)
        .bind(now)
        .bind(study_id)
        .bind(line)
        .bind(owner)
        .execute(&mut *tx)
        .await?;
        if r.rows_affected() != 1 {
            tx.rollback().await?;
            return Ok(LineFinished::Lost);
        }
        let (done, count): (i64, i64) = sqlx::query_as(
            "UPDATE studies SET lines_done = lines_done + 1, cases_solved = cases_solved + ?1, \
             cases_reused = cases_reused + ?2, updated_at = ?3 WHERE id = ?4 \
             RETURNING lines_done, line_count",
        )
        .bind(solved)
        .bind(reused)
        .bind(now)
        .bind(study_id)
        .fetch_one(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(LineFinished::Done {
            remaining: count - done,
        })
    }

    async fn release_line(&self, study_id: &str, line: i64, owner: &str) -> StoreResult<bool> {
        let r = sqlx::query(
            "UPDATE study_lines SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL, \
             attempts = MAX(attempts - 1, 0) \
             WHERE study_id = ? AND line_index = ? AND lease_owner = ? AND status = 'running'",
        )
        .bind(study_id)
        .bind(line)
        .bind(owner)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    async fn study_awaiting_completion(&self) -> StoreResult<Option<String>> {
        Ok(sqlx::query_scalar(
            "SELECT id FROM studies WHERE status = 'running' AND lines_done >= line_count \
             ORDER BY created_at LIMIT 1",
        )
        .fetch_optional(&self.readers)
        .await?)
    }

    async fn line_results(&self, study_id: &str) -> StoreResult<Vec<(i64, String)>> {
        Ok(sqlx::query_as(
            "SELECT line_index, result_json FROM study_lines \
             WHERE study_id = ? AND status = 'done' AND result_json IS NOT NULL ORDER BY line_index",
        )
        .bind(study_id)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn complete_study(
        &self,
        id: &str,
        now: &str,
        result_json: &str,
        permits: &[StudyPermitRow],
    ) -> StoreResult<bool> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let owner: Option<(Option<String>,)> = sqlx::query_as(
            "UPDATE studies SET status = 'succeeded', result_json = ?1, error = NULL, \
             finished_at = ?2, updated_at = ?2 WHERE id = ?3 AND status = 'running' \
             RETURNING created_by",
        )
        .bind(result_json)
        .bind(now)
        .bind(id)
        .fetch_optional(&mut *tx)
        .await?;
        let Some((owner,)) = owner else {
            tx.rollback().await?;
            return Ok(false);
        };
        let actor = owner.as_deref().unwrap_or("anonymous");
        for row in permits {
            let a = &row.assessment;
            let p = &row.permit;
            sqlx::query(
                "INSERT INTO assessments (id, status, request_json, bridge_spec_json, bridge_key, \
                 vehicle_id, vehicle_label, vehicle_class, convoy_count, spacing_m, speed_kmh, \
                 eccentricity_m, current_ms, verify_envelope, case_count, progress, verdict, \
                 summary_json, created_at, started_at, finished_at, updated_at, created_by) \
                 VALUES (?1, 'succeeded', ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, \
                 1, 'GO', ?15, ?16, ?16, ?16, ?16, ?17)",
            )
            .bind(&a.id)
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
            .bind(&row.summary_json)
            .bind(now)
            .bind(&a.created_by)
            .execute(&mut *tx)
            .await?;
            insert_permit(&mut tx, p, &a.id).await?;
            audit(
                &mut tx,
                now,
                actor,
                "permit.issue",
                "permit",
                &p.id,
                Some(&format!(
                    "for study {id} (assessment {}), valid until {}",
                    a.id, p.valid_until
                )),
            )
            .await?;
        }
        tx.commit().await?;
        Ok(true)
    }

    async fn fail_study(&self, id: &str, now: &str, error: &str) -> StoreResult<bool> {
        let r = sqlx::query(
            "UPDATE studies SET status = 'failed', error = ?1, finished_at = ?2, updated_at = ?2 \
             WHERE id = ?3 AND status IN ('queued', 'running')",
        )
        .bind(error)
        .bind(now)
        .bind(id)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    async fn requeue_expired_lines(&self, now: &str, max_attempts: i64) -> StoreResult<u64> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        sqlx::query(
            "UPDATE studies SET status = 'failed', finished_at = ?1, updated_at = ?1, \
             error = 'the worker running one of its lines stopped responding on each of its attempts' \
             WHERE status = 'running' AND id IN (SELECT study_id FROM study_lines \
             WHERE status = 'running' AND lease_expires_at < ?1 AND attempts >= ?2)",
        )
        .bind(now)
        .bind(max_attempts)
        .execute(&mut *tx)
        .await?;
        let r = sqlx::query(
            "UPDATE study_lines SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL \
             WHERE status = 'running' AND lease_expires_at < ?1",
        )
        .bind(now)
        .execute(&mut *tx)
        .await?;
        tx.commit().await?;
        Ok(r.rows_affected())
    }
}
