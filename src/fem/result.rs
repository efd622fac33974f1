//! What a crossing returns: the result contract of `pontoon assess` and `GET …/result`.
//!
//! Displacements are signed, upward positive (the thesis convention) and measured from the
//! self-weight equilibrium; magnitudes (`max_deflection_m`, …) are of downward deflection.
//! Bending moments are sagging-positive (the thesis tables print sagging as negative).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Verdict {
    #[serde(rename = "GO")]
    Go,
    #[serde(rename = "NO-GO")]
    NoGo,
}

impl Verdict {
    pub fn as_str(&self) -> &'static str {
        match self {
            Verdict::Go => "GO",
            Verdict::NoGo => "NO-GO",
        }
    }
}

/// One natural mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModeInfo {
    pub frequency_hz: f64,
    /// "vertical", "torsional" or "lateral".
    pub kind: String,
}

/// Per-node envelopes over the crossing.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    pub x_m: Vec<f64>,
    pub deflection_min_m: Vec<f64>,
    pub deflection_max_m: Vec<f64>,
    /// Worst downward deflection at either deck edge, w − |θx|·b/2, as a magnitude.
    pub edge_deflection_max_m: Vec<f64>,
    pub moment_min_knm: Vec<f64>,
    pub moment_max_knm: Vec<f64>,
    pub shear_min_kn: Vec<f64>,
    pub shear_max_kn: Vec<f64>,
    pub torsion_min_knm: Vec<f64>,
    pub torsion_max_knm: Vec<f64>,
}

/// Time histories at mid-span, down-sampled to at most 2,000 points.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Histories {
    pub t_s: Vec<f64>,
    pub midspan_deflection_m: Vec<f64>,
    pub midspan_acceleration_ms2: Vec<f64>,
    /// The largest |vertical acceleration| of any vehicle body at each instant (results
    /// stored before it was recorded read as empty).
    #[serde(default)]
    pub vehicle_acceleration_ms2: Vec<f64>,
}

/// Per-node lateral envelopes (current and boats).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LateralEnvelope {
    pub x_m: Vec<f64>,
    /// Downstream positive.
    pub deflection_min_m: Vec<f64>,
    pub deflection_max_m: Vec<f64>,
    pub moment_min_knm: Vec<f64>,
    pub moment_max_knm: Vec<f64>,
    pub shear_min_kn: Vec<f64>,
    pub shear_max_kn: Vec<f64>,
}

/// The current as modelled, with the velocity profile along the bridge.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurrentEcho {
    pub velocity_ms: f64,
    pub profile: String,
    pub channel_width_m: f64,
    pub drag_coefficient: f64,
    pub friction_coefficient: f64,
    /// True when the friction coefficient came from the ITTC-57 line.
    pub friction_from_reynolds: bool,
    pub x_m: Vec<f64>,
    pub velocity_profile_ms: Vec<f64>,
}

/// A supporting boat as applied.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoatEcho {
    pub position_m: f64,
    /// The node the force was applied at.
    pub applied_at_m: f64,
    pub force_kn: f64,
    /// True when the force came from the optimiser.
    pub optimised: bool,
}

/// Static mode: the response to one placement of the vehicles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    pub leading_axle_m: f64,
    pub max_deflection_m: f64,
    pub max_deflection_position_m: f64,
    pub max_moment_knm: f64,
    pub max_moment_position_m: f64,
    pub max_edge_deflection_m: f64,
    pub x_m: Vec<f64>,
    pub deflection_m: Vec<f64>,
    pub moment_knm: Vec<f64>,
}

/// Rayleigh damping actually used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Damping {
    pub damping_ratio: f64,
    pub alpha_m: f64,
    pub beta_k: f64,
    /// Frequencies of the two vertical modes the coefficients were fitted to [Hz].
    pub anchor_frequencies_hz: Vec<f64>,
}

/// A vehicle as the solver modelled it (echoed so users see the defaults applied).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleEcho {
    pub name: String,
    /// The catalogue class it was built from (`MLC70T`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_class: Option<String>,
    pub model: String,
    pub total_mass_t: f64,
    pub body_mass_t: f64,
    pub pitch_inertia_tm2: Option<f64>,
    pub axles: Vec<AxleEcho>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxleEcho {
    pub offset_m: f64,
    pub unsprung_mass_t: f64,
    pub stiffness_kn_m: f64,
    pub damping_kns_m: f64,
    pub static_load_kn: f64,
}

/// The full result of one crossing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outcome {
    pub mode: String,
    pub bridge: String,
    pub verdict: Verdict,
    /// (self-weight draft + largest downward edge deflection) / depth, worst node and instant.
    pub freeboard_utilisation: f64,
    pub freeboard_limit: f64,
    /// limit − utilisation (negative on NO-GO).
    pub freeboard_margin: f64,
    pub governing_position_m: f64,
    pub governing_time_s: Option<f64>,
    pub verdict_reason: String,
    pub self_weight_draft_m: f64,
    pub depth_m: f64,
    pub max_deflection_m: f64,
    pub max_deflection_position_m: f64,
    pub max_deflection_time_s: Option<f64>,
    pub static_max_deflection_m: f64,
    pub daf_deflection: Option<f64>,
    pub max_edge_deflection_m: f64,
    pub max_moment_knm: f64,
    pub max_moment_position_m: f64,
    pub max_moment_time_s: Option<f64>,
    pub static_max_moment_knm: f64,
    pub daf_moment: Option<f64>,
    pub max_shear_kn: f64,
    /// Largest |torque|, vehicle eccentricity and current together.
    pub max_torsion_knm: f64,
    /// Lateral response to the current and the boats (0 without a current).
    pub max_lateral_deflection_m: f64,
    pub max_lateral_moment_knm: f64,
    pub max_lateral_shear_kn: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lateral_envelope: Option<LateralEnvelope>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub current: Option<CurrentEcho>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub boats: Vec<BoatEcho>,
    pub frequencies_hz: Vec<ModeInfo>,
    pub damping: Damping,
    pub max_vehicle_acceleration_ms2: Option<f64>,
    pub min_contact_force_kn: Option<f64>,
    pub speed_kmh: Option<f64>,
    pub spacing_m: f64,
    pub eccentricity_m: f64,
    pub time_step_s: Option<f64>,
    pub steps: usize,
    pub duration_s: Option<f64>,
    pub vehicles: Vec<VehicleEcho>,
    pub envelope: Envelope,
    pub static_envelope: Envelope,
    pub self_weight_deflection_m: Vec<f64>,
    pub histories: Histories,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub placements: Vec<Placement>,
    /// How the added mass of hull out of the water was treated (dynamic runs on water with the
    /// lift-off buoyancy; `None` otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub added_mass_when_dry: Option<DryHullEcho>,
    /// The hull's largest rise above the still waterline over the crossing, dynamic or
    /// quasi-static (element mean, hull bottom above the water) [m]; 0 where it never left the
    /// water (and with the linear water, which never lets it).
    #[serde(default)]
    pub max_hull_rise_m: f64,
    /// Where the hull rose out of the water (lift-off buoyancy only), if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_lifted_out: Option<WaterState>,
    /// Where the deck went under water, if it did (always outside the model's validity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deck_submerged: Option<WaterState>,
    /// Every time an axle left the deck (dynamic runs), in the order they ended; at most
    /// `limits::MAX_AXLE_SEPARATIONS_REPORTED`, then `axle_separations_truncated`.
    #[serde(default)]
    pub axle_separations: Vec<AxleSeparation>,
    #[serde(default)]
    pub axle_separations_truncated: bool,
    pub warnings: Vec<String>,
}

/// The per-node and per-instant parts of an [`Outcome`]: its envelopes, the self-weight
/// deflection line, the mid-span histories, the placements and the lateral envelope — nearly
/// all of its size (about 0.17 MB of JSON on the hinged bridge, against a few kB for the rest).
/// The outcome cache stores them apart (`jobs::cache`), so a reader that needs only the verdict,
/// the scalars, the warnings and the echoes (a capacity study) neither writes nor parses them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct OutcomeDetail {
    pub envelope: Envelope,
    pub static_envelope: Envelope,
    pub self_weight_deflection_m: Vec<f64>,
    pub histories: Histories,
    #[serde(default)]
    pub placements: Vec<Placement>,
    #[serde(default)]
    pub lateral_envelope: Option<LateralEnvelope>,
}

impl Outcome {
    /// Move the detail out, leaving those fields empty.
    pub fn take_detail(&mut self) -> OutcomeDetail {
        OutcomeDetail {
            envelope: std::mem::take(&mut self.envelope),
            static_envelope: std::mem::take(&mut self.static_envelope),
            self_weight_deflection_m: std::mem::take(&mut self.self_weight_deflection_m),
            histories: std::mem::take(&mut self.histories),
            placements: std::mem::take(&mut self.placements),
            lateral_envelope: self.lateral_envelope.take(),
        }
    }

    /// Put a detail taken by [`Outcome::take_detail`] back.
    pub fn restore_detail(&mut self, d: OutcomeDetail) {
        self.envelope = d.envelope;
        self.static_envelope = d.static_envelope;
        self.self_weight_deflection_m = d.self_weight_deflection_m;
        self.histories = d.histories;
        self.placements = d.placements;
        self.lateral_envelope = d.lateral_envelope;
    }
}

/// One flight of an axle's unsprung mass off the deck (fem/verdict/wheels.rs; docs/scenario.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AxleSeparation {
    /// Index of the vehicle in the column (convoy copies counted) and of the axle in it
    /// (in the order the vehicle lists them).
    pub vehicle: usize,
    pub axle: usize,
    /// Where the axle was when it lifted off, from the bridge's start [m].
    pub position_m: f64,
    pub start_s: f64,
    pub duration_s: f64,
    /// Distance the axle travelled in the air [m].
    #[serde(default)]
    pub distance_m: Option<f64>,
    /// Largest height of the tyre's bottom above the deck point [m].
    pub max_gap_m: f64,
    /// Closing speed at landing [m/s]; `None` if the crossing ended with the axle in the air.
    pub landing_speed_ms: Option<f64>,
    /// A rigid tyre's landing: the momentum handed to the deck, unsprung mass × speed [N·s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing_impulse_ns: Option<f64>,
    /// A compliant tyre's landing: the largest contact force within
    /// `wheels::LANDING_WINDOW_S` of touching down [kN].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub landing_force_kn: Option<f64>,
    /// The axle's static load [kN].
    #[serde(default)]
    pub static_load_kn: f64,
}

/// A one-sided water state reached during the crossing (dynamic or quasi-static): the furthest
/// excursion, where and when, and the stretch of bridge that was ever in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WaterState {
    /// Hull bottom above the still waterline, or deck below it [m] (element mean).
    pub max_m: f64,
    pub position_m: f64,
    /// `None` in static mode.
    pub time_s: Option<f64>,
    pub from_m: f64,
    pub to_m: f64,
    /// Beyond the model's range of validity: the verdict is NO-GO (docs/scenario.md).
    pub outside_validity: bool,
}

impl Outcome {
    /// The one-sided water contact's part of the result (fem/water/validity.rs).
    pub fn with_water_contact(
        mut self,
        dry: Option<DryHullEcho>,
        hull_lifted_out: Option<WaterState>,
        deck_submerged: Option<WaterState>,
    ) -> Self {
        self.added_mass_when_dry = dry;
        self.max_hull_rise_m = hull_lifted_out.as_ref().map_or(0.0, |w| w.max_m);
        self.hull_lifted_out = hull_lifted_out;
        self.deck_submerged = deck_submerged;
        self
    }
}

/// The dry-hull added-mass choice of a crossing (issue 10, part 1; docs/scenario.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DryHullEcho {
    /// The choice this result was solved with: `"removed"` or `"kept"`.
    pub used: String,
    /// Whether the request pinned the choice (`"kept"` is for comparison only: no permit follows).
    pub pinned: bool,
    /// Whether any hull was out of the water during the crossing (otherwise the choice is moot).
    pub hull_dry: bool,
    /// Changes of the dry set (each a re-factorisation and a momentum balance).
    pub mass_changes: usize,
}
