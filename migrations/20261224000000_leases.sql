-- One lease protocol for every unit of queued work (store::lease): each kind's table carries
-- the same lease columns. `lease_generation` counts the unit's claims and is the fencing token
-- every worker write presents; study lines get their own attempt limit, like assessments.
ALTER TABLE assessments ADD COLUMN lease_generation INTEGER NOT NULL DEFAULT 0;
ALTER TABLE study_lines ADD COLUMN lease_generation INTEGER NOT NULL DEFAULT 0;
ALTER TABLE study_lines ADD COLUMN max_attempts INTEGER NOT NULL DEFAULT 3;
