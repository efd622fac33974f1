-- PostgreSQL dialect of ../20250301000000_limits.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- Bounded permit checks and result retention (issue 8, limits).
-- `GET /v1/permits/check` looks up the few permits whose coverage box contains the queried
-- crossing; these indexes serve its two arms (vehicle id, vehicle class) by speed range.
CREATE INDEX permits_cover_vehicle ON permits (bridge_key, vehicle_id, max_speed_kmh, valid_until);
CREATE INDEX permits_cover_class ON permits (bridge_key, vehicle_class, max_speed_kmh, valid_until);
-- Retention finds finished jobs by age.
CREATE INDEX assessments_finished ON assessments (finished_at);
