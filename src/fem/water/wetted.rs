//! Added mass that follows the wetted hull (issue 10, part 1).
//!
//! The heave and roll added mass of an element (lumped half to each node, `element::added_mass`)
//! is the water that moves with the hull. Where the element's hull is out of the water — the
//! same test as the buoyancy's active set, [`LiftOff`](crate::fem::water::buoyancy::LiftOff): mean total heave
//! above the unloaded waterline — there is no water to accelerate, so its lumps are taken out of
//! the mass matrix, and with them their share α·M of the mass-proportional Rayleigh damping
//! (C = α M + β K is rebuilt from the new M). The set is updated explicitly from the shape at the
//! start of a step, like the lift-off correction load.
//!
//! A change of mass is an impulsive event and is resolved with momentum, not with energy:
//! - hull leaving the water: the water that was moving with it stays behind with its own momentum;
//!   the structure keeps its velocity.
//! - hull re-entering the water: the water it must set moving starts at rest, so the structure
//!   gives it the momentum m_a·v — a perfectly inelastic impact, applied as the impulse
//!   −m_a·v over the next step ([`CoupledStepper::change_mass`](crate::fem::integrator::newmark::CoupledStepper::change_mass)).
//!
//! The energy lost on re-entry is the impact's (physically radiated by the water); a mass change
//! never injects energy.

use crate::fem::banded::SymBanded;
use crate::fem::model::mesh::BridgeModel;

/// The VT mass matrix with the added mass of the dry elements taken out.
#[derive(Debug, Clone)]
pub struct WettedMass {
    /// Per element: up to four (block DOF, lumped added mass) pairs, DOF `usize::MAX` if absent.
    lumps: Vec<[(usize, f64); 4]>,
    dry: Vec<bool>,
    any_dry: bool,
    /// The current mass matrix (the model's, less the dry lumps).
    pub m: SymBanded,
    /// Per DOF: added mass that joined the structure at the last change (it arrives at rest).
    pub arrived: Vec<f64>,
    /// Number of changes of the dry set so far.
    pub changes: usize,
}

impl WettedMass {
    pub fn new(model: &BridgeModel) -> Self {
        let w = &model.water;
        let lumps = model
            .elements
            .iter()
            .map(|el| {
                let l = el.length;
                // VT_LOCAL: [UY1, RZ1, RX1, UY2, RZ2, RX2].
                [
                    (el.vt_idx[0], w.heave_added_mass * l / 2.0),
                    (el.vt_idx[2], w.roll_added_inertia * l / 2.0),
                    (el.vt_idx[3], w.heave_added_mass * l / 2.0),
                    (el.vt_idx[5], w.roll_added_inertia * l / 2.0),
                ]
            })
            .collect();
        Self {
            lumps,
            dry: vec![false; model.elements.len()],
            any_dry: false,
            m: model.vt.m.clone(),
            arrived: vec![0.0; model.vt.n()],
            changes: 0,
        }
    }

    /// Whether some element's added mass is removed now.
    pub fn any_dry(&self) -> bool {
        self.any_dry
    }

    /// Make the dry set equal to `lifted` (per element). Returns `true` if it changed; then
    /// [`m`](Self::m) is the new mass and [`arrived`](Self::arrived) the added mass that joined.
    pub fn follow(&mut self, lifted: &[bool]) -> bool {
        if self.dry == lifted {
            return false;
        }
        self.arrived.fill(0.0);
        for (e, (&was, &now)) in self.dry.iter().zip(lifted).enumerate() {
            if was == now {
                continue;
            }
            for &(i, m) in &self.lumps[e] {
                if i == usize::MAX || m == 0.0 {
                    continue;
                }
                if now {
                    self.m.add(i, i, -m);
                } else {
                    self.m.add(i, i, m);
                    self.arrived[i] += m;
                }
            }
        }
        self.dry.copy_from_slice(lifted);
        self.any_dry = lifted.iter().any(|&d| d);
        self.changes += 1;
        true
    }
}
