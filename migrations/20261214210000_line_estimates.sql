-- Each study line's expected crossings (study::expected_cases), set at submission: the
-- denominator of the study's progress, which then moves as each crossing finishes. Lines of
-- studies submitted before this column read 0 and their study's progress counts lines.
ALTER TABLE study_lines ADD COLUMN case_estimate INTEGER NOT NULL DEFAULT 0;
