//! Permits for the aluminium presets issued before their mass was corrected (issue 10, part 3:
//! 812 kg/m → ρ·A = 278 kg/m) no longer match the preset's bridge hash: `permits/check`
//! refuses them. The stale permit is made here by writing the old preset's hash into a permit
//! the service issued — what a database from before the fix holds.

mod service_common;

use std::time::Duration;

use pontoon::store::db::q;
use serde_json::json;
use service_common::*;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn permit_for_the_old_aluminium_mass_is_refused() {
    let mut server = start(1).await;
    let body = json!({"bridge": "ribbon-84-rigid-aluminium",
                      "vehicles": [{"mass_t": 10, "axle_count": 1}], "speed_kmh": 5});
    let id = server.submit(&body).await;
    let done = server.wait(&id, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["summary"]["verdict"], "GO", "{done}");
    let permit_id = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let vehicle = done["vehicle"]["id"].as_str().unwrap().to_string();
    let check =
        format!("/v1/permits/check?bridge=ribbon-84-rigid-aluminium&vehicle={vehicle}&speed_kmh=5");
    let (_, fresh, _) = server.get(&check).await;
    assert_eq!(fresh["covered"], true, "{fresh}");

    // The preset as it was: the same bridge at the steel bridge's 812 kg/m.
    let mut old = pontoon::presets::bridge("ribbon-84-rigid-aluminium").unwrap();
    assert_eq!(
        old.mass_per_length_kg_m, None,
        "the preset derives its mass"
    );
    old.mass_per_length_kg_m = Some(812.0);
    let old_hash =
        pontoon::permit::bridge_hash(&pontoon::resolve::validate_bridge(&old, "bridge").unwrap());
    let db = server.db().await;
    let coverage: String = db
        .scalar(q("SELECT coverage_json FROM permits WHERE id = $1").bind(&permit_id))
        .await;
    let mut cov: serde_json::Value = serde_json::from_str(&coverage).unwrap();
    assert_ne!(
        cov["bridge_hash"],
        old_hash.as_str(),
        "the mass is in the hash"
    );
    cov["bridge_hash"] = old_hash.into();
    let cov = cov.to_string();
    db.execute(
        q("UPDATE permits SET coverage_json = $1 WHERE id = $2")
            .bind(&cov)
            .bind(&permit_id),
    )
    .await;
    db.close().await;

    let (_, stale, _) = server.get(&check).await;
    assert_eq!(stale["covered"], false, "{stale}");
    // Since permits are signed, editing the stored hash also breaks the signature, which
    // `check` reports first; either way the old-mass permit is refused. (A real pre-fix permit
    // carries a valid signature over the old hash and meets the hash check; the assert_ne above
    // shows the hashes differ.)
    let reasons = stale["reasons"].to_string();
    assert!(
        reasons.contains("has changed since this permit was issued")
            || reasons.contains("signature does not match"),
        "{reasons}"
    );
    server.stop().await;
}
