-- PostgreSQL dialect of ../20261225100000_bridge_sites.sql (kept in step by tests/store_contract.rs: the
-- same versions, tables and columns; INTEGER is BIGINT, REAL is DOUBLE PRECISION, flags are BOOLEAN).
-- Where a registered bridge stands (issue 30): its site, for a planning tool's map. A row of
-- its own, so the bridges row stays immutable (permits refer to it) while the site may be set
-- and replaced (`PUT /v1/bridges/{id}/site`). Presets have no site.
CREATE TABLE bridge_sites (
    bridge_id     TEXT PRIMARY KEY REFERENCES bridges (id),
    latitude_deg  DOUBLE PRECISION NOT NULL CHECK (latitude_deg BETWEEN -90 AND 90),
    longitude_deg DOUBLE PRECISION NOT NULL CHECK (longitude_deg BETWEEN -180 AND 180),
    river         TEXT,
    gap_width_m   DOUBLE PRECISION CHECK (gap_width_m > 0),
    label         TEXT,
    updated_at    TEXT NOT NULL,
    updated_by    TEXT
);
-- The bounding-box query filters on latitude first.
CREATE INDEX bridge_sites_position ON bridge_sites (latitude_deg, longitude_deg);
