//! Lift-off: where the hull rises out of the water it has no buoyancy.
//!
//! The thesis' buoyancy is a linear Winkler foundation about the still waterline, which keeps
//! pulling a hull that has risen above the waterline back down — as if the water held it. Here
//! an element whose mean heave (self-weight plus response) is above its unloaded waterline
//! loses its foundation: its consistent buoyancy matrix Kf_e is taken out of the equations by
//! the correction load Kf_e·(w_sw + u), which cancels exactly the force the linear springs would
//! exert there. Statically the lifted set is found by an active-set iteration on K − Σ Kf_e;
//! in time stepping the correction is applied explicitly from the previous step's shape, like
//! the current loads (its stiffness, ρ_w·g·b per metre, is far too soft to destabilise a
//! 0.005–0.01 s step).

use super::banded::{BandedCholesky, SymBanded};
use super::mesh::BridgeModel;
use crate::scenario::BuoyancyModel;

/// Which elements are out of the water, and their correction loads.
#[derive(Debug, Clone)]
pub struct LiftOff {
    lifted: Vec<bool>,
    any: bool,
    /// `false` for the thesis' linear water (`buoyancy: "linear"`) or a bridge without water.
    enabled: bool,
}

impl LiftOff {
    pub fn new(model: &BridgeModel, buoyancy: BuoyancyModel) -> Self {
        Self {
            lifted: vec![false; model.elements.len()],
            any: false,
            enabled: buoyancy == BuoyancyModel::LiftOff
                && model.bridge.water_density_kg_m3.is_some(),
        }
    }

    /// Mark the elements whose mean total heave is above the waterline; `true` if any is.
    pub fn update(&mut self, model: &BridgeModel, sw: &[f64], u: &[f64]) -> bool {
        if !self.enabled {
            return false;
        }
        self.any = false;
        for (e, el) in model.elements.iter().enumerate() {
            let (s, d) = (el.gather_vt(sw), el.gather_vt(u));
            // VT_LOCAL[0] and [3]: heave of node 1 and node 2.
            let up = 0.5 * (s[0] + d[0] + s[3] + d[3]);
            self.lifted[e] = up > 0.0;
            self.any |= self.lifted[e];
        }
        self.any
    }

    pub fn any(&self) -> bool {
        self.any
    }

    pub fn lifted(&self) -> &[bool] {
        &self.lifted
    }

    /// f += Σ_lifted Kf_e·(w_sw + u): cancels the linear buoyancy of the lifted elements.
    pub fn add_correction(&self, model: &BridgeModel, sw: &[f64], u: &[f64], f: &mut [f64]) {
        if !self.any {
            return;
        }
        for (e, el) in model.elements.iter().enumerate() {
            if !self.lifted[e] {
                continue;
            }
            let (s, d) = (el.gather_vt(sw), el.gather_vt(u));
            for (a, &i) in el.vt_idx.iter().enumerate() {
                if i == usize::MAX {
                    continue;
                }
                let row = &el.kf_vt[a];
                f[i] += (0..6).map(|b| row[b] * (s[b] + d[b])).sum::<f64>();
            }
        }
    }

    /// Static equilibrium with lift-off: given the linear solution `u` of K u = f (f = `load`),
    /// find the lifted set and solve (K − Σ_L Kf_e) u = f + Σ_L Kf_e·w_sw until the set no
    /// longer changes (at most 30 rounds). Returns the number of rounds taken (0: no lift).
    pub fn static_solve(
        &mut self,
        model: &BridgeModel,
        k: &SymBanded,
        sw: &[f64],
        load: &[f64],
        u: &mut [f64],
    ) -> usize {
        if !self.update(model, sw, u) {
            return 0;
        }
        let mut prev = self.lifted.clone();
        for round in 1..=30 {
            let mut km = k.clone();
            let mut rhs = load.to_vec();
            for (e, el) in model.elements.iter().enumerate() {
                if !self.lifted[e] {
                    continue;
                }
                let s = el.gather_vt(sw);
                for (a, &i) in el.vt_idx.iter().enumerate() {
                    if i == usize::MAX {
                        continue;
                    }
                    rhs[i] += (0..6).map(|b| el.kf_vt[a][b] * s[b]).sum::<f64>();
                    for (b, &j) in el.vt_idx.iter().enumerate() {
                        if j != usize::MAX && j <= i && el.kf_vt[a][b] != 0.0 {
                            km.add(i, j, -el.kf_vt[a][b]);
                        }
                    }
                }
            }
            let Ok(f) = BandedCholesky::factor(&km) else {
                // A part floats free of both shores and the water: keep the linear answer,
                // which the lift warning then flags.
                return round;
            };
            u.copy_from_slice(&rhs);
            f.solve_in_place(u);
            self.update(model, sw, u);
            if self.lifted == prev {
                return round;
            }
            prev.clone_from(&self.lifted);
        }
        30
    }
}
