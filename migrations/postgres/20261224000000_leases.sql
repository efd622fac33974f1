-- PostgreSQL dialect of ../20261224000000_leases.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- One lease protocol for every unit of queued work (store::lease): each kind's table carries
-- the same lease columns. `lease_generation` counts the unit's claims and is the fencing token
-- every worker write presents; study lines get their own attempt limit, like assessments.
ALTER TABLE assessments ADD COLUMN lease_generation BIGINT NOT NULL DEFAULT 0;
ALTER TABLE study_lines ADD COLUMN lease_generation BIGINT NOT NULL DEFAULT 0;
ALTER TABLE study_lines ADD COLUMN max_attempts BIGINT NOT NULL DEFAULT 3;
