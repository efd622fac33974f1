-- PostgreSQL dialect of ../20261222000000_outcome_detail.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- The outcome cache keeps an outcome's detail (envelopes, histories, placements: nearly all of
-- its size) in a column of its own, written only by readers that need it (assessments): a
-- capacity study stores and reads the few kB of verdict, scalars, warnings and echoes. Entries
-- stored before this migration hold the whole outcome in outcome_json and no detail; their keys
-- name the solver build that wrote them, so no later build reads them (jobs/cache.rs).
ALTER TABLE outcome_cache ADD COLUMN detail_json TEXT;
