//! The solver: a pure library that simulates one crossing of a floating bridge.
//!
//! No I/O, no async, no database: a validated [`Scenario`] goes in, an [`Outcome`] comes
//! out; progress and cancellation come in through [`Control`].
//!
//! Layout (model → analysis → recorder, as in OpenSees):
//! - [`model`]: the solver's input — `Scenario`, `Bridge`, `Vehicle`, current, analysis
//!   settings (SI); the request layer builds it, `fem` imports nothing from that layer.
//! - [`element`]: the 12-DOF frame element, hinge condensation, water terms.
//! - [`mesh`]: pontoon layout → nodes, elements, DOF blocks, banded global matrices.
//! - [`banded`]: symmetric banded storage and Cholesky.
//! - [`modal`]: lowest modes by subspace iteration, Rayleigh coefficients.
//! - [`current`]: water-current drag and torque on the deflected bridge, supporting boats.
//! - [`buoyancy`]: lift-off — no buoyancy where the hull rises out of the water.
//! - [`wetted`]: added mass only where the hull is in the water.
//! - [`contact`]: the dry-hull added mass as a model uncertainty — both choices, the worse governs.
//! - [`mirror`]: a still-water crossing at −e is the mirror image of the one at +e.
//! - [`vehicle`]: vehicle DOFs, axle placement and the coupling terms.
//! - [`newmark`]: the coupled Newmark stepper (knows nothing of pontoons).
//! - [`recorder`]: envelopes, histories, internal forces.
//! - [`verdict`]: one crossing's freeboard verdict (draft + edge deflection against the limit).
//! - [`wheels`]: axles that leave the deck — their separations and the limit on them.
//! - [`result`]: the result contract.
//!
//! `analysis` drives a crossing (`prepare`, `assess_prepared`); beside it `statics` (the
//! quasi-static twin), `water` (the current's coupling and the boats) and `report` (unit
//! shaping into the [`Outcome`]).

// Numerical kernels index several arrays in lock-step, as the equations do.
#![allow(clippy::needless_range_loop)]

pub mod banded;
pub mod buoyancy;
pub mod contact;
pub mod current;
pub mod element;
pub mod mesh;
pub mod mirror;
pub mod modal;
pub mod model;
pub mod newmark;
pub mod recorder;
pub mod result;
pub mod vehicle;
pub mod wetted;
pub mod wheels;

mod analysis;
mod prepared;
mod report;
mod statics;
pub mod verdict;
mod water;

pub use analysis::{assess, assess_prepared};
pub use model::Scenario;
pub use prepared::{PreparedBridge, PreparedBridges, prepare};
pub use result::{Outcome, OutcomeDetail, Verdict};

/// Test helper: the bridge a crossing request (JSON) names, prepared as a solve prepares it.
#[cfg(test)]
pub(crate) fn prepared_from_request(req: &str) -> PreparedBridge {
    let s = crate::scenario::parse_request(req)
        .unwrap()
        .validate()
        .unwrap();
    prepare(&s.bridge, &s.analysis).unwrap()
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
