//! The quasi-static twin of a crossing: the column's static axle loads placed on the bridge
//! and solved through K⁻¹ (with lift-off's active set when the hull rises out of the water).

use super::integrator::wheels::Contact;
use super::model::mesh::BridgeModel;
use super::model::vehicle::Column;
use super::prepared::PreparedBridge;
use super::record::loads::{self, ElementLoad};
use super::water::buoyancy::LiftOff;

#[derive(Clone)]
pub(super) struct Loads {
    pub contacts: Vec<Contact>,
    pub dyn_loads: Vec<ElementLoad>,
    pub static_loads: Vec<ElementLoad>,
}

impl Loads {
    pub fn new(n_axles: usize) -> Self {
        Self {
            contacts: Vec::with_capacity(n_axles),
            dyn_loads: Vec::with_capacity(n_axles),
            static_loads: Vec::with_capacity(n_axles),
        }
    }
    /// Place the column with its leading axle at `x_lead`: contacts and static element loads.
    /// The rows are written over the previous step's where there are some (no copies of
    /// whole rows through the stack).
    pub fn place(&mut self, model: &BridgeModel, column: &Column, x_lead: f64, ecc: f64) {
        let mut k = 0;
        for (j, ax) in column.axles.iter().enumerate() {
            let x = x_lead - ax.behind_lead_m;
            if let Some(l) = loads::element_load(model, x, ecc, ax.p_static) {
                if k < self.contacts.len() {
                    let ct = &mut self.contacts[k];
                    ct.axle = j;
                    loads::fill_block_row(model, l.element, &l.shape, &mut ct.row);
                    self.static_loads[k] = l;
                } else {
                    let row = loads::block_row(model, l.element, &l.shape);
                    self.contacts.push(Contact { axle: j, row });
                    self.static_loads.push(l);
                }
                k += 1;
            }
        }
        self.contacts.truncate(k);
        self.static_loads.truncate(k);
    }

    /// The static response with lift-off and saturation: the linear answer of
    /// [`solve_static`](Self::solve_static), then, if part of the hull rose out of the water or
    /// went under, the active-set solve (`buoyancy::LiftOff::static_solve`).
    pub fn solve_static_lifting(
        &mut self,
        p: &PreparedBridge,
        column: &Column,
        lift: &mut LiftOff,
        f: &mut [f64],
        u: &mut [f64],
    ) {
        let seen = (lift.lift, lift.submersion);
        self.solve_static(p, column, u);
        if lift.update(&p.model, &p.self_weight, u) {
            f.fill(0.0);
            for ct in &self.contacts {
                ct.row.axpy(-column.axles[ct.axle].p_static, f);
            }
            lift.static_solve(&p.model, &p.self_weight, f, u);
            // Record the converged state only, not the active-set iterates.
            (lift.lift, lift.submersion) = seen;
            lift.update(&p.model, &p.self_weight, u);
        }
    }

    /// The static response to the placed axles' static loads, into `u` (linear buoyancy).
    pub fn solve_static(&mut self, p: &PreparedBridge, column: &Column, u: &mut [f64]) {
        u.fill(0.0);
        match &p.k_inv {
            Some(inv) => {
                for ct in &self.contacts {
                    inv.apply_add(&ct.row, -column.axles[ct.axle].p_static, u);
                }
            }
            None => {
                for ct in &self.contacts {
                    ct.row.axpy(-column.axles[ct.axle].p_static, u);
                }
                p.k_factor.solve_in_place(u);
            }
        }
    }
}
