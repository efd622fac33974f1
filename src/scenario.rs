//! The crossing request, shared by the `assess` command and `POST /v1/assessments`.
//!
//! A request arrives as JSON ([`ScenarioRequest`]); [`ScenarioRequest::validate`] checks every field
//! against its allowed range and resolves presets and vehicle shorthands into a [`Scenario`], the
//! only input the solver accepts. Validation reports *all* bad fields at once, each with a JSON
//! path (`vehicles[0].axles[1].stiffness_kn_m`) and a message naming the allowed range.
//!
//! Units: every field that crosses this boundary carries its unit in its name; the resolved
//! [`Scenario`] is SI throughout (kg, m, s, N).

use serde::{Deserialize, Serialize};

/// Gravitational acceleration used throughout (the thesis' value).
pub const G: f64 = 9.81;

/// Default sprung-mass body frequency for vehicles described by mass only [Hz].
/// Heavy military vehicles have body bounce frequencies of 1.5–3 Hz (reference README, item 4);
/// 2 Hz is the middle of that range.
pub const DEFAULT_BODY_FREQUENCY_HZ: f64 = 2.0;
/// Default suspension damping ratio for vehicles described by mass only (an assumption: typical
/// heavy-vehicle suspensions are damped at 5–20 % of critical).
pub const DEFAULT_SUSPENSION_DAMPING_RATIO: f64 = 0.1;
/// Sprung share of a vehicle described by mass only (thesis §4: 90 % sprung, 10 % unsprung).
pub const DEFAULT_SPRUNG_FRACTION: f64 = 0.9;
/// Default clear gap between successive vehicles [m] (100 ft, the field convention).
pub const DEFAULT_SPACING_M: f64 = 30.5;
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
    /// 0 when omitted. A `condition` sets it itself (see [`crate::conditions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_m: Option<f64>,
    /// Crossing condition (`normal`, `caution`, `risk`): fills and checks speed, spacing and
    /// lateral placement (see [`crate::conditions`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<crate::conditions::Condition>,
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
}

/// Velocity profile across the channel (thesis eq. 3.52).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Profile {
    /// u = u_m (x/R)^(1/7) from each bank (x: distance from the bank, R: half-width).
    #[default]
    Turbulent,
    /// u = u_m [1 − (r/R)²] (r: distance from the channel's centre line).
    Laminar,
    /// u = u_m everywhere in the channel.
    Uniform,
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

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    #[default]
    Dynamic,
    Static,
}

/// A bridge given by name (preset or registered id) or inline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum BridgeRef {
    Named(String),
    Inline(Box<BridgeSpec>),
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MaterialSpec {
    Named(String),
    Custom {
        e_pa: f64,
        g_pa: f64,
        density_kg_m3: f64,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum WaterSpec {
    /// `"none"`: no buoyancy and no added mass (non-floating verification examples).
    Named(String),
    Props {
        #[serde(default = "default_water_density")]
        density_kg_m3: f64,
    },
}

fn default_water_density() -> f64 {
    1000.0
}

impl Default for WaterSpec {
    fn default() -> Self {
        WaterSpec::Props {
            density_kg_m3: default_water_density(),
        }
    }
}

/// A vehicle as described in a request. Which fields apply depends on `model`:
/// `force` (`mass_t`), `sprung` (`sprung_mass_t`, `unsprung_mass_t`, `stiffness_kn_m`,
/// `damping_kns_m`), `rigid` (`body_mass_t`, `pitch_inertia_tm2`, `axles`), or no model with
/// `mass_t`, `axle_count`, `axle_spacing_m` (filled with documented defaults). Or, instead of a
/// model, a `vehicle_class` from [`crate::catalogue`] (with optional `mass_t`,
/// `body_frequency_hz`, `suspension_damping_ratio`). `width_m` applies to every kind.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// A STANAG 2021 hypothetical vehicle: `"MLC70T"` or `{"mlc": 70, "kind": "tracked"}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_class: Option<crate::catalogue::ClassRef>,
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
    /// `"removed"` or `"kept"`: pins the added mass of hull out of the water (never a permit);
    /// unset, the verdict takes the worse of both (docs/scenario.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass_when_dry: Option<DryAddedMass>,
}

/// The water's restoring force on the hull.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BuoyancyModel {
    /// No pull on hull out of the water; no more lift than the submerged hull gives.
    #[default]
    LiftOff,
    /// The thesis' linear Winkler water, about the still waterline, without limit.
    Linear,
}

/// What happens to the heave and roll added mass (and its mass-proportional damping) of an
/// element whose hull is out of the water.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DryAddedMass {
    /// Removed where dry (no water to accelerate); restored on re-entry with momentum kept.
    Removed,
    /// Kept everywhere (the thesis' and Pontoon's earlier model).
    Kept,
}

impl DryAddedMass {
    pub fn as_str(self) -> &'static str {
        match self {
            DryAddedMass::Removed => "removed",
            DryAddedMass::Kept => "kept",
        }
    }
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeboard_fraction: Option<f64>,
}

// ---------------------------------------------------------------------------------------------
// Resolved types (what the solver takes): SI units, every default filled in
// ---------------------------------------------------------------------------------------------

/// A validated crossing, SI units, every default resolved.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scenario {
    pub bridge: Bridge,
    /// Every vehicle on the crossing in driving order (convoy already expanded).
    pub vehicles: Vec<Vehicle>,
    /// Clear gap between consecutive vehicles [m].
    pub spacing_m: f64,
    pub speed_ms: f64,
    pub eccentricity_m: f64,
    pub mode: Mode,
    pub vehicle_positions_m: Vec<f64>,
    pub analysis: Analysis,
    pub freeboard_fraction: f64,
    pub current: Option<Current>,
    pub boats: Vec<Boat>,
    pub optimise_boat_forces: bool,
}

/// Default form drag coefficient of the pontoon's submerged side. An assumption: the submerged
/// part is a long flat box (8 m in the flow direction, 0.1–0.5 m deep), for which the flow
/// reattaches along the bottom and rectangular-section drag falls from ≈ 2 (length/depth ≤ 1)
/// to ≈ 1 (length/depth ≥ 4) in wind- and water-tunnel data (Nakaguchi et al. 1968; Hoerner,
/// Fluid-Dynamic Drag, ch. 3). The thesis states no value.
pub const DEFAULT_DRAG_COEFFICIENT: f64 = 1.0;
/// Kinematic viscosity of fresh water at 15–20 °C [m²/s] (ITTC recommended value ≈ 1.1e-6 at
/// 15 °C, 1.0e-6 at 20 °C), for the Reynolds number of the friction line.
pub const WATER_KINEMATIC_VISCOSITY_M2_S: f64 = 1.0e-6;

/// ITTC-1957 model–ship correlation line, C_F = 0.075 / (log10 Re − 2)².
pub fn ittc57_friction(reynolds: f64) -> f64 {
    0.075 / (reynolds.log10() - 2.0).powi(2)
}

/// The resolved current (SI).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Current {
    pub velocity_ms: f64,
    pub profile: Profile,
    pub channel_width_m: f64,
    pub drag_coefficient: f64,
    pub friction_coefficient: f64,
    /// Whether the friction coefficient came from the ITTC-57 line.
    pub friction_from_reynolds: bool,
}

/// A supporting boat (SI): pushes upstream (−z) at a node.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Boat {
    pub position_m: f64,
    pub force_n: f64,
}

/// A bridge ready to be meshed (SI).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bridge {
    pub name: String,
    pub length_m: f64,
    /// Pontoon length, or the whole length for a plain beam.
    pub pontoon_length_m: f64,
    pub pontoon_count: usize,
    /// Hinge positions [m] from the entry shore (interior only).
    pub hinge_positions_m: Vec<f64>,
    pub width_m: f64,
    pub depth_m: f64,
    pub area_m2: f64,
    pub iz_m4: f64,
    pub iy_m4: f64,
    pub j_m4: f64,
    pub e_pa: f64,
    pub g_pa: f64,
    pub density_kg_m3: f64,
    pub mass_per_length_kg_m: f64,
    /// `None` = no water (no buoyancy, no added mass).
    pub water_density_kg_m3: Option<f64>,
    /// Roadway width between the curbs (≤ `width_m`); not used by the solver.
    pub roadway_width_m: f64,
}

/// Resolved numerical options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Analysis {
    pub element_length_m: f64,
    /// `None`: chosen from the modes and speeds that matter.
    pub time_step_s: Option<f64>,
    pub tail_s: f64,
    pub added_mass_coefficient: f64,
    pub added_inertia_coefficient: f64,
    pub damping_ratio: f64,
    pub buoyancy: BuoyancyModel,
    /// `None`: not pinned — where some hull lifts out the solver solves both and keeps the worse.
    pub added_mass_when_dry: Option<DryAddedMass>,
}

/// A vehicle model for the solver (SI).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Vehicle {
    pub name: String,
    pub body: Body,
    /// Axles front to rear.
    pub axles: Vec<Axle>,
    /// The catalogue class it was built from, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub class_id: Option<String>,
    /// Overall width [m], if known (crossing conditions only; not used by the solver).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub width_m: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Body {
    /// A moving force or unsprung mass only: no suspended body.
    None,
    /// A sprung mass in bounce only (single-axle model, thesis §3.7).
    Bounce { mass_kg: f64 },
    /// A rigid body in bounce and pitch (thesis §3.9 generalised to N axles).
    Rigid {
        mass_kg: f64,
        pitch_inertia_kgm2: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Axle {
    /// Offset from the centre of mass, positive forward [m].
    pub offset_m: f64,
    pub unsprung_mass_kg: f64,
    pub stiffness_n_m: f64,
    pub damping_ns_m: f64,
    /// Static load on the deck: body share plus unsprung weight [N].
    pub static_load_n: f64,
}

impl Vehicle {
    pub fn total_mass_kg(&self) -> f64 {
        let body = match self.body {
            Body::None => 0.0,
            Body::Bounce { mass_kg } | Body::Rigid { mass_kg, .. } => mass_kg,
        };
        body + self.axles.iter().map(|a| a.unsprung_mass_kg).sum::<f64>()
    }
    /// Length from the first to the last axle [m].
    pub fn wheelbase_m(&self) -> f64 {
        let max = self
            .axles
            .iter()
            .map(|a| a.offset_m)
            .fold(f64::NEG_INFINITY, f64::max);
        let min = self
            .axles
            .iter()
            .map(|a| a.offset_m)
            .fold(f64::INFINITY, f64::min);
        max - min
    }
}

// ---------------------------------------------------------------------------------------------
// Validation
// ---------------------------------------------------------------------------------------------

/// Collects field errors while walking a request.
#[derive(Default)]
pub(crate) struct Checker {
    pub errors: Vec<FieldError>,
}

impl Checker {
    pub fn fail(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.errors.push(FieldError {
            field: field.into(),
            message: message.into(),
        });
    }
    /// `lo < x <= hi` (open below) or `lo <= x <= hi` (closed).
    pub fn range(&mut self, field: &str, x: f64, lo: f64, lo_open: bool, hi: f64) -> bool {
        let ok = x.is_finite() && (if lo_open { x > lo } else { x >= lo }) && x <= hi;
        if !ok {
            let lo_s = if lo_open {
                format!("> {lo}")
            } else {
                format!(">= {lo}")
            };
            let hi_s = if hi.is_finite() {
                format!(" and <= {hi}")
            } else {
                String::new()
            };
            self.fail(field, format!("must be {lo_s}{hi_s}, got {x}"));
        }
        ok
    }
    fn positive(&mut self, field: &str, x: f64) -> bool {
        self.range(field, x, 0.0, true, f64::INFINITY)
    }
}

/// Validate an inline bridge on its own (the rules `validate` applies to a request's bridge),
/// with field paths under `path`; used to register bridges with the service.
pub fn validate_bridge(spec: &BridgeSpec, path: &str) -> Result<Bridge, ValidationErrors> {
    let mut c = Checker::default();
    match resolve_bridge(spec, path, &mut c) {
        Some(b) if c.errors.is_empty() => Ok(b),
        _ => Err(ValidationErrors { errors: c.errors }),
    }
}

impl ScenarioRequest {
    /// Validate and resolve against the built-in presets only.
    pub fn validate(&self) -> Result<Scenario, ValidationErrors> {
        self.validate_with(&|name| crate::presets::bridge(name))
    }

    /// Validate and resolve; `lookup` resolves a bridge name (preset or registered id).
    ///
    /// With a `condition`, this is the plan's first case only (for `normal`, the vehicles at
    /// the +z edge of the roadway); [`crate::conditions::plan_with`] gives every case that
    /// the condition must be assessed at.
    pub fn validate_with(
        &self,
        lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
    ) -> Result<Scenario, ValidationErrors> {
        self.plan_with(lookup).map(|p| p.scenario)
    }

    /// Validate and resolve into a [`crate::conditions::Plan`]: the scenario and the lateral
    /// positions its crossing condition must be assessed at.
    pub(crate) fn plan_with(
        &self,
        lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
    ) -> Result<crate::conditions::Plan, ValidationErrors> {
        let mut c = Checker::default();
        let bridge = match &self.bridge {
            BridgeRef::Named(name) => match lookup(name) {
                Some(spec) => resolve_bridge(&spec, "bridge", &mut c),
                None => {
                    c.fail(
                        "bridge",
                        format!(
                            "unknown bridge {name:?}: use a preset ({}), a registered bridge id, or an inline bridge object",
                            crate::presets::names().join(", ")
                        ),
                    );
                    None
                }
            },
            BridgeRef::Inline(spec) => resolve_bridge(spec, "bridge", &mut c),
        };

        // Analysis options.
        let a = &self.analysis;
        let element_length_m = a.element_length_m.unwrap_or(0.5);
        c.range(
            "analysis.element_length_m",
            element_length_m,
            0.01,
            false,
            10.0,
        );
        if let Some(h) = a.time_step_s {
            c.range("analysis.time_step_s", h, 1e-5, false, 0.1);
        }
        let tail_s = a.tail_s.unwrap_or(2.0);
        c.range("analysis.tail_s", tail_s, 0.0, false, 600.0);
        let default_cm = bridge
            .as_ref()
            .map(|b| added_mass_coefficient_for(b.width_m / b.depth_m))
            .unwrap_or(1.0);
        let added_mass_coefficient = a.added_mass_coefficient.unwrap_or(default_cm);
        c.range(
            "analysis.added_mass_coefficient",
            added_mass_coefficient,
            0.0,
            false,
            10.0,
        );
        let added_inertia_coefficient = a.added_inertia_coefficient.unwrap_or(1.0);
        c.range(
            "analysis.added_inertia_coefficient",
            added_inertia_coefficient,
            0.0,
            false,
            10.0,
        );
        let damping_ratio = a.damping_ratio.unwrap_or(0.05);
        c.range("analysis.damping_ratio", damping_ratio, 0.0, false, 0.5);
        if let Some(b) = &bridge {
            check_element_length(b, element_length_m, &mut c);
        }

        let freeboard_fraction = self.limits.freeboard_fraction.unwrap_or(0.8);
        c.range(
            "limits.freeboard_fraction",
            freeboard_fraction,
            0.0,
            true,
            1.0,
        );

        // Vehicles.
        let current_only =
            self.vehicles.is_empty() && self.mode == Mode::Static && self.current.is_some();
        if self.vehicles.is_empty() && !current_only {
            c.fail(
                "vehicles",
                "at least one vehicle is required (none only for a static current-only study)",
            );
        }
        let mut base = Vec::new();
        for (i, v) in self.vehicles.iter().enumerate() {
            if let Some(v) = resolve_vehicle(v, &format!("vehicles[{i}]"), &mut c) {
                base.push(v);
            }
        }
        let (count, mut spacing_m) = match self.convoy {
            Some(cv) => {
                c.range("convoy.count", cv.count as f64, 1.0, false, 50.0);
                let s = cv.spacing_m.unwrap_or(DEFAULT_SPACING_M);
                c.range("convoy.spacing_m", s, 0.0, false, 1000.0);
                (cv.count.max(1), s)
            }
            None => (1, DEFAULT_SPACING_M),
        };
        let vehicles: Vec<Vehicle> = (0..count).flat_map(|_| base.iter().cloned()).collect();

        // Eccentricity within the half-width.
        let mut eccentricity_m = self.eccentricity_m.unwrap_or(0.0);
        if let Some(b) = &bridge {
            let half = b.width_m / 2.0;
            c.range("eccentricity_m", eccentricity_m, -half, false, half);
        } else if !eccentricity_m.is_finite() {
            c.fail("eccentricity_m", "must be a finite number");
        }

        // Speed and positions by mode.
        let mut speed_ms = 0.0;
        let mut positions = Vec::new();
        match self.mode {
            Mode::Dynamic => match self.speed_kmh {
                Some(s) => {
                    if c.range("speed_kmh", s, 0.0, true, MAX_SPEED_KMH) {
                        speed_ms = s / 3.6;
                    }
                }
                // A crossing condition fills it (below).
                None if self.condition.is_some() => {}
                None => c.fail(
                    "speed_kmh",
                    format!("required in dynamic mode: > 0 and <= {MAX_SPEED_KMH}"),
                ),
            },
            Mode::Static => match &self.vehicle_positions_m {
                None if current_only => {}
                Some(p) if current_only && !p.is_empty() => c.fail(
                    "vehicle_positions_m",
                    "a current-only study has no vehicle to place: omit it",
                ),
                Some(p) if !p.is_empty() && p.len() <= 1000 => {
                    for (i, x) in p.iter().enumerate() {
                        if x.is_finite() {
                            positions.push(*x);
                        } else {
                            c.fail(
                                format!("vehicle_positions_m[{i}]"),
                                "must be a finite number",
                            );
                        }
                    }
                }
                _ => c.fail(
                    "vehicle_positions_m",
                    "static mode needs 1 to 1000 positions of the leading axle [m]",
                ),
            },
        }
        if self.mode == Mode::Dynamic && self.vehicle_positions_m.is_some() {
            c.fail(
                "vehicle_positions_m",
                "only allowed with \"mode\": \"static\"",
            );
        }
        let current = self.current.as_ref().and_then(|cs| {
            let before = c.errors.len();
            c.range("current.velocity_ms", cs.velocity_ms, 0.0, true, 5.0);
            let span = bridge.as_ref().map_or(1.0, |b| b.length_m);
            let width = cs.channel_width_m.unwrap_or(span);
            c.range("current.channel_width_m", width, 1.0, false, 10_000.0);
            let cd = cs.drag_coefficient.unwrap_or(DEFAULT_DRAG_COEFFICIENT);
            c.range("current.drag_coefficient", cd, 0.0, false, 5.0);
            if let Some(cf) = cs.friction_coefficient {
                c.range("current.friction_coefficient", cf, 0.0, false, 0.1);
            }
            if c.errors.len() > before {
                return None;
            }
            let b = bridge.as_ref().map_or(1.0, |b| b.width_m);
            let cf = cs.friction_coefficient.unwrap_or_else(|| {
                ittc57_friction(cs.velocity_ms * b / WATER_KINEMATIC_VISCOSITY_M2_S)
            });
            Some(Current {
                velocity_ms: cs.velocity_ms,
                profile: cs.profile,
                channel_width_m: width,
                drag_coefficient: cd,
                friction_coefficient: cf,
                friction_from_reynolds: cs.friction_coefficient.is_none(),
            })
        });
        let optimise = self.optimise_boat_forces.unwrap_or(false);
        let mut boats = Vec::new();
        for (i, bs) in self.boats.iter().flatten().enumerate() {
            let span = bridge.as_ref().map_or(f64::INFINITY, |b| b.length_m);
            c.range(
                &format!("boats[{i}].position_m"),
                bs.position_m,
                0.0,
                true,
                span,
            );
            if bs.position_m >= span {
                c.fail(
                    format!("boats[{i}].position_m"),
                    format!("must be inside the bridge (0, {span}) m"),
                );
            }
            let f = match (bs.force_kn, optimise) {
                (Some(f), _) => {
                    c.range(&format!("boats[{i}].force_kn"), f, 0.0, false, 1000.0);
                    f * 1000.0
                }
                (None, true) => 0.0,
                (None, false) => {
                    c.fail(
                        format!("boats[{i}].force_kn"),
                        "required (>= 0 and <= 1000 kN) unless optimise_boat_forces is true",
                    );
                    0.0
                }
            };
            boats.push(Boat {
                position_m: bs.position_m,
                force_n: f,
            });
        }
        if self.boats.as_ref().is_some_and(|b| b.len() > 20) {
            c.fail("boats", "at most 20 boats");
        }
        if optimise && (boats.is_empty() || current.is_none()) {
            c.fail(
                "optimise_boat_forces",
                "needs a current and at least one boat",
            );
        }
        if (!boats.is_empty()) && self.current.is_none() {
            c.fail(
                "boats",
                "boats hold the bridge against a current: give `current` too",
            );
        }

        // Crossing condition: fills and checks speed, spacing and lateral placement.
        let mut eccentricities = vec![eccentricity_m];
        let mut placement = None;
        if let Some(cond) = self.condition
            && base.len() == self.vehicles.len()
        {
            let a = crate::conditions::apply(cond, self, bridge.as_ref(), &base, count, &mut c);
            if self.mode == Mode::Dynamic
                && self.speed_kmh.is_none()
                && let Some(v) = a.speed_kmh
            {
                speed_ms = v / 3.6;
            }
            spacing_m = a.spacing_m;
            eccentricities = a.eccentricities_m.clone();
            eccentricity_m = eccentricities[0];
            placement = Some(a);
        }

        if !c.errors.is_empty() {
            return Err(ValidationErrors { errors: c.errors });
        }
        let scenario = Scenario {
            bridge: bridge.expect("bridge resolved when no errors"),
            vehicles,
            spacing_m,
            speed_ms,
            eccentricity_m,
            mode: self.mode,
            vehicle_positions_m: positions,
            analysis: Analysis {
                element_length_m,
                time_step_s: a.time_step_s,
                tail_s,
                added_mass_coefficient,
                added_inertia_coefficient,
                damping_ratio,
                buoyancy: a.buoyancy.unwrap_or_default(),
                added_mass_when_dry: a.added_mass_when_dry,
            },
            freeboard_fraction,
            current,
            boats,
            optimise_boat_forces: optimise,
        };
        Ok(crate::conditions::Plan::new(
            self.condition,
            scenario,
            eccentricities,
            placement,
        ))
    }
}

/// Heave added-mass coefficient of a rectangular section of aspect ratio `b/d`, heaving normal
/// to the side `b` (DNV-RP-C205, Appendix A, Table A-1, "rectangle"; C_A is referred to
/// π(b/2)² per metre). Linear interpolation between the tabulated ratios; beyond b/d = 10 the
/// value goes linearly in d/b to the flat plate's 1.0. A square gives 1.51; the thesis section
/// (b/d = 8.13/1.12 = 7.26) gives 1.18.
pub fn added_mass_coefficient_for(b_over_d: f64) -> f64 {
    const TABLE: [(f64, f64); 7] = [
        (0.1, 2.23),
        (0.2, 1.98),
        (0.5, 1.70),
        (1.0, 1.51),
        (2.0, 1.36),
        (5.0, 1.21),
        (10.0, 1.14),
    ];
    if !b_over_d.is_finite() || b_over_d <= TABLE[0].0 {
        return TABLE[0].1;
    }
    if b_over_d >= 10.0 {
        // Between b/d = 10 (1.14) and the flat plate (d/b = 0, 1.0), linear in d/b.
        let r = 1.0 / b_over_d;
        return 1.0 + (1.14 - 1.0) * r / 0.1;
    }
    for w in TABLE.windows(2) {
        let ((x0, c0), (x1, c1)) = (w[0], w[1]);
        if b_over_d <= x1 {
            return c0 + (b_over_d - x0) / (x1 - x0) * (c1 - c0);
        }
    }
    TABLE[6].1
}

fn check_element_length(b: &Bridge, le: f64, c: &mut Checker) {
    let divides = |len: f64| {
        let n = (len / le).round();
        n >= 1.0 && (n * le - len).abs() < 1e-6 * len.max(1.0)
    };
    if !divides(b.pontoon_length_m) {
        c.fail(
            "analysis.element_length_m",
            format!(
                "must divide the pontoon length {} m exactly, got {le}",
                b.pontoon_length_m
            ),
        );
        return;
    }
    let n_el = (b.length_m / le).round() as usize;
    if !(4..=20_000).contains(&n_el) {
        c.fail(
            "analysis.element_length_m",
            format!(
                "gives {n_el} elements; allowed 4 to 20000 over the bridge length {} m",
                b.length_m
            ),
        );
    }
    for (i, x) in b.hinge_positions_m.iter().enumerate() {
        let k = (x / le).round();
        if (k * le - x).abs() > 1e-6 {
            c.fail(
                format!("bridge.hinge_positions_m[{i}]"),
                format!("hinge at {x} m must lie on an element boundary (multiple of {le} m)"),
            );
        }
    }
}

fn resolve_bridge(spec: &BridgeSpec, path: &str, c: &mut Checker) -> Option<Bridge> {
    let before = c.errors.len();
    let p = |f: &str| format!("{path}.{f}");
    let (length_m, pontoon_length_m, pontoon_count) = match (
        spec.length_m,
        spec.pontoon_count,
        spec.pontoon_length_m,
    ) {
        (Some(l), None, None) => {
            c.range(&p("length_m"), l, 1.0, false, 5000.0);
            (l, l, 1)
        }
        (None, Some(n), Some(lp)) => {
            c.range(&p("pontoon_count"), n as f64, 1.0, false, 500.0);
            c.range(&p("pontoon_length_m"), lp, 0.5, false, 200.0);
            (n as f64 * lp, lp, n)
        }
        _ => {
            c.fail(
                    path,
                    "give either `pontoon_count` with `pontoon_length_m`, or `length_m` for a plain beam",
                );
            (1.0, 1.0, 1)
        }
    };
    let mut hinges = Vec::new();
    match (spec.hinge_every, &spec.hinge_positions_m) {
        (Some(_), Some(_)) => c.fail(
            p("hinge_every"),
            "give `hinge_every` or `hinge_positions_m`, not both",
        ),
        (Some(n), None) => {
            if n == 0 || n > pontoon_count {
                c.fail(
                    p("hinge_every"),
                    format!("must be >= 1 and <= pontoon_count ({pontoon_count}), got {n}"),
                );
            } else {
                let mut k = n;
                while k < pontoon_count {
                    hinges.push(k as f64 * pontoon_length_m);
                    k += n;
                }
            }
        }
        (None, Some(list)) => {
            for (i, &x) in list.iter().enumerate() {
                if c.range(
                    &format!("{path}.hinge_positions_m[{i}]"),
                    x,
                    0.0,
                    true,
                    length_m,
                ) && x < length_m
                {
                    hinges.push(x);
                } else if x >= length_m {
                    c.fail(
                        format!("{path}.hinge_positions_m[{i}]"),
                        format!("must be inside the bridge (0, {length_m}) m"),
                    );
                }
            }
            hinges.sort_by(f64::total_cmp);
            hinges.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        }
        (None, None) => {}
    }
    c.range(&p("width_m"), spec.width_m, 0.1, false, 100.0);
    c.range(&p("depth_m"), spec.depth_m, 0.05, false, 50.0);
    let s = spec.section;
    c.positive(&p("section.area_m2"), s.area_m2);
    c.positive(&p("section.iz_m4"), s.iz_m4);
    c.positive(&p("section.iy_m4"), s.iy_m4);
    c.positive(&p("section.j_m4"), s.j_m4);
    let (e_pa, g_pa, density) = match &spec.material {
        MaterialSpec::Named(n) => match n.as_str() {
            "steel" => (2.0e11, 0.793e11, 7850.0),
            "aluminium" | "aluminum" => (7.0e10, 2.7e10, 2700.0),
            other => {
                c.fail(p("material"), format!("unknown material {other:?}: \"steel\", \"aluminium\" or {{e_pa, g_pa, density_kg_m3}}"));
                (1.0, 1.0, 1.0)
            }
        },
        MaterialSpec::Custom {
            e_pa,
            g_pa,
            density_kg_m3,
        } => {
            c.positive(&p("material.e_pa"), *e_pa);
            c.positive(&p("material.g_pa"), *g_pa);
            c.positive(&p("material.density_kg_m3"), *density_kg_m3);
            (*e_pa, *g_pa, *density_kg_m3)
        }
    };
    let mass_per_length = spec.mass_per_length_kg_m.unwrap_or(density * s.area_m2);
    c.positive(&p("mass_per_length_kg_m"), mass_per_length);
    let water = match &spec.water {
        WaterSpec::Named(n) if n == "none" => None,
        WaterSpec::Named(n) => {
            c.fail(
                p("water"),
                format!("must be \"none\" or {{density_kg_m3}}, got {n:?}"),
            );
            None
        }
        WaterSpec::Props { density_kg_m3 } => {
            c.range(
                &p("water.density_kg_m3"),
                *density_kg_m3,
                500.0,
                false,
                1500.0,
            );
            Some(*density_kg_m3)
        }
    };
    let roadway_width_m = spec.roadway_width_m.unwrap_or(spec.width_m);
    if spec.roadway_width_m.is_some() {
        c.range(
            &p("roadway_width_m"),
            roadway_width_m,
            0.0,
            true,
            spec.width_m,
        );
    }
    if c.errors.len() > before {
        return None;
    }
    Some(Bridge {
        name: spec.name.clone().unwrap_or_else(|| "inline".to_string()),
        length_m,
        pontoon_length_m,
        pontoon_count,
        hinge_positions_m: hinges,
        width_m: spec.width_m,
        depth_m: spec.depth_m,
        area_m2: s.area_m2,
        iz_m4: s.iz_m4,
        iy_m4: s.iy_m4,
        j_m4: s.j_m4,
        e_pa,
        g_pa,
        density_kg_m3: density,
        mass_per_length_kg_m: mass_per_length,
        water_density_kg_m3: water,
        roadway_width_m,
    })
}

/// Which fields each vehicle model accepts (for "not used by this model" errors).
fn used_fields(v: &VehicleSpec) -> Vec<&'static str> {
    let mut f = Vec::new();
    let mut add = |present: bool, name: &'static str| {
        if present {
            f.push(name)
        }
    };
    add(v.mass_t.is_some(), "mass_t");
    add(v.sprung_mass_t.is_some(), "sprung_mass_t");
    add(v.unsprung_mass_t.is_some(), "unsprung_mass_t");
    add(v.stiffness_kn_m.is_some(), "stiffness_kn_m");
    add(v.damping_kns_m.is_some(), "damping_kns_m");
    add(v.body_mass_t.is_some(), "body_mass_t");
    add(v.pitch_inertia_tm2.is_some(), "pitch_inertia_tm2");
    add(v.axles.is_some(), "axles");
    add(v.axle_count.is_some(), "axle_count");
    add(v.axle_spacing_m.is_some(), "axle_spacing_m");
    add(v.body_frequency_hz.is_some(), "body_frequency_hz");
    add(
        v.suspension_damping_ratio.is_some(),
        "suspension_damping_ratio",
    );
    f
}

const MAX_MASS_T: f64 = 1000.0;

pub(crate) fn resolve_vehicle(v: &VehicleSpec, path: &str, c: &mut Checker) -> Option<Vehicle> {
    let before = c.errors.len();
    let p = |f: &str| format!("{path}.{f}");
    if let Some(class) = &v.vehicle_class {
        return crate::catalogue::resolve_spec(v, class, path, c);
    }
    if let Some(w) = v.width_m {
        c.range(&p("width_m"), w, 0.0, true, 20.0);
    }
    let model = v.model.as_deref().unwrap_or("generic");
    let allowed: &[&str] = match model {
        "force" => &["mass_t"],
        "sprung" => &[
            "sprung_mass_t",
            "unsprung_mass_t",
            "stiffness_kn_m",
            "damping_kns_m",
        ],
        "rigid" => &["body_mass_t", "pitch_inertia_tm2", "axles"],
        "generic" => &[
            "mass_t",
            "axle_count",
            "axle_spacing_m",
            "body_frequency_hz",
            "suspension_damping_ratio",
        ],
        other => {
            c.fail(p("model"), format!("unknown model {other:?}: \"force\", \"sprung\", \"rigid\", or omit it with mass_t/axle_count/axle_spacing_m"));
            return None;
        }
    };
    for f in used_fields(v) {
        if !allowed.contains(&f) {
            c.fail(
                p(f),
                format!(
                    "not used by vehicle model {model:?} (allowed: {})",
                    allowed.join(", ")
                ),
            );
        }
    }
    let name = v.name.clone().unwrap_or_else(|| model.to_string());
    let need = |c: &mut Checker, x: Option<f64>, f: &str, what: &str| -> f64 {
        match x {
            Some(x) => x,
            None => {
                c.fail(p(f), format!("required for model {model:?}: {what}"));
                f64::NAN
            }
        }
    };
    let vehicle = match model {
        "force" => {
            let m = need(c, v.mass_t, "mass_t", "vehicle mass in tonnes, > 0");
            c.range(&p("mass_t"), m, 0.0, true, MAX_MASS_T);
            Vehicle {
                name,
                body: Body::None,
                axles: vec![Axle {
                    offset_m: 0.0,
                    unsprung_mass_kg: 0.0,
                    stiffness_n_m: 0.0,
                    damping_ns_m: 0.0,
                    static_load_n: m * 1000.0 * G,
                }],
                class_id: None,
                width_m: None,
            }
        }
        "sprung" => {
            let ms = need(c, v.sprung_mass_t, "sprung_mass_t", "> 0 t");
            let mu = need(c, v.unsprung_mass_t, "unsprung_mass_t", ">= 0 t");
            let k = need(c, v.stiffness_kn_m, "stiffness_kn_m", "> 0 kN/m");
            let cd = v.damping_kns_m.unwrap_or(0.0);
            c.range(&p("sprung_mass_t"), ms, 0.0, true, MAX_MASS_T);
            c.range(&p("unsprung_mass_t"), mu, 0.0, false, MAX_MASS_T);
            c.range(&p("stiffness_kn_m"), k, 0.0, true, 1e7);
            c.range(&p("damping_kns_m"), cd, 0.0, false, 1e6);
            Vehicle {
                name,
                body: Body::Bounce {
                    mass_kg: ms * 1000.0,
                },
                axles: vec![Axle {
                    offset_m: 0.0,
                    unsprung_mass_kg: mu * 1000.0,
                    stiffness_n_m: k * 1000.0,
                    damping_ns_m: cd * 1000.0,
                    static_load_n: (ms + mu) * 1000.0 * G,
                }],
                class_id: None,
                width_m: None,
            }
        }
        "rigid" => {
            let mb = need(c, v.body_mass_t, "body_mass_t", "> 0 t");
            let ip = need(c, v.pitch_inertia_tm2, "pitch_inertia_tm2", "> 0 t·m²");
            c.range(&p("body_mass_t"), mb, 0.0, true, MAX_MASS_T);
            c.range(&p("pitch_inertia_tm2"), ip, 0.0, true, 1e6);
            let axles = v.axles.clone().unwrap_or_default();
            if axles.is_empty() || axles.len() > 20 {
                c.fail(p("axles"), "a rigid vehicle needs 1 to 20 axles");
            }
            let mut out = Vec::new();
            for (j, a) in axles.iter().enumerate() {
                let q = |f: &str| format!("{path}.axles[{j}].{f}");
                c.range(&q("offset_m"), a.offset_m, -50.0, false, 50.0);
                c.range(
                    &q("unsprung_mass_t"),
                    a.unsprung_mass_t,
                    0.0,
                    false,
                    MAX_MASS_T,
                );
                c.range(&q("stiffness_kn_m"), a.stiffness_kn_m, 0.0, true, 1e7);
                c.range(&q("damping_kns_m"), a.damping_kns_m, 0.0, false, 1e6);
                out.push(Axle {
                    offset_m: a.offset_m,
                    unsprung_mass_kg: a.unsprung_mass_t * 1000.0,
                    stiffness_n_m: a.stiffness_kn_m * 1000.0,
                    damping_ns_m: a.damping_kns_m * 1000.0,
                    static_load_n: 0.0,
                });
            }
            if c.errors.len() > before {
                return None;
            }
            out.sort_by(|a, b| b.offset_m.total_cmp(&a.offset_m));
            if out.len() == 1 && out[0].offset_m.abs() > 1e-9 {
                c.fail(p("axles"), "a single-axle rigid vehicle must have its axle at offset 0 (under the centre of mass)");
                return None;
            }
            if out.len() >= 2 && out[0].offset_m - out[out.len() - 1].offset_m < 1e-6 {
                c.fail(p("axles"), "axle offsets must differ so the body can pitch");
                return None;
            }
            if !(out[0].offset_m >= 0.0 && out[out.len() - 1].offset_m <= 0.0) {
                c.fail(
                    p("axles"),
                    "the centre of mass (offset 0) must lie between the first and last axle",
                );
                return None;
            }
            distribute_static_loads(mb * 1000.0, &mut out);
            Vehicle {
                name,
                body: Body::Rigid {
                    mass_kg: mb * 1000.0,
                    pitch_inertia_kgm2: ip * 1000.0,
                },
                axles: out,
                class_id: None,
                width_m: None,
            }
        }
        _ => {
            // Generic: mass, axle count and spacing with documented defaults.
            let m = need(c, v.mass_t, "mass_t", "vehicle mass in tonnes, > 0");
            c.range(&p("mass_t"), m, 0.0, true, MAX_MASS_T);
            let n = v.axle_count.unwrap_or(2);
            c.range(&p("axle_count"), n as f64, 1.0, false, 20.0);
            let s = v.axle_spacing_m.unwrap_or(if n > 1 { 6.0 } else { 0.0 });
            if n > 1 {
                c.range(&p("axle_spacing_m"), s, 0.1, false, 30.0);
            }
            let f = v.body_frequency_hz.unwrap_or(DEFAULT_BODY_FREQUENCY_HZ);
            c.range(&p("body_frequency_hz"), f, 0.2, false, 20.0);
            let zeta = v
                .suspension_damping_ratio
                .unwrap_or(DEFAULT_SUSPENSION_DAMPING_RATIO);
            c.range(&p("suspension_damping_ratio"), zeta, 0.0, false, 2.0);
            if c.errors.len() > before {
                return None;
            }
            generic_vehicle(name, m * 1000.0, n, s, f, zeta)
        }
    };
    if c.errors.len() > before {
        None
    } else {
        Some(Vehicle {
            width_m: v.width_m,
            ..vehicle
        })
    }
}

/// A vehicle from its mass alone: 90 % sprung, 10 % unsprung shared equally by the axles,
/// axles equally spaced and equally loaded, springs sized so the body bounces at `freq_hz`,
/// dampers at `zeta` of critical. One axle gives the thesis' single-axle sprung mass; two or
/// more a rigid body whose pitch inertia is that of a uniform bar as long as the wheelbase
/// plus one spacing (an assumption, stated in docs/scenario.md).
pub fn generic_vehicle(
    name: String,
    mass_kg: f64,
    axle_count: usize,
    spacing_m: f64,
    freq_hz: f64,
    zeta: f64,
) -> Vehicle {
    let n = axle_count.max(1);
    let sprung = DEFAULT_SPRUNG_FRACTION * mass_kg;
    let unsprung_each = (1.0 - DEFAULT_SPRUNG_FRACTION) * mass_kg / n as f64;
    let omega = 2.0 * std::f64::consts::PI * freq_hz;
    let k_total = sprung * omega * omega;
    let c_total = 2.0 * zeta * (k_total * sprung).sqrt();
    let wheelbase = spacing_m * (n as f64 - 1.0);
    let axles: Vec<Axle> = (0..n)
        .map(|j| Axle {
            offset_m: wheelbase / 2.0 - j as f64 * spacing_m,
            unsprung_mass_kg: unsprung_each,
            stiffness_n_m: k_total / n as f64,
            damping_ns_m: c_total / n as f64,
            static_load_n: mass_kg * G / n as f64,
        })
        .collect();
    let body = if n == 1 {
        Body::Bounce { mass_kg: sprung }
    } else {
        let len = wheelbase + spacing_m;
        Body::Rigid {
            mass_kg: sprung,
            pitch_inertia_kgm2: sprung * len * len / 12.0,
        }
    };
    Vehicle {
        name,
        body,
        axles,
        class_id: None,
        width_m: None,
    }
}

/// Static axle loads of a rigid body on springs over an undeformed deck: the body settles by
/// (z0, θ0) with Σ k_j (z0 + θ0 x_j) = W and Σ k_j (z0 + θ0 x_j) x_j = 0; each axle then adds its
/// unsprung weight. Two axles give the lever rule; more axles share by stiffness.
pub fn distribute_static_loads(body_mass_kg: f64, axles: &mut [Axle]) {
    let w = body_mass_kg * G;
    let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
    for a in axles.iter() {
        s0 += a.stiffness_n_m;
        s1 += a.stiffness_n_m * a.offset_m;
        s2 += a.stiffness_n_m * a.offset_m * a.offset_m;
    }
    let det = s0 * s2 - s1 * s1;
    let (z0, t0) = if det.abs() > 1e-12 * s0 * s2.max(1.0) {
        (w * s2 / det, -w * s1 / det)
    } else {
        (w / s0, 0.0)
    };
    for a in axles.iter_mut() {
        a.static_load_n = a.stiffness_n_m * (z0 + t0 * a.offset_m) + a.unsprung_mass_kg * G;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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

    #[test]
    fn every_bad_field_is_named_with_its_range() {
        let errs = errors(json!({
            "bridge": "ribbon-84-rigid-steel",
            "vehicles": [{"model": "sprung", "sprung_mass_t": 0, "unsprung_mass_t": -1, "stiffness_kn_m": 100}],
            "speed_kmh": 130, "eccentricity_m": 5.0,
            "analysis": {"tail_s": -1, "element_length_m": 0.3}
        }));
        assert!(has(&errs, "speed_kmh", "> 0 and <= 120"), "{errs:?}");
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

    /// DNV-RP-C205 Table A-1 points: a square section 1.51; b/d = 10 gives 1.14; the flat-plate
    /// limit 1.0; the thesis section b/d = 8.13/1.12 lies between 5 (1.21) and 10 (1.14).
    #[test]
    fn added_mass_coefficient_follows_dnv_table() {
        assert!((added_mass_coefficient_for(1.0) - 1.51).abs() < 1e-12);
        assert!((added_mass_coefficient_for(10.0) - 1.14).abs() < 1e-12);
        assert!((added_mass_coefficient_for(1e9) - 1.0).abs() < 1e-6);
        let c = added_mass_coefficient_for(8.13 / 1.12);
        assert!(c > 1.14 && c < 1.21, "{c}");
        assert!((c - 1.2).abs() < 0.03, "about 1.2: {c}");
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
