//! The capacity-study side of the store: studies, their lines (the unit a worker claims under
//! the one lease protocol, `super::lease`), the outcome cache, and the permit-bearing
//! assessments a finished study writes. A supertrait of `Store`, so `Arc<dyn Store>` has these
//! methods too; `super::sql` implements it once for both adapters.

use async_trait::async_trait;

use super::{
    Admission, Cursor, IdempotentResponse, NewAssessment, PermitRecord, Status, StoreResult,
};

#[derive(Debug, Clone)]
pub struct NewStudy {
    pub id: String,
    pub request_json: String,
    pub bridge_spec_json: Option<String>,
    pub bridge_key: String,
    pub line_count: i64,
    /// Each line's expected crossings (`study::expected_cases`), by line index: what its
    /// owner holds while the line is not done.
    pub line_case_estimates: Vec<u64>,
    pub created_at: String,
    pub created_by: Option<String>,
}

#[derive(Debug, Clone, sqlx::FromRow)]
pub struct StudyRecord {
    pub id: String,
    pub status: String,
    pub request_json: String,
    pub bridge_spec_json: Option<String>,
    pub bridge_key: String,
    pub line_count: i64,
    pub lines_done: i64,
    pub cancel_requested: bool,
    pub error: Option<String>,
    pub result_json: Option<String>,
    pub cases_solved: i64,
    pub cases_reused: i64,
    /// Σ of the lines' expected crossings.
    pub cases_expected: i64,
    /// Crossings towards it: a finished line's whole estimate, a running line's count at its
    /// last heartbeat (at most its estimate).
    pub cases_progressed: i64,
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub updated_at: String,
    pub created_by: Option<String>,
}

impl StudyRecord {
    pub fn status(&self) -> Status {
        Status::parse(&self.status).unwrap_or(Status::Failed)
    }
}

/// One permit a finished study issues, with the assessment it rests on (the study's
/// assessment at the permitted speed, stored as a succeeded assessment).
#[derive(Debug, Clone)]
pub struct StudyPermitRow {
    pub assessment: NewAssessment,
    pub summary_json: String,
    pub permit: PermitRecord,
}

#[derive(Debug, Clone, Default)]
pub struct StudyFilter {
    pub status: Option<String>,
    pub bridge: Option<String>,
    pub after: Option<Cursor>,
    pub limit: i64,
}

#[derive(Debug, Clone)]
pub enum StudyCancel {
    Cancelled(StudyRecord),
    Finished(StudyRecord),
    NotFound,
}

#[async_trait]
pub trait StudyStore: Send + Sync + 'static {
    // --- the outcome cache ---------------------------------------------------------------
    /// The outcome stored under `key` without its detail, and with it the detail's JSON when
    /// `with_detail` and the entry has one (`fem::OutcomeDetail`; `jobs::cache`).
    async fn get_outcome(
        &self,
        key: &str,
        with_detail: bool,
    ) -> StoreResult<Option<(String, Option<String>)>>;
    /// Insert the outcome without its detail and, when given, the detail. A second insert of
    /// one key keeps the first outcome (both are the same) and only adds a detail the entry
    /// lacked.
    async fn put_outcome(
        &self,
        key: &str,
        outcome_json: &str,
        detail_json: Option<&str>,
        now: &str,
    ) -> StoreResult<()>;
    /// The planner summary memoised for a study assessment's plan key (`jobs::cache`).
    async fn get_summary_memo(&self, key: &str) -> StoreResult<Option<String>>;
    /// Insert (a second insert of one key keeps the first: both are the same summary).
    async fn put_summary_memo(&self, key: &str, summary_json: &str, now: &str) -> StoreResult<()>;
    /// Upkeep: forget outcomes and memoised summaries stored before `before` (the cache is
    /// bounded by the result retention; a forgotten crossing is solved again when next
    /// needed). Returns the outcomes and summaries forgotten.
    async fn purge_outcomes(&self, before: &str) -> StoreResult<u64>;

    // --- submission and reads ------------------------------------------------------------
    /// The study, its `line_count` queued lines, its audit row and idempotency record, in one
    /// transaction, if it fits `admission` (as [`super::Store::create_assessment`]).
    async fn create_study(
        &self,
        s: &NewStudy,
        idempotent: Option<&IdempotentResponse>,
        admission: &Admission,
    ) -> StoreResult<()>;
    async fn get_study(&self, id: &str) -> StoreResult<Option<StudyRecord>>;
    async fn list_studies(&self, f: &StudyFilter) -> StoreResult<Vec<StudyRecord>>;
    /// The most recently finished succeeded study of `bridge_key`.
    async fn latest_study_for_bridge(&self, bridge_key: &str) -> StoreResult<Option<StudyRecord>>;
    /// [`Self::latest_study_for_bridge`] of each of `bridge_keys` at once (a map page's
    /// bridges), in no particular order; a bridge with none has no row.
    async fn latest_studies_for_bridges(
        &self,
        bridge_keys: &[String],
    ) -> StoreResult<Vec<StudyRecord>>;
    /// A queued or running study → cancelled at once (running lines see it on their next
    /// heartbeat and write nothing).
    async fn cancel_study(&self, id: &str, now: &str, actor: &str) -> StoreResult<StudyCancel>;

    // --- completion --------------------------------------------------------------------
    /// A running study whose lines are all done but which is not completed yet (its completing
    /// worker stopped): any worker may complete it.
    async fn study_awaiting_completion(&self) -> StoreResult<Option<String>>;
    /// The `result_json` of every done line, by line index.
    async fn line_results(&self, study_id: &str) -> StoreResult<Vec<(i64, String)>>;
    /// Mark a running study succeeded with its result, and write its permits (each with its
    /// assessment) in the same transaction. `false` (nothing written) unless it was running.
    async fn complete_study(
        &self,
        id: &str,
        now: &str,
        result_json: &str,
        permits: &[StudyPermitRow],
    ) -> StoreResult<bool>;
    /// Mark a running or queued study failed.
    async fn fail_study(&self, id: &str, now: &str, error: &str) -> StoreResult<bool>;
}
