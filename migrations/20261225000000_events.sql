-- The event log and the webhooks' durable outbox (issue 30). Every event is written in the
-- transaction of the state change it reports (store::sql::events), and with it one delivery
-- row for every subscription to its type: no event without its change, none lost across a
-- crash.

-- One row per state change of an assessment, a capacity study or a permit. `seq` is global
-- and grows with every insert; a resource's events are written under its row's lock, so its
-- own events' `seq` order is their commit order.
CREATE TABLE events (
    seq           INTEGER PRIMARY KEY AUTOINCREMENT,
    resource_kind TEXT NOT NULL CHECK (resource_kind IN ('assessment', 'capacity_study', 'permit')),
    resource_id   TEXT NOT NULL,
    type          TEXT NOT NULL,
    -- The event's `data` (the webhook body is {type, timestamp: created_at, data}).
    payload_json  TEXT NOT NULL,
    created_at    TEXT NOT NULL
);
CREATE INDEX events_resource ON events (resource_kind, resource_id, seq);

-- The last whole percent a progress event reported (at most one event per percent step; never
-- lowered, so a retried job does not report the same steps twice).
ALTER TABLE assessments ADD COLUMN progress_event_pct INTEGER NOT NULL DEFAULT 0;
ALTER TABLE studies ADD COLUMN progress_event_pct INTEGER NOT NULL DEFAULT 0;

-- Webhook subscriptions. The secret is kept as given out (`whsec_` + base64): signing needs
-- it, so unlike an API key it cannot be stored as a hash.
CREATE TABLE webhooks (
    id          TEXT PRIMARY KEY,
    url         TEXT NOT NULL,
    description TEXT,
    secret      TEXT NOT NULL,
    created_at  TEXT NOT NULL,
    created_by  TEXT NOT NULL,
    updated_at  TEXT NOT NULL
);
CREATE INDEX webhooks_owner ON webhooks (created_by);

-- The event types a subscription receives (the fan-out's join).
CREATE TABLE webhook_event_types (
    webhook_id TEXT NOT NULL,
    event_type TEXT NOT NULL,
    PRIMARY KEY (event_type, webhook_id)
);

-- One delivery of one event to one subscription; its id is the `webhook-id` header of every
-- attempt. A unit of the one lease protocol (store::lease, Kind::Delivery): `queued` waits for
-- `next_attempt_at`, `running` is being attempted under a lease, `succeeded`, or `failed` (the
-- dead letter after the last attempt).
CREATE TABLE webhook_deliveries (
    id               TEXT PRIMARY KEY,
    webhook_id       TEXT NOT NULL,
    event_seq        INTEGER NOT NULL,
    event_type       TEXT NOT NULL,
    status           TEXT NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed')),
    attempts         INTEGER NOT NULL DEFAULT 0,
    lease_owner      TEXT,
    lease_generation INTEGER NOT NULL DEFAULT 0,
    lease_expires_at TEXT,
    next_attempt_at  TEXT NOT NULL,
    created_at       TEXT NOT NULL,
    finished_at      TEXT
);
CREATE INDEX webhook_deliveries_due ON webhook_deliveries (status, next_attempt_at);
CREATE INDEX webhook_deliveries_by_webhook ON webhook_deliveries (webhook_id, created_at, id);

-- Every attempt of a delivery: when, how long, the HTTP status or the error.
CREATE TABLE webhook_attempts (
    seq         INTEGER PRIMARY KEY AUTOINCREMENT,
    delivery_id TEXT NOT NULL,
    attempt     INTEGER NOT NULL,
    at          TEXT NOT NULL,
    duration_ms INTEGER NOT NULL,
    http_status INTEGER,
    error       TEXT
);
CREATE INDEX webhook_attempts_delivery ON webhook_attempts (delivery_id, seq);
