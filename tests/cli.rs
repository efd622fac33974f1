//! The `pontoon assess` command: JSON on stdout, clear errors and a non-zero exit on bad input.

use std::process::Command;

fn pontoon() -> Command {
    Command::new(env!("CARGO_BIN_EXE_pontoon"))
}

#[test]
fn invalid_scenario_exits_non_zero_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.json");
    std::fs::write(&path, r#"{"bridge": "ribbon-84-rigid-steel", "vehicles": [{"model": "force", "mass_t": 50}], "speed_kmh": 0}"#).unwrap();
    let out = pontoon().arg("assess").arg(&path).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("speed_kmh") && err.contains(">= 1 and <= 120"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

/// A static placement from stdin: the thesis' 50 t load at mid-span of the rigid bridge
/// deflects 0.162 m (Table 4.2, static column).
#[test]
fn static_assessment_prints_json_result() {
    use std::io::Write;
    let mut child = pontoon()
        .args(["assess", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(br#"{"bridge": "ribbon-84-rigid-steel", "vehicles": [{"model": "force", "mass_t": 50}], "mode": "static", "vehicle_positions_m": [42]}"#)
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["verdict"], "GO");
    let d = v["placements"][0]["max_deflection_m"].as_f64().unwrap();
    assert!((d - 0.162).abs() < 0.001, "{d}");
}
