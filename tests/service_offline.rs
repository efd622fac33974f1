//! The permit page's QR code, end to end on a real server: a GO assessment's permit page is
//! fetched over HTTP, its QR code is read back by an independent decoder (`qr_raster`: the
//! page's SVG parsed and rasterised here, decoded by `rqrr`), and the decoded text is checked
//! offline by the `pontoon` binary (`permits verify`, from standard input and from a file):
//! it verifies; one changed byte, or another key, fails. The compact permit's fields are
//! compared with the permit's JSON view, and the size the page states with the decoder's.

mod qr_raster;
mod service_common;

use std::time::Duration;

use serde_json::Value;
use service_common::*;

/// `pontoon permits verify FILE --key KEY` with `text` on standard input when FILE is "-".
fn verify(args: &[&str], key: &std::path::Path, stdin: &str) -> (bool, String) {
    let mut all: Vec<&std::ffi::OsStr> = args.iter().map(std::ffi::OsStr::new).collect();
    all.extend([std::ffi::OsStr::new("--key"), key.as_os_str()]);
    run_pontoon(&all, stdin)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_permit_pages_qr_code_decodes_and_verifies_offline() {
    let s = start(1).await;
    let id = s.submit(&beam_request(5.0)).await;
    let done = s.wait(&id, Duration::from_secs(120)).await;
    assert_eq!(done["status"], "succeeded", "{done}");
    let permit = done["summary"]["permit_id"].as_str().unwrap().to_string();
    let (_, view, _) = s.get(&format!("/v1/permits/{permit}")).await;
    let html = s.text(&format!("/v1/permits/{permit}/page")).await;
    let qr = qr_raster::decode_svg(qr_raster::svg_after(&html, "id=\"permit-qr\""));
    let text = qr.text.clone();
    println!(
        "compact permit: {} bytes, QR version {}, format ECC bits {:02b}\n{text}",
        text.len(),
        qr.version,
        qr.ecc_bits
    );
    assert!(text.starts_with("PNT1."), "{text}");
    // Scannable: version 20 or less at level M (format bits 00, ISO/IEC 18004 Table 12).
    assert!(qr.version <= 20, "version {}", qr.version);
    assert_eq!(qr.ecc_bits, 0b00, "error correction M");
    // The page states the size and version the decoder found.
    assert!(
        html.contains(&format!(
            "{} bytes; QR version {}, error correction M",
            text.len(),
            qr.version
        )),
        "the page states the payload's size"
    );
    // What the code carries is the permit as its JSON view shows it.
    let json: Value = serde_json::from_str(
        text.strip_prefix("PNT1.")
            .unwrap()
            .rsplit_once('.')
            .unwrap()
            .0,
    )
    .unwrap();
    assert_eq!(json["permit_id"], view["id"]);
    assert_eq!(json["bridge"], view["bridge"]);
    assert_eq!(json["vehicle"], view["vehicle"]["id"]);
    assert_eq!(json["speed_kmh"][0], view["min_speed_kmh"]);
    assert_eq!(json["speed_kmh"][1], view["max_speed_kmh"]);
    assert_eq!(json["eccentricity_m"][1], view["max_eccentricity_m"]);
    assert_eq!(json["valid_until"], view["valid_until"]);

    let dir = tempfile::tempdir().unwrap();
    let key = dir.path().join("key.json");
    let (_, published, _) = s.get("/v1/permit-signing-key").await;
    std::fs::write(&key, published.to_string()).unwrap();
    let (ok, out) = verify(&["permits", "verify", "-"], &key, &text);
    assert!(ok, "{out}");
    assert!(
        out.contains(&permit) && out.contains("signature valid"),
        "{out}"
    );
    // From a file too, with the trailing newline a scanner app may add.
    let file = dir.path().join("scanned.txt");
    std::fs::write(&file, format!("{text}\n")).unwrap();
    let (ok, out) = verify(&["permits", "verify", file.to_str().unwrap()], &key, "");
    assert!(ok, "{out}");

    // One byte changed, in the signed JSON (a digit of the top speed, a letter of the
    // bridge) or in the signature: refused.
    let top = format!("\"speed_kmh\":[{},", view["min_speed_kmh"]);
    let at = text.find(&top).expect("the speed band") + top.len();
    let bridge_at = text.find("\"bridge\":\"").unwrap() + "\"bridge\":\"".len();
    let sig_at = text.len() - 10;
    for i in [at, bridge_at, sig_at] {
        let mut b = text.clone().into_bytes();
        b[i] = if b[i] == b'1' {
            b'2'
        } else if b[i].is_ascii_digit() {
            b'1'
        } else if b[i] == b'x' {
            b'y'
        } else {
            b'x'
        };
        let altered = String::from_utf8(b).unwrap();
        let (ok, out) = verify(&["permits", "verify", "-"], &key, &altered);
        assert!(!ok, "byte {i} changed must fail: {out}");
        assert!(out.contains("does not verify"), "{out}");
    }
    // Another service's key: refused.
    let other = dir.path().join("other.key");
    std::fs::write(&other, pontoon::signing::Signer::generate().public_b64()).unwrap();
    let (ok, out) = verify(&["permits", "verify", "-"], &other, &text);
    assert!(!ok, "{out}");

    // A revoked permit's page carries no code (a printed one cannot learn of the revocation:
    // docs/service.md, *Offline checking*).
    let (st, v, _) = s
        .post(
            &format!("/v1/permits/{permit}/revoke"),
            &serde_json::json!({"reason": "test"}),
        )
        .await;
    assert_eq!(st, 200, "{v}");
    let html = s.text(&format!("/v1/permits/{permit}/page")).await;
    assert!(
        !html.contains("permit-qr"),
        "no QR code on a revoked permit"
    );
}
