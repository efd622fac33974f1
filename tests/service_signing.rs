//! Signed permits end to end: `check` honours only a permit whose stored row still matches its
//! signature (an altered column or a row inserted by hand is refused with a reason), and an
//! exported permit verifies offline with `pontoon permits verify` until any promised field
//! changes.

mod service_common;

use std::time::Duration;

use pontoon::store::db::q;
use serde_json::Value;
use service_common::*;

fn verify(dir: &std::path::Path, doc: &Value, key: &Value) -> (bool, String) {
    verify_text(dir, &serde_json::to_string_pretty(doc).unwrap(), key)
}

/// `pontoon permits verify` on the exported file's exact text.
fn verify_text(dir: &std::path::Path, doc: &str, key: &Value) -> (bool, String) {
    let f = dir.join("permit.json");
    let k = dir.join("key.json");
    std::fs::write(&f, doc).unwrap();
    std::fs::write(&k, key.to_string()).unwrap();
    run_pontoon(
        &[
            "permits".as_ref(),
            "verify".as_ref(),
            f.as_os_str(),
            "--key".as_ref(),
            k.as_os_str(),
        ],
        "",
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn check_honours_only_signed_unaltered_permits() {
    let mut s = start(1).await;
    let id = s.submit(&beam_request(5.0)).await;
    let done = s.wait(&id, Duration::from_secs(120)).await;
    let permit = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, p, _) = s.get(&format!("/v1/permits/{permit}")).await;
    assert_eq!(p["signature"]["valid"], true, "{p}");
    assert_eq!(p["solver_version"], env!("CARGO_PKG_VERSION"));
    let bridge = p["bridge"].as_str().unwrap().to_string();
    let vehicle = p["vehicle"]["id"].as_str().unwrap().to_string();
    let check = |speed: f64| {
        format!("/v1/permits/check?bridge={bridge}&vehicle={vehicle}&speed_kmh={speed}")
    };
    let (_, c, _) = s.get(&check(20.0)).await;
    assert_eq!(c["covered"], true, "{c}");

    // Offline: the exported document verifies with the published key...
    let (st, doc, _) = s.get(&format!("/v1/permits/{permit}/document")).await;
    assert_eq!(st, 200, "{doc}");
    let (st, key, _) = s.get("/v1/permit-signing-key").await;
    assert_eq!(st, 200);
    assert_eq!(key["key_id"], doc["key_id"]);
    let (ok, text) = verify(s.dir.path(), &doc, &key);
    assert!(ok, "{text}");
    assert!(text.contains("signature valid"), "{text}");
    // ...and fails once any promised field changes.
    let edits: [(&str, Value); 6] = [
        ("/speed_kmh/max", Value::from(60.0)),
        ("/valid_until", Value::from("2099-01-01T00:00:00.000000Z")),
        ("/bridge/id", Value::from("ribbon-84-hinged-steel")),
        ("/vehicle/class", Value::from("MLC70T")),
        ("/eccentricity_m/max", Value::from(2.0)),
        ("/solver_version", Value::from("0.0.1")),
    ];
    for (path, value) in edits {
        let mut d = doc.clone();
        *d["document"].pointer_mut(path).unwrap() = value;
        let (ok, text) = verify(s.dir.path(), &d, &key);
        assert!(!ok, "changed {path} still verifies: {text}");
        assert!(text.contains("does not verify"), "{text}");
    }

    // In the database: widen the speed band (both the column and the coverage check reads).
    let db = s.db().await;
    let original: (String, f64) = db
        .one(q("SELECT coverage_json, max_speed_kmh FROM permits WHERE id = $1").bind(&permit))
        .await;
    let widened = original
        .0
        .replace("\"max_speed_kmh\":20.0", "\"max_speed_kmh\":60.0");
    assert_ne!(
        widened, original.0,
        "the coverage names the band: {}",
        original.0
    );
    db.execute(
        q("UPDATE permits SET max_speed_kmh = 60, coverage_json = $1 WHERE id = $2")
            .bind(&widened)
            .bind(&permit),
    )
    .await;
    for speed in [20.0, 40.0] {
        let (_, c, _) = s.get(&check(speed)).await;
        assert_eq!(c["covered"], false, "altered permit honoured: {c}");
        let reasons = c["reasons"].to_string();
        assert!(reasons.contains("signature does not match"), "{c}");
    }
    let (_, p2, _) = s.get(&format!("/v1/permits/{permit}")).await;
    assert_eq!(p2["signature"]["valid"], false, "{p2}");

    // Put it back: honoured again. Then extend its validity: refused.
    db.execute(
        q("UPDATE permits SET max_speed_kmh = $1, coverage_json = $2 WHERE id = $3")
            .bind(original.1)
            .bind(&original.0)
            .bind(&permit),
    )
    .await;
    let (_, c, _) = s.get(&check(20.0)).await;
    assert_eq!(c["covered"], true, "{c}");
    db.execute(
        q("UPDATE permits SET valid_until = '2099-01-01T00:00:00.000000Z' WHERE id = $1")
            .bind(&permit),
    )
    .await;
    let (_, c, _) = s.get(&check(20.0)).await;
    assert_eq!(c["covered"], false, "{c}");

    // A permit inserted by hand for a class never assessed: no signature, or a copied one.
    db.execute(q("INSERT INTO assessments (id, status, request_json, bridge_key, vehicle_id, vehicle_label, \
         convoy_count, spacing_m, eccentricity_m, verify_envelope, case_count, created_at, updated_at) \
         SELECT 'forged', 'succeeded', request_json, 'ribbon-84-hinged-steel', 'veh-forged', 'MLC70T', \
         1, spacing_m, 0, TRUE, 1, created_at, updated_at FROM assessments WHERE id = $1",).bind(&id)).await;
    for copy_signature in [false, true] {
        let sig = match copy_signature {
            false => None,
            true => Some(
                db.scalar::<String>(q("SELECT signature FROM permits WHERE id = $1").bind(&permit))
                    .await,
            ),
        };
        db.execute(q("DELETE FROM permits WHERE id = 'pmt-forged'"))
            .await;
        db.execute(q("INSERT INTO permits (id, assessment_id, bridge_key, vehicle_id, vehicle_label, vehicle_class, \
             min_speed_kmh, max_speed_kmh, spacing_m, max_vehicles, min_eccentricity_m, max_eccentricity_m, \
             min_current_ms, max_current_ms, freeboard_utilisation, freeboard_limit, coverage_json, \
             issued_at, valid_until, solver_version, signing_key_id, signature) \
             SELECT 'pmt-forged', 'forged', 'ribbon-84-hinged-steel', 'veh-forged', 'MLC70T', 'MLC70T', \
             0.1, 100, spacing_m, 1, -5, 5, 0, 5, 0.1, 0.8, \
             '{\"min_speed_kmh\":0.1,\"max_speed_kmh\":100.0,\"speed_grid_kmh\":null,\"min_eccentricity_m\":-5.0,\"max_eccentricity_m\":5.0,\"min_current_ms\":0.0,\"max_current_ms\":5.0,\"vehicle_counts\":[1],\"spacing_m\":30.5,\"vehicles_per_unit\":1}', \
             issued_at, '2099-01-01T00:00:00.000000Z', solver_version, signing_key_id, $1 FROM permits WHERE id = $2",).bind(&sig).bind(&permit)).await;
        let (_, c, _) = s
            .get("/v1/permits/check?bridge=ribbon-84-hinged-steel&vehicle=MLC70T&speed_kmh=10")
            .await;
        assert_eq!(c["covered"], false, "forged permit honoured: {c}");
        let reasons = c["reasons"].to_string();
        let expected = if sig.is_none() {
            "no signature"
        } else {
            "signature does not match"
        };
        assert!(
            reasons.contains("pmt-forged") && reasons.contains(expected),
            "{c}"
        );
    }
    db.close().await;
    s.stop().await;
}

/// Issue 27, items 2 and 3: `permits verify` read the file leniently (the last of two
/// `valid_until` keys won, so a file with an inserted `"valid_until": "2099-…"` before the
/// real one printed "signature valid" while a tool reading the first key saw 2099) and ignored
/// the unsigned envelope (`algorithm: "none"`, another `format` or `key_id` verified). Each is
/// refused now, naming what is wrong, and the untouched file still verifies.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn verify_reads_strictly_and_checks_the_envelope() {
    let mut s = start(1).await;
    let id = s.submit(&beam_request(5.0)).await;
    let done = s.wait(&id, Duration::from_secs(120)).await;
    let permit = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, doc, _) = s.get(&format!("/v1/permits/{permit}/document")).await;
    let (_, key, _) = s.get("/v1/permit-signing-key").await;
    let text = serde_json::to_string_pretty(&doc).unwrap();
    let (ok, out) = verify_text(s.dir.path(), &text, &key);
    assert!(ok, "{out}");

    // The finding: a second valid_until before the real one (a lenient reader keeps the last).
    let real = format!("\"valid_until\": {}", doc["document"]["valid_until"]);
    assert!(text.contains(&real), "{text}");
    let forged = text.replacen(
        &real,
        &format!("\"valid_until\": \"2099-01-01T00:00:00.000000Z\",\n    {real}"),
        1,
    );
    let (ok, out) = verify_text(s.dir.path(), &forged, &key);
    assert!(!ok, "a duplicate valid_until verified: {out}");
    assert!(out.contains("duplicate key \"valid_until\""), "{out}");

    // Trailing data, and a number not in its canonical (signed) form.
    let (ok, out) = verify_text(s.dir.path(), &format!("{text}\n{{}}"), &key);
    assert!(!ok && out.contains("trailing data"), "{out}");
    let max = doc["document"]["speed_kmh"]["max"].to_string();
    let padded = text.replacen(&format!("\"max\": {max}"), &format!("\"max\": {max}0"), 1);
    assert_ne!(padded, text);
    let (ok, out) = verify_text(s.dir.path(), &padded, &key);
    assert!(!ok && out.contains("non-canonical number"), "{out}");

    // The unsigned envelope must say what the signed content is.
    let edits: [(&str, Value, &str); 5] = [
        (
            "algorithm",
            Value::from("none"),
            "unknown signature algorithm",
        ),
        ("format", Value::from("pontoon-permit/2"), "unknown format"),
        (
            "key_id",
            Value::from("ed25519:0000000000000000"),
            "is not the id of the key given",
        ),
        ("key_id", Value::Null, "is not the id of the key given"),
        ("comment", Value::from("x"), "unknown field \"comment\""),
    ];
    for (field, value, expect) in edits {
        let mut d = doc.clone();
        d[field] = value.clone();
        let (ok, out) = verify(s.dir.path(), &d, &key);
        assert!(!ok, "{field} = {value} still verifies: {out}");
        assert!(out.contains(expect), "{field} = {value}: {out}");
    }
    s.stop().await;
}

/// Issue 27, item 7: a restart without the signing key file created a new key, reported
/// ready, and refused every earlier permit as "altered". Now, while a permit signed by the
/// lost key is valid and no running node holds that key, the real server refuses to start
/// (naming the file, the key and the switch); with `new_signing_key` (PONTOON_NEW_SIGNING_KEY)
/// it starts with a new key, the old permit still verifies with the lost key's public half in
/// the keyring (issue 29), and once that key is revoked `check` refuses the old permit naming
/// the key it was signed with.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_lost_signing_key_is_not_replaced_silently() {
    let mut s = start(1).await;
    let id = s.submit(&beam_request(5.0)).await;
    let done = s.wait(&id, Duration::from_secs(120)).await;
    let permit = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, p, _) = s.get(&format!("/v1/permits/{permit}")).await;
    let (_, key, _) = s.get("/v1/permit-signing-key").await;
    let old_key = key["key_id"].as_str().unwrap().to_string();
    let check = format!(
        "/v1/permits/check?bridge={}&vehicle={}&speed_kmh=20",
        p["bridge"].as_str().unwrap(),
        p["vehicle"]["id"].as_str().unwrap()
    );
    assert_eq!(s.get(&check).await.1["covered"], true);
    s.stop().await;

    let key_file = s.dir.path().join("pontoon.signing-key");
    std::fs::remove_file(&key_file).unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let err = pontoon::api::start(test_config_at(&s.database_url, s.dir.path(), 1), listener)
        .await
        .err()
        .expect("a start without the key file is refused");
    let msg = err.to_string();
    for needle in [
        "pontoon.signing-key",
        "is missing",
        "1 permit(s)",
        old_key.as_str(),
        "PONTOON_NEW_SIGNING_KEY",
    ] {
        assert!(msg.contains(needle), "{needle:?} in {msg}");
    }
    assert!(
        !key_file.exists(),
        "no key was created by the refused start"
    );

    let mut config = test_config_at(&s.database_url, s.dir.path(), 1);
    config.new_signing_key = true;
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let running = pontoon::api::start(config, listener).await.expect("starts");
    assert_ne!(running.signing_key.0, old_key);
    assert!(running.signing_key.1, "a new key file was created");
    s.base = format!("http://{}", running.addr);
    s.running = Some(running);
    // The keyring kept the lost key's public half: what it signed still verifies (issue 29).
    let (st, c, _) = s.get(&check).await;
    assert_eq!((st, &c["covered"]), (200, &serde_json::json!(true)), "{c}");
    // Revoked (it may have leaked rather than been lost): refused, naming the key.
    let store = pontoon::store::open(&s.database_url).await.unwrap();
    let now = pontoon::store::timestamp(chrono::Utc::now());
    assert!(
        store
            .revoke_signing_key(&old_key, &now, "test")
            .await
            .unwrap()
    );
    store.close().await;
    let (st, c, _) = s.get(&check).await;
    assert_eq!(st, 200, "{c}");
    assert_eq!(c["covered"], false, "{c}");
    let reasons = c["reasons"].to_string();
    assert!(
        reasons.contains(&format!("signed with key {old_key}")),
        "{reasons}"
    );
    // The next restart has its key file: no question asked.
    s.stop().await;
    s.restart(1).await;
    s.stop().await;
}
