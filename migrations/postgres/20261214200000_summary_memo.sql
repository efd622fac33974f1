-- PostgreSQL dialect of ../20261214200000_summary_memo.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- Finished assessments of capacity studies by the content hash of their plan (every planned
-- case's resolved scenario in plan order, the request as submitted and made explicit) and the
-- solver build (jobs::cache): the planner's summary, so a repeated study does not re-read
-- every crossing's outcome. Forgotten with the outcome cache.
CREATE TABLE summary_memo (
    key          TEXT PRIMARY KEY,
    summary_json TEXT NOT NULL,
    created_at   TEXT NOT NULL
);
