-- PostgreSQL dialect of ../20250101000000_initial.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- Pontoon job-service schema. Timestamps are UTC RFC 3339 text with microseconds
-- ("2025-01-01T12:00:00.000000Z"), which sort lexically; SQL portable to Postgres except
-- the REAL/INTEGER affinities. `created_by` columns are reserved for API keys and roles.

-- Bridges registered through POST /v1/bridges. Presets live in code and are never stored.
-- Rows are immutable: permits refer to a bridge by id, so its properties must never change.
CREATE TABLE bridges (
    id            TEXT PRIMARY KEY,
    name          TEXT,
    spec_json     TEXT NOT NULL,
    resolved_json TEXT NOT NULL,
    created_at    TEXT NOT NULL,
    created_by    TEXT
);

-- The job queue: one row per POST /v1/assessments.
CREATE TABLE assessments (
    id               TEXT PRIMARY KEY,
    status           TEXT NOT NULL
                     CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    request_json     TEXT NOT NULL,
    -- Snapshot of a named bridge's spec at submission (NULL for inline bridges).
    bridge_spec_json TEXT,
    bridge_key       TEXT NOT NULL,
    vehicle_id       TEXT NOT NULL,
    vehicle_label    TEXT NOT NULL,
    vehicle_class    TEXT,
    convoy_count     BIGINT NOT NULL,
    spacing_m        DOUBLE PRECISION NOT NULL,
    speed_kmh        DOUBLE PRECISION,
    eccentricity_m   DOUBLE PRECISION NOT NULL,
    current_ms       DOUBLE PRECISION NOT NULL DEFAULT 0,
    verify_envelope  BOOLEAN NOT NULL,
    case_count       BIGINT NOT NULL,
    progress         DOUBLE PRECISION NOT NULL DEFAULT 0,
    -- Times a worker claimed the job.
    attempts         BIGINT NOT NULL DEFAULT 0,
    max_attempts     BIGINT NOT NULL DEFAULT 3,
    lease_owner      TEXT,
    lease_expires_at TEXT,
    cancel_requested BOOLEAN NOT NULL DEFAULT FALSE,
    error            TEXT,
    verdict          TEXT CHECK (verdict IN ('GO', 'NO-GO')),
    summary_json     TEXT,
    created_at       TEXT NOT NULL,
    started_at       TEXT,
    finished_at      TEXT,
    updated_at       TEXT NOT NULL,
    created_by       TEXT
);
CREATE INDEX assessments_queue ON assessments (status, created_at, id);
CREATE INDEX assessments_lease ON assessments (status, lease_expires_at);
CREATE INDEX assessments_list ON assessments (created_at, id);
CREATE INDEX assessments_bridge ON assessments (bridge_key, created_at);
CREATE INDEX assessments_verdict ON assessments (verdict, created_at);
CREATE INDEX assessments_vehicle ON assessments (vehicle_id, created_at);

-- One row per solved case of a succeeded assessment (case 0 is the requested crossing).
CREATE TABLE results (
    assessment_id         TEXT NOT NULL REFERENCES assessments (id),
    case_index            BIGINT NOT NULL,
    case_label            TEXT NOT NULL,
    governing             BOOLEAN NOT NULL,
    bridge_key            TEXT NOT NULL,
    vehicle_id            TEXT NOT NULL,
    speed_kmh             DOUBLE PRECISION,
    spacing_m             DOUBLE PRECISION NOT NULL,
    eccentricity_m        DOUBLE PRECISION NOT NULL,
    convoy_count          BIGINT NOT NULL,
    current_ms            DOUBLE PRECISION NOT NULL,
    verdict               TEXT NOT NULL CHECK (verdict IN ('GO', 'NO-GO')),
    freeboard_utilisation DOUBLE PRECISION NOT NULL,
    freeboard_limit       DOUBLE PRECISION NOT NULL,
    max_deflection_m      DOUBLE PRECISION NOT NULL,
    daf_deflection        DOUBLE PRECISION,
    daf_moment            DOUBLE PRECISION,
    max_moment_knm        DOUBLE PRECISION NOT NULL,
    -- The full Outcome (envelopes, histories).
    outcome_json          TEXT NOT NULL,
    created_at            TEXT NOT NULL,
    PRIMARY KEY (assessment_id, case_index)
);
CREATE INDEX results_bridge_vehicle ON results (bridge_key, vehicle_id);
CREATE INDEX results_verdict ON results (verdict, freeboard_utilisation);

-- Crossing permits: at most one per assessment (the UNIQUE makes "run twice into two
-- permits" impossible). `signature` and `revoked_at` are reserved for signed permits.
CREATE TABLE permits (
    id                    TEXT PRIMARY KEY,
    assessment_id         TEXT NOT NULL UNIQUE REFERENCES assessments (id),
    bridge_key            TEXT NOT NULL,
    vehicle_id            TEXT NOT NULL,
    vehicle_label         TEXT NOT NULL,
    vehicle_class         TEXT,
    min_speed_kmh         DOUBLE PRECISION NOT NULL,
    max_speed_kmh         DOUBLE PRECISION NOT NULL,
    spacing_m             DOUBLE PRECISION NOT NULL,
    max_vehicles          BIGINT NOT NULL,
    min_eccentricity_m    DOUBLE PRECISION NOT NULL,
    max_eccentricity_m    DOUBLE PRECISION NOT NULL,
    min_current_ms        DOUBLE PRECISION NOT NULL,
    max_current_ms        DOUBLE PRECISION NOT NULL,
    freeboard_utilisation DOUBLE PRECISION NOT NULL,
    freeboard_limit       DOUBLE PRECISION NOT NULL,
    -- permit::Coverage as JSON: the exact rules `check` applies.
    coverage_json         TEXT NOT NULL,
    issued_at             TEXT NOT NULL,
    valid_until           TEXT NOT NULL,
    revoked_at            TEXT,
    signature             TEXT
);
CREATE INDEX permits_lookup ON permits (bridge_key, vehicle_id, valid_until);
CREATE INDEX permits_list ON permits (issued_at, id);

-- Idempotency-Key records for POST /v1/assessments.
CREATE TABLE idempotency_keys (
    principal       TEXT NOT NULL DEFAULT '',
    key             TEXT NOT NULL,
    request_hash    TEXT NOT NULL,
    state           TEXT NOT NULL CHECK (state IN ('in_flight', 'done')),
    assessment_id   TEXT,
    response_status BIGINT,
    response_body   TEXT,
    created_at      TEXT NOT NULL,
    PRIMARY KEY (principal, key)
);
CREATE INDEX idempotency_age ON idempotency_keys (state, created_at);
