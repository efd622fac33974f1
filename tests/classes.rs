//! Vehicle classes and crossing conditions, end to end: catalogue against the reference table,
//! requests naming classes and conditions, and solver runs on the thesis' hinged bridge.
//!
//! Reference numbers come from `../shared/reference/mlc-vehicles.md` (typed in here again,
//! not read from the catalogue) and from first principles stated beside each assertion.

use pontoon::catalogue::{self, Kind};
use pontoon::conditions::Condition;
use pontoon::fem::model::G;
use pontoon::plan::{self, Solved, SolvedCase};
use pontoon::request::{ScenarioRequest, ValidationErrors, request_from_value};
use pontoon::resolve::{self, Resolved};
use serde_json::{Value, json};

/// mlc-vehicles.md, "Tracked hypothetical vehicles": (MLC, mass t).
const TRACKED_MASS_T: [(u32, f64); 16] = [
    (4, 3.63),
    (8, 7.26),
    (12, 10.88),
    (16, 14.51),
    (20, 18.14),
    (24, 21.77),
    (30, 27.22),
    (40, 36.29),
    (50, 45.36),
    (60, 54.43),
    (70, 63.50),
    (80, 72.58),
    (90, 81.65),
    (100, 90.72),
    (120, 108.86),
    (150, 136.08),
];

/// mlc-vehicles.md, "Wheeled hypothetical vehicles": (MLC, total t, axle loads t).
const WHEELED_T: [(u32, f64, &[f64]); 16] = [
    (4, 4.09, &[0.91, 1.59, 1.59]),
    (8, 8.16, &[2.72, 2.72, 2.72]),
    (12, 13.61, &[2.72, 4.54, 4.54, 1.81]),
    (16, 16.79, &[2.72, 5.90, 5.90, 2.27]),
    (20, 21.77, &[3.63, 7.71, 7.71, 2.72]),
    (24, 25.40, &[4.54, 9.07, 9.07, 2.72]),
    (30, 30.84, &[5.44, 9.98, 9.98, 5.44]),
    (40, 42.63, &[6.35, 11.79, 11.79, 12.70]),
    (50, 52.62, &[7.26, 13.61, 13.61, 18.14]),
    (60, 63.50, &[7.26, 16.33, 16.33, 11.79, 11.79]),
    (70, 73.02, &[9.52, 19.05, 19.05, 12.70, 12.70]),
    (80, 83.45, &[10.89, 21.77, 21.77, 14.51, 14.51]),
    (90, 93.89, &[12.25, 24.49, 24.49, 16.33, 16.33]),
    (100, 104.33, &[13.61, 27.22, 27.22, 18.14, 18.14]),
    (120, 125.19, &[16.33, 32.66, 32.66, 21.77, 21.77]),
    (150, 154.22, &[19.96, 38.10, 38.10, 29.03, 29.03]),
];

/// mlc-vehicles.md, wheeled axle spacings where tabulated (classes ≥ 40).
const WHEELED_SPACINGS_M: [(u32, &[f64]); 6] = [
    (40, &[3.66, 1.22, 4.88]),
    (60, &[3.66, 1.52, 4.57, 1.22]),
    (80, &[3.66, 1.52, 5.49, 1.52]),
    (100, &[3.66, 1.68, 6.25, 1.52]),
    (120, &[3.66, 1.83, 6.10, 1.52]),
    (150, &[3.66, 2.13, 6.71, 1.83]),
];

fn req(v: Value) -> Result<ScenarioRequest, ValidationErrors> {
    request_from_value(v)
}

fn plan(v: Value) -> Result<Resolved, ValidationErrors> {
    req(v).and_then(|r| resolve::resolve(&r))
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn catalogue_reproduces_the_reference_masses_and_axle_loads() {
    for (mlc, mass) in TRACKED_MASS_T {
        let c = catalogue::find(mlc, Kind::Tracked).unwrap();
        assert_eq!(c.mass_t, mass, "{}", c.id);
        assert_eq!(c.id, format!("MLC{mlc}T"));
    }
    for (mlc, total, loads) in WHEELED_T {
        let c = catalogue::find(mlc, Kind::Wheeled).unwrap();
        assert_eq!(c.mass_t, total, "{}", c.id);
        assert_eq!(c.axle_loads_t, loads.to_vec(), "{}", c.id);
        // The table's axle loads add up to its totals (to its 0.01 t rounding).
        assert!(
            (loads.iter().sum::<f64>() - total).abs() < 0.005,
            "{}",
            c.id
        );
    }
    for (mlc, sp) in WHEELED_SPACINGS_M {
        let c = catalogue::find(mlc, Kind::Wheeled).unwrap();
        assert_eq!(c.axle_spacings_m, sp.to_vec(), "{}", c.id);
        assert!(!c.interpolated.contains(&"axle_spacings_m".to_string()));
    }
    // Classes whose spacings the table lacks are marked.
    for mlc in [4, 8, 12, 16, 20, 24, 30, 50, 70, 90] {
        let c = catalogue::find(mlc, Kind::Wheeled).unwrap();
        assert!(
            c.interpolated.contains(&"axle_spacings_m".to_string()),
            "{}",
            c.id
        );
    }
}

#[test]
fn resolved_models_carry_the_table_loads_and_centre_of_mass() {
    for c in catalogue::all() {
        let v = c.vehicle();
        let weight = c.mass_t * 1000.0 * G;
        let sum: f64 = v.axles.iter().map(|a| a.static_load_n).sum();
        // Static reactions sum to the weight.
        assert!(rel(sum, weight) < 1e-9, "{}: {sum} vs {weight}", c.id);
        assert!(rel(v.total_mass_kg(), c.mass_t * 1000.0) < 1e-9, "{}", c.id);
        // Each reaction is the table's axle (or station) load.
        let table: Vec<f64> = match c.kind {
            Kind::Wheeled => WHEELED_T.iter().find(|w| w.0 == c.mlc).unwrap().2.to_vec(),
            Kind::Tracked => vec![c.mass_t / 7.0; 7],
        };
        assert_eq!(v.axles.len(), table.len(), "{}", c.id);
        for (a, p) in v.axles.iter().zip(&table) {
            assert!(
                rel(a.static_load_n, p * 1000.0 * G) < 1e-9,
                "{}: {} vs {}",
                c.id,
                a.static_load_n,
                p * 1000.0 * G
            );
        }
        // The body's centre of mass (offset 0) is at the load centroid: the reactions have no
        // moment about it, and it lies Σ P·x / Σ P behind the first axle (x from the table's
        // spacings, or the stations at the centres of the track's sevenths).
        let moment: f64 = v.axles.iter().map(|a| a.static_load_n * a.offset_m).sum();
        assert!(
            moment.abs() < 1e-9 * weight * c.wheelbase_m.max(1.0),
            "{}",
            c.id
        );
        let mut x = vec![0.0];
        for s in &c.axle_spacings_m {
            x.push(x.last().unwrap() + s);
        }
        let centroid =
            table.iter().zip(&x).map(|(p, x)| p * x).sum::<f64>() / table.iter().sum::<f64>();
        let first = v.axles[0].offset_m;
        assert!((first - centroid).abs() < 1e-9, "{}", c.id);
        if c.kind == Kind::Tracked {
            // The track's ends lie half a station pitch (L/14) beyond the outer stations; the
            // centre of mass is mid-track.
            let l = c.track_contact_length_m.unwrap();
            assert!((first - (l / 2.0 - l / 14.0)).abs() < 1e-9, "{}", c.id);
            assert!((c.centre_of_mass_behind_front_m - l / 2.0).abs() < 1e-9);
        } else {
            assert!((c.centre_of_mass_behind_front_m - centroid).abs() < 1e-9);
        }
    }
}

#[test]
fn a_request_names_a_class_by_id_or_parts_alone_or_in_a_convoy() {
    let base = json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC70T"}, {"vehicle_class": {"mlc": 70, "kind": "wheeled"}}],
        "convoy": {"count": 2},
        "speed_kmh": 10.0,
    });
    let s = req(base).unwrap().validate().unwrap();
    assert_eq!(s.vehicles.len(), 4);
    assert_eq!(s.vehicles[0].class_id.as_deref(), Some("MLC70T"));
    assert_eq!(s.vehicles[1].class_id.as_deref(), Some("MLC70W"));
    assert_eq!(s.vehicles[0].axles.len(), 7);
    assert_eq!(s.vehicles[1].axles.len(), 5);
    // Case and spaces are forgiven; the echo carries the canonical id.
    let s = req(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "mlc 40 w", "name": "truck"}], "speed_kmh": 10.0}))
        .unwrap()
        .validate()
        .unwrap();
    assert_eq!(s.vehicles[0].name, "truck");
    assert_eq!(s.vehicles[0].class_id.as_deref(), Some("MLC40W"));
    // An explicit mass scales the class (the thesis' "MLC 60 ≈ 60 t").
    let s = req(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC60T", "mass_t": 60.0}], "speed_kmh": 10.0}))
        .unwrap()
        .validate()
        .unwrap();
    let w: f64 = s.vehicles[0].axles.iter().map(|a| a.static_load_n).sum();
    assert!(rel(w, 60_000.0 * G) < 1e-9);
}

#[test]
fn unknown_classes_and_foreign_fields_are_field_errors() {
    let e = req(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC65T"}], "speed_kmh": 10.0}))
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.errors.len(), 1);
    assert_eq!(e.errors[0].field, "vehicles[0].vehicle_class");
    assert!(e.errors[0].message.contains("MLC65T"));
    for id in ["MLC4T", "MLC70T", "MLC150W"] {
        assert!(e.errors[0].message.contains(id), "{}", e.errors[0].message);
    }
    let e = req(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": {"mlc": 65, "kind": "tracked"}}], "speed_kmh": 10.0}))
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.errors[0].field, "vehicles[0].vehicle_class");
    // A class's model comes from the catalogue.
    let e = req(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T", "axle_count": 3}], "speed_kmh": 10.0}))
        .unwrap()
        .validate()
        .unwrap_err();
    assert_eq!(e.errors[0].field, "vehicles[0].axle_count");
    // A malformed class is a parse error at the path of what is wrong in it.
    let e = req(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": {"mlc": 70, "kind": "hover"}}]}))
        .unwrap_err();
    assert_eq!(e.errors[0].field, "vehicles[0].vehicle_class.kind");
    assert!(e.errors[0].message.contains("hover"), "{:?}", e.errors[0]);
}

/// Peak static moment and deflection over a sweep of placements on the hinged bridge.
fn static_sweep(vehicle: Value) -> (f64, f64, f64) {
    // Leading axle every 0.5 m from the entry shore to the exit shore (a placement must put an
    // axle on the bridge; past 84 m only the trailing axles stand near the supported shore).
    let positions: Vec<f64> = (0..=168).map(|i| i as f64 * 0.5).collect();
    let s = req(json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [vehicle],
        "mode": "static",
        "vehicle_positions_m": positions,
        "analysis": {"element_length_m": 0.5},
    }))
    .unwrap()
    .validate()
    .unwrap();
    let mass_t = s.vehicles[0].total_mass_kg() / 1000.0;
    let o = pontoon::fem::assess(&s, &Default::default()).unwrap();
    (o.max_moment_knm, o.max_deflection_m, mass_t)
}

#[test]
fn tracked_and_wheeled_classes_of_the_same_number_load_the_hinged_bridge_differently() {
    // MLC 70 tracked: 63.50 t on one 4.575 m track patch (7 stations). MLC 70 wheeled: 73.02 t
    // on five axles spread over 11.58 m. The wheeled vehicle is heavier, but its load is spread
    // over two and a half times the length. A beam's bending moment under a load group falls as
    // the group lengthens (the moment influence line is peaked under the load, so spreading
    // the same weight away from the peak lowers the sum), while the draft is governed by the
    // total weight against buoyancy over the bridge's ≈ 20 m load-spreading length and
    // changes much less. So:
    let (m_t, d_t, mass_t) = static_sweep(json!({"vehicle_class": "MLC70T"}));
    let (m_w, d_w, mass_w) = static_sweep(json!({"vehicle_class": "MLC70W"}));
    assert!((mass_t - 63.50).abs() < 1e-9 && (mass_w - 73.02).abs() < 1e-9);
    // (1) per tonne, the compact tracked load bends the bridge more, and deflects it more;
    assert!(m_t / mass_t > 1.15 * (m_w / mass_w), "{m_t} {m_w}");
    assert!(d_t / mass_t > d_w / mass_w, "{d_t} {d_w}");
    // (2) at equal total mass (the wheeled geometry scaled to 63.50 t) the tracked vehicle's
    // peak moment is the larger — concentration, not weight, makes the difference;
    let (m_w_eq, _, mass_w_eq) = static_sweep(json!({"vehicle_class": "MLC70W", "mass_t": 63.50}));
    assert!((mass_w_eq - 63.50).abs() < 1e-9);
    assert!(m_t > m_w_eq, "{m_t} vs {m_w_eq}");
    // (3) and it stays the larger even against the 15 % heavier real wheeled class.
    assert!(m_t > m_w, "{m_t} vs {m_w}");
}

#[test]
fn a_normal_crossing_is_assessed_at_both_roadway_edges_and_reports_the_worse() {
    let p = plan(json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC70T"}],
        "condition": "normal",
        "analysis": {"element_length_m": 1.0},
    }))
    .unwrap();
    // Roadway 4.09 m (Standard Ribbon Bridge, mlc-vehicles.md); MLC 70 tracked width
    // (3.35 + 3.66)/2 = 3.505 m, interpolated between MLC 60 and 80 of the same table.
    let e = (4.09 - 3.505) / 2.0;
    assert_eq!(p.eccentricities_m.len(), 2);
    assert!((p.eccentricities_m[0] - e).abs() < 1e-9);
    assert!((p.eccentricities_m[1] + e).abs() < 1e-9);
    // Thesis Table 1.1: essential speed above MLC 30 is 16 km/h; normal spacing 30.5 m.
    assert!((p.scenario.speed_ms * 3.6 - 16.0).abs() < 1e-9);
    assert!((p.scenario.spacing_m - 30.5).abs() < 1e-12);
    // The planner's cases at the requested speed are the two edges; solve them and let the
    // planner's one governing rule and summary report the worse.
    let planned = plan::plan(
        &req(json!({
            "bridge": "ribbon-84-hinged-steel",
            "vehicles": [{"vehicle_class": "MLC70T"}],
            "condition": "normal",
            "analysis": {"element_length_m": 1.0},
        }))
        .unwrap(),
    )
    .unwrap();
    assert_eq!(planned.condition, Some(Condition::Normal));
    let cases: Vec<SolvedCase> = planned
        .cases
        .iter()
        .filter(|(c, _)| c.speed_kmh == Some(16.0))
        .map(|(c, s)| SolvedCase {
            case: c.clone(),
            spacing_m: s.spacing_m,
            outcome: pontoon::fem::assess(s, &Default::default()).unwrap(),
            mirror_of: None,
            scenario: s.clone(),
        })
        .collect();
    assert_eq!(cases.len(), 2);
    let refs: Vec<&pontoon::fem::Outcome> = cases.iter().map(|c| &c.outcome).collect();
    let g = plan::governing(&refs).unwrap();
    let solved = Solved {
        governing: g,
        bounding: 2,
        max_refinement_solves: 0,
        cases,
        robust: None,
    };
    let a = plan::summarise(&planned, &solved);
    let worst = solved
        .cases
        .iter()
        .map(|c| c.outcome.freeboard_utilisation)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(a.freeboard_utilisation, worst);
    let governing_eccentricity_m = a.governing_case.eccentricity_m;
    assert_eq!(
        solved.governing().outcome.eccentricity_m,
        governing_eccentricity_m
    );
    assert!(
        solved
            .cases
            .iter()
            .any(|c| c.case.eccentricity_m == governing_eccentricity_m)
    );
    assert!(a.verdict_reason.contains("normal"));
    // The two runs are each other's mirror image (the bridge section is laterally symmetric
    // and nothing else acts sideways yet), and off-centre driving twists the bridge: each
    // edge case has the same draft and more torsion than the same crossing on the centre line.
    let (c0, c1) = (&solved.cases[0].outcome, &solved.cases[1].outcome);
    assert!(rel(c0.max_edge_deflection_m, c1.max_edge_deflection_m) < 1e-6);
    let mut centre = p.scenario.clone();
    centre.eccentricity_m = 0.0;
    let o0 = pontoon::fem::assess(&centre, &Default::default()).unwrap();
    assert!(c0.max_torsion_knm > o0.max_torsion_knm + 1.0);
    assert!(c0.max_edge_deflection_m > o0.max_edge_deflection_m);
    assert!(a.freeboard_utilisation > o0.freeboard_utilisation);
}

#[test]
fn the_worse_case_is_no_go_first_then_the_higher_utilisation() {
    let p = plan(json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC8W"}],
        "mode": "static",
        "vehicle_positions_m": [40.0],
        "analysis": {"element_length_m": 3.5},
    }))
    .unwrap();
    let a = pontoon::fem::assess(&p.scenario, &Default::default()).unwrap();
    let mut b = a.clone();
    b.freeboard_utilisation += 0.01;
    assert!(plan::is_worse(&b, &a));
    assert!(!plan::is_worse(&a, &b));
    assert!(!plan::is_worse(&a, &a.clone()));
    let mut nogo = a.clone();
    nogo.verdict = pontoon::fem::Verdict::NoGo;
    nogo.freeboard_utilisation -= 0.5;
    assert!(plan::is_worse(&nogo, &b));
}

#[test]
fn caution_and_risk_fill_centre_line_speed_and_spacing() {
    let p = plan(json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC70T"}],
        "convoy": {"count": 2},
        "condition": "caution",
    }))
    .unwrap();
    // TM 5-5420-209-12 §2-24 via mlc-vehicles.md: caution ≤ 12.9 km/h, 45.7 m, centre line.
    assert_eq!(p.eccentricities_m, vec![0.0]);
    assert!((p.scenario.speed_ms * 3.6 - 12.9).abs() < 1e-9);
    assert!((p.scenario.spacing_m - 45.7).abs() < 1e-12);
    assert_eq!(p.scenario.vehicles.len(), 2);
    let p = plan(json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC70W"}],
        "condition": "risk",
    }))
    .unwrap();
    assert!((p.scenario.speed_ms * 3.6 - 4.8).abs() < 1e-9);
    assert_eq!(p.scenario.eccentricity_m, 0.0);
    // Normal crossing of light classes: 25 km/h up to MLC 30 (thesis Table 1.1).
    let p = plan(json!({
        "bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC30W"}, {"vehicle_class": "MLC24T"}],
        "condition": "normal",
    }))
    .unwrap();
    assert!((p.scenario.speed_ms * 3.6 - 25.0).abs() < 1e-9);
}

#[test]
fn a_risk_crossing_with_two_vehicles_is_refused() {
    for body in [
        json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}, {"vehicle_class": "MLC40W"}], "condition": "risk"}),
        json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "convoy": {"count": 2}, "condition": "risk"}),
    ] {
        let e = plan(body).unwrap_err();
        assert_eq!(e.errors.len(), 1, "{e}");
        let f = &e.errors[0];
        assert!(
            f.field == "vehicles" || f.field == "convoy.count",
            "{}",
            f.field
        );
        assert!(f.message.contains("condition \"risk\""), "{}", f.message);
        assert!(
            f.message.contains("1 vehicle on the bridge"),
            "{}",
            f.message
        );
        assert!(f.message.contains("puts 2"), "{}", f.message);
    }
}

#[test]
fn explicit_values_that_break_the_condition_name_both_fields() {
    let case = |extra: Value, cond: &str| -> Vec<(String, String)> {
        let mut body = json!({
            "bridge": "ribbon-84-hinged-steel",
            "vehicles": [{"vehicle_class": "MLC70T"}],
            "condition": cond,
        });
        for (k, v) in extra.as_object().unwrap() {
            body[k] = v.clone();
        }
        plan(body)
            .unwrap_err()
            .errors
            .into_iter()
            .map(|e| (e.field, e.message))
            .collect()
    };
    let e = case(json!({"speed_kmh": 20.0}), "caution");
    assert_eq!(e[0].0, "speed_kmh");
    assert!(e[0].1.contains("condition \"caution\"") && e[0].1.contains("12.9"));
    let e = case(json!({"speed_kmh": 5.0}), "risk");
    assert_eq!(e[0].0, "speed_kmh");
    assert!(e[0].1.contains("condition \"risk\"") && e[0].1.contains("4.8"));
    let e = case(
        json!({"convoy": {"count": 2, "spacing_m": 30.5}}),
        "caution",
    );
    assert_eq!(e[0].0, "convoy.spacing_m");
    assert!(e[0].1.contains("condition \"caution\"") && e[0].1.contains("45.7"));
    let e = case(json!({"convoy": {"count": 2, "spacing_m": 20.0}}), "normal");
    assert_eq!(e[0].0, "convoy.spacing_m");
    assert!(e[0].1.contains("condition \"normal\""));
    let e = case(json!({"eccentricity_m": 0.5}), "caution");
    assert_eq!(e[0].0, "eccentricity_m");
    assert!(e[0].1.contains("condition \"caution\"") && e[0].1.contains("centre line"));
    let e = case(json!({"eccentricity_m": 0.2}), "normal");
    assert_eq!(e[0].0, "eccentricity_m");
    assert!(e[0].1.contains("condition \"normal\""));
    // Values inside the rules are accepted.
    assert!(
        plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "condition": "caution", "speed_kmh": 10.0, "eccentricity_m": 0.0, "convoy": {"count": 2, "spacing_m": 60.0}}))
            .is_ok()
    );
    // A normal crossing of a vehicle that is not an unscaled class needs an explicit speed.
    let e = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40.0}], "condition": "normal"}))
        .unwrap_err();
    assert_eq!(e.errors[0].field, "speed_kmh");
    assert!(e.errors[0].message.contains("condition \"normal\""));
}

#[test]
fn a_vehicle_wider_than_the_roadway_cannot_cross_under_a_condition() {
    // MLC 120 tracked is 4.27 m wide (mlc-vehicles.md); the presets' roadway is 4.09 m.
    let e = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC120T"}], "condition": "risk"}))
        .unwrap_err();
    assert_eq!(e.errors[0].field, "vehicles[0]");
    assert!(e.errors[0].message.contains("roadway"));
    // A vehicle of unknown width under normal: centre line on the roadway edge, with a warning.
    let p = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40.0}], "condition": "normal", "speed_kmh": 10.0}))
        .unwrap();
    assert!((p.eccentricities_m[0] - 4.09 / 2.0).abs() < 1e-12);
    assert!(!p.applied.unwrap().warnings.is_empty());
    // With its width given: (4.09 − 2.5)/2.
    let p = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40.0, "width_m": 2.5}], "condition": "normal", "speed_kmh": 10.0}))
        .unwrap();
    assert!((p.eccentricities_m[0] - 0.795).abs() < 1e-12);
}

#[test]
fn requests_without_a_condition_keep_their_old_meaning() {
    let p = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40.0}], "speed_kmh": 10.0, "eccentricity_m": 0.5}))
        .unwrap();
    assert_eq!(p.condition, None);
    assert_eq!(p.eccentricities_m, vec![0.5]);
    assert!((p.scenario.spacing_m - 30.5).abs() < 1e-12);
    let e = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40.0}]}))
        .unwrap_err();
    assert_eq!(e.errors[0].field, "speed_kmh");
}

#[test]
fn every_example_in_docs_vehicles_md_plans() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/vehicles.md")).unwrap();
    let mut n = 0;
    for block in text.split("```json").skip(1) {
        let json = block.split("```").next().unwrap();
        let r = pontoon::request::parse_request(json).unwrap_or_else(|e| panic!("{e}\n{json}"));
        let p = resolve::resolve(&r).unwrap_or_else(|e| panic!("{e}\n{json}"));
        assert!(p.condition.is_some(), "{json}");
        n += 1;
    }
    assert_eq!(n, 4);
}

#[test]
fn documented_eccentricity_limits_follow_from_the_widths() {
    // docs/vehicles.md quotes these for the 4.09 m roadway; widths from the reference table:
    // MLC 70 T (3.35 + 3.66)/2; MLC 70 W gauge (2.38 + 2.26)/2 + 0.30 m tyre; MLC 100 T 3.96.
    for (id, w) in [
        ("MLC70T", 3.505),
        ("MLC70W", (2.38 + 2.26) / 2.0 + 0.30),
        ("MLC100T", 3.96),
    ] {
        let c = catalogue::get(id).unwrap();
        assert!((c.overall_width_m - w).abs() < 1e-9, "{id}");
        let p = plan(json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": id}], "condition": "normal"}))
            .unwrap();
        assert!(
            (p.eccentricities_m[0] - (4.09 - w) / 2.0).abs() < 1e-9,
            "{id}"
        );
    }
}

/// A permit for a class must only ever be a permit for the class as catalogued: a scaled or
/// re-tuned variant keeps its own physics but loses the class id, so `check?vehicle=MLC60T`
/// cannot match it.
#[test]
fn only_the_catalogued_class_carries_its_id() {
    let resolve = |v: serde_json::Value| {
        let req = pontoon::request::request_from_value(serde_json::json!({
            "bridge": "ribbon-84-rigid-steel", "vehicles": [v], "speed_kmh": 10}))
        .unwrap();
        req.validate().unwrap().vehicles[0].class_id.clone()
    };
    assert_eq!(
        resolve(serde_json::json!({"vehicle_class": "MLC60T"})).as_deref(),
        Some("MLC60T")
    );
    assert_eq!(
        resolve(serde_json::json!({"vehicle_class": "MLC60T", "mass_t": 60})),
        None
    );
    assert_eq!(
        resolve(serde_json::json!({"vehicle_class": "MLC60T", "body_frequency_hz": 3})),
        None
    );
}
