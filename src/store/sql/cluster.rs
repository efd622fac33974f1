//! What several nodes on one database share besides the queue: the node table, the signing
//! keys' public halves, and (PostgreSQL) the per-key rate limit.

use super::*;

impl<B: Backend> SqlStore<B> {
    pub(super) async fn register_node_row(&self, n: &NodeRecord) -> StoreResult<()> {
        self.db
            .w()
            .execute(
                q(
                    "INSERT INTO nodes (id, role, build, hostname, pid, addr, workers, \
                   signing_key_id, started_at, heartbeat_at) \
                   VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10)",
                )
                .bind(&n.id)
                .bind(&n.role)
                .bind(&n.build)
                .bind(&n.hostname)
                .bind(n.pid)
                .bind(&n.addr)
                .bind(n.workers)
                .bind(&n.signing_key_id)
                .bind(&n.started_at)
                .bind(&n.heartbeat_at),
            )
            .await?;
        Ok(())
    }

    pub(super) async fn heartbeat_node_row(&self, id: &str, now: &str) -> StoreResult<bool> {
        Ok(self
            .db
            .w()
            .execute(
                q("UPDATE nodes SET heartbeat_at = $1 WHERE id = $2 AND stopped_at IS NULL")
                    .bind(now)
                    .bind(id),
            )
            .await?
            == 1)
    }

    pub(super) async fn stop_node_row(&self, id: &str, now: &str) -> StoreResult<()> {
        self.db
            .w()
            .execute(
                q("UPDATE nodes SET stopped_at = $1, heartbeat_at = $1 WHERE id = $2")
                    .bind(now)
                    .bind(id),
            )
            .await?;
        Ok(())
    }

    pub(super) async fn live_node_rows(
        &self,
        since: &str,
        limit: i64,
    ) -> StoreResult<Vec<NodeRecord>> {
        self.db
            .r()
            .all(
                q(
                    "SELECT * FROM nodes WHERE stopped_at IS NULL AND heartbeat_at >= $1 \
                   ORDER BY started_at, id LIMIT $2",
                )
                .bind(since)
                .bind(limit),
            )
            .await
    }

    pub(super) async fn held_unit_rows(&self, node_id: &str) -> StoreResult<Vec<HeldUnit>> {
        // A node id is hex; the prefix has no LIKE wildcards.
        let prefix = format!("{node_id}/%");
        self.db
            .r()
            .all(
                q(
                    "SELECT 'assessment' AS kind, id, CAST(NULL AS BIGINT) AS line_index, \
                   lease_owner, lease_expires_at, attempts FROM assessments \
                   WHERE status = 'running' AND lease_owner LIKE $1 \
                   UNION ALL \
                   SELECT 'line' AS kind, study_id AS id, line_index, lease_owner, \
                   lease_expires_at, attempts FROM study_lines \
                   WHERE status = 'running' AND lease_owner LIKE $1 \
                   ORDER BY lease_owner",
                )
                .bind(&prefix),
            )
            .await
    }

    pub(super) async fn purge_node_rows(&self, before: &str) -> StoreResult<u64> {
        self.db
            .w()
            .execute(q("DELETE FROM nodes WHERE heartbeat_at < $1").bind(before))
            .await
    }

    pub(super) async fn register_key_row(
        &self,
        k: &SigningKeyRecord,
    ) -> StoreResult<SigningKeyRecord> {
        let mut tx = self.db.begin().await?;
        tx.execute(
            q(
                "INSERT INTO signing_keys (key_id, public_key, created_at, created_by) \
               VALUES ($1, $2, $3, $4) ON CONFLICT (key_id) DO NOTHING",
            )
            .bind(&k.key_id)
            .bind(&k.public_key)
            .bind(&k.created_at)
            .bind(&k.created_by),
        )
        .await?;
        let row: SigningKeyRecord = tx
            .one(q("SELECT * FROM signing_keys WHERE key_id = $1").bind(&k.key_id))
            .await?;
        tx.commit().await?;
        Ok(row)
    }

    pub(super) async fn key_row(&self, key_id: &str) -> StoreResult<Option<SigningKeyRecord>> {
        self.db
            .r()
            .optional(q("SELECT * FROM signing_keys WHERE key_id = $1").bind(key_id))
            .await
    }

    pub(super) async fn valid_key_rows(
        &self,
        now: &str,
        limit: i64,
    ) -> StoreResult<Vec<SigningKeyRecord>> {
        self.db
            .r()
            .all(
                q(
                    "SELECT * FROM signing_keys k WHERE k.revoked_at IS NULL AND \
                   (k.retired_at IS NULL OR EXISTS (SELECT 1 FROM permits p \
                   WHERE p.signing_key_id = k.key_id AND p.valid_until > $1 \
                   AND p.revoked_at IS NULL)) ORDER BY k.created_at DESC, k.key_id LIMIT $2",
                )
                .bind(now)
                .bind(limit),
            )
            .await
    }

    /// Set `column` (`retired_at` or `revoked_at`) of a key not yet retired (revoked), with an
    /// audit row `action`.
    pub(super) async fn mark_key(
        &self,
        key_id: &str,
        now: &str,
        actor: &str,
        column: &str,
        action: AuditAction,
    ) -> StoreResult<bool> {
        let query = if column == "revoked_at" {
            q(
                "UPDATE signing_keys SET revoked_at = $1, revoked_by = $2 WHERE key_id = $3 \
               AND revoked_at IS NULL",
            )
            .bind(now)
            .bind(actor)
        } else {
            q("UPDATE signing_keys SET retired_at = $1 WHERE key_id = $2 AND retired_at IS NULL")
                .bind(now)
        };
        let mut tx = self.db.begin().await?;
        let n = tx.execute(query.bind(key_id)).await?;
        if n == 1 {
            audit(
                &mut tx,
                now,
                actor,
                action,
                AuditTarget::SigningKey,
                key_id,
                None,
            )
            .await?;
        }
        tx.commit().await?;
        Ok(n == 1)
    }
}
