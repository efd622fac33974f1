//! Capacity studies through the service, on a real port with a fresh database: submission
//! (202 + Location, Idempotency-Key, problem+json), the card, agreement with independent
//! assessments, permits from the study, and a restart mid-way.

mod service_common;

use std::time::{Duration, Instant};

use pontoon::store::db::q;
use serde_json::{Value, json};
use service_common::*;

const BRIDGE: &str = "ribbon-84-hinged-steel";

async fn submit_study(
    s: &TestServer,
    body: &Value,
    key: Option<&str>,
) -> (u16, Value, reqwest::header::HeaderMap) {
    let mut r = s.client.post(s.url("/v1/capacity-studies")).json(body);
    if let Some(k) = key {
        r = r.header("Idempotency-Key", k);
    }
    split(r.send().await.unwrap()).await
}

/// Two studies on the hinged bridge: MLC 80T under `normal` on a 3.75 km/h grid to 7.5 km/h,
/// and MLC 30T under `risk` (2.5 km/h and the 4.8 km/h cap). The hinged bridge's response to
/// the heavy tracked vehicle grows past the limit between 3.75 and 7.5 km/h, so MLC 80T stops
/// below the cap and the next grid speed is a NO-GO an assessment must reproduce.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn studies_agree_with_assessments_and_issue_permits() {
    let server = start(2).await;
    // Bad input: problem+json naming the field.
    let (st, v, h) = submit_study(
        &server,
        &json!({"bridge": BRIDGE, "vehicle_classes": ["MLC999Q"]}),
        None,
    )
    .await;
    assert_problem(st, 422, &v, &h, "vehicle_classes[0]");
    let (st, v, h) = submit_study(
        &server,
        &json!({"bridge": BRIDGE, "speed_step_kmh": 0}),
        None,
    )
    .await;
    assert_problem(st, 422, &v, &h, "speed_step_kmh");
    let (st, v, h) = submit_study(
        &server,
        &json!({"bridge": BRIDGE, "currents_ms": [0, 7]}),
        None,
    )
    .await;
    assert_problem(st, 422, &v, &h, "currents_ms[1]");

    let normal = json!({"bridge": BRIDGE, "vehicle_classes": ["MLC80T"], "conditions": ["normal"],
                        "speed_step_kmh": 3.75, "max_speed_kmh": 7.5});
    let risk = json!({"bridge": BRIDGE, "vehicle_classes": ["MLC30T"], "conditions": ["risk"]});
    // 202 + Location; the same Idempotency-Key and body replay the same study.
    let (st, v, h) = submit_study(&server, &normal, Some("card-1")).await;
    assert_eq!(st, 202, "{v}");
    let a = v["id"].as_str().unwrap().to_string();
    assert_eq!(
        h["location"].to_str().unwrap(),
        format!("/v1/capacity-studies/{a}")
    );
    assert!(h.get("retry-after").is_some());
    assert_eq!(v["line_count"], 1);
    let (st, again, h) = submit_study(&server, &normal, Some("card-1")).await;
    assert_eq!((st, again["id"].as_str()), (202, Some(a.as_str())));
    assert_eq!(h["idempotent-replayed"], "true");
    let (st, _, _) = submit_study(&server, &risk, Some("card-1")).await;
    assert_eq!(st, 422, "same key, another body");
    let (st, v, _) = submit_study(&server, &risk, None).await;
    assert_eq!(st, 202, "{v}");
    let b = v["id"].as_str().unwrap().to_string();

    // The counts move while the study's one line runs (its heartbeat reports them every 0.5 s
    // here): the line makes tens of crossings of a many-axled vehicle, seconds of work.
    let t0 = Instant::now();
    loop {
        let (_, v, _) = server.get(&format!("/v1/capacity-studies/{a}")).await;
        let live = v["cases_solved"].as_i64().unwrap() + v["cases_reused"].as_i64().unwrap();
        if v["lines_done"] == 0 && live > 0 {
            assert_eq!(v["status"], "running", "{v}");
            // Progress counts crossings, so it moves before the one line is done. The
            // expected count, by hand: the line's speeds are 3.75 and 7.5 km/h; the planner
            // assesses each on its own 2.5 km/h grid ([2.5, 3.75] and [2.5, 5, 7.5]) at ±e
            // (2 lateral positions) and refines the top bracket of each position from its top
            // speed, one solve per split on the 2.5 km/h lattice down to 0.1 km/h for a rising
            // response: 1.25 km/h (3.125, 3.4375, 3.59375, 3.671875) takes 4, 2.5 km/h
            // (2.5 / 2^5 = 0.078 ≤ 0.1 < 2.5 / 2^4) 5; each GO assessment then solves the
            // robust search's tornado, both ends of c_m, damping and bridge mass and one end of
            // water density and vehicle mass: 8.
            // 2·(2 + 4) + 8 + 2·(3 + 5) + 8 = 44.
            assert_eq!(v["cases_expected"], 44, "{v}");
            let p = v["progress"].as_f64().unwrap();
            assert!(p > 0.0 && p < 1.0, "{v}");
            assert_eq!(p, live.min(44) as f64 / 44.0, "{v}");
            break;
        }
        assert_eq!(
            v["lines_done"], 0,
            "the line finished before its counts were seen: {v}"
        );
        assert!(t0.elapsed() < Duration::from_secs(120), "{v}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }

    let mut classes = Vec::new();
    for id in [&a, &b] {
        let done = server.wait_study(id, Duration::from_secs(300)).await;
        assert_eq!(done["status"], "succeeded", "{done}");
        assert_eq!(done["progress"], 1.0);
        let result = &done["result"];
        println!("{}", serde_json::to_string_pretty(result).unwrap());
        assert!(result["cases_solved"].as_u64().unwrap() > 0);
        classes.push(result["classes"][0].clone());
    }
    let (heavy, light) = (&classes[0], &classes[1]);
    assert_eq!(heavy["nogo_speed_kmh"], 7.5, "{heavy}");
    assert_eq!(heavy["max_speed_kmh"], 3.75, "{heavy}");
    assert_eq!(light["max_speed_kmh"], 4.8, "the risk cap: {light}");

    // The card endpoint serves the latest succeeded study's card.
    let (_, latest, _) = server
        .get(&format!(
            "/v1/capacity-studies?bridge={BRIDGE}&status=succeeded"
        ))
        .await;
    assert_eq!(latest["items"].as_array().unwrap().len(), 2, "{latest}");
    let (st, card, _) = server.get(&format!("/v1/bridges/{BRIDGE}/card")).await;
    assert_eq!(st, 200, "{card}");
    assert!([a.as_str(), b.as_str()].contains(&card["study_id"].as_str().unwrap()));

    // Independent assessments on a second server (its own database: nothing cached): at the
    // permitted speed GO with the study's (robust) utilisation, at the next grid speed NO-GO
    // with the study's utilisation there.
    let other = start(2).await;
    let mut jobs = Vec::new();
    for (class, condition, speed, verdict, u) in [
        ("MLC80T", "normal", 3.75, "GO", &heavy["utilisation"]),
        ("MLC80T", "normal", 7.5, "NO-GO", &heavy["nogo_utilisation"]),
        ("MLC30T", "risk", 4.8, "GO", &light["utilisation"]),
    ] {
        let id = other
            .submit(
                &json!({"bridge": BRIDGE, "vehicles": [{"vehicle_class": class}],
                            "condition": condition, "speed_kmh": speed}),
            )
            .await;
        jobs.push((id, class, speed, verdict, u.clone()));
    }
    for (id, class, speed, verdict, u) in jobs {
        let done = other.wait(&id, Duration::from_secs(300)).await;
        assert_eq!(done["status"], "succeeded", "{done}");
        let s = &done["summary"];
        assert_eq!(s["verdict"], verdict, "{class} at {speed} km/h: {s}");
        assert_eq!(
            s["robust"]["freeboard_utilisation"], u,
            "{class} at {speed} km/h"
        );
    }

    // Permits from the studies: the permitted speed band, refused above it with the reason,
    // and only for the condition studied.
    let check = |class: &str, speed: f64, condition: &str| {
        format!(
            "/v1/permits/check?bridge={BRIDGE}&vehicle={class}&speed_kmh={speed}&condition={condition}"
        )
    };
    for (class, condition, v) in [("MLC80T", "normal", 3.75), ("MLC30T", "risk", 4.8)] {
        for speed in [2.5, v] {
            let (st, ok, _) = server.get(&check(class, speed, condition)).await;
            assert_eq!(st, 200, "{ok}");
            assert_eq!(ok["covered"], true, "{class} at {speed} km/h: {ok}");
        }
        let (_, other_condition, _) = server.get(&check(class, v, "caution")).await;
        assert_eq!(other_condition["covered"], false, "{other_condition}");
    }
    let (_, fast, _) = server.get(&check("MLC80T", 5.0, "normal")).await;
    assert_eq!(fast["covered"], false, "{fast}");
    let reasons = fast["reasons"].to_string();
    assert!(
        reasons.contains("speed 5 km/h is outside the verified 2.5–3.75 km/h"),
        "{reasons}"
    );
}

/// A study whose server stops after some of its lines finished, one unfinished line left as a
/// crashed worker's: after the restart the expired line is requeued, the finished lines are
/// not run again (their finish times are untouched), and the study completes once, with one
/// permit per permitted line.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_study_survives_a_restart() {
    let mut server = start(1).await;
    let body = json!({"bridge": BRIDGE, "vehicle_classes": ["MLC30T", "MLC40T"],
                      "conditions": ["risk"]});
    let (st, v, _) = server.post("/v1/capacity-studies", &body).await;
    assert_eq!(st, 202, "{v}");
    let id = v["id"].as_str().unwrap().to_string();
    let t0 = Instant::now();
    loop {
        let (_, v, _) = server.get(&format!("/v1/capacity-studies/{id}")).await;
        if v["lines_done"].as_i64().unwrap() >= 1 {
            assert!(
                v["lines_done"].as_i64().unwrap() < 3,
                "too fast to interrupt: {v}"
            );
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "{v}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // Stop mid-way (the running line is handed back), then make one unfinished line look
    // like a crashed worker's: running, another owner, its lease expired.
    server.stop().await;
    let db = server.db().await;
    let before: Vec<(i64, String)> = db.all(q("SELECT line_index, finished_at FROM study_lines WHERE study_id = $1 AND status = 'done'",).bind(&id)).await;
    assert_eq!(before.len(), 1, "{before:?}");
    let crashed = db.execute(q("UPDATE study_lines SET status = 'running', lease_owner = 'dead-worker', attempts = 1, \
         lease_expires_at = '2000-01-01T00:00:00.000000Z' WHERE study_id = $1 AND line_index = \
         (SELECT MIN(line_index) FROM study_lines WHERE study_id = $2 AND status = 'queued')",).bind(&id).bind(&id)).await;
    assert_eq!(crashed, 1);

    server.restart(2).await;
    let done = server.wait_study(&id, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let after: Vec<(i64, String)> = db.all(q("SELECT line_index, finished_at FROM study_lines WHERE study_id = $1 AND status = 'done'",).bind(&id)).await;
    assert_eq!(after.len(), 2);
    for b in &before {
        assert!(after.contains(b), "line {b:?} was run again: {after:?}");
    }
    // One permit per permitted line, each on its own assessment row.
    let permitted = done["result"]["classes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| !c["max_speed_kmh"].is_null())
        .count() as i64;
    let permits: i64 = db.scalar(q("SELECT COUNT(*) FROM audit WHERE action = 'permit.issue' AND detail LIKE 'for study ' || $1 || '%'",).bind(&id)).await;
    assert_eq!(permits, permitted);
}
