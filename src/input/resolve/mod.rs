//! Validation and resolution: a [`ScenarioRequest`] checked field by field against its allowed
//! range and resolved — presets and registered bridges, vehicle shorthands and catalogue
//! classes, a crossing condition's rules — into the solver's [`Scenario`] (SI throughout).
//!
//! Validation reports *all* bad fields at once, each with a JSON path
//! (`vehicles[0].axles[1].stiffness_kn_m`) and a message naming the allowed range. Units are
//! converted here, once, on the way in.
//!
//! By what it resolves: `bridge`, `vehicle` (axles, bodies, catalogue classes), `condition`
//! (a crossing condition's rules), `crossing` (the whole request into the `Scenario`);
//! `checker` collects the field errors they report.

mod bridge;
mod checker;
mod condition;
mod crossing;
mod vehicle;

pub use bridge::{
    MAX_AREA_M2, MAX_DENSITY_KG_M3, MAX_E_PA, MAX_G_OVER_E, MAX_INERTIA_M4,
    MAX_MASS_PER_LENGTH_KG_M, MIN_AREA_M2, MIN_DENSITY_KG_M3, MIN_E_PA, MIN_G_OVER_E,
    MIN_INERTIA_M4, MIN_MASS_PER_LENGTH_KG_M, validate_bridge,
};
pub(crate) use checker::fmt_num;

use crate::fem::model::Scenario;
use crate::input::conditions::{Applied, Condition};
use crate::input::request::{ScenarioRequest, ValidationErrors};

/// A validated request: the scenario and every lateral position its crossing condition must be
/// assessed at (the planner builds the cases from it).
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub condition: Option<Condition>,
    /// The scenario at the first position (`eccentricities_m[0]`).
    pub scenario: Scenario,
    pub eccentricities_m: Vec<f64>,
    /// What the condition applied (`None` without a condition).
    pub applied: Option<Applied>,
}

/// Validate and resolve against the built-in presets only.
pub fn resolve(req: &ScenarioRequest) -> Result<Resolved, ValidationErrors> {
    req.resolve_with(&|name| crate::input::presets::bridge(name))
}

#[cfg(test)]
mod tests {

    use crate::fem::model::{
        Axle, Body, DEFAULT_BODY_FREQUENCY_HZ, DEFAULT_SUSPENSION_DAMPING_RATIO, G,
        distribute_static_loads, generic_vehicle,
    };
    use crate::input::request::FieldError;
    use crate::input::request::request_from_value;
    use serde_json::json;

    fn errors(v: serde_json::Value) -> Vec<FieldError> {
        match request_from_value(v) {
            Err(e) => e.errors,
            Ok(r) => r.validate().err().map(|e| e.errors).unwrap_or_default(),
        }
    }

    fn has(errs: &[FieldError], field: &str, needle: &str) -> bool {
        errs.iter()
            .any(|e| e.field == field && e.message.contains(needle))
    }

    /// Static mode does not use `speed_kmh`, but a value outside the published range (the one
    /// schema of openapi.yaml, 1–120 km/h) is refused there too, since the request is stored
    /// and echoed: speed 0 with `"mode": "static"`.
    #[test]
    fn a_static_request_holds_a_given_speed_to_its_range() {
        let base = json!({
            "bridge": "ribbon-84-rigid-steel", "mode": "static",
            "vehicle_positions_m": [0.0], "vehicles": [{"model": "force", "mass_t": 40}]
        });
        assert!(errors(base.clone()).is_empty());
        for bad in [0.0, 0.5, 121.0] {
            let mut r = base.clone();
            r["speed_kmh"] = json!(bad);
            assert!(has(&errors(r), "speed_kmh", ">= 1 and <= 120"), "{bad}");
        }
        let mut r = base;
        r["speed_kmh"] = json!(10);
        assert!(
            errors(r).is_empty(),
            "a speed in range is allowed and unused"
        );
    }

    #[test]
    fn every_bad_field_is_named_with_its_range() {
        let errs = errors(json!({
            "bridge": "ribbon-84-rigid-steel",
            "vehicles": [{"model": "sprung", "sprung_mass_t": 0, "unsprung_mass_t": -1, "stiffness_kn_m": 100}],
            "speed_kmh": 130, "eccentricity_m": 5.0,
            "analysis": {"tail_s": -1, "element_length_m": 0.3}
        }));
        assert!(has(&errs, "speed_kmh", ">= 1 and <= 120"), "{errs:?}");
        assert!(has(&errs, "vehicles[0].sprung_mass_t", "> 0"), "{errs:?}");
        assert!(
            has(&errs, "vehicles[0].unsprung_mass_t", ">= 0"),
            "{errs:?}"
        );
        assert!(has(&errs, "analysis.tail_s", ">= 0"), "{errs:?}");
        // Half-width of the 8.13 m deck.
        assert!(has(&errs, "eccentricity_m", "<= 4.065"), "{errs:?}");
        assert!(
            has(
                &errs,
                "analysis.element_length_m",
                "divide the pontoon length 7"
            ),
            "{errs:?}"
        );
    }

    #[test]
    fn unknown_fields_and_wrong_types_name_their_path() {
        let errs = errors(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"model": "force", "mass_t": "heavy"}], "speed_kmh": 10}),
        );
        assert_eq!(errs[0].field, "vehicles[0].mass_t");
        let errs =
            errors(json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [], "sped_kmh": 10}));
        assert!(errs[0].message.contains("sped_kmh"), "{errs:?}");
        let errs = errors(
            json!({"bridge": "no-such", "vehicles": [{"model": "force", "mass_t": 1}], "speed_kmh": 10}),
        );
        assert!(has(&errs, "bridge", "ribbon-84-rigid-steel"), "{errs:?}");
        let errs = errors(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"model": "force", "mass_t": 1, "stiffness_kn_m": 5}], "speed_kmh": 10}),
        );
        assert!(
            has(&errs, "vehicles[0].stiffness_kn_m", "not used"),
            "{errs:?}"
        );
    }

    /// Lever rule: a 40 t body with axles 1 m ahead of and 3 m behind its centre of mass puts
    /// 3/4 of its weight on the front axle; each axle adds its own unsprung weight.
    #[test]
    fn two_axle_static_loads_follow_the_lever_rule() {
        let mut axles = vec![
            Axle {
                offset_m: 1.0,
                unsprung_mass_kg: 1000.0,
                stiffness_n_m: 1e6,
                damping_ns_m: 0.0,
                static_load_n: 0.0,
            },
            Axle {
                offset_m: -3.0,
                unsprung_mass_kg: 2000.0,
                stiffness_n_m: 3e6,
                damping_ns_m: 0.0,
                static_load_n: 0.0,
            },
        ];
        distribute_static_loads(40_000.0, &mut axles);
        let w = 40_000.0 * G;
        assert!((axles[0].static_load_n - (0.75 * w + 1000.0 * G)).abs() < 1e-6 * w);
        assert!((axles[1].static_load_n - (0.25 * w + 2000.0 * G)).abs() < 1e-6 * w);
    }

    #[test]
    fn generic_vehicle_defaults_are_documented_values() {
        let v = generic_vehicle(
            "g".into(),
            50_000.0,
            2,
            6.0,
            DEFAULT_BODY_FREQUENCY_HZ,
            DEFAULT_SUSPENSION_DAMPING_RATIO,
        );
        assert!((v.total_mass_kg() - 50_000.0).abs() < 1e-9);
        let Body::Rigid { mass_kg, .. } = v.body else {
            panic!("two axles give a rigid body")
        };
        assert!((mass_kg - 45_000.0).abs() < 1e-9, "90 % sprung");
        // Bounce frequency sqrt(Σk / M) = 2 Hz.
        let k: f64 = v.axles.iter().map(|a| a.stiffness_n_m).sum();
        assert!(((k / mass_kg).sqrt() / (2.0 * std::f64::consts::PI) - 2.0).abs() < 1e-9);
        let total: f64 = v.axles.iter().map(|a| a.static_load_n).sum();
        assert!((total - 50_000.0 * G).abs() < 1e-6);
    }
}
