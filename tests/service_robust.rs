//! Robust verdicts through the service and the command line (issue 26), on a real port with a
//! fresh database: a crossing that passes at the nominal inputs and fails across the box is
//! NO-GO (not robust) both ways, with no permit and the worst inputs named; a capacity study's
//! line is cut there and the card page shows why; a permit issued before robust verdicts (its
//! coverage without the robust part) is refused by `check`, saying so.
//!
//! The crossings use 1 m elements and 0.01 s steps where no permit is needed.

mod service_common;

use std::time::Duration;

use pontoon::store::db::q;
use serde_json::{Value, json};
use service_common::*;

const BRIDGE: &str = "ribbon-84-hinged-steel";

fn coarse() -> Value {
    json!({"element_length_m": 1.0, "time_step_s": 0.01})
}

/// `pontoon assess` on `body`: the printed JSON.
fn cli(body: &Value) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("request.json");
    std::fs::write(&path, body.to_string()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_pontoon"))
        .arg("assess")
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// MLC 60W under `normal` on the hinged bridge at 22.5 km/h: GO at the nominal inputs (its
/// utilisation under 0.8) and NO-GO across the default box, whose worst point lowers the
/// damping — so the verdict is NO-GO (not robust), the same from the command line and the
/// service, naming the inputs; the service issues no permit. A study of the class on a 7.5 km/h
/// grid permits 15 km/h, its line cut by robustness at 22.5 km/h, and the card page draws that
/// assessment's tornado.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_crossing_that_is_not_robust_is_no_go_everywhere() {
    let body = json!({"bridge": BRIDGE, "vehicles": [{"vehicle_class": "MLC60W"}],
                      "condition": "normal", "speed_kmh": 22.5, "analysis": coarse()});
    let printed = cli(&body);
    let server = start(2).await;
    let id = server.submit(&body).await;
    let done = server.wait(&id, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let stored = &done["summary"];
    for s in [&printed, stored] {
        assert_eq!(s["verdict"], "NO-GO");
        assert_eq!(s["nominal_verdict"], "GO");
        assert!(s["freeboard_utilisation"].as_f64().unwrap() <= 0.8);
        let r = &s["robust"];
        assert_eq!(r["verdict"], "NO-GO (not robust)");
        assert!(r["freeboard_utilisation"].as_f64().unwrap() > 0.8, "{r}");
        let inputs: Vec<&str> = r["worst"]["inputs"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x["input"].as_str().unwrap())
            .collect();
        assert!(inputs.contains(&"damping_ratio"), "{inputs:?}");
        let reason = s["verdict_reason"].as_str().unwrap();
        assert!(
            reason.starts_with("NO-GO (not robust)") && reason.contains("damping_ratio 0.03"),
            "{reason}"
        );
    }
    assert_eq!(printed["robust"], stored["robust"]);
    assert!(stored["permit_id"].is_null());
    assert!(
        stored["no_permit_reason"]
            .as_str()
            .unwrap()
            .starts_with("NO-GO (not robust)"),
        "{stored}"
    );
    // The report page leads with the robust verdict and draws the tornado.
    let page = server.text(&format!("/v1/assessments/{id}/report")).await;
    assert!(page.contains("NO-GO (not robust)") && page.contains("id=\"robust\""));
    assert!(page.contains("Sensitivities: each input alone at its range ends"));

    // The study's line stops there.
    let study = json!({"bridge": BRIDGE, "vehicle_classes": ["MLC60W"], "conditions": ["normal"],
                       "speed_step_kmh": 7.5, "max_speed_kmh": 22.5, "analysis": coarse()});
    let (st, v, _) = server.post("/v1/capacity-studies", &study).await;
    assert_eq!(st, 202, "{v}");
    let sid = v["id"].as_str().unwrap().to_string();
    let done = server.wait_study(&sid, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let class = &done["result"]["classes"][0];
    assert_eq!(class["max_speed_kmh"], 15.0, "{class}");
    assert_eq!(class["nogo_speed_kmh"], 22.5, "{class}");
    assert_eq!(class["cut_by_robustness"]["verdict"], "NO-GO (not robust)");
    // The cut is the assessment a client gets for that crossing.
    assert_eq!(class["cut_by_robustness"], stored["robust"]);
    let card = server
        .text(&format!("/v1/capacity-studies/{sid}/report"))
        .await;
    assert!(
        card.contains("MLC60W cut by robustness at 22.5 km/h"),
        "card page"
    );
    assert!(card.contains("Sensitivities: each input alone at its range ends"));
}

/// A permit issued before robust verdicts — its coverage without the robust part, signed —
/// is refused by `check` after the upgrade, saying why; the same permit as issued (with the
/// robust part) covers the crossing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_nominal_only_permit_is_refused_by_check() {
    let mut server = start(2).await;
    let body = json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"vehicle_class": "MLC20T"}],
                      "speed_kmh": 5});
    let id = server.submit(&body).await;
    let done = server.wait(&id, Duration::from_secs(300)).await;
    let permit_id = done["summary"]["permit_id"]
        .as_str()
        .unwrap_or_else(|| panic!("a permit: {done}"))
        .to_string();
    let check = "/v1/permits/check?bridge=ribbon-84-rigid-steel&vehicle=MLC20T&speed_kmh=5";
    let (_, ok, _) = server.get(check).await;
    assert_eq!(ok["covered"], true, "{ok}");
    assert!(ok["permit"]["robust"]["box"].is_array(), "{ok}");

    // The same permit as a release before robust verdicts would have signed it.
    server.stop().await;
    let store = pontoon::store::open(&server.database_url).await.unwrap();
    let mut p = store.get_permit(&permit_id).await.unwrap().unwrap();
    let mut cov: Value = serde_json::from_str(&p.coverage_json).unwrap();
    cov.as_object_mut().unwrap().remove("robust");
    p.coverage_json = serde_json::to_string(&cov).unwrap();
    let (signer, created) =
        pontoon::signing::Signer::load_or_create(&server.dir.path().join("pontoon.signing-key"))
            .unwrap();
    assert!(!created, "the service's own key");
    signer.seal(&mut p);
    drop(store);
    let db = server.db().await;
    db.execute(
        q("UPDATE permits SET coverage_json = $1, signature = $2 WHERE id = $3")
            .bind(&p.coverage_json)
            .bind(&p.seal.signature)
            .bind(&permit_id),
    )
    .await;
    drop(db);
    server.restart(2).await;
    let (_, refused, _) = server.get(check).await;
    assert_eq!(refused["covered"], false, "{refused}");
    let reasons = refused["reasons"].to_string();
    assert!(
        reasons.contains("issued on the nominal inputs alone, before robust verdicts"),
        "{reasons}"
    );
    // Its signature is valid: the refusal is the missing robust verdict, not tampering.
    let (_, shown, _) = server.get(&format!("/v1/permits/{permit_id}")).await;
    assert_eq!(shown["signature"]["valid"], true, "{shown}");
    assert!(shown["robust"].is_null());
}

/// The issue's own case in the model it was measured in (the dry hull's added mass kept, the
/// rigid tyre: the thesis' and earlier releases' model, pinned for comparison): MLC 70T under
/// `caution` on the hinged bridge is GO at the nominal inputs at 0.799 (issue 26: governing
/// 8.40 km/h) and NO-GO (not robust) across the box, with damping 3 % among the worst point's
/// inputs — the same from the command line and the service; a study of its caution line in that
/// model is cut there by robustness, at the 10 km/h assessment (the first whose bracket holds
/// the 8.4 km/h peak).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_issues_caution_crossing_in_its_own_model() {
    let analysis = json!({"added_mass_when_dry": "kept", "tyre": "rigid"});
    let body = json!({"bridge": BRIDGE, "vehicles": [{"vehicle_class": "MLC70T"}],
                      "condition": "caution", "analysis": analysis});
    let printed = cli(&body);
    let server = start(2).await;
    let id = server.submit(&body).await;
    let done = server.wait(&id, Duration::from_secs(300)).await;
    let stored = &done["summary"];
    for s in [&printed, stored] {
        assert_eq!(s["nominal_verdict"], "GO");
        let u = s["freeboard_utilisation"].as_f64().unwrap();
        assert!((u - 0.799).abs() < 0.001, "{u}");
        assert_eq!(s["robust"]["verdict"], "NO-GO (not robust)");
        assert!(
            s["verdict_reason"]
                .as_str()
                .unwrap()
                .contains("damping_ratio 0.03"),
            "{}",
            s["verdict_reason"]
        );
    }
    assert_eq!(printed["robust"], stored["robust"]);
    let study = json!({"bridge": BRIDGE, "vehicle_classes": ["MLC70T"], "conditions": ["caution"],
                       "analysis": analysis});
    let (st, v, _) = server.post("/v1/capacity-studies", &study).await;
    assert_eq!(st, 202, "{v}");
    let sid = v["id"].as_str().unwrap().to_string();
    let done = server.wait_study(&sid, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let class = &done["result"]["classes"][0];
    assert_eq!(class["nogo_speed_kmh"], 10.0, "{class}");
    assert_eq!(class["max_speed_kmh"], 7.5, "{class}");
    assert_eq!(class["cut_by_robustness"]["verdict"], "NO-GO (not robust)");
}
