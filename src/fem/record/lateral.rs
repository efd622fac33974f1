//! The lateral recorder: the current's and the boats' response, its internal forces and
//! envelopes.

use crate::fem::model::element::dof;
use crate::fem::model::mesh::BridgeModel;

/// Lateral internal forces and envelopes (the current's and the boats' response).
#[derive(Debug, Clone)]
pub struct LateralRecorder {
    pub defl_min: Vec<f64>,
    pub defl_max: Vec<f64>,
    pub m_min: Vec<f64>,
    pub m_max: Vec<f64>,
    pub v_min: Vec<f64>,
    pub v_max: Vec<f64>,
    moment: Vec<f64>,
}

impl LateralRecorder {
    pub fn new(model: &BridgeModel) -> Self {
        let n = model.nodes_x.len();
        let (lo, hi) = (vec![f64::INFINITY; n], vec![f64::NEG_INFINITY; n]);
        Self {
            defl_min: lo.clone(),
            defl_max: hi.clone(),
            m_min: lo.clone(),
            m_max: hi.clone(),
            v_min: lo,
            v_max: hi,
            moment: vec![0.0; n],
        }
    }

    /// Lateral bending moment at each node (mean of the adjacent element ends), M = EIy·w''
    /// with w the downstream displacement, from k·d minus the consistent load of the element's
    /// uniform current load `q` [N/m]. Shears of both sides go to the envelope.
    pub fn forces(
        &mut self,
        model: &BridgeModel,
        u: &[f64],
        q: &[f64],
        mut shear: impl FnMut(usize, f64),
    ) -> &[f64] {
        let nn = model.nodes_x.len();
        self.moment.fill(0.0);
        for (e, el) in model.elements.iter().enumerate() {
            let mut d = [0.0; 4];
            for (a, &i) in el.lat_idx.iter().enumerate() {
                if i != usize::MAX {
                    d[a] = u[i];
                }
            }
            let mut f = [0.0; 4];
            for (a, row) in el.k_lat.iter().enumerate() {
                f[a] = row.iter().zip(&d).map(|(k, x)| k * x).sum();
            }
            let (qe, l) = (q[e], el.length);
            let feq = [
                qe * l / 2.0,
                -qe * l * l / 12.0,
                qe * l / 2.0,
                qe * l * l / 12.0,
            ];
            for a in 0..4 {
                f[a] -= feq[a];
            }
            // With θ' = −θy the pattern is the standard one: M(0) = −m'1 = f_θy1, M(L) = −f_θy2;
            // V = dM/dx: V(0) = f_z1, V(L) = −f_z2.
            let (m1, m2) = (f[1], -f[3]);
            self.moment[e] += if e == 0 { m1 } else { 0.5 * m1 };
            self.moment[e + 1] += if e + 1 == nn - 1 { m2 } else { 0.5 * m2 };
            shear(e, f[0]);
            shear(e + 1, -f[2]);
        }
        &self.moment
    }

    pub fn record(&mut self, model: &BridgeModel, u: &[f64], q: &[f64]) {
        let (mut vmin, mut vmax) = (
            std::mem::take(&mut self.v_min),
            std::mem::take(&mut self.v_max),
        );
        self.forces(model, u, q, |i, v| {
            if v < vmin[i] {
                vmin[i] = v;
            }
            if v > vmax[i] {
                vmax[i] = v;
            }
        });
        let m = &self.moment;
        self.v_min = vmin;
        self.v_max = vmax;
        for (i, nd) in model.node_dofs.iter().enumerate() {
            let w = nd[dof::UZ].map_or(0.0, |k| u[k]);
            if w < self.defl_min[i] {
                self.defl_min[i] = w;
            }
            if w > self.defl_max[i] {
                self.defl_max[i] = w;
            }
            if m[i] < self.m_min[i] {
                self.m_min[i] = m[i];
            }
            if m[i] > self.m_max[i] {
                self.m_max[i] = m[i];
            }
        }
    }

    fn abs_max(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .chain(b)
            .filter(|v| v.is_finite())
            .fold(0.0, |m, v| m.max(v.abs()))
    }
    pub fn max_deflection(&self) -> f64 {
        Self::abs_max(&self.defl_min, &self.defl_max)
    }
    pub fn max_moment(&self) -> f64 {
        Self::abs_max(&self.m_min, &self.m_max)
    }
    pub fn max_shear(&self) -> f64 {
        Self::abs_max(&self.v_min, &self.v_max)
    }
}
