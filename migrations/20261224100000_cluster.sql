-- Several nodes on one database (issue 29): the node table, the signing keys every node's
-- permits verify against, and what one API key holds queued.

-- One row per process start (`pontoon serve`, `serve --workers 0`, `pontoon worker`); its
-- heartbeat says it is alive; its workers' lease owners are `<id>/w<n>`.
CREATE TABLE nodes (
    id           TEXT PRIMARY KEY,
    role         TEXT NOT NULL CHECK (role IN ('api+workers', 'api', 'worker')),
    build        TEXT NOT NULL,
    hostname     TEXT NOT NULL,
    pid          INTEGER NOT NULL,
    -- The address an API node listens on (NULL for a worker node).
    addr         TEXT,
    workers      INTEGER NOT NULL,
    signing_key_id TEXT,
    started_at   TEXT NOT NULL,
    heartbeat_at TEXT NOT NULL,
    stopped_at   TEXT
);
CREATE INDEX nodes_heartbeat ON nodes (heartbeat_at);

-- The public half of every key that signed, or signs, permits: a permit verifies against the
-- key its `signing_key_id` names. A rotated key is retired (still verifies what it signed); a
-- revoked key verifies nothing.
CREATE TABLE signing_keys (
    key_id      TEXT PRIMARY KEY,
    public_key  TEXT NOT NULL,
    created_at  TEXT NOT NULL,
    -- The node that registered it first.
    created_by  TEXT,
    retired_at  TEXT,
    revoked_at  TEXT,
    revoked_by  TEXT
);
CREATE INDEX permits_signing_key ON permits (signing_key_id, valid_until);

-- The crossings an assessment can solve at most (its cases and refinement bound): what its key
-- holds while it is queued or running (a study's is the sum of its unfinished lines'
-- estimates).
ALTER TABLE assessments ADD COLUMN crossings INTEGER NOT NULL DEFAULT 0;
CREATE INDEX studies_owner ON studies (created_by, status);
CREATE INDEX assessments_owner_status ON assessments (created_by, status);

-- The key that signed a permit's revocation (the revoking node's; a permit's own key may be
-- another node's, or retired since). NULL: the permit's own key (revocations made before).
ALTER TABLE permits ADD COLUMN revocation_key_id TEXT;
