//! The inputs a verdict must hold across: what nobody measures on the day (issue 26).
//!
//! A crossing's nominal inputs are the model's best values; the real ones lie in ranges. Each
//! uncertain input here has a default range with its source, bounds within which a request (or
//! a bridge's own `uncertainty`) may narrow or widen it, and the rule that moves a solver
//! scenario to a point of the box. The planner's robust search (`plan::robust`) finds the worst
//! point of the box × the speed band; this module knows nothing of that search.
//!
//! | input | default | bounds | source |
//! |---|---|---|---|
//! | added-mass coefficient c_m | 1.0–1.4 | 0.5–2.0 | DNV-RP-C205 (2010) Table A-1: rectangular sections from b/d = 2 (1.36) to the flat plate (1.0); the ribbon bridge's b/d = 7.3 gives 1.18. The roll coefficient follows in proportion |
//! | damping ratio ξ | 3–7 % | 0.5–20 % | floating bridges' measured damping in heave and roll is a few per cent of critical (the thesis assumes 5 %, §3.8.7); 3–7 % brackets it |
//! | water density ρ_w | 1000–1025 kg/m³ | 990–1050 kg/m³ | fresh (1000) to brackish and sea water (1025); 990 is fresh water at 45 °C |
//! | bridge mass per length | ×0.95–1.05 | ×0.8–1.2 | fabrication and wear allowance on the stated 812 kg/m (ballast water, mud, fittings) |
//! | current drag coefficient C_D | 0.5–1.2 | 0.3–2.0 | reference README item 13: the thesis' lateral results imply C_D ≈ 0.5; 1.0 (the default) to 1.2 covers blunt pontoon bows (DNV-RP-C205 §6) |
//! | vehicle mass | ×0.9–1.0 | ×0.7–1.0 for a class, ×0.7–1.2 for a stated mass | a class's vehicle is its upper bound (lighter only); a measured mass may carry its tolerance both ways |
//!
//! The model-form choice that was solved both ways before — the added mass of hull out of the
//! water kept or removed — is not in the box: "kept" is excluded by evidence (docs/scenario.md,
//! *Water contact*; `tests/dry_hull.rs`).

use serde::{Deserialize, Serialize};

use crate::fem::model::Scenario;
use crate::input::request::{FieldError, RangeSpec, UncertaintySpec};

/// One uncertain input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Input {
    AddedMassCoefficient,
    DampingRatio,
    WaterDensityKgM3,
    BridgeMassScale,
    DragCoefficient,
    VehicleMassScale,
}

impl Input {
    pub const ALL: [Input; 6] = [
        Input::AddedMassCoefficient,
        Input::DampingRatio,
        Input::WaterDensityKgM3,
        Input::BridgeMassScale,
        Input::DragCoefficient,
        Input::VehicleMassScale,
    ];

    /// The field name in requests and results.
    pub fn name(self) -> &'static str {
        match self {
            Input::AddedMassCoefficient => "added_mass_coefficient",
            Input::DampingRatio => "damping_ratio",
            Input::WaterDensityKgM3 => "water_density_kg_m3",
            Input::BridgeMassScale => "bridge_mass_scale",
            Input::DragCoefficient => "drag_coefficient",
            Input::VehicleMassScale => "vehicle_mass_scale",
        }
    }

    /// Bounds on a range a request or a bridge may set (closed).
    pub fn bounds(self, class_vehicle: bool) -> (f64, f64) {
        match self {
            Input::AddedMassCoefficient => (0.5, 2.0),
            Input::DampingRatio => (0.005, 0.2),
            Input::WaterDensityKgM3 => (990.0, 1050.0),
            Input::BridgeMassScale => (0.8, 1.2),
            Input::DragCoefficient => (0.3, 2.0),
            Input::VehicleMassScale if class_vehicle => (0.7, 1.0),
            Input::VehicleMassScale => (0.7, 1.2),
        }
    }

    /// The default range around the nominal value (which it always contains).
    pub fn default_range(self, nominal: f64) -> (f64, f64) {
        let (lo, hi): (f64, f64) = match self {
            Input::AddedMassCoefficient => (1.0, 1.4),
            Input::DampingRatio => (0.03, 0.07),
            Input::WaterDensityKgM3 => (1000.0, 1025.0),
            Input::BridgeMassScale => (0.95, 1.05),
            Input::DragCoefficient => (0.5, 1.2),
            Input::VehicleMassScale => (0.9, 1.0),
        };
        (lo.min(nominal), hi.max(nominal))
    }

    fn spec(self, u: &UncertaintySpec) -> Option<RangeSpec> {
        match self {
            Input::AddedMassCoefficient => u.added_mass_coefficient,
            Input::DampingRatio => u.damping_ratio,
            Input::WaterDensityKgM3 => u.water_density_kg_m3,
            Input::BridgeMassScale => u.bridge_mass_scale,
            Input::DragCoefficient => u.drag_coefficient,
            Input::VehicleMassScale => u.vehicle_mass_scale,
        }
    }

    /// The input's nominal value in `s`, `None` where it does not apply (no water, no current,
    /// no vehicle, a bridge without mass).
    pub fn nominal(self, s: &Scenario) -> Option<f64> {
        match self {
            Input::AddedMassCoefficient => s
                .bridge
                .water_density_kg_m3
                .map(|_| s.analysis.added_mass_coefficient),
            Input::DampingRatio => Some(s.analysis.damping_ratio),
            Input::WaterDensityKgM3 => s.bridge.water_density_kg_m3,
            Input::BridgeMassScale => (s.bridge.mass_per_length_kg_m > 0.0).then_some(1.0),
            Input::DragCoefficient => s.current.map(|c| c.drag_coefficient),
            Input::VehicleMassScale => (!s.vehicles.is_empty()).then_some(1.0),
        }
    }
}

/// One input's range as verified.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputRange {
    pub input: Input,
    pub min: f64,
    pub nominal: f64,
    pub max: f64,
    /// Where the range came from: `"default"`, `"bridge"` or `"request"`.
    pub from: RangeSource,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RangeSource {
    Default,
    Bridge,
    Request,
}

/// The box a verdict must hold across: every uncertain input that applies, with its range.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct UncertaintyBox {
    pub inputs: Vec<InputRange>,
    /// The request asked for the nominal inputs alone (no robust verdict, no permit).
    #[serde(default)]
    pub nominal_only: bool,
    /// Latin-hypercube samples for the probability of exceeding the limit (0: none).
    #[serde(default)]
    pub samples: usize,
}

/// The most samples a request may ask for (each a whole plan).
pub const MAX_SAMPLES: usize = 32;

/// A point of the box: one value per input of [`UncertaintyBox::inputs`], in order.
pub type Point = Vec<f64>;

impl UncertaintyBox {
    /// The nominal point.
    pub fn nominal(&self) -> Point {
        self.inputs.iter().map(|r| r.nominal).collect()
    }

    /// The inputs whose range is more than a point (the others cannot move a verdict).
    pub fn varying(&self) -> impl Iterator<Item = (usize, &InputRange)> {
        self.inputs
            .iter()
            .enumerate()
            .filter(|(_, r)| r.max > r.min)
    }

    /// Whether the box is to be searched at all.
    pub fn searched(&self) -> bool {
        !self.nominal_only && self.varying().next().is_some()
    }

    /// `(input, value)` of every input of `p` that differs from its nominal value.
    pub fn describe(&self, p: &[f64]) -> Vec<(Input, f64)> {
        self.inputs
            .iter()
            .zip(p)
            .filter(|(r, x)| **x != r.nominal)
            .map(|(r, x)| (r.input, *x))
            .collect()
    }
}

/// The box of a crossing whose nominal solver scenario is `s`: for each input that applies,
/// the request's range, else the bridge's, else the default, each checked against its bounds
/// and required to contain the nominal value. `class_vehicle`: every vehicle is a catalogued
/// class as catalogued (then the vehicle's mass may only be lighter).
pub fn resolve(
    request: Option<&UncertaintySpec>,
    bridge: Option<&UncertaintySpec>,
    s: &Scenario,
    class_vehicle: bool,
) -> Result<UncertaintyBox, Vec<FieldError>> {
    let mut errors = Vec::new();
    let mut inputs = Vec::new();
    for input in Input::ALL {
        let given = |u: Option<&UncertaintySpec>| u.and_then(|u| input.spec(u));
        let Some(nominal) = input.nominal(s) else {
            if given(request).is_some() {
                errors.push(FieldError {
                    field: format!("uncertainty.{}", input.name()),
                    message: match input {
                        Input::DragCoefficient => "applies only with a current".into(),
                        _ => "does not apply to this crossing (no water, no vehicle or a massless bridge)".into(),
                    },
                });
            }
            continue;
        };
        let (range, from, field) = match (given(request), given(bridge)) {
            (Some(r), _) => (
                (r.min, r.max),
                RangeSource::Request,
                format!("uncertainty.{}", input.name()),
            ),
            (None, Some(r)) => (
                (r.min, r.max),
                RangeSource::Bridge,
                format!("bridge.uncertainty.{}", input.name()),
            ),
            (None, None) => (
                input.default_range(nominal),
                RangeSource::Default,
                String::new(),
            ),
        };
        if from != RangeSource::Default {
            let (lo, hi) = input.bounds(class_vehicle);
            let (min, max) = range;
            let finite = min.is_finite() && max.is_finite();
            if !finite || min < lo || max > hi || min > max {
                let extra = if input == Input::VehicleMassScale && class_vehicle && max > hi {
                    " (a catalogued class's vehicle is its upper bound: lighter only)"
                } else {
                    ""
                };
                errors.push(FieldError {
                    field,
                    message: format!(
                        "must be a range with {lo} <= min <= max <= {hi}{extra}, got {min}..{max}"
                    ),
                });
                continue;
            }
            if nominal < min || nominal > max {
                errors.push(FieldError {
                    field,
                    message: format!("must contain the nominal value {nominal}, got {min}..{max}"),
                });
                continue;
            }
        }
        inputs.push(InputRange {
            input,
            min: range.0,
            nominal,
            max: range.1,
            from,
        });
    }
    let samples = request.and_then(|u| u.samples).unwrap_or(0);
    if samples > MAX_SAMPLES {
        errors.push(FieldError {
            field: "uncertainty.samples".into(),
            message: format!("must be >= 0 and <= {MAX_SAMPLES}, got {samples}"),
        });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    Ok(UncertaintyBox {
        inputs,
        nominal_only: request.and_then(|u| u.nominal_only).unwrap_or(false),
        samples,
    })
}

/// The scenario `s` moved to point `p` of `b` (whose nominal point `s` is): the analysis'
/// added-mass coefficients (roll in proportion to heave) and damping ratio, the water's
/// density, the bridge's mass per length, the current's drag coefficient, and every vehicle's
/// masses and axle loads scaled together (springs and dampers as they are: a lighter load on
/// the same suspension).
pub fn apply(s: &Scenario, b: &UncertaintyBox, p: &[f64]) -> Scenario {
    let mut out = s.clone();
    for (r, &x) in b.inputs.iter().zip(p) {
        if x == r.nominal {
            continue;
        }
        match r.input {
            Input::AddedMassCoefficient => {
                let k = x / r.nominal;
                out.analysis.added_mass_coefficient = x;
                out.analysis.added_inertia_coefficient *= k;
            }
            Input::DampingRatio => out.analysis.damping_ratio = x,
            Input::WaterDensityKgM3 => out.bridge.water_density_kg_m3 = Some(x),
            Input::BridgeMassScale => out.bridge.mass_per_length_kg_m *= x,
            Input::DragCoefficient => {
                if let Some(c) = out.current.as_mut() {
                    c.drag_coefficient = x;
                }
            }
            Input::VehicleMassScale => {
                for v in &mut out.vehicles {
                    scale_vehicle_mass(v, x);
                }
            }
        }
    }
    out
}

fn scale_vehicle_mass(v: &mut crate::fem::model::Vehicle, k: f64) {
    use crate::fem::model::Body;
    v.body = match v.body {
        Body::None => Body::None,
        Body::Bounce { mass_kg } => Body::Bounce {
            mass_kg: mass_kg * k,
        },
        Body::Rigid {
            mass_kg,
            pitch_inertia_kgm2,
        } => Body::Rigid {
            mass_kg: mass_kg * k,
            pitch_inertia_kgm2: pitch_inertia_kgm2 * k,
        },
    };
    for a in &mut v.axles {
        a.unsprung_mass_kg *= k;
        a.static_load_n *= k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenario(body: &str) -> Scenario {
        crate::input::request::parse_request(body)
            .unwrap()
            .validate_with(&|n| crate::input::presets::bridge(n))
            .unwrap()
    }

    /// The defaults on the hinged bridge in still water: five inputs (no drag without a
    /// current), each range the table's and containing the nominal value (c_m from
    /// DNV-RP-C205 Table A-1 interpolated linearly for b/d = 8.13 / 1.12 between 5 (1.21) and
    /// 10 (1.14); ξ 5 %; ρ_w 1000 kg/m³, the range's fresh-water end).
    #[test]
    fn the_default_box_and_its_checks() {
        let s = scenario(
            r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "speed_kmh": 10}"#,
        );
        let b = resolve(None, None, &s, true).unwrap();
        let names: Vec<_> = b.inputs.iter().map(|r| r.input.name()).collect();
        assert_eq!(
            names,
            [
                "added_mass_coefficient",
                "damping_ratio",
                "water_density_kg_m3",
                "bridge_mass_scale",
                "vehicle_mass_scale"
            ]
        );
        let cm = b.inputs[0];
        let dnv = 1.21 + (8.13 / 1.12 - 5.0) / 5.0 * (1.14 - 1.21);
        assert!((cm.nominal - dnv).abs() < 1e-12 && (cm.min, cm.max) == (1.0, 1.4));
        assert_eq!((b.inputs[2].min, b.inputs[2].nominal), (1000.0, 1000.0));
        assert!(b.searched());
        let spec = |v: serde_json::Value| -> UncertaintySpec { serde_json::from_value(v).unwrap() };
        // A class's vehicle may only be lighter; a stated mass may be heavier.
        let heavier = spec(serde_json::json!({"vehicle_mass_scale": {"min": 0.95, "max": 1.05}}));
        let e = resolve(Some(&heavier), None, &s, true).unwrap_err();
        assert_eq!(e[0].field, "uncertainty.vehicle_mass_scale");
        assert!(e[0].message.contains("lighter only"), "{e:?}");
        assert!(resolve(Some(&heavier), None, &s, false).is_ok());
        // A range must contain the nominal value and lie within the bounds.
        let off = spec(serde_json::json!({"damping_ratio": {"min": 0.06, "max": 0.07}}));
        let e = resolve(Some(&off), None, &s, true).unwrap_err();
        assert!(e[0].message.contains("nominal value 0.05"), "{e:?}");
        let wide = spec(serde_json::json!({"damping_ratio": {"min": 0.0, "max": 0.07}}));
        assert!(resolve(Some(&wide), None, &s, true).is_err());
        // No current: a drag range is refused; the bridge's own range is used when the request
        // gives none.
        let drag = spec(serde_json::json!({"drag_coefficient": {"min": 0.5, "max": 1.0}}));
        assert_eq!(
            resolve(Some(&drag), None, &s, true).unwrap_err()[0].message,
            "applies only with a current"
        );
        let own = spec(serde_json::json!({"bridge_mass_scale": {"min": 0.9, "max": 1.1}}));
        let b = resolve(None, Some(&own), &s, true).unwrap();
        assert_eq!(
            (b.inputs[3].min, b.inputs[3].from),
            (0.9, RangeSource::Bridge)
        );
        let b = resolve(Some(&heavier), Some(&own), &s, false).unwrap();
        assert_eq!(b.inputs[4].max, 1.05);
    }

    /// Moving a scenario to a point changes exactly the named quantities: c_m and the roll
    /// coefficient in proportion, ξ, ρ_w, the bridge's mass, and the vehicle's masses and static
    /// axle loads by the same factor (so the loads still sum to its weight).
    #[test]
    fn a_point_moves_the_named_quantities() {
        let s = scenario(
            r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T"}], "speed_kmh": 10}"#,
        );
        let b = resolve(None, None, &s, true).unwrap();
        let p = vec![1.0, 0.03, 1025.0, 1.05, 0.9];
        let m = apply(&s, &b, &p);
        assert_eq!(m.analysis.added_mass_coefficient, 1.0);
        let ci = s.analysis.added_inertia_coefficient / s.analysis.added_mass_coefficient;
        assert!((m.analysis.added_inertia_coefficient - ci).abs() < 1e-12);
        assert_eq!(m.analysis.damping_ratio, 0.03);
        assert_eq!(m.bridge.water_density_kg_m3, Some(1025.0));
        assert!((m.bridge.mass_per_length_kg_m - 812.0 * 1.05).abs() < 1e-9);
        let (w0, w1) = (s.vehicles[0].total_mass_kg(), m.vehicles[0].total_mass_kg());
        assert!((w1 / w0 - 0.9).abs() < 1e-12);
        let loads: f64 = m.vehicles[0].axles.iter().map(|a| a.static_load_n).sum();
        assert!((loads - w1 * crate::fem::model::G).abs() < 1e-6 * loads);
        assert_eq!(apply(&s, &b, &b.nominal()), s);
    }
}
