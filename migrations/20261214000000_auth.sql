-- Access and trust: API keys (stored only as SHA-256 hashes of high-entropy tokens), the audit
-- trail, job owners, and signed permits and revocations.

CREATE TABLE api_keys (
    id          TEXT PRIMARY KEY,
    name        TEXT NOT NULL,
    role        TEXT NOT NULL CHECK (role IN ('viewer', 'planner', 'approver')),
    -- hex SHA-256 of the bearer token; the token itself is never stored.
    token_hash  TEXT NOT NULL UNIQUE,
    created_at  TEXT NOT NULL,
    created_by  TEXT,
    revoked_at  TEXT,
    revoked_by  TEXT
);

-- Who did what, and when. Rows are only ever inserted.
CREATE TABLE audit (
    seq         INTEGER PRIMARY KEY AUTOINCREMENT,
    at          TEXT NOT NULL,
    -- The API key id that acted, or 'cli' / 'system'.
    actor       TEXT NOT NULL,
    action      TEXT NOT NULL,
    target_kind TEXT NOT NULL,
    target_id   TEXT NOT NULL,
    detail      TEXT
);
CREATE INDEX audit_action ON audit (action, seq);
CREATE INDEX audit_actor ON audit (actor, seq);

CREATE INDEX assessments_owner ON assessments (created_by, created_at);

-- What the signature covers is rebuilt from the row (permit::signing), so these columns are
-- part of the signed document; `signature` (reserved by the first migration) holds it.
ALTER TABLE permits ADD COLUMN solver_version TEXT;
ALTER TABLE permits ADD COLUMN signing_key_id TEXT;
ALTER TABLE permits ADD COLUMN revoked_by TEXT;
ALTER TABLE permits ADD COLUMN revocation_reason TEXT;
ALTER TABLE permits ADD COLUMN revocation_signature TEXT;
