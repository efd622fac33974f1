//! The PostgreSQL adapter, for a deployment of several nodes on one database: one pool for
//! reads and writes (PostgreSQL's MVCC serves both), `BEGIN` for a write transaction with row
//! locks where it reads before it writes (`FOR UPDATE`), claims with `FOR UPDATE … SKIP
//! LOCKED` (concurrent workers take different rows without waiting for each other), an
//! advisory transaction lock around each admission (count and insert are one step across
//! nodes) and around upkeep's lease expiry (one node at a time does it), and `NOTIFY
//! pontoon_work` in every transaction that queues work, which a listener per node turns into
//! a wake-up of its idle workers ([`Postgres::listen`]). Migrations in
//! `migrations/postgres/` (the SQLite schema's dialect twin) run on [`PgStore::open`] under
//! sqlx's advisory lock, so nodes starting at once on a fresh database migrate it once.
//! The store's SQL is `super::sql`'s.

use std::str::FromStr;
use std::sync::Arc;
use std::time::Duration;

use async_trait::async_trait;
use sqlx::postgres::{PgConnectOptions, PgListener, PgPool, PgPoolOptions};

use super::db::{Backend, Dialect, Exec, Q};
use super::{SqlStore, StoreResult};

/// The migrations compiled into this binary.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations/postgres");

/// The channel `NOTIFY` wakes idle workers on.
pub const WORK_CHANNEL: &str = "pontoon_work";

/// Advisory lock keys (one namespace: the two halves of "pontoon" in ASCII).
const ADMISSION_LOCK: i64 = 0x706f_6e74_6f6f_6e01;
const UPKEEP_LOCK: i64 = 0x706f_6e74_6f6f_6e02;

super::db::exec_for!(sqlx::Postgres, PgPool);

/// The PostgreSQL backend: its pool.
pub struct Postgres {
    pub pool: PgPool,
}

/// The store on a PostgreSQL database.
pub type PgStore = SqlStore<Postgres>;

/// See [`PgStore::open`].
const IDLE_IN_TRANSACTION: &str = "10s";

/// Connections a node opens at most: its workers' writes and heartbeats, its HTTP handlers'
/// reads, its listener (which holds one of its own).
const MAX_CONNECTIONS: u32 = 32;

impl PgStore {
    /// Connect and migrate. Every connection this node opens has PostgreSQL end a transaction
    /// it leaves idle for [`IDLE_IN_TRANSACTION`] (the store's transactions take milliseconds):
    /// a node cut off from the database mid-transaction releases its row locks then, instead of
    /// holding them until TCP notices.
    pub async fn open(url: &str) -> StoreResult<Self> {
        let opts = PgConnectOptions::from_str(url)?
            .options([("idle_in_transaction_session_timeout", IDLE_IN_TRANSACTION)]);
        let pool = PgPoolOptions::new()
            .max_connections(MAX_CONNECTIONS)
            .acquire_timeout(Duration::from_secs(30))
            .connect_with(opts)
            .await?;
        MIGRATOR.run(&pool).await?;
        Ok(SqlStore::new(Postgres { pool }))
    }
}

/// Listen on [`WORK_CHANNEL`] and wake this node's idle workers at each notification, until
/// the pool closes. A lost connection is reopened (notifications sent meanwhile are missed;
/// the workers' idle poll picks that work up).
fn listen(pool: PgPool, wake: Arc<tokio::sync::Notify>) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        loop {
            if pool.is_closed() {
                return;
            }
            let mut listener = match PgListener::connect_with(&pool).await {
                Ok(l) => l,
                Err(e) => {
                    tracing::warn!(error = %e, "work listener cannot connect; retrying");
                    tokio::time::sleep(Duration::from_secs(1)).await;
                    continue;
                }
            };
            if let Err(e) = listener.listen(WORK_CHANNEL).await {
                tracing::warn!(error = %e, "LISTEN failed; retrying");
                tokio::time::sleep(Duration::from_secs(1)).await;
                continue;
            }
            loop {
                match listener.try_recv().await {
                    Ok(Some(_)) => {
                        // Every idle worker races for the new work (the losers find none
                        // and wait again); the stored permit covers a worker on its way
                        // to waiting.
                        wake.notify_waiters();
                        wake.notify_one();
                    }
                    // The connection dropped: the listener reconnects on the next call.
                    Ok(None) => continue,
                    Err(e) => {
                        tracing::warn!(error = %e, "work listener failed; reconnecting");
                        tokio::time::sleep(Duration::from_secs(1)).await;
                        break;
                    }
                }
            }
        }
    })
}

#[async_trait]
impl Backend for Postgres {
    type Tx = Txn;
    const DIALECT: Dialect = Dialect::Postgres;
    const FOR_UPDATE: &'static str = " FOR UPDATE";
    fn skip_locked(of: &str) -> String {
        format!(" FOR UPDATE OF {of} SKIP LOCKED")
    }
    fn expected_schema_version() -> Option<i64> {
        MIGRATOR.iter().map(|m| m.version).max()
    }
    fn w(&self) -> impl Exec + '_ {
        OnPool(&self.pool)
    }
    fn r(&self) -> impl Exec + '_ {
        OnPool(&self.pool)
    }
    async fn begin(&self) -> StoreResult<Txn> {
        Ok(Txn(self.pool.begin().await?))
    }
    async fn serialize_admissions(tx: &mut Txn) -> StoreResult<()> {
        tx.execute(super::db::q("SELECT pg_advisory_xact_lock($1)").bind(ADMISSION_LOCK))
            .await?;
        Ok(())
    }
    async fn try_lock_upkeep(tx: &mut Txn) -> StoreResult<bool> {
        tx.scalar(super::db::q("SELECT pg_try_advisory_xact_lock($1)").bind(UPKEEP_LOCK))
            .await
    }
    async fn notify_work(tx: &mut Txn) -> StoreResult<()> {
        tx.execute(super::db::q("SELECT pg_notify($1, '')").bind(WORK_CHANNEL))
            .await?;
        Ok(())
    }
    fn listen(&self, wake: Arc<tokio::sync::Notify>) -> Option<tokio::task::JoinHandle<()>> {
        Some(listen(self.pool.clone(), wake))
    }
    /// The generic cell rate algorithm (the token bucket of `auth::RateLimiter` as one row
    /// per key): each key's theoretical arrival time `tat`; a request at `t` is allowed while
    /// `max(tat, t) ≤ t + τ`, τ = (burst − 1)/rate, and moves `tat` on by 1/rate — one
    /// statement, so every API node draws from the same bucket.
    async fn take_rate_token(
        &self,
        key: &str,
        per_s: f64,
        burst: f64,
        now_s: f64,
    ) -> StoreResult<Option<Result<(), f64>>> {
        let interval = 1.0 / per_s;
        let tau = (burst.max(1.0) - 1.0) * interval;
        let taken: Option<(f64,)> = self
            .w()
            .optional(
                super::db::q(
                    "INSERT INTO rate_buckets (key_id, tat_s) VALUES ($1, $2 + $3) \
                     ON CONFLICT (key_id) DO UPDATE \
                     SET tat_s = GREATEST(rate_buckets.tat_s, $2) + $3 \
                     WHERE GREATEST(rate_buckets.tat_s, $2) <= $2 + $4 RETURNING tat_s",
                )
                .bind(key)
                .bind(now_s)
                .bind(interval)
                .bind(tau),
            )
            .await?;
        if taken.is_some() {
            return Ok(Some(Ok(())));
        }
        let tat: f64 = self
            .r()
            .scalar(super::db::q("SELECT tat_s FROM rate_buckets WHERE key_id = $1").bind(key))
            .await?;
        Ok(Some(Err((tat - (now_s + tau)).max(0.0))))
    }
    async fn close(&self) {
        self.pool.close().await;
    }
}
