//! The crossing request as users send it (the `assess` command's file and the body of
//! `POST /v1/assessments`): serde types with `deny_unknown_fields`, units in every field name,
//! and parsing that reports type errors with their JSON path.
//!
//! Validation and resolution into the solver's model are in `resolve`; this module only
//! describes what may be sent.

use serde::{Deserialize, Serialize};

use crate::fem::model::{BuoyancyModel, DryAddedMass, Mode, Profile, Tyre, WheelContact};
use crate::input::catalogue::ClassRef;
use crate::input::conditions::Condition;
use crate::input::forms::NameOr;

pub use crate::input::conditions::DEFAULT_SPACING_M;
/// Largest accepted speed [km/h].
pub const MAX_SPEED_KMH: f64 = 120.0;

/// One invalid field: a JSON path and what is allowed there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FieldError {
    pub field: String,
    pub message: String,
}

/// Every problem found in a request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, thiserror::Error)]
#[error("invalid scenario: {}", .errors.iter().map(|e| format!("{}: {}", e.field, e.message)).collect::<Vec<_>>().join("; "))]
pub struct ValidationErrors {
    pub errors: Vec<FieldError>,
}

impl ValidationErrors {
    pub fn single(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            errors: vec![FieldError {
                field: field.into(),
                message: message.into(),
            }],
        }
    }
}

/// Parse a request from JSON text, reporting type errors with their JSON path.
pub fn parse_request(text: &str) -> Result<ScenarioRequest, ValidationErrors> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { String::new() } else { path };
        ValidationErrors::single(field, e.inner().to_string())
    })
}

/// Parse a request from an already-decoded JSON value.
pub fn request_from_value(value: serde_json::Value) -> Result<ScenarioRequest, ValidationErrors> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let field = if path == "." { String::new() } else { path };
        ValidationErrors::single(field, e.inner().to_string())
    })
}

// ---------------------------------------------------------------------------------------------
// Request types (what users send)
// ---------------------------------------------------------------------------------------------

/// The crossing request as sent by a user or planning tool.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRequest {
    /// A preset name, a registered bridge id, or an inline bridge.
    pub bridge: BridgeRef,
    /// The vehicles in driving order (the first enters first).
    #[serde(default)]
    pub vehicles: Vec<VehicleSpec>,
    /// Repeats the vehicle list `count` times with `spacing_m` clear gap between vehicles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convoy: Option<ConvoySpec>,
    /// Constant crossing speed (dynamic mode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// Lateral offset of the vehicles' centre line from the bridge axis (+ towards +z);
    /// 0 when omitted. A `condition` sets it itself (see [`crate::input::conditions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_m: Option<f64>,
    /// Crossing condition (`normal`, `caution`, `risk`): fills and checks speed, spacing and
    /// lateral placement (see [`crate::input::conditions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<Condition>,
    #[serde(default)]
    pub mode: Mode,
    /// Static mode: positions of the leading axle to evaluate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_positions_m: Option<Vec<f64>>,
    #[serde(default)]
    pub analysis: AnalysisSpec,
    #[serde(default)]
    pub limits: LimitsSpec,
    /// Water current across the bridge (thesis §3.11, Appendix A).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<CurrentSpec>,
    /// Supporting boats pushing the bridge upstream.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boats: Option<Vec<BoatSpec>>,
    /// Replace the boats' forces by those that minimise the peak lateral bending moment under
    /// the current (static, self-weight draft); the boats' positions stay as given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub optimise_boat_forces: Option<bool>,
    /// Service only: also solve the cases that bound the permit (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify_envelope: Option<bool>,
    /// The inputs nobody measured on the day, as ranges the verdict must hold across
    /// (the `uncertainty` module); unset ranges take the bridge's own, then the defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<UncertaintySpec>,
}

/// Ranges of the uncertain inputs (the `uncertainty` module gives each one's default, its bounds
/// and their sources). Each range must contain the input's nominal value.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintySpec {
    /// Heave added-mass coefficient c_m (the roll added inertia follows it in proportion).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass_coefficient: Option<RangeSpec>,
    /// Rayleigh damping ratio of the bridge's first two vertical modes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<RangeSpec>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub water_density_kg_m3: Option<RangeSpec>,
    /// The bridge's mass per length as a factor of its stated value.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bridge_mass_scale: Option<RangeSpec>,
    /// The current's form drag coefficient (only with a current).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_coefficient: Option<RangeSpec>,
    /// Every vehicle's mass (body, unsprung masses, axle loads) as a factor of its stated
    /// value; at most 1 for a catalogued class (its vehicle is the class's upper bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_mass_scale: Option<RangeSpec>,
    /// Solve the nominal inputs only (no robust verdict, so never a permit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_only: Option<bool>,
    /// Also estimate the probability of exceeding the limit from this many Latin-hypercube
    /// samples of the box (each a whole plan; 0–32, default 0: none). It never changes the
    /// verdict.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
}

/// A closed range `min ≤ x ≤ max`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    pub min: f64,
    pub max: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentSpec {
    /// Maximum velocity, at mid-channel.
    pub velocity_ms: f64,
    #[serde(default)]
    pub profile: Profile,
    /// Channel width, centred on the bridge's mid-span (default: the bridge length, banks at the shores).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel_width_m: Option<f64>,
    /// Form drag coefficient on the submerged projected area (default 1.0, see docs/scenario.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub drag_coefficient: Option<f64>,
    /// Skin-friction coefficient on the wetted bottom (default: ITTC-57 line at the maximum velocity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction_coefficient: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoatSpec {
    /// Along the bridge from the entry shore (snapped to the nearest node).
    pub position_m: f64,
    /// Upstream push; may be omitted with `optimise_boat_forces`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_kn: Option<f64>,
}

/// A bridge given by name (preset or registered id) or inline.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum BridgeRef {
    Named(String),
    Inline(Box<BridgeSpec>),
}

impl<'de> Deserialize<'de> for BridgeRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match NameOr::<BridgeSpec>::deserialize(d)? {
            NameOr::Name(n) => BridgeRef::Named(n),
            NameOr::Object(b) => BridgeRef::Inline(Box::new(b)),
        })
    }
}

/// An inline bridge description.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pontoon_count: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pontoon_length_m: Option<f64>,
    /// A plain beam instead of pontoons (verification examples).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// Bays of N rigidly joined pontoons with hinges between bays.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hinge_every: Option<usize>,
    /// Explicit hinge positions measured from the entry shore.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hinge_positions_m: Option<Vec<f64>>,
    pub width_m: f64,
    pub depth_m: f64,
    pub section: SectionSpec,
    pub material: MaterialSpec,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_per_length_kg_m: Option<f64>,
    #[serde(default)]
    pub water: WaterSpec,
    /// Width of the roadway between the curbs (default: the deck width `width_m`); limits
    /// off-centre driving under crossing conditions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roadway_width_m: Option<f64>,
    /// This bridge's own ranges of the uncertain inputs (a request's ranges take precedence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<UncertaintySpec>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    pub area_m2: f64,
    /// Second moment of area for vertical bending (about z).
    pub iz_m4: f64,
    /// Second moment of area for lateral bending (about y).
    pub iy_m4: f64,
    /// Torsion constant.
    pub j_m4: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum MaterialSpec {
    Named(String),
    Custom(CustomMaterial),
}

/// A material given by its constants (closed: an unknown field is an error, not dropped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CustomMaterial {
    pub e_pa: f64,
    pub g_pa: f64,
    pub density_kg_m3: f64,
}

impl<'de> Deserialize<'de> for MaterialSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match NameOr::deserialize(d)? {
            NameOr::Name(n) => MaterialSpec::Named(n),
            NameOr::Object(m) => MaterialSpec::Custom(m),
        })
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum WaterSpec {
    /// `"none"`: no buoyancy and no added mass (non-floating verification examples).
    Named(String),
    Props(WaterProps),
}

/// Water given by its properties (closed, like [`CustomMaterial`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaterProps {
    #[serde(default = "default_water_density")]
    pub density_kg_m3: f64,
}

impl<'de> Deserialize<'de> for WaterSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match NameOr::deserialize(d)? {
            NameOr::Name(n) => WaterSpec::Named(n),
            NameOr::Object(w) => WaterSpec::Props(w),
        })
    }
}

fn default_water_density() -> f64 {
    1000.0
}

impl Default for WaterSpec {
    fn default() -> Self {
        WaterSpec::Props(WaterProps {
            density_kg_m3: default_water_density(),
        })
    }
}

/// A vehicle as described in a request. Which fields apply depends on `model`:
/// `force` (`mass_t`), `sprung` (`sprung_mass_t`, `unsprung_mass_t`, `stiffness_kn_m`,
/// `damping_kns_m`), `rigid` (`body_mass_t`, `pitch_inertia_tm2`, `axles`), or no model with
/// `mass_t`, `axle_count`, `axle_spacing_m` (filled with documented defaults). Or, instead of a
/// model, a `vehicle_class` from [`crate::input::catalogue`] (with optional `mass_t`,
/// `body_frequency_hz`, `suspension_damping_ratio`). `width_m` applies to every kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// A STANAG 2021 hypothetical vehicle: `"MLC70T"` or `{"mlc": 70, "kind": "tracked"}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_class: Option<ClassRef>,
    /// Overall width [m] (crossing conditions: how far off-centre it can drive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_t: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sprung_mass_t: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unsprung_mass_t: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness_kn_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_kns_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_mass_t: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pitch_inertia_tm2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axles: Option<Vec<AxleSpec>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axle_count: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axle_spacing_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_frequency_hz: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub suspension_damping_ratio: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxleSpec {
    /// Distance from the centre of mass, positive forward (towards the far shore).
    pub offset_m: f64,
    #[serde(default)]
    pub unsprung_mass_t: f64,
    pub stiffness_kn_m: f64,
    #[serde(default)]
    pub damping_kns_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvoySpec {
    #[serde(default = "one")]
    pub count: usize,
    /// Clear gap from the last axle of one vehicle to the first axle of the next
    /// (default 30.5 m, or the `condition`'s spacing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_m: Option<f64>,
}

fn one() -> usize {
    1
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub element_length_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_step_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tail_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass_coefficient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_inertia_coefficient: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub damping_ratio: Option<f64>,
    /// `"lift-off"` (default) or `"linear"` (the thesis' water; never a permit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub buoyancy: Option<BuoyancyModel>,
    /// `"removed"` (the default) or `"kept"` (the thesis' model, excluded by evidence:
    /// docs/scenario.md, *Water contact*; for comparison, never a permit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass_when_dry: Option<DryAddedMass>,
    /// `"unilateral"` (default: an axle may leave the deck) or `"bilateral"` (the thesis' tyre
    /// that never leaves it; for comparison, never a permit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_contact: Option<WheelContact>,
    /// `"compliant"` (default: a tyre spring between each axle's unsprung mass and the deck)
    /// or `"rigid"` (the thesis' tyre; for comparison, never a permit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tyre: Option<Tyre>,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeboard_fraction: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mistake inside an object that may also be a name (an inline bridge, its material, its
    /// water) is reported at its own path with its own message, from text and from a value.
    #[test]
    fn a_name_or_object_field_reports_the_objects_own_error() {
        let body = |bridge: serde_json::Value| serde_json::json!({"bridge": bridge, "vehicles": [{"mass_t": 40}]});
        let section = serde_json::json!({"area_m2": 1, "iz_m4": 1, "iy_m4": 1, "j_m4": 1});
        let inline = |material: serde_json::Value, water: serde_json::Value| {
            serde_json::json!({"length_m": 20, "width_m": 4, "depth_m": 0.7, "section": section,
                "material": material, "water": water})
        };
        let steel = serde_json::json!("steel");
        let water = serde_json::json!({"density_kg_m3": 1000});
        let cases = [
            (
                serde_json::json!({"width_m": 4, "typo": 1}),
                "bridge",
                "typo",
            ),
            (
                serde_json::json!({"width_m": 4}),
                "bridge",
                "missing field `depth_m`",
            ),
            (
                serde_json::json!(5),
                "bridge",
                "a name (a string) or an object",
            ),
            (
                inline(
                    serde_json::json!({"e_pa": 2e11, "g_pa": 8e10, "density_kg_m3": 7850, "nu": 0.3}),
                    water.clone(),
                ),
                "bridge.material",
                "unknown field `nu`",
            ),
            (
                inline(serde_json::json!({"e_pa": 2e11}), water.clone()),
                "bridge.material",
                "missing field `g_pa`",
            ),
            (
                inline(steel.clone(), serde_json::json!({"salinity": 1})),
                "bridge.water",
                "unknown field `salinity`",
            ),
        ];
        for (bridge, path, message) in cases {
            let b = body(bridge);
            for errs in [
                parse_request(&b.to_string()).unwrap_err(),
                request_from_value(b.clone()).unwrap_err(),
            ] {
                let e = &errs.errors[0];
                assert!(e.field.starts_with(path), "{b}: {e:?}");
                assert!(e.message.contains(message), "{b}: {e:?}");
            }
        }
        // The good forms still parse: a name, an inline bridge, a custom material, default water.
        for bridge in [
            serde_json::json!("ribbon-84-hinged-steel"),
            inline(
                serde_json::json!({"e_pa": 2e11, "g_pa": 8e10, "density_kg_m3": 7850}),
                water,
            ),
            inline(steel, serde_json::json!({})),
        ] {
            let r = parse_request(&body(bridge.clone()).to_string()).unwrap();
            assert_eq!(
                serde_json::to_value(&r.bridge).unwrap()["material"].is_null(),
                bridge.is_string()
            );
        }
    }
}
