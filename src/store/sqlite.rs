//! The SQLite adapter of [`Store`]: WAL journal, `synchronous=NORMAL`, a busy timeout, one
//! writer connection (SQLite allows one writer at a time; queueing in the pool beats
//! `SQLITE_BUSY` retries) and a pool of read-only connections. Transactions that read before
//! they write start with `BEGIN IMMEDIATE`, so they take the write lock up front and cannot
//! fail half-way on a lock upgrade. Migrations in `migrations/` run on [`SqliteStore::open`].

use std::str::FromStr;
use std::time::Duration;

use async_trait::async_trait;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};

use super::*;

mod studies;

/// The migrations compiled into this binary.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations");

const ASSESSMENT_COLUMNS: &str = "id, status, request_json, bridge_key, vehicle_id, vehicle_label, \
    vehicle_class, convoy_count, spacing_m, speed_kmh, eccentricity_m, current_ms, verify_envelope, \
    case_count, progress, attempts, cancel_requested, error, verdict, summary_json, created_at, \
    started_at, finished_at, updated_at, created_by";

#[derive(Clone)]
pub struct SqliteStore {
    writer: SqlitePool,
    readers: SqlitePool,
}

impl SqliteStore {
    /// Open (creating the file if missing) and migrate.
    pub async fn open(url: &str) -> StoreResult<Self> {
        let base = SqliteConnectOptions::from_str(url)?
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(Duration::from_secs(10))
            .foreign_keys(true);
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .connect_with(base.clone().create_if_missing(true))
            .await?;
        MIGRATOR.run(&writer).await?;
        let readers = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(base.read_only(true))
            .await?;
        Ok(Self { writer, readers })
    }

    /// Close both pools (checkpoints the WAL).
    pub async fn close(&self) {
        self.readers.close().await;
        self.writer.close().await;
    }
}

/// What [`backup`] copied.
#[derive(Debug, Clone)]
pub struct BackupReport {
    pub assessments: i64,
    pub permits: i64,
    pub bytes: u64,
}

/// A consistent copy of the database at `url` into the new file `dest` (`VACUUM INTO`, one
/// read transaction, so it is safe while the server runs and writes). The copy is checked
/// with `PRAGMA integrity_check` before this returns.
pub async fn backup(url: &str, dest: &std::path::Path) -> Result<BackupReport, String> {
    if dest.exists() {
        return Err(format!("{} exists; give a new file", dest.display()));
    }
    let opts = SqliteConnectOptions::from_str(url)
        .map_err(|e| format!("database url {url:?}: {e}"))?
        .read_only(true)
        .create_if_missing(false)
        .busy_timeout(Duration::from_secs(30));
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(opts)
        .await
        .map_err(|e| format!("cannot open {url}: {e}"))?;
    let dest_s = dest.to_string_lossy().into_owned();
    let r = sqlx::query("VACUUM INTO ?")
        .bind(&dest_s)
        .execute(&pool)
        .await
        .map_err(|e| format!("VACUUM INTO {dest_s}: {e}"));
    pool.close().await;
    r?;
    let copy = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(SqliteConnectOptions::new().filename(dest).read_only(true))
        .await
        .map_err(|e| format!("cannot open the copy: {e}"))?;
    let check = async {
        let ok: String = sqlx::query_scalar("PRAGMA integrity_check")
            .fetch_one(&copy)
            .await?;
        let a: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM assessments")
            .fetch_one(&copy)
            .await?;
        let p: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM permits")
            .fetch_one(&copy)
            .await?;
        Ok::<_, sqlx::Error>((ok, a, p))
    }
    .await;
    copy.close().await;
    let (ok, assessments, permits) = check.map_err(|e| format!("checking the copy: {e}"))?;
    if ok != "ok" {
        return Err(format!("the copy fails its integrity check: {ok}"));
    }
    Ok(BackupReport {
        assessments,
        permits,
        bytes: std::fs::metadata(dest).map(|m| m.len()).unwrap_or(0),
    })
}

fn assessment_select(tail: &'static str) -> sqlx::AssertSqlSafe<String> {
    sqlx::AssertSqlSafe(format!(
        "SELECT {ASSESSMENT_COLUMNS} FROM assessments {tail}"
    ))
}

#[async_trait]
impl Store for SqliteStore {
    async fn schema_state(&self) -> StoreResult<SchemaState> {
        let applied: Option<i64> =
            sqlx::query_scalar("SELECT MAX(version) FROM _sqlx_migrations WHERE success = 1")
                .fetch_one(&self.readers)
                .await?;
        Ok(SchemaState {
            applied_version: applied,
            expected_version: MIGRATOR.iter().map(|m| m.version).max(),
        })
    }

    async fn insert_bridge(&self, b: &BridgeRecord, actor: &str) -> StoreResult<()> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let r = sqlx::query(
            "INSERT INTO bridges (id, name, spec_json, resolved_json, created_at, created_by) \
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(&b.id)
        .bind(&b.name)
        .bind(&b.spec_json)
        .bind(&b.resolved_json)
        .bind(&b.created_at)
        .bind(actor)
        .execute(&mut *tx)
        .await;
        match r {
            Ok(_) => {
                audit(
                    &mut tx,
                    &b.created_at,
                    actor,
                    "bridge.register",
                    "bridge",
                    &b.id,
                    None,
                )
                .await?;
                tx.commit().await?;
                Ok(())
            }
            Err(sqlx::Error::Database(e)) if e.is_unique_violation() => Err(StoreError::Conflict(
                format!("a bridge with id {:?} is already registered", b.id),
            )),
            Err(e) => Err(e.into()),
        }
    }

    async fn get_bridge(&self, id: &str) -> StoreResult<Option<BridgeRecord>> {
        let row: Option<(String, Option<String>, String, String, String)> = sqlx::query_as(
            "SELECT id, name, spec_json, resolved_json, created_at FROM bridges WHERE id = ?",
        )
        .bind(id)
        .fetch_optional(&self.readers)
        .await?;
        Ok(row.map(bridge_from_row))
    }

    async fn list_bridges(
        &self,
        after_id: Option<&str>,
        limit: i64,
    ) -> StoreResult<Vec<BridgeRecord>> {
        let rows: Vec<(String, Option<String>, String, String, String)> = sqlx::query_as(
            "SELECT id, name, spec_json, resolved_json, created_at FROM bridges \
             WHERE (?1 IS NULL OR id > ?1) ORDER BY id LIMIT ?2",
        )
        .bind(after_id)
        .bind(limit)
        .fetch_all(&self.readers)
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
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let row: Option<(String, String, Option<i64>, Option<String>)> = sqlx::query_as(
            "SELECT request_hash, state, response_status, response_body FROM idempotency_keys \
             WHERE principal = ? AND key = ?",
        )
        .bind(principal)
        .bind(key)
        .fetch_optional(&mut *tx)
        .await?;
        let out = match row {
            None => {
                sqlx::query(
                    "INSERT INTO idempotency_keys (principal, key, request_hash, state, created_at) \
                     VALUES (?, ?, ?, 'in_flight', ?)",
                )
                .bind(principal)
                .bind(key)
                .bind(request_hash)
                .bind(now)
                .execute(&mut *tx)
                .await?;
                Reservation::Reserved
            }
            Some((hash, _, _, _)) if hash != request_hash => Reservation::Mismatch,
            Some((_, state, Some(status), Some(body))) if state == "done" => Reservation::Replay {
                status: u16::try_from(status).unwrap_or(202),
                body,
            },
            Some(_) => Reservation::InFlight,
        };
        tx.commit().await?;
        Ok(out)
    }

    async fn release_idempotency_key(&self, principal: &str, key: &str) -> StoreResult<()> {
        sqlx::query(
            "DELETE FROM idempotency_keys WHERE principal = ? AND key = ? AND state = 'in_flight'",
        )
        .bind(principal)
        .bind(key)
        .execute(&self.writer)
        .await?;
        Ok(())
    }

    async fn create_assessment(
        &self,
        a: &NewAssessment,
        idempotent: Option<&IdempotentResponse>,
    ) -> StoreResult<()> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        sqlx::query(
            "INSERT INTO assessments (id, status, request_json, bridge_spec_json, bridge_key, \
             vehicle_id, vehicle_label, vehicle_class, convoy_count, spacing_m, speed_kmh, \
             eccentricity_m, current_ms, verify_envelope, case_count, created_at, updated_at, \
             created_by) \
             VALUES (?, 'queued', ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
        .bind(&a.created_at)
        .bind(&a.created_at)
        .bind(&a.created_by)
        .execute(&mut *tx)
        .await?;
        audit(
            &mut tx,
            &a.created_at,
            a.created_by.as_deref().unwrap_or("anonymous"),
            "assessment.submit",
            "assessment",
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
        tx.commit().await?;
        Ok(())
    }

    async fn get_assessment(&self, id: &str) -> StoreResult<Option<AssessmentRecord>> {
        Ok(sqlx::query_as(assessment_select("WHERE id = ?"))
            .bind(id)
            .fetch_optional(&self.readers)
            .await?)
    }

    async fn list_assessments(&self, f: &AssessmentFilter) -> StoreResult<Vec<AssessmentRecord>> {
        let (t, id) = cursor_parts(&f.after);
        Ok(sqlx::query_as(assessment_select(
            "WHERE (?1 IS NULL OR status = ?1) AND (?2 IS NULL OR bridge_key = ?2) \
             AND (?3 IS NULL OR verdict = ?3) \
             AND (?4 IS NULL OR created_at < ?4 OR (created_at = ?4 AND id < ?5)) \
             ORDER BY created_at DESC, id DESC LIMIT ?6",
        ))
        .bind(&f.status)
        .bind(&f.bridge)
        .bind(&f.verdict)
        .bind(t)
        .bind(id)
        .bind(f.limit)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn get_case(&self, id: &str, case: Option<i64>) -> StoreResult<Option<StoredCase>> {
        Ok(sqlx::query_as(
            "SELECT case_index, case_label, governing, outcome_json FROM results \
             WHERE assessment_id = ?1 AND ((?2 IS NULL AND governing = 1) OR case_index = ?2)",
        )
        .bind(id)
        .bind(case)
        .fetch_optional(&self.readers)
        .await?)
    }

    async fn get_permit(&self, id: &str) -> StoreResult<Option<PermitRecord>> {
        Ok(sqlx::query_as("SELECT * FROM permits WHERE id = ?")
            .bind(id)
            .fetch_optional(&self.readers)
            .await?)
    }

    async fn permit_for_assessment(
        &self,
        assessment_id: &str,
    ) -> StoreResult<Option<PermitRecord>> {
        Ok(
            sqlx::query_as("SELECT * FROM permits WHERE assessment_id = ?")
                .bind(assessment_id)
                .fetch_optional(&self.readers)
                .await?,
        )
    }

    async fn list_permits(&self, f: &PermitFilter) -> StoreResult<Vec<PermitRecord>> {
        let (t, id) = cursor_parts(&f.after);
        Ok(sqlx::query_as(
            "SELECT * FROM permits \
             WHERE (?1 IS NULL OR bridge_key = ?1) AND (?2 IS NULL OR vehicle_id = ?2) \
             AND (?3 IS NULL OR vehicle_class = ?3) \
             AND (?4 IS NULL OR (issued_at <= ?4 AND valid_until > ?4 AND revoked_at IS NULL)) \
             AND (?5 IS NULL OR issued_at < ?5 OR (issued_at = ?5 AND id < ?6)) \
             ORDER BY issued_at DESC, id DESC LIMIT ?7",
        )
        .bind(&f.bridge)
        .bind(&f.vehicle)
        .bind(&f.vehicle_class)
        .bind(&f.valid_at)
        .bind(t)
        .bind(id)
        .bind(f.limit)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn valid_permits(
        &self,
        bridge: &str,
        vehicle: &str,
        now: &str,
        limit: i64,
    ) -> StoreResult<Vec<PermitRecord>> {
        Ok(sqlx::query_as(
            "SELECT * FROM permits WHERE bridge_key = ?1 AND (vehicle_id = ?2 OR vehicle_class = ?2) \
             AND issued_at <= ?3 AND valid_until > ?3 AND revoked_at IS NULL \
             ORDER BY valid_until DESC, id LIMIT ?4",
        )
        .bind(bridge)
        .bind(vehicle)
        .bind(now)
        .bind(limit)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn covering_permits(
        &self,
        q: &PermitQuery,
        limit: i64,
    ) -> StoreResult<Vec<PermitRecord>> {
        // Both arms use the coverage indexes (bridge, vehicle or class, speed range); the
        // tolerance matches permit::TOLERANCE so the exact check decides borderline cases.
        let tol = crate::plan::cases::TOLERANCE;
        let arm = |col: &str| {
            format!(
                "SELECT * FROM permits WHERE bridge_key = ?1 AND {col} = ?2 \
                 AND max_speed_kmh >= ?4 - {tol} AND min_speed_kmh <= ?4 + {tol} \
                 AND min_eccentricity_m <= ?5 + {tol} AND max_eccentricity_m >= ?5 - {tol} \
                 AND min_current_ms <= ?6 + {tol} AND max_current_ms >= ?6 - {tol} \
                 AND max_vehicles >= ?7 \
                 AND issued_at <= ?3 AND valid_until > ?3 AND revoked_at IS NULL"
            )
        };
        let sql = format!(
            "SELECT * FROM ({} UNION {}) ORDER BY valid_until DESC, id LIMIT ?8",
            arm("vehicle_id"),
            arm("vehicle_class")
        );
        Ok(sqlx::query_as(sqlx::AssertSqlSafe(sql))
            .bind(&q.bridge)
            .bind(&q.vehicle)
            .bind(&q.now)
            .bind(q.speed_kmh)
            .bind(q.eccentricity_m)
            .bind(q.current_ms)
            .bind(q.vehicle_count)
            .bind(limit)
            .fetch_all(&self.readers)
            .await?)
    }

    async fn queued_count(&self) -> StoreResult<i64> {
        Ok(
            sqlx::query_scalar("SELECT COUNT(*) FROM assessments WHERE status = 'queued'")
                .fetch_one(&self.readers)
                .await?,
        )
    }

    async fn purge_results(&self, finished_before: &str, now: &str) -> StoreResult<u64> {
        let mut tx = self.writer.begin().await?;
        // Jobs past retention whose permit (if any) is no longer valid.
        let expired = "SELECT a.id FROM assessments a WHERE a.finished_at IS NOT NULL \
             AND a.finished_at < ?1 AND NOT EXISTS (SELECT 1 FROM permits p \
             WHERE p.assessment_id = a.id AND p.valid_until > ?2 AND p.revoked_at IS NULL)";
        let results = sqlx::query(sqlx::AssertSqlSafe(format!(
            "DELETE FROM results WHERE assessment_id IN ({expired})"
        )))
        .bind(finished_before)
        .bind(now)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        let jobs = sqlx::query(sqlx::AssertSqlSafe(format!(
            "DELETE FROM assessments WHERE id IN ({expired}) \
             AND NOT EXISTS (SELECT 1 FROM permits p WHERE p.assessment_id = assessments.id)"
        )))
        .bind(finished_before)
        .bind(now)
        .execute(&mut *tx)
        .await?
        .rows_affected();
        tx.commit().await?;
        Ok(results + jobs)
    }

    async fn latest_request_for_vehicle(&self, vehicle: &str) -> StoreResult<Option<String>> {
        Ok(sqlx::query_scalar(
            "SELECT request_json FROM assessments WHERE vehicle_id = ?1 OR vehicle_class = ?1 \
             ORDER BY created_at DESC, id DESC LIMIT 1",
        )
        .bind(vehicle)
        .fetch_optional(&self.readers)
        .await?)
    }

    async fn claim(
        &self,
        owner: &str,
        now: &str,
        lease_until: &str,
    ) -> StoreResult<Option<ClaimedJob>> {
        Ok(sqlx::query_as(
            "UPDATE assessments SET status = 'running', lease_owner = ?1, lease_expires_at = ?2, \
             attempts = attempts + 1, started_at = ?3, updated_at = ?3, progress = 0 \
             WHERE status = 'queued' AND id = (SELECT id FROM assessments WHERE status = 'queued' \
             ORDER BY created_at, id LIMIT 1) \
             RETURNING id, request_json, bridge_spec_json, attempts",
        )
        .bind(owner)
        .bind(lease_until)
        .bind(now)
        .fetch_optional(&self.writer)
        .await?)
    }

    async fn renew_lease(
        &self,
        id: &str,
        owner: &str,
        now: &str,
        lease_until: &str,
        progress: f64,
    ) -> StoreResult<Lease> {
        let row: Option<(bool,)> = sqlx::query_as(
            "UPDATE assessments SET lease_expires_at = ?1, progress = MAX(progress, ?2), updated_at = ?3 \
             WHERE id = ?4 AND lease_owner = ?5 AND status = 'running' RETURNING cancel_requested",
        )
        .bind(lease_until)
        .bind(progress)
        .bind(now)
        .bind(id)
        .bind(owner)
        .fetch_optional(&self.writer)
        .await?;
        Ok(match row {
            Some((cancel_requested,)) => Lease::Held { cancel_requested },
            None => Lease::Lost,
        })
    }

    async fn complete(
        &self,
        id: &str,
        owner: &str,
        now: &str,
        c: &Completion,
    ) -> StoreResult<Completed> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let row: Option<(bool, String, String, Option<String>)> = sqlx::query_as(
            "SELECT cancel_requested, bridge_key, vehicle_id, created_by FROM assessments \
             WHERE id = ? AND lease_owner = ? AND status = 'running'",
        )
        .bind(id)
        .bind(owner)
        .fetch_optional(&mut *tx)
        .await?;
        let Some((cancel_requested, bridge_key, vehicle_id, owner_key)) = row else {
            tx.rollback().await?;
            return Ok(Completed::LeaseLost);
        };
        if cancel_requested {
            sqlx::query(
                "UPDATE assessments SET status = 'cancelled', lease_owner = NULL, \
                 lease_expires_at = NULL, finished_at = ?1, updated_at = ?1 WHERE id = ?2",
            )
            .bind(now)
            .bind(id)
            .execute(&mut *tx)
            .await?;
            tx.commit().await?;
            return Ok(Completed::Cancelled);
        }
        sqlx::query(
            "UPDATE assessments SET status = 'succeeded', progress = 1, verdict = ?1, \
             summary_json = ?2, lease_owner = NULL, lease_expires_at = NULL, error = NULL, \
             finished_at = ?3, updated_at = ?3 WHERE id = ?4",
        )
        .bind(&c.verdict)
        .bind(&c.summary_json)
        .bind(now)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        for r in &c.results {
            sqlx::query(
                "INSERT INTO results (assessment_id, case_index, case_label, governing, bridge_key, \
                 vehicle_id, speed_kmh, spacing_m, eccentricity_m, convoy_count, current_ms, verdict, \
                 freeboard_utilisation, freeboard_limit, max_deflection_m, daf_deflection, daf_moment, \
                 max_moment_knm, outcome_json, created_at) \
                 VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
            .bind(now)
            .execute(&mut *tx)
            .await?;
        }
        if let Some(p) = &c.permit {
            insert_permit(&mut tx, p, id).await?;
            // Issued on behalf of the key that submitted the assessment.
            audit(
                &mut tx,
                now,
                owner_key.as_deref().unwrap_or("anonymous"),
                "permit.issue",
                "permit",
                &p.id,
                Some(&format!(
                    "for assessment {id}, valid until {}",
                    p.valid_until
                )),
            )
            .await?;
        }
        tx.commit().await?;
        Ok(Completed::Succeeded)
    }

    async fn finish(
        &self,
        id: &str,
        owner: &str,
        now: &str,
        status: Status,
        error: Option<&str>,
    ) -> StoreResult<bool> {
        let r = sqlx::query(
            "UPDATE assessments SET status = ?1, error = ?2, lease_owner = NULL, \
             lease_expires_at = NULL, finished_at = ?3, updated_at = ?3 \
             WHERE id = ?4 AND lease_owner = ?5 AND status = 'running'",
        )
        .bind(status.as_str())
        .bind(error)
        .bind(now)
        .bind(id)
        .bind(owner)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    async fn release(&self, id: &str, owner: &str, now: &str) -> StoreResult<bool> {
        let r = sqlx::query(
            "UPDATE assessments SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL, \
             attempts = MAX(attempts - 1, 0), progress = 0, started_at = NULL, updated_at = ?1 \
             WHERE id = ?2 AND lease_owner = ?3 AND status = 'running'",
        )
        .bind(now)
        .bind(id)
        .bind(owner)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected() == 1)
    }

    async fn cancel(&self, id: &str, now: &str, actor: &str) -> StoreResult<CancelOutcome> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let status: Option<String> =
            sqlx::query_scalar("SELECT status FROM assessments WHERE id = ?")
                .bind(id)
                .fetch_optional(&mut *tx)
                .await?;
        let kind = match status.as_deref().and_then(Status::parse) {
            None => {
                tx.rollback().await?;
                return Ok(CancelOutcome::NotFound);
            }
            Some(Status::Queued) => {
                sqlx::query(
                    "UPDATE assessments SET status = 'cancelled', cancel_requested = 1, \
                     finished_at = ?1, updated_at = ?1 WHERE id = ?2",
                )
                .bind(now)
                .bind(id)
                .execute(&mut *tx)
                .await?;
                0
            }
            Some(Status::Running) => {
                sqlx::query(
                    "UPDATE assessments SET cancel_requested = 1, updated_at = ?1 WHERE id = ?2",
                )
                .bind(now)
                .bind(id)
                .execute(&mut *tx)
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
                "assessment.cancel",
                "assessment",
                id,
                Some(what),
            )
            .await?;
        }
        let rec: AssessmentRecord = sqlx::query_as(assessment_select("WHERE id = ?"))
            .bind(id)
            .fetch_one(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(match kind {
            0 => CancelOutcome::Cancelled(rec),
            1 => CancelOutcome::Requested(rec),
            _ => CancelOutcome::Finished(rec),
        })
    }

    async fn cancel_expired_requested(&self, now: &str) -> StoreResult<u64> {
        let r = sqlx::query(
            "UPDATE assessments SET status = 'cancelled', lease_owner = NULL, lease_expires_at = NULL, \
             finished_at = ?1, updated_at = ?1 \
             WHERE status = 'running' AND lease_expires_at < ?1 AND cancel_requested = 1",
        )
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected())
    }

    async fn fail_exhausted_leases(&self, now: &str) -> StoreResult<u64> {
        let r = sqlx::query(
            "UPDATE assessments SET status = 'failed', lease_owner = NULL, lease_expires_at = NULL, \
             error = 'the worker running this job stopped responding on each of its ' || attempts || ' attempts', \
             finished_at = ?1, updated_at = ?1 \
             WHERE status = 'running' AND lease_expires_at < ?1 AND attempts >= max_attempts",
        )
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected())
    }

    async fn requeue_expired_leases(&self, now: &str) -> StoreResult<u64> {
        let r = sqlx::query(
            "UPDATE assessments SET status = 'queued', lease_owner = NULL, lease_expires_at = NULL, \
             progress = 0, updated_at = ?1 \
             WHERE status = 'running' AND lease_expires_at < ?1 AND attempts < max_attempts",
        )
        .bind(now)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected())
    }

    async fn purge_idempotency_keys(
        &self,
        done_before: &str,
        in_flight_before: &str,
    ) -> StoreResult<u64> {
        let r = sqlx::query(
            "DELETE FROM idempotency_keys WHERE (state = 'done' AND created_at < ?1) \
             OR (state = 'in_flight' AND created_at < ?2)",
        )
        .bind(done_before)
        .bind(in_flight_before)
        .execute(&self.writer)
        .await?;
        Ok(r.rows_affected())
    }

    async fn insert_key(&self, k: &KeyRecord, actor: &str) -> StoreResult<()> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        sqlx::query(
            "INSERT INTO api_keys (id, name, role, token_hash, created_at, created_by) \
             VALUES (?, ?, ?, ?, ?, ?)",
        )
        .bind(&k.id)
        .bind(&k.name)
        .bind(&k.role)
        .bind(&k.token_hash)
        .bind(&k.created_at)
        .bind(&k.created_by)
        .execute(&mut *tx)
        .await?;
        let detail = format!("role {} name {:?}", k.role, k.name);
        audit(
            &mut tx,
            &k.created_at,
            actor,
            "key.create",
            "key",
            &k.id,
            Some(&detail),
        )
        .await?;
        tx.commit().await?;
        Ok(())
    }

    async fn key_by_token_hash(&self, token_hash: &str) -> StoreResult<Option<KeyRecord>> {
        // Every request reads the key afresh: a revoke is refused from its commit on.
        Ok(
            sqlx::query_as("SELECT * FROM api_keys WHERE token_hash = ?")
                .bind(token_hash)
                .fetch_optional(&self.readers)
                .await?,
        )
    }

    async fn list_keys(&self, after_id: Option<&str>, limit: i64) -> StoreResult<Vec<KeyRecord>> {
        Ok(sqlx::query_as(
            "SELECT * FROM api_keys WHERE (?1 IS NULL OR id > ?1) ORDER BY id LIMIT ?2",
        )
        .bind(after_id)
        .bind(limit)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn count_active_keys(&self) -> StoreResult<i64> {
        Ok(
            sqlx::query_scalar("SELECT COUNT(*) FROM api_keys WHERE revoked_at IS NULL")
                .fetch_one(&self.writer)
                .await?,
        )
    }

    async fn revoke_key(&self, id: &str, now: &str, actor: &str) -> StoreResult<Option<KeyRecord>> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let r = sqlx::query(
            "UPDATE api_keys SET revoked_at = ?1, revoked_by = ?2 WHERE id = ?3 AND revoked_at IS NULL",
        )
        .bind(now)
        .bind(actor)
        .bind(id)
        .execute(&mut *tx)
        .await?;
        if r.rows_affected() == 1 {
            audit(&mut tx, now, actor, "key.revoke", "key", id, None).await?;
        }
        let k: Option<KeyRecord> = sqlx::query_as("SELECT * FROM api_keys WHERE id = ?")
            .bind(id)
            .fetch_optional(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(k)
    }

    async fn list_audit(&self, f: &AuditFilter) -> StoreResult<Vec<AuditRecord>> {
        Ok(sqlx::query_as(
            "SELECT * FROM audit WHERE (?1 IS NULL OR action = ?1) AND (?2 IS NULL OR actor = ?2) \
             AND (?3 IS NULL OR target_id = ?3) AND (?4 IS NULL OR seq < ?4) \
             ORDER BY seq DESC LIMIT ?5",
        )
        .bind(&f.action)
        .bind(&f.actor)
        .bind(&f.target_id)
        .bind(f.before_seq)
        .bind(f.limit)
        .fetch_all(&self.readers)
        .await?)
    }

    async fn revoke_permit(&self, p: &PermitRecord, actor: &str) -> StoreResult<bool> {
        let mut tx = self.writer.begin_with("BEGIN IMMEDIATE").await?;
        let r = sqlx::query(
            "UPDATE permits SET revoked_at = ?1, revoked_by = ?2, revocation_reason = ?3, \
             revocation_signature = ?4 WHERE id = ?5 AND revoked_at IS NULL",
        )
        .bind(&p.seal.revoked_at)
        .bind(&p.seal.revoked_by)
        .bind(&p.seal.revocation_reason)
        .bind(&p.seal.revocation_signature)
        .bind(&p.id)
        .execute(&mut *tx)
        .await?;
        let done = r.rows_affected() == 1;
        if done {
            audit(
                &mut tx,
                p.seal.revoked_at.as_deref().unwrap_or_default(),
                actor,
                "permit.revoke",
                "permit",
                &p.id,
                p.seal.revocation_reason.as_deref(),
            )
            .await?;
        }
        tx.commit().await?;
        Ok(done)
    }
}

/// One permit row for assessment `id`, inside the caller's transaction.
async fn insert_permit(
    tx: &mut sqlx::SqliteConnection,
    p: &PermitRecord,
    id: &str,
) -> StoreResult<()> {
    sqlx::query(
        "INSERT INTO permits (id, assessment_id, bridge_key, vehicle_id, vehicle_label, \
         vehicle_class, min_speed_kmh, max_speed_kmh, spacing_m, max_vehicles, \
         min_eccentricity_m, max_eccentricity_m, min_current_ms, max_current_ms, \
         freeboard_utilisation, freeboard_limit, coverage_json, issued_at, valid_until, \
         solver_version, signing_key_id, signature) \
         VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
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
    .bind(&p.seal.signature)
    .execute(&mut *tx)
    .await?;
    Ok(())
}

/// Record the response of a submission under its idempotency key, inside the caller's
/// transaction; `false` when the key's reservation vanished (purged as stale), so the caller
/// rolls back rather than enqueue unrecorded work ([`no_longer_reserved`]).
async fn settle_idempotency(
    tx: &mut sqlx::SqliteConnection,
    id: &str,
    i: &IdempotentResponse,
) -> StoreResult<bool> {
    let done = sqlx::query(
        "UPDATE idempotency_keys SET state = 'done', assessment_id = ?, \
         response_status = ?, response_body = ? \
         WHERE principal = ? AND key = ? AND state = 'in_flight'",
    )
    .bind(id)
    .bind(i64::from(i.status))
    .bind(&i.body)
    .bind(&i.principal)
    .bind(&i.key)
    .execute(&mut *tx)
    .await?;
    Ok(done.rows_affected() == 1)
}

fn no_longer_reserved(i: &IdempotentResponse) -> StoreError {
    StoreError::Conflict(format!("idempotency key {:?} is no longer reserved", i.key))
}

/// One audit row, inside the caller's transaction.
async fn audit(
    tx: &mut sqlx::SqliteConnection,
    at: &str,
    actor: &str,
    action: &str,
    target_kind: &str,
    target_id: &str,
    detail: Option<&str>,
) -> StoreResult<()> {
    sqlx::query(
        "INSERT INTO audit (at, actor, action, target_kind, target_id, detail) VALUES (?, ?, ?, ?, ?, ?)",
    )
    .bind(at)
    .bind(actor)
    .bind(action)
    .bind(target_kind)
    .bind(target_id)
    .bind(detail)
    .execute(&mut *tx)
    .await?;
    Ok(())
}

fn bridge_from_row(r: (String, Option<String>, String, String, String)) -> BridgeRecord {
    BridgeRecord {
        id: r.0,
        name: r.1,
        spec_json: r.2,
        resolved_json: r.3,
        created_at: r.4,
    }
}

fn cursor_parts(c: &Option<Cursor>) -> (Option<String>, Option<String>) {
    match c {
        Some(c) => (Some(c.t.clone()), Some(c.id.clone())),
        None => (None, None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    async fn store() -> (tempfile::TempDir, SqliteStore) {
        let dir = tempfile::tempdir().unwrap();
        let url = format!("sqlite://{}", dir.path().join("t.db").display());
        let s = SqliteStore::open(&url).await.unwrap();
        (dir, s)
    }

    fn job(id: &str, t: &str) -> NewAssessment {
        NewAssessment {
            id: id.into(),
            request_json: "{}".into(),
            bridge_spec_json: None,
            bridge_key: "b".into(),
            vehicle_id: "v".into(),
            vehicle_label: "v".into(),
            vehicle_class: None,
            convoy_count: 1,
            spacing_m: 30.5,
            speed_kmh: Some(10.0),
            eccentricity_m: 0.0,
            current_ms: 0.0,
            verify_envelope: false,
            case_count: 1,
            created_at: t.into(),
            created_by: None,
        }
    }

    fn completion(permit_id: &str, assessment: &str) -> Completion {
        Completion {
            verdict: "GO".into(),
            summary_json: "{}".into(),
            results: vec![],
            permit: Some(PermitRecord {
                id: permit_id.into(),
                assessment_id: assessment.into(),
                bridge_key: "b".into(),
                vehicle_id: "v".into(),
                vehicle_label: "v".into(),
                vehicle_class: None,
                min_speed_kmh: 10.0,
                max_speed_kmh: 10.0,
                spacing_m: 30.5,
                max_vehicles: 1,
                min_eccentricity_m: 0.0,
                max_eccentricity_m: 0.0,
                min_current_ms: 0.0,
                max_current_ms: 0.0,
                freeboard_utilisation: 0.5,
                freeboard_limit: 0.8,
                coverage_json: "{}".into(),
                issued_at: "2025-01-01T00:00:00.000000Z".into(),
                valid_until: "2025-01-04T00:00:00.000000Z".into(),
                seal: PermitSeal::default(),
            }),
        }
    }

    #[tokio::test]
    async fn a_worker_that_lost_its_lease_writes_nothing() {
        let (_d, s) = store().await;
        let t0 = "2025-01-01T00:00:00.000000Z";
        s.create_assessment(&job("a", t0), None).await.unwrap();
        let c = s
            .claim("w1", t0, "2025-01-01T00:00:30.000000Z")
            .await
            .unwrap()
            .unwrap();
        assert_eq!((c.id.as_str(), c.attempts), ("a", 1));
        // w1 stalls; its lease expires and upkeep requeues the job; w2 takes it.
        let later = "2025-01-01T00:01:00.000000Z";
        assert_eq!(s.fail_exhausted_leases(later).await.unwrap(), 0);
        assert_eq!(s.requeue_expired_leases(later).await.unwrap(), 1);
        let c2 = s
            .claim("w2", later, "2025-01-01T00:01:30.000000Z")
            .await
            .unwrap()
            .unwrap();
        assert_eq!(c2.attempts, 2);
        assert_eq!(
            s.renew_lease("a", "w1", later, later, 0.5).await.unwrap(),
            Lease::Lost
        );
        assert_eq!(
            s.complete("a", "w1", later, &completion("p1", "a"))
                .await
                .unwrap(),
            Completed::LeaseLost
        );
        assert!(
            !s.finish("a", "w1", later, Status::Failed, Some("x"))
                .await
                .unwrap()
        );
        assert_eq!(
            s.complete("a", "w2", later, &completion("p2", "a"))
                .await
                .unwrap(),
            Completed::Succeeded
        );
        assert_eq!(
            s.permit_for_assessment("a").await.unwrap().unwrap().id,
            "p2"
        );
        let rec = s.get_assessment("a").await.unwrap().unwrap();
        assert_eq!((rec.status(), rec.attempts), (Status::Succeeded, 2));
    }

    #[tokio::test]
    async fn a_second_permit_for_one_assessment_is_refused() {
        let (_d, s) = store().await;
        let t0 = "2025-01-01T00:00:00.000000Z";
        s.create_assessment(&job("a", t0), None).await.unwrap();
        s.claim("w1", t0, "2025-01-01T00:00:30.000000Z")
            .await
            .unwrap()
            .unwrap();
        s.complete("a", "w1", t0, &completion("p1", "a"))
            .await
            .unwrap();
        // Even a forged second completion cannot add a permit: the job is no longer running.
        sqlx::query("UPDATE assessments SET status = 'running', lease_owner = 'w1' WHERE id = 'a'")
            .execute(&s.writer)
            .await
            .unwrap();
        assert!(
            s.complete("a", "w1", t0, &completion("p2", "a"))
                .await
                .is_err()
        );
        let n: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM permits")
            .fetch_one(&s.readers)
            .await
            .unwrap();
        assert_eq!(n, 1);
        // The failed transaction rolled back whole: the first result still stands.
        assert_eq!(
            s.permit_for_assessment("a").await.unwrap().unwrap().id,
            "p1"
        );
    }

    #[tokio::test]
    async fn leases_lost_three_times_fail_the_job() {
        let (_d, s) = store().await;
        let mut t = chrono::DateTime::parse_from_rfc3339("2025-01-01T00:00:00Z")
            .unwrap()
            .with_timezone(&Utc);
        s.create_assessment(&job("a", &timestamp(t)), None)
            .await
            .unwrap();
        for attempt in 1..=3 {
            let lease = timestamp(t + chrono::Duration::seconds(30));
            let c = s.claim("w", &timestamp(t), &lease).await.unwrap().unwrap();
            assert_eq!(c.attempts, attempt);
            t += chrono::Duration::seconds(60);
            let now = timestamp(t);
            let failed = s.fail_exhausted_leases(&now).await.unwrap();
            let requeued = s.requeue_expired_leases(&now).await.unwrap();
            assert_eq!(
                (failed, requeued),
                if attempt < 3 { (0, 1) } else { (1, 0) }
            );
        }
        let rec = s.get_assessment("a").await.unwrap().unwrap();
        assert_eq!(rec.status(), Status::Failed);
        assert!(rec.error.unwrap().contains("3 attempts"));
        assert!(
            s.claim("w", &timestamp(t), &timestamp(t))
                .await
                .unwrap()
                .is_none()
        );
    }

    #[tokio::test]
    async fn idempotency_reservations() {
        let (_d, s) = store().await;
        let t0 = "2025-01-01T00:00:00.000000Z";
        assert_eq!(
            s.reserve_idempotency_key("", "k", "h1", t0).await.unwrap(),
            Reservation::Reserved
        );
        assert_eq!(
            s.reserve_idempotency_key("", "k", "h1", t0).await.unwrap(),
            Reservation::InFlight
        );
        assert_eq!(
            s.reserve_idempotency_key("", "k", "h2", t0).await.unwrap(),
            Reservation::Mismatch
        );
        let resp = IdempotentResponse {
            principal: "".into(),
            key: "k".into(),
            status: 202,
            body: "{\"id\":\"a\"}".into(),
        };
        s.create_assessment(&job("a", t0), Some(&resp))
            .await
            .unwrap();
        assert_eq!(
            s.reserve_idempotency_key("", "k", "h1", t0).await.unwrap(),
            Reservation::Replay {
                status: 202,
                body: resp.body.clone()
            }
        );
        // A reservation purged as stale cannot complete into an unrecorded job.
        s.reserve_idempotency_key("", "k2", "h", t0).await.unwrap();
        assert_eq!(
            s.purge_idempotency_keys(t0, "2025-01-01T00:10:00.000000Z")
                .await
                .unwrap(),
            1
        );
        let resp2 = IdempotentResponse {
            key: "k2".into(),
            ..resp
        };
        assert!(
            s.create_assessment(&job("b", t0), Some(&resp2))
                .await
                .is_err()
        );
        assert!(s.get_assessment("b").await.unwrap().is_none());
    }

    /// The outcome cache's two columns: an entry stored without a detail (a study's) reads
    /// with none; a later store with a detail (an assessment's) adds it and keeps the first
    /// outcome; a third store changes nothing; a read without the detail never returns it.
    #[tokio::test]
    async fn an_outcome_entry_gains_its_detail_once() {
        let (_d, s) = store().await;
        let t = "2025-01-01T00:00:00.000000Z";
        let some = |o: &str, d: Option<&str>| Some((o.to_string(), d.map(str::to_string)));
        assert_eq!(s.get_outcome("k", true).await.unwrap(), None);
        s.put_outcome("k", "{\"a\":1}", None, t).await.unwrap();
        assert_eq!(
            s.get_outcome("k", true).await.unwrap(),
            some("{\"a\":1}", None)
        );
        s.put_outcome("k", "{\"a\":2}", Some("[1]"), t)
            .await
            .unwrap();
        assert_eq!(
            s.get_outcome("k", true).await.unwrap(),
            some("{\"a\":1}", Some("[1]"))
        );
        s.put_outcome("k", "{\"a\":3}", Some("[2]"), t)
            .await
            .unwrap();
        s.put_outcome("k", "{\"a\":4}", None, t).await.unwrap();
        assert_eq!(
            s.get_outcome("k", true).await.unwrap(),
            some("{\"a\":1}", Some("[1]"))
        );
        assert_eq!(
            s.get_outcome("k", false).await.unwrap(),
            some("{\"a\":1}", None)
        );
    }
}
