//! Vehicles in the time-stepped model: body DOFs, axles and where they are.
//!
//! Each vehicle contributes its body DOFs — none (moving force or mass), bounce (single-axle
//! sprung mass, thesis §3.7) or bounce and pitch (rigid body on N axles, §3.9) — measured from
//! its static equilibrium. Each axle has an unsprung mass that rides on the deck (it moves with
//! the contact point), a spring and a damper to the body, and a static load. The body sees the
//! axle through `g`: the body's vertical displacement over the axle is `g · y`.
//!
//! The column: the first axle of vehicle 0 leads; each following vehicle's first axle is the
//! clear gap `spacing_m` behind the previous vehicle's last axle (the field convention; the
//! thesis' eq. 3.48 measures front axle to front axle, reference README item 11).

use crate::fem::model::{Body, TYRE_DAMPING_RATIO, TYRE_STATIC_DEFLECTION_M, Tyre, Vehicle};

/// One axle of the column, ready for the stepper.
#[derive(Debug, Clone, Copy)]
pub struct AxleRt {
    pub vehicle: usize,
    /// Distance behind the leading axle of the column [m].
    pub behind_lead_m: f64,
    /// First body DOF of its vehicle and the coefficients on (bounce, pitch).
    pub dof0: usize,
    pub g: [f64; 2],
    pub ndof: usize,
    pub k: f64,
    pub c: f64,
    pub mu: f64,
    pub p_static: f64,
    /// The tyre's radial stiffness and damping between the unsprung mass and the deck point;
    /// `kt` infinite for a rigid tyre (the unsprung mass rides the deck point).
    pub kt: f64,
    pub ct: f64,
}

impl AxleRt {
    /// Whether the unsprung mass rides on a tyre spring (else it moves with the deck point).
    #[inline]
    pub fn compliant(&self) -> bool {
        self.kt.is_finite() && self.mu > 0.0
    }

    /// The tyre's static deflection P / k_t (0 for a rigid tyre).
    #[inline]
    pub fn tyre_static_deflection(&self) -> f64 {
        if self.compliant() {
            self.p_static / self.kt
        } else {
            0.0
        }
    }

    /// g · y for this axle.
    #[inline]
    pub fn body_disp(&self, y: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..self.ndof {
            s += self.g[i] * y[self.dof0 + i];
        }
        s
    }
}

/// All vehicles of a crossing.
#[derive(Debug, Clone)]
pub struct Column {
    pub axles: Vec<AxleRt>,
    /// Body DOF masses (mass for bounce, inertia for pitch).
    pub body_mass: Vec<f64>,
    /// (first DOF, DOF count) per vehicle.
    pub vehicle_dofs: Vec<(usize, usize)>,
    /// Distance from the leading axle to the last axle of the column [m].
    pub length_m: f64,
}

impl Column {
    /// The column on rigid tyres (the thesis' model).
    pub fn new(vehicles: &[Vehicle], spacing_m: f64) -> Self {
        Self::with_tyres(vehicles, spacing_m, Tyre::Rigid)
    }

    /// The column with each axle's tyres as `tyre` says: compliant tyres get k_t = P / δ
    /// ([`TYRE_STATIC_DEFLECTION_M`]) and c_t = 2·ζ·√(k_t·μ) ([`TYRE_DAMPING_RATIO`]); an axle
    /// without unsprung mass (a moving force) has no tyre to compress.
    pub fn with_tyres(vehicles: &[Vehicle], spacing_m: f64, tyre: Tyre) -> Self {
        let mut axles = Vec::new();
        let mut body_mass = Vec::new();
        let mut vehicle_dofs = Vec::new();
        let mut front = 0.0;
        for (vi, v) in vehicles.iter().enumerate() {
            let dof0 = body_mass.len();
            let ndof = match v.body {
                Body::None => 0,
                Body::Bounce { mass_kg } => {
                    body_mass.push(mass_kg);
                    1
                }
                Body::Rigid {
                    mass_kg,
                    pitch_inertia_kgm2,
                } => {
                    body_mass.push(mass_kg);
                    body_mass.push(pitch_inertia_kgm2);
                    2
                }
            };
            vehicle_dofs.push((dof0, ndof));
            let first = v
                .axles
                .iter()
                .map(|a| a.offset_m)
                .fold(f64::NEG_INFINITY, f64::max);
            for a in &v.axles {
                axles.push(AxleRt {
                    vehicle: vi,
                    behind_lead_m: front + (first - a.offset_m),
                    dof0,
                    g: [1.0, a.offset_m],
                    ndof,
                    k: if ndof == 0 { 0.0 } else { a.stiffness_n_m },
                    c: if ndof == 0 { 0.0 } else { a.damping_ns_m },
                    mu: a.unsprung_mass_kg,
                    p_static: a.static_load_n,
                    kt: f64::INFINITY,
                    ct: 0.0,
                });
                let ax = axles.last_mut().expect("just pushed");
                if tyre == Tyre::Compliant && ax.mu > 0.0 && ax.p_static > 0.0 {
                    ax.kt = ax.p_static / TYRE_STATIC_DEFLECTION_M;
                    ax.ct = 2.0 * TYRE_DAMPING_RATIO * (ax.kt * ax.mu).sqrt();
                }
            }
            front += v.wheelbase_m() + spacing_m;
        }
        let length_m = axles.iter().map(|a| a.behind_lead_m).fold(0.0, f64::max);
        Column {
            axles,
            body_mass,
            vehicle_dofs,
            length_m,
        }
    }

    pub fn n_body_dofs(&self) -> usize {
        self.body_mass.len()
    }

    /// Highest natural frequency of a body on its springs over a rigid deck [Hz]: bounce
    /// sqrt(Σk/M) and pitch sqrt(Σk·x²/I).
    pub fn max_body_frequency_hz(&self) -> f64 {
        let mut f: f64 = 0.0;
        for &(d0, nd) in &self.vehicle_dofs {
            for i in 0..nd {
                let k: f64 = self
                    .axles
                    .iter()
                    .filter(|a| a.dof0 == d0 && a.ndof == nd)
                    .map(|a| a.k * a.g[i] * a.g[i])
                    .sum();
                f = f.max((k / self.body_mass[d0 + i]).sqrt() / (2.0 * std::f64::consts::PI));
            }
        }
        f
    }
}
