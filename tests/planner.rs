//! One planner for every answer: the same request through `pontoon assess` (the CLI entry point)
//! and through `POST /v1/assessments` gets the same cases, governing case, verdict, utilisation
//! and warnings; refinement finds the hinged bridge's peak between grid speeds.
//!
//! Expected numbers come from issue 9 (measured on the hinged bridge by speed sweeps outside
//! this code: MLC 70T caution peaks at 8.5 km/h with utilisation 0.799, against 0.765 at the
//! 7.5 km/h grid point), from issue 26 (the same crossing under one input moved at a time, by
//! an independent 2-D model: damping 3 % gives 0.825; added-mass coefficient 1.0 gives 0.801
//! with the peak moved to 9 km/h; a bridge 5 % lighter 0.801), and from the crossing-condition
//! rules (TM 5-5420-209-12 via mlc-vehicles.md: caution ≤ 12.9 km/h on the centre line). Both
//! issues measured the model of their day — the thesis' added mass kept on a dry hull and its
//! rigid tyre — so the tests that compare with them pin those two choices.

mod service_common;

use std::time::Duration;

use serde_json::{Value, json};
use service_common::*;

/// Run `pontoon assess` on `body`; the printed JSON.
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

/// Submit `body` to the service and wait for its stored summary.
async fn service(server: &TestServer, body: &Value) -> Value {
    let id = server.submit(body).await;
    let done = server.wait(&id, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    done
}

/// What identifies a case: label, speed, eccentricity, convoy count, current.
fn case_keys(cases: &Value) -> Vec<(String, f64, f64, u64, bool)> {
    cases
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["label"].as_str().unwrap().to_string(),
                c["speed_kmh"].as_f64().unwrap(),
                c["eccentricity_m"].as_f64().unwrap(),
                c["convoy_count"].as_u64().unwrap(),
                c["with_current"].as_bool().unwrap(),
            )
        })
        .collect()
}

/// The CLI's printed summary and the service's stored one agree on everything the planner
/// decides; every summary field is printed by the CLI with the stored value (the permit
/// fields aside: only the service issues permits).
fn assert_same_answer(printed: &Value, stored: &Value) {
    for key in ["cases", "refined_cases"] {
        assert_eq!(
            case_keys(&printed[key]),
            case_keys(&stored[key]),
            "{key} differ"
        );
    }
    for key in [
        "verdict",
        "verdict_reason",
        "condition",
        "condition_applied",
        "freeboard_utilisation",
        "governing_case",
        "cases",
        "refined_cases",
        "refinement",
        "warnings",
        "max_deflection_m",
        "daf_deflection",
        "max_moment_knm",
    ] {
        assert_eq!(printed[key], stored[key], "{key} differs");
    }
    for (k, v) in stored.as_object().unwrap() {
        if k != "permit_id" && k != "no_permit_reason" {
            assert_eq!(&printed[k], v, "summary field {k}");
        }
    }
}

/// The wrong GO of issue 9: the caution condition allows every speed up to 12.9 km/h, and the
/// MLC 80T response peaks near 8.5 km/h (above the 0.8 limit), so both ways in say NO-GO,
/// governed by the same (refined) case; the CLI no longer solves the 12.9 km/h cap alone
/// (its old answer, GO 0.763).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn mlc80t_caution_is_no_go_from_the_cli_and_the_service_with_one_governing_case() {
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC80T"}], "condition": "caution"});
    let printed = cli(&body);
    let server = start(1).await;
    let done = service(&server, &body).await;
    let stored = &done["summary"];
    assert_eq!(printed["verdict"], "NO-GO");
    assert_eq!(stored["verdict"], "NO-GO");
    assert_eq!(printed["governing_case"], stored["governing_case"]);
    // Worse than the grid's 7.5 km/h point: the peak lies between grid points.
    let u = stored["freeboard_utilisation"].as_f64().unwrap();
    let grid = stored["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["speed_kmh"] == 7.5)
        .unwrap()["freeboard_utilisation"]
        .as_f64()
        .unwrap();
    assert!(u > grid && u > 0.8, "{u} vs {grid}");
    // NO-GO at the nominal inputs: the box is not searched.
    assert_eq!(stored["robust"]["verdict"], "NO-GO");
    let v = stored["governing_case"]["speed_kmh"].as_f64().unwrap();
    assert!(v > 7.5 && v < 10.0, "{v}");
    assert!(stored["permit_id"].is_null());
    assert_same_answer(&printed, stored);
}

/// MLC 70T, caution, hinged bridge, in the model issues 9 and 26 measured (added mass kept on
/// a dry hull, rigid tyre): the governing speed is within 0.25 km/h of the true peak
/// (≈ 8.5 km/h) and its utilisation ≈ 0.80 (0.799, issue 9), not the grid's 0.765 at 7.5 km/h.
/// Nominal GO at 0.799 — and robust NO-GO: the tornado's ends are issue 26's independent
/// one-at-a-time figures (within 0.002), the worst corner takes the three adverse inputs
/// together, and the verdict names them.
#[test]
fn mlc70t_caution_reports_the_peak_between_grid_points() {
    let printed = cli(
        &json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "condition": "caution",
                "analysis": {"added_mass_when_dry": "kept", "tyre": "rigid"}}),
    );
    let gov = &printed["governing_case"];
    let v = gov["speed_kmh"].as_f64().unwrap();
    assert!((v - 8.5).abs() <= 0.25, "governing speed {v}");
    let u = printed["freeboard_utilisation"].as_f64().unwrap();
    assert!((u - 0.799).abs() < 0.005, "{u}");
    // The grid point the old planner stopped at.
    let grid = printed["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["speed_kmh"] == 7.5)
        .unwrap();
    let g = grid["freeboard_utilisation"].as_f64().unwrap();
    assert!((g - 0.765).abs() < 0.005, "{g}");
    assert!(u > g + 0.02);
    // Bounded: the refinement stayed within the bound announced before solving.
    let r = &printed["refinement"];
    assert!(r["solves"].as_u64().unwrap() <= r["max_solves"].as_u64().unwrap());
    assert_eq!(r["tolerance_kmh"], 0.1);

    // Robust: nominal GO, a point of the box NO-GO.
    assert_eq!(printed["nominal_verdict"], "GO");
    assert_eq!(printed["verdict"], "NO-GO");
    let robust = &printed["robust"];
    assert_eq!(robust["verdict"], "NO-GO (not robust)");
    assert!(!robust["screened"].as_bool().unwrap());
    let bar = |input: &str| {
        robust["tornado"]
            .as_array()
            .unwrap()
            .iter()
            .find(|b| b["input"] == input)
            .unwrap_or_else(|| panic!("no bar for {input}"))
            .clone()
    };
    let end = |input: &str, side: &str| bar(input)[side]["freeboard_utilisation"].as_f64().unwrap();
    assert!((end("damping_ratio", "low") - 0.825).abs() < 0.002);
    assert!((end("added_mass_coefficient", "low") - 0.801).abs() < 0.002);
    assert!((end("bridge_mass_scale", "low") - 0.801).abs() < 0.002);
    // The peak moved with the lighter water: solved near 9 km/h.
    let v = bar("added_mass_coefficient")["low"]["speed_kmh"]
        .as_f64()
        .unwrap();
    assert!((v - 9.0).abs() < 0.25, "{v}");
    // "Several together are worse still": the worst point is worse than any one input alone.
    let worst = robust["freeboard_utilisation"].as_f64().unwrap();
    assert!(worst > end("damping_ratio", "low"), "{worst}");
    let named: Vec<&str> = robust["worst"]["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["input"].as_str().unwrap())
        .collect();
    assert!(named.contains(&"damping_ratio"), "{named:?}");
    let reason = printed["verdict_reason"].as_str().unwrap();
    assert!(
        reason.starts_with("NO-GO (not robust)") && reason.contains("damping_ratio 0.03"),
        "{reason}"
    );
}

/// Two requests — one under a condition, one a convoy off the centre line — through both
/// entry points: the same cases, governing case, verdict, utilisation and warnings. The
/// condition's warning (a vehicle of unknown width is placed on the roadway edge) reaches the
/// stored summary and `GET /v1/assessments/{id}`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cli_and_service_give_the_same_answer_and_the_condition_warnings() {
    let coarse = json!({"element_length_m": 3.5});
    let with_condition = json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"mass_t": 40, "axle_count": 2, "axle_spacing_m": 4}],
        "condition": "normal", "speed_kmh": 6, "analysis": coarse,
    });
    let convoy = json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"mass_t": 30, "axle_count": 2, "axle_spacing_m": 4}],
        "convoy": {"count": 2, "spacing_m": 35}, "eccentricity_m": 0.6, "speed_kmh": 7,
        "analysis": coarse,
    });
    let server = start(2).await;
    let (a, b) = (
        server.submit(&with_condition).await,
        server.submit(&convoy).await,
    );
    let printed_a = cli(&with_condition);
    let printed_b = cli(&convoy);
    let done_a = server.wait(&a, Duration::from_secs(300)).await;
    let done_b = server.wait(&b, Duration::from_secs(300)).await;
    assert_eq!(done_a["status"], "succeeded", "{done_a}");
    assert_eq!(done_b["status"], "succeeded", "{done_b}");
    assert_same_answer(&printed_a, &done_a["summary"]);
    assert_same_answer(&printed_b, &done_b["summary"]);

    // Normal: both roadway edges ±4.09/2 m (unknown width taken as 0) over 2.5, 5, 6 km/h.
    let keys = case_keys(&done_a["summary"]["cases"]);
    assert_eq!(keys.len(), 6);
    for v in [2.5, 5.0, 6.0] {
        for e in [4.09 / 2.0, -4.09 / 2.0] {
            assert!(
                keys.iter()
                    .any(|k| k.1 == v && (k.2 - e).abs() < 1e-9 && k.3 == 1),
                "{v} km/h at {e} m: {keys:?}"
            );
        }
    }
    // Convoy off-centre: 2.5, 5, 7 km/h × ±0.6 m × 2 vehicles and the single vehicle.
    let keys = case_keys(&done_b["summary"]["cases"]);
    assert_eq!(keys.len(), 12);
    assert!(keys.iter().any(|k| k.1 == 5.0 && k.2 == -0.6 && k.3 == 1));
    for s in [&done_a["summary"], &done_b["summary"]] {
        let u = s["freeboard_utilisation"].as_f64().unwrap();
        let all = s["cases"]
            .as_array()
            .unwrap()
            .iter()
            .chain(s["refined_cases"].as_array().unwrap())
            .map(|c| c["freeboard_utilisation"].as_f64().unwrap())
            .fold(f64::MIN, f64::max);
        assert_eq!(u, all, "the governing case is the worst solved");
    }

    // The condition's warning, in the stored summary and in GET /v1/assessments/{id}.
    let warning = "vehicles[0] has no known width";
    let (status, got, _) = server.get(&format!("/v1/assessments/{a}")).await;
    assert_eq!(status, 200);
    for w in [&got["summary"]["warnings"], &printed_a["warnings"]] {
        let w = w.as_array().unwrap();
        assert!(w[0].as_str().unwrap().starts_with(warning), "{w:?}");
    }
    let db = server.db().await;
    let stored: String = db
        .scalar(
            pontoon::store::db::q("SELECT summary_json FROM assessments WHERE id = $1").bind(&a),
        )
        .await;
    let stored: Value = serde_json::from_str(&stored).unwrap();
    assert!(stored["warnings"][0].as_str().unwrap().starts_with(warning));
    // A request without a condition has no such warning.
    assert!(
        !done_b["summary"]["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().starts_with(warning))
    );
}
