//! One query layer over both databases, so the store's SQL and logic are written once
//! (`store/sql/`) and each adapter supplies only its connections and a few dialect words.
//!
//! A query is its SQL in the subset SQLite and PostgreSQL share — `$1`-style placeholders
//! (sqlx binds `$N` on SQLite too), `TRUE`/`FALSE`, `CASE` instead of the two-argument
//! `MAX`/`MIN`, `CAST(SUM(…) AS BIGINT)`, `RETURNING`, `ON CONFLICT` — with its arguments
//! ([`Q`]). An [`Exec`] runs it on a pool or inside a transaction and decodes rows with
//! their `sqlx::FromRow` impls, which every record type derives for both row types.
//! [`Backend`] is what an adapter implements: its write and read executors, a write
//! transaction (SQLite: `BEGIN IMMEDIATE` on the one writer; PostgreSQL: `BEGIN`, with row
//! locks where a transaction reads before it writes), and the dialect's locking clauses.

use std::borrow::Cow;

use async_trait::async_trait;
use sqlx::postgres::PgRow;
use sqlx::sqlite::SqliteRow;

use super::StoreResult;

/// One bound value.
#[derive(Debug, Clone, Copy)]
pub enum Arg<'a> {
    Text(Option<&'a str>),
    Int(Option<i64>),
    Real(Option<f64>),
    Bool(Option<bool>),
}

/// What [`Q::bind`] accepts.
pub trait IntoArg<'a> {
    fn arg(self) -> Arg<'a>;
}

impl<'a> IntoArg<'a> for &'a str {
    fn arg(self) -> Arg<'a> {
        Arg::Text(Some(self))
    }
}
impl<'a> IntoArg<'a> for &'a String {
    fn arg(self) -> Arg<'a> {
        Arg::Text(Some(self))
    }
}
impl<'a> IntoArg<'a> for Option<&'a str> {
    fn arg(self) -> Arg<'a> {
        Arg::Text(self)
    }
}
impl<'a> IntoArg<'a> for &'a Option<String> {
    fn arg(self) -> Arg<'a> {
        Arg::Text(self.as_deref())
    }
}
impl<'a> IntoArg<'a> for i64 {
    fn arg(self) -> Arg<'a> {
        Arg::Int(Some(self))
    }
}
impl<'a> IntoArg<'a> for Option<i64> {
    fn arg(self) -> Arg<'a> {
        Arg::Int(self)
    }
}
impl<'a> IntoArg<'a> for f64 {
    fn arg(self) -> Arg<'a> {
        Arg::Real(Some(self))
    }
}
impl<'a> IntoArg<'a> for Option<f64> {
    fn arg(self) -> Arg<'a> {
        Arg::Real(self)
    }
}
impl<'a> IntoArg<'a> for bool {
    fn arg(self) -> Arg<'a> {
        Arg::Bool(Some(self))
    }
}

/// A query: SQL with `$N` placeholders and its arguments in order.
#[derive(Debug, Clone)]
pub struct Q<'a> {
    pub(crate) sql: Cow<'static, str>,
    pub(crate) args: Vec<Arg<'a>>,
}

/// A query with a fixed text.
pub fn q<'a>(sql: &'static str) -> Q<'a> {
    Q {
        sql: Cow::Borrowed(sql),
        args: Vec::new(),
    }
}

/// A query whose text was composed at run time from fixed fragments (never from input).
pub fn qf<'a>(sql: String) -> Q<'a> {
    Q {
        sql: Cow::Owned(sql),
        args: Vec::new(),
    }
}

impl<'a> Q<'a> {
    pub fn bind(mut self, a: impl IntoArg<'a>) -> Self {
        self.args.push(a.arg());
        self
    }
    pub fn sql(&self) -> &str {
        &self.sql
    }
    /// Debug builds: every argument has its placeholder and every placeholder its argument
    /// (SQLite would bind a missing one as NULL and ignore an extra one silently).
    pub(crate) fn check_arity(&self) {
        debug_assert_eq!(
            highest_placeholder(&self.sql),
            self.args.len(),
            "placeholders and arguments of: {}",
            self.sql
        );
    }
}

/// The highest `$N` outside single-quoted literals.
fn highest_placeholder(sql: &str) -> usize {
    let (mut max, mut quoted) = (0, false);
    let b = sql.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'\'' => quoted = !quoted,
            b'$' if !quoted => {
                let digits = b[i + 1..].iter().take_while(|c| c.is_ascii_digit()).count();
                if let Ok(n) = sql[i + 1..i + 1 + digits].parse::<usize>() {
                    max = max.max(n);
                }
                i += digits;
            }
            _ => {}
        }
        i += 1;
    }
    max
}

/// Rows every adapter can decode (the record types derive `sqlx::FromRow`; tuples of
/// `String`, `i64`, `f64`, `bool` and their options decode on both).
pub trait FromRows:
    for<'r> sqlx::FromRow<'r, SqliteRow> + for<'r> sqlx::FromRow<'r, PgRow> + Send + Unpin + 'static
{
}
impl<T> FromRows for T where
    T: for<'r> sqlx::FromRow<'r, SqliteRow>
        + for<'r> sqlx::FromRow<'r, PgRow>
        + Send
        + Unpin
        + 'static
{
}

/// Something queries run on: a pool or an open transaction.
#[async_trait]
pub trait Exec: Send {
    /// Rows affected.
    async fn execute(&mut self, q: Q<'_>) -> StoreResult<u64>;
    async fn all<T: FromRows>(&mut self, q: Q<'_>) -> StoreResult<Vec<T>>;
    async fn optional<T: FromRows>(&mut self, q: Q<'_>) -> StoreResult<Option<T>>;
    async fn one<T: FromRows>(&mut self, q: Q<'_>) -> StoreResult<T> {
        self.optional(q)
            .await?
            .ok_or(super::StoreError::Database(sqlx::Error::RowNotFound))
    }
    /// The first column of the one row.
    async fn scalar<T>(&mut self, q: Q<'_>) -> StoreResult<T>
    where
        (T,): FromRows,
        T: Send,
    {
        Ok(self.one::<(T,)>(q).await?.0)
    }
}

/// An open write transaction.
#[async_trait]
pub trait Tx: Exec {
    async fn commit(self) -> StoreResult<()>;
    async fn rollback(self) -> StoreResult<()>;
}

/// Which SQL dialect an adapter speaks, for the few statements that differ.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dialect {
    Sqlite,
    Postgres,
}

/// What an adapter provides.
#[async_trait]
pub trait Backend: Send + Sync + 'static {
    type Tx: Tx;
    const DIALECT: Dialect;
    /// Appended to a `SELECT` that reads a row the same transaction then changes: nothing on
    /// SQLite (its write transaction holds the whole database), `FOR UPDATE` on PostgreSQL.
    const FOR_UPDATE: &'static str;
    /// Appended to the `SELECT` that picks a queued unit to claim (locking the rows of table
    /// or alias `of`): ` FOR UPDATE OF of SKIP LOCKED` on PostgreSQL, so concurrent claims
    /// take different rows without waiting for each other; nothing on SQLite.
    fn skip_locked(of: &str) -> String;
    /// The newest migration this build carries.
    fn expected_schema_version() -> Option<i64>;
    /// The executor for single-statement writes.
    fn w(&self) -> impl Exec + '_;
    /// The executor for reads.
    fn r(&self) -> impl Exec + '_;
    /// A write transaction.
    async fn begin(&self) -> StoreResult<Self::Tx>;
    /// Inside `tx`: wait until no other admission (a submission's count-then-insert) runs.
    async fn serialize_admissions(tx: &mut Self::Tx) -> StoreResult<()>;
    /// Inside `tx`: `false` if another node's upkeep holds the upkeep lock (skip this pass).
    async fn try_lock_upkeep(tx: &mut Self::Tx) -> StoreResult<bool>;
    /// Inside `tx`: tell idle workers on every node that work was queued (at commit).
    async fn notify_work(tx: &mut Self::Tx) -> StoreResult<()>;
    /// Wake `wake`'s waiters whenever any node queues work (PostgreSQL: `LISTEN`); `None`
    /// where workers poll.
    fn listen(
        &self,
        wake: std::sync::Arc<tokio::sync::Notify>,
    ) -> Option<tokio::task::JoinHandle<()>> {
        let _ = wake;
        None
    }
    /// The rate limit shared by every node (see `Store::take_rate_token`); `None` where the
    /// process keeps it.
    async fn take_rate_token(
        &self,
        key: &str,
        per_s: f64,
        burst: f64,
        now_s: f64,
    ) -> StoreResult<Option<Result<(), f64>>> {
        let _ = (key, per_s, burst, now_s);
        Ok(None)
    }
    /// Close the pools.
    async fn close(&self);
}

/// `Exec` for one database's pools and transactions.
macro_rules! exec_for {
    ($db:ty, $pool:ty) => {
        fn build<'q>(
            q: Q<'q>,
        ) -> sqlx::query::Query<'static, $db, <$db as sqlx::Database>::Arguments> {
            q.check_arity();
            let mut query = sqlx::query(sqlx::AssertSqlSafe(q.sql));
            for a in q.args {
                query = match a {
                    $crate::store::db::Arg::Text(v) => query.bind(v),
                    $crate::store::db::Arg::Int(v) => query.bind(v),
                    $crate::store::db::Arg::Real(v) => query.bind(v),
                    $crate::store::db::Arg::Bool(v) => query.bind(v),
                };
            }
            query
        }

        fn build_as<'q, T: $crate::store::db::FromRows>(
            q: Q<'q>,
        ) -> sqlx::query::Map<
            'static,
            $db,
            impl FnMut(<$db as sqlx::Database>::Row) -> Result<T, sqlx::Error> + Send,
            <$db as sqlx::Database>::Arguments,
        > {
            build(q).try_map(|row| <T as sqlx::FromRow<_>>::from_row(&row))
        }

        /// A pool as an executor.
        pub struct OnPool<'p>(pub &'p $pool);

        #[async_trait::async_trait]
        impl $crate::store::db::Exec for OnPool<'_> {
            async fn execute(&mut self, q: Q<'_>) -> StoreResult<u64> {
                Ok(build(q).execute(self.0).await?.rows_affected())
            }
            async fn all<T: $crate::store::db::FromRows>(
                &mut self,
                q: Q<'_>,
            ) -> StoreResult<Vec<T>> {
                Ok(build_as::<T>(q).fetch_all(self.0).await?)
            }
            async fn optional<T: $crate::store::db::FromRows>(
                &mut self,
                q: Q<'_>,
            ) -> StoreResult<Option<T>> {
                Ok(build_as::<T>(q).fetch_optional(self.0).await?)
            }
        }

        /// A write transaction.
        pub struct Txn(pub sqlx::Transaction<'static, $db>);

        #[async_trait::async_trait]
        impl $crate::store::db::Exec for Txn {
            async fn execute(&mut self, q: Q<'_>) -> StoreResult<u64> {
                Ok(build(q).execute(&mut *self.0).await?.rows_affected())
            }
            async fn all<T: $crate::store::db::FromRows>(
                &mut self,
                q: Q<'_>,
            ) -> StoreResult<Vec<T>> {
                Ok(build_as::<T>(q).fetch_all(&mut *self.0).await?)
            }
            async fn optional<T: $crate::store::db::FromRows>(
                &mut self,
                q: Q<'_>,
            ) -> StoreResult<Option<T>> {
                Ok(build_as::<T>(q).fetch_optional(&mut *self.0).await?)
            }
        }

        #[async_trait::async_trait]
        impl $crate::store::db::Tx for Txn {
            async fn commit(self) -> StoreResult<()> {
                Ok(self.0.commit().await?)
            }
            async fn rollback(self) -> StoreResult<()> {
                Ok(self.0.rollback().await?)
            }
        }
    };
}
pub(crate) use exec_for;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_are_counted_outside_literals() {
        assert_eq!(highest_placeholder("SELECT 1"), 0);
        assert_eq!(highest_placeholder("SELECT $2, $1 WHERE a = $1"), 2);
        assert_eq!(
            highest_placeholder("SELECT '$9', json_set(x, '$.a', $3)"),
            3
        );
        assert_eq!(highest_placeholder("SELECT $12, $3"), 12);
        q("SELECT $1, $2").bind(1i64).bind("a").check_arity();
    }

    #[test]
    #[should_panic(expected = "placeholders and arguments")]
    fn an_argument_without_its_placeholder_is_caught() {
        q("INSERT INTO t (a) VALUES ($1)")
            .bind(1i64)
            .bind(2i64)
            .check_arity();
    }
}
