//! Water-current drag and supporting boats (thesis §3.11, Appendix A).
//!
//! Per element and step, the submerged depth is the local self-weight draft plus the current
//! downward deflection (mean of the element's two nodes). Where it is ≤ 0 the bridge has lifted
//! clear and carries no current load. Otherwise, per metre of bridge:
//!
//! - form drag q_D = ½·C_D·ρ_w·u(x)²·depth on the submerged projected side,
//! - skin friction q_F = ½·C_F·ρ_w·u(x)²·b on the wetted bottom (ρ_w, not the unit weight:
//!   reference README item 7),
//! - their torque about the centroid (d/2 above the keel): the form drag acts at the centre of
//!   the submerged side, depth/2 above the keel, the friction at the keel:
//!   t = −[q_D·(d/2 − depth/2) + q_F·d/2] (negative θx: the upstream edge dips). The thesis
//!   writes the form-drag arm as d/2 − depth; the resultant of a uniform pressure acts at the
//!   centroid of the wetted side, which is what this uses.
//!
//! Loads go on the lateral block (uz, θy) and the torsion DOFs of the vertical–torsional block as
//! consistent nodal loads. Boats push upstream (−z) at their nearest node.

use crate::fem::banded::SparseRow;
use crate::fem::model::element::dof;
use crate::fem::model::mesh::BridgeModel;
use crate::fem::model::{Boat, Current, Profile};

/// Velocity at a station across the channel [m/s].
pub fn velocity_at(c: &Current, bridge_length: f64, x: f64) -> f64 {
    let offset = (bridge_length - c.channel_width_m) / 2.0;
    let xw = x - offset; // distance from the entry-side bank
    let w = c.channel_width_m;
    if !(0.0..=w).contains(&xw) {
        return 0.0;
    }
    let r_half = w / 2.0;
    let from_bank = xw.min(w - xw);
    match c.profile {
        Profile::Turbulent => c.velocity_ms * (from_bank / r_half).powf(1.0 / 7.0),
        Profile::Laminar => {
            let r = (r_half - xw).abs() / r_half;
            c.velocity_ms * (1.0 - r * r)
        }
        Profile::Uniform => c.velocity_ms,
    }
}

/// Everything the current and the boats need, per element, computed once per crossing.
#[derive(Debug, Clone)]
pub struct CurrentLoads {
    /// ½·ρ_w·u² at each element's midpoint [Pa].
    dyn_pressure: Vec<f64>,
    cd: f64,
    cf: f64,
    width: f64,
    depth: f64,
    /// Local self-weight draft per element (positive down) [m].
    sw_draft: Vec<f64>,
    /// Boats as lateral-block point loads (upstream, −z).
    boats: Vec<SparseRow>,
    /// Velocity at each node, for the report.
    pub node_velocity: Vec<f64>,
    /// Per-element lateral load intensity [N/m] and torque [N·m/m] of the last assembly
    /// (for force recovery).
    pub q_lateral: Vec<f64>,
    pub t_torsion: Vec<f64>,
}

impl CurrentLoads {
    /// `self_weight`: VT displacements under self-weight.
    pub fn new(
        model: &BridgeModel,
        current: &Current,
        boats: &[Boat],
        self_weight: &[f64],
    ) -> Self {
        let rho = model.bridge.water_density_kg_m3.unwrap_or(1000.0);
        let l = model.length();
        let dyn_pressure = model
            .elements
            .iter()
            .map(|e| {
                let u = velocity_at(current, l, e.x0 + e.length / 2.0);
                0.5 * rho * u * u
            })
            .collect();
        let sw_draft = (0..model.elements.len())
            .map(|e| {
                -0.5 * (model.node_value(self_weight, e, dof::UY)
                    + model.node_value(self_weight, e + 1, dof::UY))
            })
            .collect();
        let node_velocity = model
            .nodes_x
            .iter()
            .map(|&x| velocity_at(current, l, x))
            .collect();
        let mut rows = Vec::new();
        for b in boats {
            let node = ((b.position_m / model.element_length).round() as usize)
                .min(model.nodes_x.len() - 1);
            let mut row = SparseRow::default();
            if let Some(i) = model.node_dofs[node][dof::UZ] {
                row.push(i, -b.force_n);
            }
            rows.push(row);
        }
        Self {
            dyn_pressure,
            cd: current.drag_coefficient,
            cf: current.friction_coefficient,
            width: model.bridge.width_m,
            depth: model.bridge.depth_m,
            sw_draft,
            boats: rows,
            node_velocity,
            q_lateral: vec![0.0; model.elements.len()],
            t_torsion: vec![0.0; model.elements.len()],
        }
    }

    /// Submerged depth of element `e` given the VT displacements `u` from self-weight equilibrium.
    pub fn submerged_depth(&self, model: &BridgeModel, u: &[f64], e: usize) -> f64 {
        let down = -0.5 * (model.node_value(u, e, dof::UY) + model.node_value(u, e + 1, dof::UY));
        (self.sw_draft[e] + down).min(self.depth)
    }

    /// Assemble the current and boat loads for the deflected shape `u` (VT block, from
    /// self-weight equilibrium) into `lateral` (lateral block) and `torsion` (VT block).
    pub fn assemble(
        &mut self,
        model: &BridgeModel,
        u: &[f64],
        lateral: &mut [f64],
        torsion: &mut [f64],
    ) {
        lateral.fill(0.0);
        torsion.fill(0.0);
        for (e, el) in model.elements.iter().enumerate() {
            let h = self.submerged_depth(model, u, e);
            let (q, t) = if h > 0.0 {
                let qd = self.cd * self.dyn_pressure[e] * h;
                let qf = self.cf * self.dyn_pressure[e] * self.width;
                (
                    qd + qf,
                    -(qd * (self.depth - h) / 2.0 + qf * self.depth / 2.0),
                )
            } else {
                (0.0, 0.0)
            };
            self.q_lateral[e] = q;
            self.t_torsion[e] = t;
            let len = el.length;
            // Lateral: (uz1, θy1, uz2, θy2) with θy = −dw/dx.
            let fl = [
                (dof::UZ, q * len / 2.0),
                (dof::RY, -q * len * len / 12.0),
                (dof::N2 + dof::UZ, q * len / 2.0),
                (dof::N2 + dof::RY, q * len * len / 12.0),
            ];
            for (k, v) in fl {
                if let Some(i) = el.map[k] {
                    lateral[i] += v;
                }
            }
            for k in [dof::RX, dof::N2 + dof::RX] {
                if let Some(i) = el.map[k] {
                    torsion[i] += t * len / 2.0;
                }
            }
        }
        for b in &self.boats {
            b.axpy(1.0, lateral);
        }
    }

    /// The lateral block load of one boat pushing with 1 N (for the boat-force optimiser).
    pub fn unit_boat(&self, k: usize, n: usize) -> Vec<f64> {
        let mut f = vec![0.0; n];
        let row = &self.boats[k];
        for j in 0..row.len {
            f[row.idx[j]] = -1.0; // upstream
        }
        f
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::banded::BandedCholesky;
    use crate::fem::record::loads;
    use crate::input::request::ScenarioRequest;

    /// During a crossing the current load grows over the pontoons the vehicle pushes down and
    /// vanishes where the bridge lifts clear: the load vector at two vehicle positions.
    #[test]
    fn current_load_follows_the_deflected_shape() {
        let req: ScenarioRequest = serde_json::from_value(serde_json::json!({
            "bridge": "ribbon-84-hinged-steel", "vehicles": [{"model": "force", "mass_t": 1}], "speed_kmh": 10,
            "current": {"velocity_ms": 1.5}
        }))
        .unwrap();
        let s = req.validate().unwrap();
        let p = crate::fem::prepare(&s.bridge, &s.analysis).unwrap();
        let m = &p.model;
        let mut cl = CurrentLoads::new(m, s.current.as_ref().unwrap(), &[], &p.self_weight);
        let kf = BandedCholesky::factor(&m.vt.k).unwrap();
        // A 60 t load at x: its static deflection (a heavy vehicle lifts the far bays of the
        // hinged bridge clear of the water).
        let deflect = |x: f64| {
            let l = loads::element_load(m, x, 0.0, 60_000.0 * 9.81).unwrap();
            let row = loads::block_row(m, l.element, &l.shape);
            let mut u = vec![0.0; m.vt.n()];
            row.axpy(-l.force_down_n, &mut u);
            kf.solve_in_place(&mut u);
            u
        };
        let (mut lat, mut tor) = (vec![0.0; m.lateral.n()], vec![0.0; m.vt.n()]);
        let at = |lat: &[f64], x: f64| {
            lat[m.node_dofs[(x / m.element_length).round() as usize][dof::UZ].unwrap()]
        };
        cl.assemble(m, &vec![0.0; m.vt.n()], &mut lat, &mut tor);
        let (rest_10, rest_60) = (at(&lat, 10.5), at(&lat, 60.0));
        cl.assemble(m, &deflect(10.5), &mut lat, &mut tor);
        let (loaded_10, loaded_60) = (at(&lat, 10.5), at(&lat, 60.0));
        assert!(
            loaded_10 > 1.5 * rest_10,
            "load under the vehicle rises: {rest_10} → {loaded_10}"
        );
        cl.assemble(m, &deflect(60.0), &mut lat, &mut tor);
        let moved_60 = at(&lat, 60.0);
        assert!(
            moved_60 > loaded_60 && moved_60 > rest_60,
            "{rest_60} {loaded_60} {moved_60}"
        );
        // Lift the bridge clear by hand: 0.2 m up everywhere (more than any draft) → no load.
        let up: Vec<f64> =
            m.vt.dofs
                .iter()
                .map(|d| if d.local == dof::UY { 0.2 } else { 0.0 })
                .collect();
        cl.assemble(m, &up, &mut lat, &mut tor);
        assert!(lat.iter().all(|v| *v == 0.0) && tor.iter().all(|v| *v == 0.0));
    }

    #[test]
    fn profiles_vanish_at_the_banks_and_peak_mid_channel() {
        let c = Current {
            velocity_ms: 2.0,
            profile: Profile::Turbulent,
            channel_width_m: 80.0,
            drag_coefficient: 1.0,
            friction_coefficient: 0.003,
            friction_from_reynolds: false,
        };
        assert_eq!(velocity_at(&c, 84.0, 2.0), 0.0);
        assert!((velocity_at(&c, 84.0, 42.0) - 2.0).abs() < 1e-12);
        // 1/7 power: a quarter of the way across, (1/2)^(1/7) of the maximum.
        assert!((velocity_at(&c, 84.0, 22.0) - 2.0 * 0.5f64.powf(1.0 / 7.0)).abs() < 1e-12);
        let lam = Current {
            profile: Profile::Laminar,
            ..c
        };
        assert!((velocity_at(&lam, 84.0, 22.0) - 2.0 * 0.75).abs() < 1e-12);
    }
}
