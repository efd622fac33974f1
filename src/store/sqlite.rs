//! The SQLite adapter: WAL journal, `synchronous=NORMAL`, a busy timeout, one writer
//! connection (SQLite allows one writer at a time; queueing in the pool beats `SQLITE_BUSY`
//! retries) and a pool of read-only connections. Write transactions start with
//! `BEGIN IMMEDIATE`, so they take the write lock up front and cannot fail half-way on a lock
//! upgrade; holding the whole database, they need no row locks, and an admission's count and
//! insert are one step. Migrations in `migrations/` run on [`SqliteStore::open`] under a lock
//! file beside the database, so several processes started at once on a fresh file migrate it
//! once. The store's SQL is `super::sql`'s.

use std::str::FromStr;
use std::time::Duration;

use async_trait::async_trait;
use sqlx::sqlite::{
    SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous,
};

use super::db::{Backend, Dialect, Exec, Q};
use super::{SqlStore, StoreError, StoreResult};

/// The migrations compiled into this binary.
pub static MIGRATOR: sqlx::migrate::Migrator = sqlx::migrate!("./migrations");

super::db::exec_for!(sqlx::Sqlite, SqlitePool);

/// The SQLite backend: its two pools.
pub struct Sqlite {
    pub writer: SqlitePool,
    pub readers: SqlitePool,
}

/// The store on a SQLite file.
pub type SqliteStore = SqlStore<Sqlite>;

impl SqliteStore {
    /// Open (creating the file if missing) and migrate.
    pub async fn open(url: &str) -> StoreResult<Self> {
        let base = SqliteConnectOptions::from_str(url)?
            .journal_mode(SqliteJournalMode::Wal)
            .synchronous(SqliteSynchronous::Normal)
            .busy_timeout(Duration::from_secs(10))
            .foreign_keys(true);
        // The first connection of a fresh file switches it to WAL and the migrations create
        // its tables: both under the lock, so a second process starting at once waits for
        // them instead of finding the file locked or half made.
        let lock = setup_lock(url).await?;
        let writer = SqlitePoolOptions::new()
            .max_connections(1)
            .min_connections(1)
            .connect_with(base.clone().create_if_missing(true))
            .await?;
        let migrated = MIGRATOR.run(&writer).await;
        drop(lock);
        migrated?;
        let readers = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(base.read_only(true))
            .await?;
        Ok(SqlStore::new(Sqlite { writer, readers }))
    }
}

/// An exclusive lock on `<database>.migrate-lock`, held while a process opens and migrates
/// the file (SQLite's migrator takes no lock of its own: two processes starting at once on a
/// fresh file would both create the first tables, and one would exit). An in-memory database
/// has no second process.
async fn setup_lock(url: &str) -> StoreResult<Option<std::fs::File>> {
    let Some(db) = crate::config::database_file(url) else {
        return Ok(None);
    };
    let mut path = db.into_os_string();
    path.push(".migrate-lock");
    tokio::task::spawn_blocking(move || {
        let f = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)?;
        f.lock()?;
        Ok::<_, std::io::Error>(Some(f))
    })
    .await
    .map_err(|e| StoreError::Corrupt(format!("migration lock task: {e}")))?
    .map_err(|e| StoreError::Corrupt(format!("cannot lock the migration lock file: {e}")))
}

#[async_trait]
impl Backend for Sqlite {
    type Tx = Txn;
    const DIALECT: Dialect = Dialect::Sqlite;
    const FOR_UPDATE: &'static str = "";
    fn skip_locked(_of: &str) -> String {
        String::new()
    }
    fn expected_schema_version() -> Option<i64> {
        MIGRATOR.iter().map(|m| m.version).max()
    }
    fn w(&self) -> impl Exec + '_ {
        OnPool(&self.writer)
    }
    fn r(&self) -> impl Exec + '_ {
        OnPool(&self.readers)
    }
    async fn begin(&self) -> StoreResult<Txn> {
        Ok(Txn(self.writer.begin_with("BEGIN IMMEDIATE").await?))
    }
    async fn serialize_admissions(_tx: &mut Txn) -> StoreResult<()> {
        // BEGIN IMMEDIATE already holds the one write lock.
        Ok(())
    }
    async fn try_lock_upkeep(_tx: &mut Txn) -> StoreResult<bool> {
        Ok(true)
    }
    async fn notify_work(_tx: &mut Txn) -> StoreResult<()> {
        // Workers on this file poll (`idle_poll`); in this process a submission wakes them.
        Ok(())
    }
    /// Close both pools (checkpoints the WAL).
    async fn close(&self) {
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
