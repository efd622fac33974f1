//! Where registered bridges stand: a site per bridge (latitude, longitude, river, gap width, a
//! label) in a table of its own, so the bridge's row stays immutable while its site is set and
//! replaced. A supertrait of `Store`, implemented once in `super::sql` for both adapters.

use async_trait::async_trait;

use super::{BridgeRecord, StoreResult};

/// A bridge's site (WGS 84 degrees). Validated by the API before it is stored.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct BridgeSite {
    pub bridge_id: String,
    pub latitude_deg: f64,
    pub longitude_deg: f64,
    pub river: Option<String>,
    pub gap_width_m: Option<f64>,
    pub label: Option<String>,
    pub updated_at: String,
    pub updated_by: Option<String>,
}

/// A bounding box in RFC 7946 order. `min_lon > max_lon` crosses the antimeridian: the box
/// is `min_lon..=180` and `-180..=max_lon`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bbox {
    pub min_lon: f64,
    pub min_lat: f64,
    pub max_lon: f64,
    pub max_lat: f64,
}

impl Bbox {
    /// The whole globe.
    pub const WORLD: Bbox = Bbox {
        min_lon: -180.0,
        min_lat: -90.0,
        max_lon: 180.0,
        max_lat: 90.0,
    };

    /// Whether a point lies in the box, edges included (the rule the store's query applies).
    pub fn contains(&self, lon: f64, lat: f64) -> bool {
        let lon_in = if self.min_lon <= self.max_lon {
            self.min_lon <= lon && lon <= self.max_lon
        } else {
            lon >= self.min_lon || lon <= self.max_lon
        };
        lon_in && self.min_lat <= lat && lat <= self.max_lat
    }
}

#[async_trait]
pub trait SiteStore: Send + Sync + 'static {
    /// Register a bridge with its site in one transaction (audited as `actor`); `Conflict`
    /// if the id is taken.
    async fn insert_bridge_with_site(
        &self,
        b: &BridgeRecord,
        site: &BridgeSite,
        actor: &str,
    ) -> StoreResult<()>;
    /// Set or replace a registered bridge's site (audited); `false` if no bridge is
    /// registered under `site.bridge_id`.
    async fn put_bridge_site(&self, site: &BridgeSite, actor: &str) -> StoreResult<bool>;
    async fn get_bridge_site(&self, bridge_id: &str) -> StoreResult<Option<BridgeSite>>;
    /// The sites of the registered bridges whose ids lie in `first..=last` (a listing page's
    /// registered bridges, which are consecutive by id: at most one site each).
    async fn sites_between(&self, first: &str, last: &str) -> StoreResult<Vec<BridgeSite>>;
    /// Registered bridges with a site inside `bbox` (edges included), ordered by id, after
    /// `after_id`, at most `limit`.
    async fn list_sited_bridges(
        &self,
        bbox: &Bbox,
        after_id: Option<&str>,
        limit: i64,
    ) -> StoreResult<Vec<(BridgeRecord, BridgeSite)>>;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Edges belong to the box; a box with min_lon > max_lon wraps across ±180°.
    #[test]
    fn boxes_include_their_edges_and_may_cross_the_antimeridian() {
        let b = Bbox {
            min_lon: 10.0,
            min_lat: 45.0,
            max_lon: 20.0,
            max_lat: 50.0,
        };
        assert!(b.contains(10.0, 45.0) && b.contains(20.0, 50.0) && b.contains(15.0, 47.0));
        assert!(!b.contains(9.999, 47.0) && !b.contains(15.0, 50.001));
        let wrap = Bbox {
            min_lon: 170.0,
            min_lat: -20.0,
            max_lon: -170.0,
            max_lat: 0.0,
        };
        assert!(wrap.contains(175.0, -10.0) && wrap.contains(-175.0, -10.0));
        assert!(wrap.contains(180.0, 0.0) && wrap.contains(-180.0, -20.0));
        assert!(!wrap.contains(0.0, -10.0) && !wrap.contains(169.0, -10.0));
        assert!(Bbox::WORLD.contains(-180.0, -90.0) && Bbox::WORLD.contains(180.0, 90.0));
    }
}
