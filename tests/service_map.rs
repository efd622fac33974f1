//! Bridges on a map and the signed crossing card, on a real server with a fresh database:
//! registered bridges with sites; `?bbox=` against a point-in-box rule written here (points
//! inside, outside and on the edges; a box across the antimeridian); 422s naming the field
//! with its range; the GeoJSON FeatureCollection checked against RFC 7946's rules by hand
//! (types, [longitude, latitude] order, numbers, bridges without a site left out); the
//! heaviest tracked and wheeled class per condition taken here from the study's own class
//! results (the heaviest MLC permitted, by kind) and compared with the map's; the card
//! document verified offline by the `pontoon` binary (and refused with one byte changed or
//! another key); the card page's QR code decoded independently (`qr_raster`) and verified.
//!
//! The card is small so it runs in seconds: three classes, one condition, one grid speed
//! (5 km/h) on the hinged bridge registered under an id of its own.

mod qr_raster;
mod service_common;

use std::time::Duration;

use serde_json::{Value, json};
use service_common::*;

/// (id, longitude, latitude)
const SITES: [(&str, f64, f64); 6] = [
    ("br-corner", 8.0, 45.0),     // the box's south-west corner
    ("br-edge", 20.0, 47.5),      // on its east edge
    ("br-inside", 12.5, 48.25),   // inside
    ("br-east", 20.000001, 47.5), // just outside the east edge
    ("br-fiji", 179.5, -17.8),    // west of the antimeridian
    ("br-samoa", -171.7, -13.8),  // east of it
];

fn in_box(b: [f64; 4], lon: f64, lat: f64) -> bool {
    let lon_in = if b[0] <= b[2] {
        b[0] <= lon && lon <= b[2]
    } else {
        lon >= b[0] || lon <= b[2]
    };
    lon_in && b[1] <= lat && lat <= b[3]
}

async fn ids_in(s: &TestServer, bbox: &str) -> Vec<String> {
    let (st, v, _) = s.get(&format!("/v1/bridges?bbox={bbox}")).await;
    assert_eq!(st, 200, "{v}");
    let mut ids: Vec<String> = v["items"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["id"].as_str().unwrap().to_string())
        .collect();
    ids.sort();
    ids
}

fn expected_in(b: [f64; 4]) -> Vec<String> {
    let mut ids: Vec<String> = SITES
        .iter()
        .filter(|(_, lon, lat)| in_box(b, *lon, *lat))
        .map(|(id, _, _)| id.to_string())
        .collect();
    ids.sort();
    ids
}

/// RFC 7946: §3.3 a FeatureCollection has "features", an array of Features; §3.2 a Feature
/// has "geometry" and "properties" (an object or null) and an id that is a string or number;
/// §3.1.2 a Point's "coordinates" is one position; §3.1.1 a position is [longitude,
/// latitude], numbers, longitude in -180..180 and latitude in -90..90.
fn check_rfc7946(fc: &Value) {
    assert_eq!(fc["type"], "FeatureCollection");
    for f in fc["features"].as_array().expect("features is an array") {
        assert_eq!(f["type"], "Feature", "{f}");
        assert!(f["id"].is_string() || f["id"].is_number(), "{f}");
        assert!(
            f["properties"].is_object() || f["properties"].is_null(),
            "{f}"
        );
        let g = &f["geometry"];
        assert_eq!(g["type"], "Point", "{f}");
        let c = g["coordinates"].as_array().expect("coordinates");
        assert_eq!(c.len(), 2, "{f}");
        let (lon, lat) = (c[0].as_f64().unwrap(), c[1].as_f64().unwrap());
        assert!(
            (-180.0..=180.0).contains(&lon) && (-90.0..=90.0).contains(&lat),
            "{f}"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bridges_on_a_map_with_their_signed_card() {
    let s = start(2).await;
    let (_, preset, _) = s.get("/v1/bridges/ribbon-84-hinged-steel").await;
    let spec = preset["bridge"].clone();
    assert_eq!(preset["site"], Value::Null, "presets have no site");

    // Bad sites: 422 naming the field and its range, nothing registered.
    let (st, v, h) = s
        .post(
            "/v1/bridges",
            &json!({"id": "br-bad", "bridge": spec, "site": {"latitude_deg": 91, "longitude_deg": 0}}),
        )
        .await;
    assert_problem(st, 422, &v, &h, "site.latitude_deg");
    assert!(v.to_string().contains("-90 to 90"), "{v}");
    let (st, _, _) = s.get("/v1/bridges/br-bad").await;
    assert_eq!(st, 404);

    for (id, lon, lat) in SITES {
        let (st, v, _) = s
            .post(
                "/v1/bridges",
                &json!({"id": id, "bridge": spec, "site": {"latitude_deg": lat, "longitude_deg": lon,
                        "river": "Danube", "gap_width_m": 84.5, "label": format!("site of {id}")}}),
            )
            .await;
        assert_eq!(st, 201, "{v}");
        assert_eq!(v["site"]["latitude_deg"], lat, "{v}");
    }
    // A bridge registered without a site, which gets one by PUT later.
    let (st, v, _) = s
        .post("/v1/bridges", &json!({"id": "br-later", "bridge": spec}))
        .await;
    assert_eq!((st, &v["site"]), (201, &Value::Null), "{v}");

    // bbox: inside, the edges and the corner in, just outside out; presets never in.
    let b = [8.0, 45.0, 20.0, 48.25];
    assert_eq!(ids_in(&s, "8,45,20,48.25").await, expected_in(b));
    assert_eq!(
        expected_in(b),
        ["br-corner", "br-edge", "br-inside"],
        "the rule here agrees with the sites' comments"
    );
    // Across the antimeridian (min_lon > max_lon).
    let wrap = [170.0, -20.0, -170.0, 0.0];
    assert_eq!(ids_in(&s, "170,-20,-170,0").await, expected_in(wrap));
    assert_eq!(expected_in(wrap), ["br-fiji", "br-samoa"]);
    // A page of one at a time walks the same set.
    let (_, p1, _) = s.get("/v1/bridges?bbox=8,45,20,48.25&page_size=1").await;
    let token = p1["next_page_token"].as_str().unwrap();
    let (_, p2, _) = s
        .get(&format!(
            "/v1/bridges?bbox=8,45,20,48.25&page_size=1&page_token={token}"
        ))
        .await;
    assert_eq!(p1["items"][0]["id"], "br-corner");
    assert_eq!(p2["items"][0]["id"], "br-edge");
    for bad in [
        "8,45,20",
        "8,45,20,x",
        "8,45,200,48",
        "8,50,20,45",
        "8,-95,20,45",
    ] {
        let (st, v, h) = s.get(&format!("/v1/bridges?bbox={bad}")).await;
        assert_problem(st, 422, &v, &h, "bbox");
        assert!(v.to_string().contains("-180 to 180"), "{bad}: {v}");
    }

    // PUT …/site: 422 on a bad field, 409 on a preset, 404 on an unknown id, 200 and listed.
    let site =
        json!({"latitude_deg": 47.0, "longitude_deg": 15.0, "river": "Mur", "gap_width_m": 0});
    let r = s
        .client
        .put(s.url("/v1/bridges/br-later/site"))
        .json(&site)
        .send()
        .await
        .unwrap();
    let (st, v, h) = split(r).await;
    assert_problem(st, 422, &v, &h, "gap_width_m");
    let good =
        json!({"latitude_deg": 47.0, "longitude_deg": 15.0, "river": "Mur", "gap_width_m": 120.0});
    let r = s
        .client
        .put(s.url("/v1/bridges/ribbon-84-hinged-steel/site"))
        .json(&good)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 409);
    let r = s
        .client
        .put(s.url("/v1/bridges/br-nowhere/site"))
        .json(&good)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status().as_u16(), 404);
    let r = s
        .client
        .put(s.url("/v1/bridges/br-later/site"))
        .json(&good)
        .send()
        .await
        .unwrap();
    let (st, v, _) = split(r).await;
    assert_eq!(st, 200, "{v}");
    let (_, v, _) = s.get("/v1/bridges/br-later").await;
    assert_eq!(v["site"]["river"], "Mur", "{v}");
    // The change is audited, and the audit log can be filtered by that action.
    let (st, v, _) = s.get("/v1/audit?action=bridge.site").await;
    assert_eq!(st, 200, "{v}");
    assert!(
        v["items"]
            .as_array()
            .unwrap()
            .iter()
            .any(|a| a["target"]["id"] == "br-later" && a["target"]["kind"] == "bridge"),
        "{v}"
    );
    assert!(
        ids_in(&s, "8,45,20,48.25")
            .await
            .contains(&"br-later".to_string())
    );

    // A small card for br-inside.
    let body = json!({"bridge": "br-inside", "vehicle_classes": ["MLC20T", "MLC40T", "MLC30W"],
                      "conditions": ["normal"], "speed_step_kmh": 5, "max_speed_kmh": 5});
    let (st, v, _) = s.post("/v1/capacity-studies", &body).await;
    assert_eq!(st, 202, "{v}");
    let study = v["id"].as_str().unwrap().to_string();
    let done = s.wait_study(&study, Duration::from_secs(300)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    // The heaviest permitted class per kind, from the class results.
    let classes = done["result"]["classes"].as_array().unwrap();
    let heaviest = |kind: &str| {
        classes
            .iter()
            .filter(|c| c["kind"] == kind && !c["max_speed_kmh"].is_null())
            .max_by_key(|c| c["mlc"].as_u64().unwrap())
            .map(|c| c["vehicle_class"].as_str().unwrap().to_string())
    };
    let (tracked, wheeled) = (heaviest("tracked"), heaviest("wheeled"));
    println!("heaviest tracked {tracked:?}, wheeled {wheeled:?}");
    assert!(
        tracked.is_some() && wheeled.is_some(),
        "a card with both kinds: {classes:?}"
    );

    // GeoJSON: every sited bridge, the one with a card carrying it; content type; RFC 7946.
    let r = s
        .client
        .get(s.url("/v1/bridges?page_size=100"))
        .header("accept", "application/geo+json")
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "application/geo+json");
    let fc: Value = r.json().await.unwrap();
    check_rfc7946(&fc);
    let features = fc["features"].as_array().unwrap();
    let mut ids: Vec<&str> = features.iter().map(|f| f["id"].as_str().unwrap()).collect();
    ids.sort();
    let mut want: Vec<&str> = SITES.iter().map(|x| x.0).chain(["br-later"]).collect();
    want.sort();
    assert_eq!(ids, want, "sited bridges only: no presets");
    for (id, lon, lat) in SITES {
        let f = features.iter().find(|f| f["id"] == id).unwrap();
        assert_eq!(
            f["geometry"]["coordinates"],
            json!([lon, lat]),
            "[lon, lat] order"
        );
        assert_eq!(f["properties"]["river"], "Danube");
        assert_eq!(f["properties"]["gap_width_m"], 84.5);
        assert_eq!(f["properties"]["label"], format!("site of {id}"));
        if id != "br-inside" {
            assert_eq!(f["properties"]["card"], Value::Null, "{f}");
        }
    }
    let f = features.iter().find(|f| f["id"] == "br-inside").unwrap();
    let card = &f["properties"]["card"];
    assert_eq!(card["study_id"], study.as_str());
    let row = &card["rows"][0];
    assert_eq!(row["condition"], "normal");
    assert_eq!(
        row["heaviest_tracked"]["vehicle_class"],
        tracked.clone().unwrap()
    );
    assert_eq!(
        row["heaviest_wheeled"]["vehicle_class"],
        wheeled.clone().unwrap()
    );
    // bbox with GeoJSON.
    let r = s
        .client
        .get(s.url("/v1/bridges?bbox=170,-20,-170,0"))
        .header("accept", "application/geo+json")
        .send()
        .await
        .unwrap();
    let fc: Value = r.json().await.unwrap();
    check_rfc7946(&fc);
    assert_eq!(fc["features"].as_array().unwrap().len(), 2);

    // The signed card document, offline.
    let dir = tempfile::tempdir().unwrap();
    let (st, doc, _) = s.get("/v1/bridges/br-inside/card/document").await;
    assert_eq!(st, 200, "{doc}");
    assert_eq!(doc["document"]["bridge"]["id"], "br-inside");
    assert_eq!(doc["document"]["study_id"], study.as_str());
    assert_eq!(
        doc["document"]["card"][0]["heaviest_tracked"]["vehicle_class"],
        tracked.unwrap()
    );
    let (st, _, _) = s.get("/v1/bridges/br-edge/card/document").await;
    assert_eq!(st, 404, "no card, no document");
    let (_, published, _) = s.get("/v1/permit-signing-key").await;
    let key = dir.path().join("key.json");
    std::fs::write(&key, published.to_string()).unwrap();
    let key = key.to_str().unwrap();
    let text = serde_json::to_string_pretty(&doc).unwrap();
    let file = dir.path().join("card.json");
    std::fs::write(&file, &text).unwrap();
    let (ok, out) = run_pontoon(
        &["card", "verify", file.to_str().unwrap(), "--key", key],
        "",
    );
    assert!(ok, "{out}");
    assert!(
        out.contains("signature valid: card of bridge br-inside"),
        "{out}"
    );
    // One byte changed (the top speed of the heaviest tracked class: 5 → 6).
    let at =
        text.find("\"max_speed_kmh\": 5").expect("a 5 km/h limit") + "\"max_speed_kmh\": ".len();
    let mut b = text.clone().into_bytes();
    b[at] = b'6';
    std::fs::write(&file, &b).unwrap();
    let (ok, out) = run_pontoon(
        &["card", "verify", file.to_str().unwrap(), "--key", key],
        "",
    );
    assert!(!ok && out.contains("does not verify"), "{out}");
    // Another key.
    let other = dir.path().join("other.key");
    std::fs::write(&other, pontoon::signing::Signer::generate().public_b64()).unwrap();
    let (ok, out) = run_pontoon(
        &["card", "verify", "-", "--key", other.to_str().unwrap()],
        &text,
    );
    assert!(!ok, "{out}");
    // The card page's QR code: a reference to this document by its SHA-256 (computed here
    // over the tag and the canonical document, as docs/service.md defines the signed bytes).
    let html = s
        .text(&format!("/v1/capacity-studies/{study}/report"))
        .await;
    let qr = qr_raster::decode_svg(qr_raster::svg_after(&html, "id=\"card-qr\""));
    println!(
        "card reference: {} bytes, QR version {}\n{}",
        qr.text.len(),
        qr.version,
        qr.text
    );
    assert!(qr.text.starts_with("PNC1.") && qr.version <= 20 && qr.ecc_bits == 0);
    let (ok, out) = run_pontoon(&["card", "verify", "-", "--key", key], &qr.text);
    assert!(ok, "{out}");
    use sha2::Digest;
    let signed = format!(
        "pontoon-card/1\n{}",
        pontoon::signing::canonical_json(&doc["document"])
    );
    let digest: String = sha2::Sha256::digest(signed.as_bytes())
        .iter()
        .map(|x| format!("{x:02x}"))
        .collect();
    assert!(
        out.contains(&digest),
        "the reference names the document: {out}"
    );
}
