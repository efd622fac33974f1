//! Fixtures for the store's contract tests: a store on a fresh SQLite file or on a fresh
//! PostgreSQL database, and timestamps as the store writes them.
#![allow(dead_code)]

pub mod pg;

use pontoon::store::SqlStore;
use pontoon::store::postgres::Postgres;
use pontoon::store::sqlite::Sqlite;

/// A store and what keeps its database alive.
pub struct Fixture<B> {
    pub store: std::sync::Arc<SqlStore<B>>,
    _dir: tempfile::TempDir,
}

pub async fn fixture_sqlite() -> Fixture<Sqlite> {
    let dir = tempfile::tempdir().unwrap();
    let url = format!("sqlite://{}", dir.path().join("t.db").display());
    Fixture {
        store: std::sync::Arc::new(pontoon::store::SqliteStore::open(&url).await.unwrap()),
        _dir: dir,
    }
}

/// A store on a fresh database of the test binary's PostgreSQL server (`None`: skipped, see
/// [`pg`]).
pub async fn fixture_pg() -> Option<Fixture<Postgres>> {
    let url = pg::fresh_database().await?;
    Some(Fixture {
        store: std::sync::Arc::new(pontoon::store::PgStore::open(&url).await.unwrap()),
        _dir: tempfile::tempdir().unwrap(),
    })
}

/// `secs` seconds after 2025-01-01T00:00:00Z, as the store writes times.
pub fn iso(secs: i64) -> String {
    let t0 = chrono::DateTime::parse_from_rfc3339("2025-01-01T00:00:00Z")
        .unwrap()
        .with_timezone(&chrono::Utc);
    pontoon::store::timestamp(t0 + chrono::Duration::seconds(secs))
}
