//! The solver: a pure library that simulates one crossing of a floating bridge.
//!
//! No I/O, no async, no database: a validated [`Scenario`] goes in, an [`Outcome`] comes
//! out; progress and cancellation come in through [`Control`].
//!
//! Layout (model → analysis → recorders, as in OpenSees; one folder per part of the method):
//! - [`model`]: the solver's input — `Scenario`, `Bridge`, `Vehicle`, current, analysis
//!   settings (SI); the request layer builds it, `fem` imports nothing from that layer. Inside
//!   it the discretised model: [`model::element`] (the 12-DOF frame element, hinge
//!   condensation, water terms), [`model::mesh`] (pontoon layout → nodes, elements, DOF blocks,
//!   banded global matrices), [`model::vehicle`] (vehicle DOFs, axle placement, the coupling
//!   terms).
//! - [`banded`]: the system of equations — symmetric banded storage, products, and the
//!   Cholesky factor with its `factor`, `update`, `solve` and `inverse` files.
//! - [`modal`]: lowest modes by subspace iteration, Rayleigh coefficients.
//! - `prepared`: the prepared bridge (mesh, factored stiffness, modes, damping, self-weight)
//!   and the automatic time step, shared by every crossing of a bridge.
//! - [`integrator`]: the coupled Newmark stepper (knows nothing of pontoons), its Woodbury
//!   coupling and the wheels' unilateral contact.
//! - [`water`]: one-sided buoyancy (lift-off), wetted added mass, the current and the boats,
//!   and the water model's range of validity.
//! - [`record`]: recorders — envelopes, peaks, internal forces, the lateral recorder.
//! - [`verdict`]: one crossing's freeboard verdict (draft + edge deflection against the limit)
//!   and the limits on wheels that leave the deck ([`verdict::wheels`]).
//! - [`mirror`]: a still-water crossing at −e is the mirror image of the one at +e.
//! - [`result`]: the result contract.
//!
//! `analysis` drives a crossing (`assess`, `assess_prepared`); beside it `statics` (the
//! quasi-static twin) and `outcome` (unit shaping of the recorders into the [`Outcome`]).
//! No room imports another back (`tests/module_graph.rs`).

// Numerical kernels index several arrays in lock-step, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod banded;
pub mod integrator;
pub mod mirror;
pub mod modal;
pub mod model;
pub mod record;
pub mod result;
pub mod verdict;
pub mod water;

mod analysis;
mod outcome;
mod prepared;
mod statics;

pub use analysis::{assess, assess_prepared};
pub use model::Scenario;
pub use prepared::{PreparedBridge, PreparedBridges, prepare};
pub use result::{Outcome, OutcomeDetail, Verdict};

/// Test helper: the bridge a crossing request (JSON) names, prepared as a solve prepares it.
#[cfg(test)]
pub(crate) fn prepared_from_request(req: &str) -> PreparedBridge {
    let s = crate::input::request::parse_request(req)
        .unwrap()
        .validate()
        .unwrap();
    prepare(&s.bridge, &s.analysis).unwrap()
}

/// Test helper: every preset bridge's name with the bridge of the request `req(name)`,
/// prepared as a solve prepares it.
#[cfg(test)]
pub(crate) fn each_preset_prepared(
    req: impl Fn(&str) -> String,
) -> impl Iterator<Item = (&'static str, PreparedBridge)> {
    crate::input::presets::names()
        .into_iter()
        .map(move |name| (name, prepared_from_request(&req(name))))
}

use std::sync::atomic::{AtomicBool, Ordering};

/// Progress and cancellation hooks for a running solve.
#[derive(Default, Clone, Copy)]
pub struct Control<'a> {
    /// Called now and then with the fraction of time steps done (0..=1).
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
    /// Polled between steps; `true` stops the solve with [`SolveError::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
}

impl<'a> Control<'a> {
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
    /// The same cancellation flag, with progress sent to `progress` when this control reports
    /// progress at all (a sub-task's share of a larger solve).
    pub fn with_progress<'b>(&self, progress: &'b (dyn Fn(f64) + Sync)) -> Control<'b>
    where
        'a: 'b,
    {
        Control {
            progress: self.progress.is_some().then_some(progress),
            cancel: self.cancel,
        }
    }
    pub fn report(&self, fraction: f64) {
        if let Some(p) = self.progress {
            p(fraction.clamp(0.0, 1.0));
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    #[error("cancelled")]
    Cancelled,
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The solve would exceed a size limit of [`crate::limits`]; nothing was allocated.
    #[error("limit exceeded: {0}")]
    Limit(String),
}
