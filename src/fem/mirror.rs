//! Mirror symmetry: a crossing at eccentricity −e is the mirror image of the one at +e.
//!
//! The model is a frame along the bridge's centre line. Its section, hinges, buoyancy, added
//! mass and lift-off are symmetric about the vertical plane through that line; a vehicle is a
//! line of axle loads at one lateral offset `e` and carries no lateral asymmetry of its own.
//! The only other lateral loads are a current's drag and its boats. Without them, mirroring
//! the crossing in that plane maps `e → −e`, leaves heave, pitch, bending, shear, the deck
//! edges' worst deflection, lift-off, wheel contact and every verdict input unchanged, and
//! reverses the sign of the twist: torque, and so the torsion envelopes, `min ↔ −max`.
//!
//! In floating point the solver keeps that symmetry exactly: the vertical and torsional
//! blocks are solved apart, each torque term is its load times `e` (negation is exact), and
//! the deck edges enter every water and edge term as the pair `w ± θ·b/2`, combined by
//! symmetric operations. The tests below solve both crossings on every preset — tracked and
//! wheeled vehicles, convoys, both contact models, fast and slow — and require [`mirrored`] of
//! the one to equal the other in every field, number by number (`==`: a torsion envelope that
//! never leaves its starting zero reads +0.0, and its negated mirror −0.0; the two are the
//! same number). The planner relies on it to solve one of each mirror pair
//! (`plan::execute_with`).

use super::model::{Mode, Scenario};
use super::result::{Envelope, Outcome};

/// Whether `s` is mirror-symmetric in the sense above: a dynamic crossing in still water
/// without boats (a current's drag and boats load the bridge from one side).
pub fn symmetric(s: &Scenario) -> bool {
    s.mode == Mode::Dynamic && s.current.is_none() && s.boats.is_empty()
}

/// `s` mirrored: the same crossing at eccentricity −e.
pub fn scenario(s: &Scenario) -> Scenario {
    Scenario {
        eccentricity_m: -s.eccentricity_m,
        ..s.clone()
    }
}

/// The outcome of the mirrored crossing ([`scenario`]), from the outcome `o` of a
/// [`symmetric`] crossing.
pub fn mirrored(o: &Outcome) -> Outcome {
    let mut m = o.clone();
    m.eccentricity_m = -o.eccentricity_m;
    flip_torsion(&mut m.envelope);
    flip_torsion(&mut m.static_envelope);
    m
}

fn flip_torsion(e: &mut Envelope) {
    let neg = |v: &[f64]| v.iter().map(|x| -x).collect::<Vec<f64>>();
    let (lo, hi) = (neg(&e.torsion_max_knm), neg(&e.torsion_min_knm));
    e.torsion_min_knm = lo;
    e.torsion_max_knm = hi;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::{Control, assess_prepared, prepare};
    use crate::input::request::parse_request;

    fn scenario_of(json: &str) -> Scenario {
        parse_request(json).unwrap().validate().unwrap()
    }

    /// The guarantee the planner relies on: on every preset bridge, for tracked and wheeled
    /// classes, a convoy, both wheel-contact models, both water models and several speeds (below, at and above the
    /// hinged bridge's resonance near 20 km/h, where the hull lifts out and the dry-hull second
    /// solve runs), the crossing at −e equals the mirror of the crossing at +e in every field
    /// of the outcome, number by number (serde_json's `==` takes −0.0 and +0.0 as equal, which
    /// an envelope that stays at its starting zero needs once negated) — the independent
    /// reference is the solver run at −e itself.
    #[test]
    fn a_crossing_at_minus_e_is_the_mirror_of_the_one_at_plus_e() {
        let presets = [
            "ribbon-84-rigid-steel",
            "ribbon-84-hinged-steel",
            "ribbon-84-rigid-aluminium",
            "ribbon-84-hinged-aluminium",
        ];
        // (vehicles, speed km/h, e m, extra analysis settings)
        let runs: [(&str, f64, f64, &str); 5] = [
            (r#"[{"vehicle_class": "MLC70T"}]"#, 20.0, 0.2925, ""),
            (r#"[{"vehicle_class": "MLC40W"}]"#, 12.5, 1.1, ""),
            (
                r#"[{"vehicle_class": "MLC30T"}], "convoy": {"count": 2, "spacing_m": 30.5}"#,
                27.5,
                0.7,
                r#", "wheel_contact": "bilateral""#,
            ),
            (r#"[{"vehicle_class": "MLC60T"}]"#, 7.5, 0.5, ""),
            (
                r#"[{"vehicle_class": "MLC50W"}]"#,
                15.0,
                0.8,
                r#", "buoyancy": "linear""#,
            ),
        ];
        let mut dry = 0;
        for bridge in presets {
            for (k, (vehicles, v, e, extra)) in runs.iter().enumerate() {
                // The slow run and the thesis' linear water only on the hinged steel bridge.
                if k >= 3 && bridge != "ribbon-84-hinged-steel" {
                    continue;
                }
                let at = |ecc: f64| {
                    scenario_of(&format!(
                        r#"{{"bridge": "{bridge}", "vehicles": {vehicles}, "speed_kmh": {v},
                            "eccentricity_m": {ecc}, "analysis": {{"element_length_m": 1.0 {extra}}}}}"#
                    ))
                };
                let (plus, minus) = (at(*e), at(-e));
                assert!(symmetric(&plus) && symmetric(&minus));
                assert_eq!(scenario(&plus), minus);
                let p = prepare(&plus.bridge, &plus.analysis).unwrap();
                let ctl = Control::default();
                let op = assess_prepared(&p, &plus, &ctl).unwrap();
                let om = assess_prepared(&p, &minus, &ctl).unwrap();
                if op.added_mass_when_dry.as_ref().is_some_and(|d| d.hull_dry) {
                    dry += 1;
                }
                assert!(op.max_torsion_knm > 1.0, "{bridge} {vehicles}: no twist");
                let want = serde_json::to_value(&om).unwrap();
                // The two crossings do differ (the twist), so the comparison below can fail.
                assert_ne!(serde_json::to_value(&op).unwrap(), want);
                let got = serde_json::to_value(mirrored(&op)).unwrap();
                assert!(
                    got == want,
                    "{bridge} {vehicles} at {v} km/h: the mirror differs from the solve at -e"
                );
            }
        }
        // The set covers the dry-hull path (added mass leaving and re-joining the structure).
        assert!(dry > 0, "no run lifted the hull out");
    }

    #[test]
    fn a_current_or_boats_break_the_symmetry() {
        let base = r#""bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC40T"}], "speed_kmh": 10, "eccentricity_m": 0.5"#;
        assert!(symmetric(&scenario_of(&format!("{{{base}}}"))));
        let current = scenario_of(&format!(r#"{{{base}, "current": {{"velocity_ms": 1.0}}}}"#));
        assert!(!symmetric(&current));
        let stat = scenario_of(&format!(
            r#"{{{base}, "mode": "static", "vehicle_positions_m": [40]}}"#
        ));
        assert!(!symmetric(&stat));
    }
}
