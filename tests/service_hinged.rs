//! End to end on the thesis' hinged ribbon bridge: the service's stored verdict, DAFs and
//! permit against the solver run directly in the test, on bounding cases the test lists itself.

mod service_common;

use std::time::Duration;

use pontoon::fem::{Outcome, Verdict};
use serde_json::{Value, json};
use service_common::*;

fn solve_direct(body: &Value) -> Outcome {
    let req = pontoon::request::request_from_value(body.clone()).unwrap();
    let s = req.validate().unwrap();
    pontoon::fem::assess(&s, &Default::default()).unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hinged_bridge_assessment_matches_the_solver_and_issues_the_permit() {
    let mut server = start(2).await;
    let vehicles = json!([{"mass_t": 40, "axle_count": 2, "axle_spacing_m": 4}]);
    let body = json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": vehicles,
        "speed_kmh": 10,
        "eccentricity_m": 0.5
    });
    let (status, queued, headers) = server.post("/v1/assessments", &body).await;
    assert_eq!(status, 202, "{queued}");
    let id = queued["id"].as_str().unwrap().to_string();
    assert_eq!(queued["status"], "queued");
    assert_eq!(
        headers["location"].to_str().unwrap(),
        format!("/v1/assessments/{id}")
    );
    assert!(headers.contains_key("retry-after"));

    // The bounding cases, listed here independently of the service's case generator:
    // 2.5 km/h grid below 10 km/h, and both signs of the eccentricity.
    let mut direct = Vec::new();
    for speed in [10.0, 2.5, 5.0, 7.5] {
        for ecc in [0.5, -0.5] {
            let case = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": vehicles,
                              "speed_kmh": speed, "eccentricity_m": ecc});
            direct.push((speed, ecc, solve_direct(&case)));
        }
    }
    let worst = direct
        .iter()
        .max_by(|a, b| {
            a.2.freeboard_utilisation
                .total_cmp(&b.2.freeboard_utilisation)
        })
        .unwrap();
    assert!(direct.iter().all(|d| d.2.verdict == Verdict::Go));

    let done = server.wait(&id, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    assert_eq!(done["progress"], 1.0);
    assert_eq!(done["case_count"], 8);
    let summary = &done["summary"];
    assert_eq!(summary["verdict"], "GO");
    // The verdict is the worst solved case: the bounding cases above, and the planner's
    // refinement between grid speeds around the grid's local maxima (docs/service.md). The
    // governing case is solved here directly at its own speed and eccentricity.
    let gov = &summary["governing_case"];
    let (gs, ge) = (
        gov["speed_kmh"].as_f64().unwrap(),
        gov["eccentricity_m"].as_f64().unwrap(),
    );
    let governing = direct
        .iter()
        .find(|d| d.0 == gs && d.1 == ge)
        .map(|d| d.2.clone())
        .unwrap_or_else(|| {
            // A refined speed lies strictly between two grid speeds of its line.
            assert!(gs > 2.5 && gs < 10.0 && gov["label"].as_str().unwrap().contains("refined"));
            solve_direct(
                &json!({"bridge": "ribbon-84-hinged-steel", "vehicles": vehicles,
                                 "speed_kmh": gs, "eccentricity_m": ge}),
            )
        });
    let u = summary["freeboard_utilisation"].as_f64().unwrap();
    assert!(
        close(u, governing.freeboard_utilisation),
        "{u} vs {}",
        governing.freeboard_utilisation
    );
    assert!(
        u >= worst.2.freeboard_utilisation,
        "never below the grid's worst"
    );
    let worst = (gs, ge, governing);
    assert!(close(
        summary["daf_deflection"].as_f64().unwrap(),
        worst.2.daf_deflection.unwrap()
    ));
    assert!(close(
        summary["daf_moment"].as_f64().unwrap(),
        worst.2.daf_moment.unwrap()
    ));
    assert!(close(
        summary["max_moment_knm"].as_f64().unwrap(),
        worst.2.max_moment_knm
    ));
    assert_eq!(summary["freeboard_limit"], 0.8);
    // Every refined case is GO and within the grid's speed band.
    for c in summary["refined_cases"].as_array().unwrap() {
        let v = c["speed_kmh"].as_f64().unwrap();
        assert!((2.5..=10.0).contains(&v) && c["verdict"] == "GO", "{c}");
    }
    // Every case the service solved agrees with the direct solve of the same conditions.
    let cases = summary["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 8);
    for c in cases {
        let (s, e) = (
            c["speed_kmh"].as_f64().unwrap(),
            c["eccentricity_m"].as_f64().unwrap(),
        );
        let d = direct
            .iter()
            .find(|d| d.0 == s && d.1 == e)
            .expect("case solved directly");
        assert!(close(
            c["freeboard_utilisation"].as_f64().unwrap(),
            d.2.freeboard_utilisation
        ));
        assert!(close(
            c["daf_deflection"].as_f64().unwrap(),
            d.2.daf_deflection.unwrap()
        ));
    }

    // The full result is the governing case's outcome.
    let (status, result, _) = server.get(&format!("/v1/assessments/{id}/result")).await;
    assert_eq!(status, 200);
    assert_eq!(result["verdict"], "GO");
    assert_eq!(result["case"]["governing"], true);
    assert!(close(
        result["max_deflection_m"].as_f64().unwrap(),
        worst.2.max_deflection_m
    ));
    assert_eq!(
        result["envelope"]["x_m"].as_array().unwrap().len(),
        worst.2.envelope.x_m.len()
    );
    let (status, requested, _) = server
        .get(&format!("/v1/assessments/{id}/result?case=0"))
        .await;
    assert_eq!(status, 200);
    assert!(close(
        requested["freeboard_utilisation"].as_f64().unwrap(),
        direct[0].2.freeboard_utilisation
    ));

    // The permit promises what was solved, no more.
    let permit_id = summary["permit_id"].as_str().unwrap();
    let (status, permit, _) = server.get(&format!("/v1/permits/{permit_id}")).await;
    assert_eq!(status, 200, "{permit}");
    assert_eq!(permit["bridge"], "ribbon-84-hinged-steel");
    assert_eq!(permit["assessment_id"], id.as_str());
    assert_eq!(permit["max_speed_kmh"], 10.0);
    assert_eq!(permit["min_speed_kmh"], 2.5);
    assert_eq!(permit["max_eccentricity_m"], 0.5);
    assert_eq!(permit["min_eccentricity_m"], -0.5);
    assert_eq!(permit["max_vehicles"], 1);
    assert_eq!(permit["max_current_ms"], 0.0);
    // The permit records the robust verdict it rests on: the box (the defaults here) and the
    // robust utilisation, never below the worst nominal case.
    let robust = &summary["robust"];
    assert_eq!(robust["verdict"], "GO");
    assert_eq!(
        permit["freeboard_utilisation"],
        robust["freeboard_utilisation"]
    );
    assert!(permit["freeboard_utilisation"].as_f64().unwrap() >= worst.2.freeboard_utilisation);
    assert_eq!(permit["robust"]["box"], robust["box"]);
    assert_eq!(permit["robust"]["box"][1]["input"], "damping_ratio");
    assert_eq!(permit["robust"]["box"][1]["min"], 0.03);
    let issued =
        chrono::DateTime::parse_from_rfc3339(permit["issued_at"].as_str().unwrap()).unwrap();
    let until =
        chrono::DateTime::parse_from_rfc3339(permit["valid_until"].as_str().unwrap()).unwrap();
    assert_eq!((until - issued).num_hours(), 72);
    assert_eq!(permit["valid_now"], true);

    let vehicle = done["vehicle"]["id"].as_str().unwrap();
    let check =
        |q: &str| format!("/v1/permits/check?bridge=ribbon-84-hinged-steel&vehicle={vehicle}&{q}");
    let (_, inside, _) = server.get(&check("speed_kmh=6&eccentricity_m=-0.3")).await;
    assert_eq!(inside["covered"], true, "{inside}");
    assert_eq!(inside["permit"]["id"], permit_id);
    let (_, faster, _) = server.get(&check("speed_kmh=11")).await;
    assert_eq!(faster["covered"], false, "{faster}");
    // The suggested body is a valid request for exactly the asked crossing.
    let suggested = faster["assess"]["body"].clone();
    assert_eq!(suggested["speed_kmh"], 11.0);
    let req = pontoon::request::request_from_value(suggested).unwrap();
    assert!(req.validate().is_ok());
    let (_, wide, _) = server.get(&check("speed_kmh=5&eccentricity_m=0.8")).await;
    assert_eq!(wide["covered"], false);
    let (_, convoy, _) = server
        .get(&check("speed_kmh=5&vehicle_count=2&spacing_m=30.5"))
        .await;
    assert_eq!(convoy["covered"], false);

    let (_, listed, _) = server
        .get("/v1/permits?bridge=ribbon-84-hinged-steel&valid_now=true")
        .await;
    assert_eq!(listed["items"].as_array().unwrap().len(), 1);
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn no_go_issues_no_permit_and_says_why() {
    let mut server = start(1).await;
    let body = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 90}],
                      "speed_kmh": 10, "verify_envelope": false});
    let direct = solve_direct(&body);
    assert_eq!(
        direct.verdict,
        Verdict::NoGo,
        "the test vehicle must overload the bridge"
    );
    let id = server.submit(&body).await;
    let done = server.wait(&id, Duration::from_secs(60)).await;
    assert_eq!(done["status"], "succeeded");
    let s = &done["summary"];
    assert_eq!(s["verdict"], "NO-GO");
    assert!(close(
        s["freeboard_utilisation"].as_f64().unwrap(),
        direct.freeboard_utilisation
    ));
    assert!(s["permit_id"].is_null());
    assert!(s["no_permit_reason"].as_str().unwrap().starts_with("NO-GO"));
    assert!(done["links"].get("permit").is_none());
    let (_, listed, _) = server.get("/v1/permits").await;
    assert!(listed["items"].as_array().unwrap().is_empty());
    let (_, by_verdict, _) = server.get("/v1/assessments?verdict=NO-GO").await;
    assert_eq!(by_verdict["items"][0]["id"], id.as_str());
    let vehicle = done["vehicle"]["id"].as_str().unwrap();
    let (_, check, _) = server
        .get(&format!(
            "/v1/permits/check?bridge=ribbon-84-hinged-steel&vehicle={vehicle}&speed_kmh=10"
        ))
        .await;
    assert_eq!(check["covered"], false);
    server.stop().await;
}
