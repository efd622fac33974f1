-- PostgreSQL dialect of ../20261214100000_studies.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- Capacity studies (issue 11): the study queue, its lines (one class × condition × current,
-- the unit a worker claims), and the outcome cache shared by studies and assessments.

-- One row per POST /v1/capacity-studies.
CREATE TABLE studies (
    id               TEXT PRIMARY KEY,
    status           TEXT NOT NULL
                     CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    request_json     TEXT NOT NULL,
    -- Snapshot of a named bridge's spec at submission (NULL for presets and inline bridges).
    bridge_spec_json TEXT,
    bridge_key       TEXT NOT NULL,
    line_count       BIGINT NOT NULL,
    lines_done       BIGINT NOT NULL DEFAULT 0,
    cancel_requested BOOLEAN NOT NULL DEFAULT FALSE,
    error            TEXT,
    -- study::StudyResult as JSON once succeeded.
    result_json      TEXT,
    cases_solved     BIGINT NOT NULL DEFAULT 0,
    cases_reused     BIGINT NOT NULL DEFAULT 0,
    created_at       TEXT NOT NULL,
    started_at       TEXT,
    finished_at      TEXT,
    updated_at       TEXT NOT NULL,
    created_by       TEXT
);
CREATE INDEX studies_list ON studies (created_at, id);
CREATE INDEX studies_card ON studies (bridge_key, status, finished_at);

-- The lines of a study: claimed one at a time by any worker (a lease, like a job), so a
-- study's lines run in parallel across the pool; a finished line keeps its result through a
-- restart.
CREATE TABLE study_lines (
    study_id         TEXT NOT NULL REFERENCES studies (id),
    line_index       BIGINT NOT NULL,
    status           TEXT NOT NULL CHECK (status IN ('queued', 'running', 'done')),
    attempts         BIGINT NOT NULL DEFAULT 0,
    lease_owner      TEXT,
    lease_expires_at TEXT,
    -- study::LineResult as JSON once done.
    result_json      TEXT,
    cases_solved     BIGINT NOT NULL DEFAULT 0,
    cases_reused     BIGINT NOT NULL DEFAULT 0,
    finished_at      TEXT,
    PRIMARY KEY (study_id, line_index)
);
CREATE INDEX study_lines_queue ON study_lines (status, study_id, line_index);
CREATE INDEX study_lines_lease ON study_lines (status, lease_expires_at);

-- Outcomes by the content hash of the fully resolved crossing and the solver build
-- (jobs::cache): reused across studies, assessments and restarts.
CREATE TABLE outcome_cache (
    key          TEXT PRIMARY KEY,
    outcome_json TEXT NOT NULL,
    created_at   TEXT NOT NULL
);
