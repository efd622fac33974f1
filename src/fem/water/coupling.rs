//! The current's coupling to a crossing: drag and torque on the deflected bridge, the lateral
//! response, and the boats that hold the bridge against the current.

use crate::fem::model::{Boat, Current};
use crate::fem::prepared::PreparedBridge;
use crate::fem::record::lateral::LateralRecorder;
use crate::fem::water::current::CurrentLoads;

/// The current's loads and the lateral response, beside the vertical crossing.
#[derive(Clone)]
pub(in crate::fem) struct Water {
    /// Loads on the dynamic state.
    pub dynamic: CurrentLoads,
    /// Loads on a static state (placements, the quasi-static twin).
    pub statics: CurrentLoads,
    pub f_lat: Vec<f64>,
    pub f_tor: Vec<f64>,
    pub u_lat: Vec<f64>,
    pub rec: LateralRecorder,
    /// The current as modelled (SI; `report` shapes its echo).
    pub current: Current,
    /// The boats as applied, with the node position each force acts at [m].
    pub boats: Vec<(Boat, f64)>,
    /// Whether the boats' forces came from the optimiser.
    pub optimised: bool,
}

impl Water {
    pub fn new(p: &PreparedBridge, current: &Current, boats: &[Boat], optimised: bool) -> Self {
        let model = &p.model;
        let loads = CurrentLoads::new(model, current, boats, &p.self_weight);
        let boats = boats
            .iter()
            .map(|b| {
                let node = ((b.position_m / model.element_length).round() as usize)
                    .min(model.nodes_x.len() - 1);
                (*b, model.nodes_x[node])
            })
            .collect();
        Self {
            statics: loads.clone(),
            dynamic: loads,
            f_lat: vec![0.0; model.lateral.n()],
            f_tor: vec![0.0; model.vt.n()],
            u_lat: vec![0.0; model.lateral.n()],
            rec: LateralRecorder::new(model),
            current: *current,
            boats,
            optimised,
        }
    }

    /// Add the static response to the current on the deflected shape `u` (VT, vehicle only) to
    /// `u` (the current's roll), and put the lateral static response in `self.u_lat`.
    pub fn static_response(&mut self, p: &PreparedBridge, u: &mut [f64]) {
        self.statics
            .assemble(&p.model, u, &mut self.f_lat, &mut self.f_tor);
        p.k_factor.solve_in_place(&mut self.f_tor);
        for (a, b) in u.iter_mut().zip(&self.f_tor) {
            *a += b;
        }
        self.u_lat.copy_from_slice(&self.f_lat);
        p.lat_factor.solve_in_place(&mut self.u_lat);
    }
}

/// Boat forces that minimise the peak lateral bending moment under the current (static, on the
/// self-weight draft), by Lawson's iteratively reweighted least squares for the minimax
/// (Chebyshev) problem min_F max_i |M0_i + Σ_k F_k G_ki|; the lateral response is linear in the
/// boat forces. Boats only push upstream: forces are kept ≥ 0.
pub fn optimise_boat_forces(p: &PreparedBridge, current: &Current, boats: &[Boat]) -> Vec<f64> {
    let model = &p.model;
    let nl = model.lateral.n();
    let mut loads = CurrentLoads::new(model, current, &[], &p.self_weight);
    let (mut f_lat, mut f_tor) = (vec![0.0; nl], vec![0.0; model.vt.n()]);
    loads.assemble(model, &vec![0.0; model.vt.n()], &mut f_lat, &mut f_tor);
    let mut rec = LateralRecorder::new(model);
    let moments = |rec: &mut LateralRecorder, f: &[f64], q: &[f64]| {
        let mut u = f.to_vec();
        p.lat_factor.solve_in_place(&mut u);
        rec.forces(model, &u, q, |_, _| {}).to_vec()
    };
    let m0 = moments(&mut rec, &f_lat, &loads.q_lateral);
    let unit = CurrentLoads::new(
        model,
        current,
        &boats
            .iter()
            .map(|b| Boat { force_n: 1.0, ..*b })
            .collect::<Vec<_>>(),
        &p.self_weight,
    );
    let zero_q = vec![0.0; model.elements.len()];
    let g: Vec<Vec<f64>> = (0..boats.len())
        .map(|k| moments(&mut rec, &unit.unit_boat(k, nl), &zero_q))
        .collect();
    let (n, m) = (m0.len(), boats.len());
    let mut w = vec![1.0 / n as f64; n];
    let mut f = vec![0.0; m];
    for _ in 0..400 {
        // Weighted normal equations (GᵀWG) F = −GᵀW M0.
        let mut a = vec![0.0; m * m];
        let mut b = vec![0.0; m];
        for i in 0..n {
            for j in 0..m {
                b[j] -= w[i] * g[j][i] * m0[i];
                for k in 0..m {
                    a[j * m + k] += w[i] * g[j][i] * g[k][i];
                }
            }
        }
        for j in 0..m {
            a[j * m + j] += 1e-12 * a[j * m + j].abs().max(1e-30);
        }
        crate::fem::integrator::coupling::solve_dense_in_place(&mut a, &mut b, m);
        f = b.iter().map(|x| x.max(0.0)).collect();
        let r: Vec<f64> = (0..n)
            .map(|i| (m0[i] + (0..m).map(|k| f[k] * g[k][i]).sum::<f64>()).abs())
            .collect();
        let s: f64 = (0..n).map(|i| w[i] * r[i]).sum();
        if s <= 0.0 {
            break;
        }
        for i in 0..n {
            w[i] *= r[i] / s;
        }
    }
    f
}
