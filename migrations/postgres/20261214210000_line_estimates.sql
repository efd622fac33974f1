-- PostgreSQL dialect of ../20261214210000_line_estimates.sql (kept in step by tests/store_contract.rs: the same
-- versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- Each study line's expected crossings (study::expected_cases), set at submission: the
-- denominator of the study's progress, which then moves as each crossing finishes. Lines of
-- studies submitted before this column read 0 and their study's progress counts lines.
ALTER TABLE study_lines ADD COLUMN case_estimate BIGINT NOT NULL DEFAULT 0;
