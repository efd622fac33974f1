//! The solver's input model: a validated crossing in SI units, every default resolved.
//!
//! The solver owns these types; the request layer (`request`, `resolve`) builds them. Nothing
//! here knows about JSON requests, presets or crossing conditions.
//!
//! Vehicle construction helpers that are physics (the static axle loads of a body on springs,
//! the generic vehicle from its mass) and their documented defaults live here too.

pub mod element;
pub mod mesh;
pub mod vehicle;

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

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    #[default]
    Dynamic,
    Static,
}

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
    pub wheel_contact: WheelContact,
    pub tyre: Tyre,
}

/// Static deflection of a compliant tyre under its axle's static load [m]: each axle's tyres
/// together get the radial stiffness k_t = P / δ. Heavy truck tyres deflect 20–40 mm at their
/// rated load (a 14.00R20 military tyre about 40 mm; a 315/80R22.5 road tyre about 25 mm at
/// about 1 MN/m); 25 mm is a documented middle value (docs/scenario.md, *Wheels that leave the
/// deck*). Tracked vehicles' road wheels and rubber track pads take the same value.
pub const TYRE_STATIC_DEFLECTION_M: f64 = 0.025;
/// Damping of a compliant tyre as a fraction of critical for its unsprung mass, c_t =
/// 2·ζ·√(k_t·μ) (rubber tyres damp a few per cent of critical).
pub const TYRE_DAMPING_RATIO: f64 = 0.05;

/// How a tyre meets the deck radially.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Tyre {
    /// A spring and damper between the unsprung mass and the deck point
    /// ([`TYRE_STATIC_DEFLECTION_M`], [`TYRE_DAMPING_RATIO`]): a landing compresses it, so its
    /// force converges with the time step.
    #[default]
    Compliant,
    /// The thesis' tyre: the unsprung mass rides the deck point; a landing is an impulse
    /// whose force does not converge. For comparison only.
    Rigid,
}

/// How a tyre meets the deck.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WheelContact {
    /// One-sided: an axle whose contact force would turn negative leaves the deck, flies on its
    /// suspension and lands again (fem/verdict/wheels.rs limits the flights).
    #[default]
    Unilateral,
    /// The thesis' assumption: the tyre never leaves the deck, pulling on it where it would;
    /// a crossing in which it pulls is outside this model's validity. For comparison only.
    Bilateral,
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
    /// Removed where dry (no water to accelerate); the water brought up to speed on re-entry.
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
