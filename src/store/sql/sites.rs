//! [`SiteStore`]: bridge sites, in their own table beside the immutable bridges rows.

use super::*;

const SITE_COLUMNS: &str = "bridge_id, latitude_deg, longitude_deg, river, gap_width_m, label, \
    updated_at, updated_by";

/// Upsert `site` and write its audit row in `tx`.
async fn write_site(tx: &mut impl Exec, site: &BridgeSite, actor: &str) -> StoreResult<()> {
    tx.execute(
        q(
            "INSERT INTO bridge_sites (bridge_id, latitude_deg, longitude_deg, river, gap_width_m, \
              label, updated_at, updated_by) VALUES ($1, $2, $3, $4, $5, $6, $7, $8) \
           ON CONFLICT (bridge_id) DO UPDATE SET latitude_deg = excluded.latitude_deg, \
              longitude_deg = excluded.longitude_deg, river = excluded.river, \
              gap_width_m = excluded.gap_width_m, label = excluded.label, \
              updated_at = excluded.updated_at, updated_by = excluded.updated_by",
        )
        .bind(&site.bridge_id)
        .bind(site.latitude_deg)
        .bind(site.longitude_deg)
        .bind(&site.river)
        .bind(site.gap_width_m)
        .bind(&site.label)
        .bind(&site.updated_at)
        .bind(actor),
    )
    .await?;
    let detail = format!("{},{}", site.latitude_deg, site.longitude_deg);
    audit(
        tx,
        &site.updated_at,
        actor,
        AuditAction::BridgeSite,
        AuditTarget::Bridge,
        &site.bridge_id,
        Some(&detail),
    )
    .await
}

type SitedRow = (
    String,
    Option<String>,
    String,
    String,
    String,
    f64,
    f64,
    Option<String>,
    Option<f64>,
    Option<String>,
    String,
    Option<String>,
);

#[async_trait]
impl<B: Backend> SiteStore for SqlStore<B> {
    async fn insert_bridge_with_site(
        &self,
        b: &BridgeRecord,
        site: &BridgeSite,
        actor: &str,
    ) -> StoreResult<()> {
        let mut tx = self.db.begin().await?;
        insert_bridge_in(&mut tx, b, actor).await?;
        write_site(&mut tx, site, actor).await?;
        tx.commit().await?;
        Ok(())
    }

    async fn put_bridge_site(&self, site: &BridgeSite, actor: &str) -> StoreResult<bool> {
        let mut tx = self.db.begin().await?;
        let exists: Option<(String,)> = tx
            .optional(
                qf(format!(
                    "SELECT id FROM bridges WHERE id = $1{}",
                    B::FOR_UPDATE
                ))
                .bind(&site.bridge_id),
            )
            .await?;
        if exists.is_none() {
            tx.rollback().await?;
            return Ok(false);
        }
        write_site(&mut tx, site, actor).await?;
        tx.commit().await?;
        Ok(true)
    }

    async fn get_bridge_site(&self, bridge_id: &str) -> StoreResult<Option<BridgeSite>> {
        self.db
            .r()
            .optional(
                qf(format!(
                    "SELECT {SITE_COLUMNS} FROM bridge_sites WHERE bridge_id = $1"
                ))
                .bind(bridge_id),
            )
            .await
    }

    async fn sites_between(&self, first: &str, last: &str) -> StoreResult<Vec<BridgeSite>> {
        self.db
            .r()
            .all(
                qf(format!(
                    "SELECT {SITE_COLUMNS} FROM bridge_sites \
                     WHERE bridge_id >= $1 AND bridge_id <= $2 ORDER BY bridge_id"
                ))
                .bind(first)
                .bind(last),
            )
            .await
    }

    async fn list_sited_bridges(
        &self,
        bbox: &Bbox,
        after_id: Option<&str>,
        limit: i64,
    ) -> StoreResult<Vec<(BridgeRecord, BridgeSite)>> {
        // A box across the antimeridian is two longitude ranges.
        let lon = if bbox.min_lon <= bbox.max_lon {
            "s.longitude_deg >= $3 AND s.longitude_deg <= $4"
        } else {
            "(s.longitude_deg >= $3 OR s.longitude_deg <= $4)"
        };
        let rows: Vec<SitedRow> = self
            .db
            .r()
            .all(
                qf(format!(
                    "SELECT b.id, b.name, b.spec_json, b.resolved_json, b.created_at, \
                        s.latitude_deg, s.longitude_deg, s.river, s.gap_width_m, s.label, \
                        s.updated_at, s.updated_by \
                     FROM bridges b JOIN bridge_sites s ON s.bridge_id = b.id \
                     WHERE s.latitude_deg >= $1 AND s.latitude_deg <= $2 AND {lon} \
                       AND ($5 IS NULL OR b.id > $5) ORDER BY b.id LIMIT $6"
                ))
                .bind(bbox.min_lat)
                .bind(bbox.max_lat)
                .bind(bbox.min_lon)
                .bind(bbox.max_lon)
                .bind(after_id)
                .bind(limit),
            )
            .await?;
        Ok(rows
            .into_iter()
            .map(|r| {
                let site = BridgeSite {
                    bridge_id: r.0.clone(),
                    latitude_deg: r.5,
                    longitude_deg: r.6,
                    river: r.7,
                    gap_width_m: r.8,
                    label: r.9,
                    updated_at: r.10,
                    updated_by: r.11,
                };
                (bridge_from_row((r.0, r.1, r.2, r.3, r.4)), site)
            })
            .collect())
    }
}
