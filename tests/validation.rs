//! The committed validation report (docs/validation, written by `pontoon validate --out
//! docs/validation`) has not drifted: the subset of its rows is solved again and must equal the
//! committed `results.json` (1e-5 relative — solver speed-ups are held to 1e-6 on the
//! verification tests); those rows must still agree with the thesis' printed values; and the
//! README has a section for every Chapter 4 table of the thesis with its regeneration command.
//! Rows are matched by their varied parameter `x` (speed; the current in Table A.1).

use pontoon::validate::{Report, SUBSET, THESIS_TABLES};

fn committed() -> Report {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/validation/results.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("docs/validation/results.json"))
        .expect("results.json parses")
}

#[test]
fn the_subset_reproduces_the_committed_report() {
    let fresh = pontoon::validate::run(true, 2).expect("subset solves");
    let old = committed();
    assert!(!old.subset, "the committed report is the full run");
    assert_eq!(fresh.tables.len(), SUBSET.len());
    for t in &fresh.tables {
        let c = old
            .tables
            .iter()
            .find(|c| c.id == t.id)
            .unwrap_or_else(|| panic!("table {} missing from the committed report", t.id));
        for r in &t.rows {
            let cr = c.rows.iter().find(|c| c.x == r.x).expect("row committed");
            assert_eq!(r.thesis, cr.thesis, "table {} thesis values", t.id);
            for (a, b) in r
                .linear
                .iter()
                .chain(&r.default)
                .zip(cr.linear.iter().chain(&cr.default))
            {
                assert!(
                    (a - b).abs() <= 1e-5 * b.abs().max(1e-9),
                    "table {} at x = {} drifted: {a} now, {b} committed — rerun `pontoon validate --out docs/validation` and commit it if the change is intended",
                    t.id,
                    r.x
                );
            }
        }
    }
}

/// The subset against the thesis itself: Table 4.2 at 30 km/h prints 0.210 m and 3382 kN·m
/// (rigid), Table 4.5 at 30 km/h 0.813 m and 2150 kN·m (hinged). With the thesis' linear water
/// Pontoon lands within 2 %. The default (one-sided) water moves the hinged bridge's answer
/// by more than 2 %, where its hull lifts out of the water (no buoyancy there, and the dry
/// hull's added mass gone with the water: docs/scenario.md, *Water contact*), and leaves the
/// rigid one, whose hull stays wet, within 0.5 % of the linear.
#[test]
fn the_subset_agrees_with_the_thesis() {
    let old = committed();
    for (id, speed, defl, moment) in [("4.2", 30.0, 0.210, 3382.0), ("4.5", 30.0, 0.813, 2150.0)] {
        let t = old.tables.iter().find(|t| t.id == id).unwrap();
        let r = t.rows.iter().find(|r| r.speed_kmh == speed).unwrap();
        assert_eq!(r.thesis, vec![defl, moment], "table {id} extracted");
        assert!(
            (r.linear[0] / defl - 1.0).abs() < 0.02,
            "{id}: {}",
            r.linear[0]
        );
        assert!(
            (r.linear[1] / moment - 1.0).abs() < 0.02,
            "{id}: {}",
            r.linear[1]
        );
        if id == "4.5" {
            assert!(
                (r.default[0] / r.linear[0] - 1.0).abs() > 0.02,
                "{id}: {:?}",
                r
            );
        } else {
            assert!(
                (r.default[0] / r.linear[0] - 1.0).abs() < 0.005,
                "{id}: {:?}",
                r
            );
        }
    }
}

#[test]
fn the_report_covers_every_chapter_4_table() {
    let readme = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/docs/validation/README.md"
    ))
    .expect("docs/validation/README.md");
    assert!(readme.contains("pontoon validate --out docs/validation"));
    // Tables 4.2–4.39 of the thesis (4.1 is the input parameters).
    let tables: serde_json::Value = serde_json::from_str(THESIS_TABLES).unwrap();
    for n in 2..=39 {
        let id = format!("4.{n}");
        assert!(tables.get(&id).is_some(), "thesis table {id} extracted");
        assert!(
            readme.contains(&format!("## Table {id}\n")),
            "README lacks Table {id}"
        );
        let svg = format!(
            "{}/docs/validation/table-{id}.svg",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&svg).unwrap_or_else(|_| panic!("{svg}"));
        roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{svg}: {e}"));
    }
}
