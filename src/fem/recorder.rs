//! Envelopes, maxima and internal forces of the vertical–torsional block, step by step.
//!
//! Internal forces follow the thesis (element stiffness × element displacements) with the
//! element's own point loads subtracted as fixed-end forces, f = k·d − f_eq, so that a moment
//! under an axle inside an element is exact rather than off by P·L/8. The moment at a node is
//! the mean of the two adjacent element ends; shear and torsion envelopes take both sides, so
//! the jump under a load is kept.

use super::element::{Vec12, dof};
use super::mesh::{Block, BridgeModel, VT_LOCAL};
use super::result::Envelope;

/// A downward point force acting on one element this step.
#[derive(Debug, Clone, Copy)]
pub struct ElementLoad {
    pub element: usize,
    /// Condensed local shape row at the load point (includes eccentricity).
    pub shape: Vec12,
    pub force_down_n: f64,
}

/// A maximum and where/when it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub value: f64,
    pub node: usize,
    pub time_s: f64,
}

impl Default for Peak {
    fn default() -> Self {
        Self {
            value: f64::NEG_INFINITY,
            node: 0,
            time_s: 0.0,
        }
    }
}

/// `if v > m { m = v }` without a branch (NaN in `v` is ignored, as the comparison would).
/// So a NaN never reaches an envelope: the crossing (fem/analysis.rs, `finite` and the
/// dynamic state checks) refuses every non-finite displacement before a verdict is given.
#[inline(always)]
fn max(m: f64, v: f64) -> f64 {
    if v > m { v } else { m }
}
#[inline(always)]
fn min(m: f64, v: f64) -> f64 {
    if v < m { v } else { m }
}

fn argmax(values: impl Iterator<Item = f64>, times: &[f64]) -> Peak {
    let mut p = Peak::default();
    for (i, v) in values.enumerate() {
        if v > p.value {
            p = Peak {
                value: v,
                node: i,
                time_s: times[i],
            };
        }
    }
    p
}

/// Per-step internal forces at nodes (scratch, reused).
#[derive(Debug, Clone)]
pub struct NodeForces {
    pub moment: Vec<f64>,
    pub shear_left: Vec<f64>,
    pub shear_right: Vec<f64>,
    pub torsion_left: Vec<f64>,
    pub torsion_right: Vec<f64>,
}

impl NodeForces {
    pub fn new(n_nodes: usize) -> Self {
        Self {
            moment: vec![0.0; n_nodes],
            shear_left: vec![0.0; n_nodes],
            shear_right: vec![0.0; n_nodes],
            torsion_left: vec![0.0; n_nodes],
            torsion_right: vec![0.0; n_nodes],
        }
    }

    /// Internal forces from the VT displacement vector `u` and the element loads.
    pub fn compute(&mut self, model: &BridgeModel, u: &[f64], loads: &[ElementLoad]) {
        self.compute_with_torque(model, u, loads, None)
    }

    /// As [`compute`](Self::compute), with a distributed torque per element [N·m/m] (the
    /// current's) subtracted as its consistent nodal load.
    pub fn compute_with_torque(
        &mut self,
        model: &BridgeModel,
        u: &[f64],
        loads: &[ElementLoad],
        torque: Option<&[f64]>,
    ) {
        let nn = model.nodes_x.len();
        self.moment.fill(0.0);
        for (e, el) in model.elements.iter().enumerate() {
            let d = el.gather_vt(u);
            // k·d: heave–pitch (VT_LOCAL 0, 1, 3, 4) and roll (2, 5) never couple in an
            // element, so 20 of the 36 products suffice.
            const V: [usize; 4] = [0, 1, 3, 4];
            let mut f6 = [0.0; 6];
            for a in V {
                let row = &el.k_vt[a];
                f6[a] = row[0] * d[0] + row[1] * d[1] + row[3] * d[3] + row[4] * d[4];
            }
            for a in [2, 5] {
                f6[a] = el.k_vt[a][2] * d[2] + el.k_vt[a][5] * d[5];
            }
            for l in loads {
                if l.element == e {
                    // f_eq = −F·N (a downward force); f = k d − f_eq.
                    for (a, &la) in VT_LOCAL.iter().enumerate() {
                        f6[a] += l.force_down_n * l.shape[la];
                    }
                }
            }
            if let Some(t) = torque {
                // f_eq = t·L/2 on both roll DOFs (VT_LOCAL[2] and [5]).
                f6[2] -= t[e] * el.length / 2.0;
                f6[5] -= t[e] * el.length / 2.0;
            }
            let mut f = [0.0; 12];
            for (a, &la) in VT_LOCAL.iter().enumerate() {
                f[la] = f6[a];
            }
            // Sagging-positive moment M = EI v'': M(0) = −f_θz1, M(L) = f_θz2.
            let (m1, m2) = (-f[dof::RZ], f[dof::N2 + dof::RZ]);
            // Shear V = dM/dx: V(0) = f_y1, V(L) = −f_y2. Torque T(0) = −f_θx1, T(L) = f_θx2.
            let (v1, v2) = (f[dof::UY], -f[dof::N2 + dof::UY]);
            let (t1, t2) = (-f[dof::RX], f[dof::N2 + dof::RX]);
            let (i, j) = (e, e + 1);
            self.moment[i] += if i == 0 { m1 } else { 0.5 * m1 };
            self.moment[j] += if j == nn - 1 { m2 } else { 0.5 * m2 };
            self.shear_right[i] = v1;
            self.torsion_right[i] = t1;
            self.shear_left[j] = v2;
            self.torsion_left[j] = t2;
        }
        self.shear_left[0] = self.shear_right[0];
        self.torsion_left[0] = self.torsion_right[0];
        self.shear_right[nn - 1] = self.shear_left[nn - 1];
        self.torsion_right[nn - 1] = self.torsion_left[nn - 1];
    }
}

/// Collects envelopes over a crossing; peaks (with where and when) are derived from them.
#[derive(Debug, Clone)]
pub struct Recorder {
    pub half_width: f64,
    pub defl_min: Vec<f64>,
    pub defl_min_time: Vec<f64>,
    pub defl_max: Vec<f64>,
    /// Worst downward edge deflection −w + |θx|·b/2 per node, and when.
    pub edge_max: Vec<f64>,
    pub edge_time: Vec<f64>,
    /// Highest edge w + |θx|·b/2 per node (lift-off check).
    pub up_max: Vec<f64>,
    pub m_min: Vec<f64>,
    pub m_max: Vec<f64>,
    pub m_abs_time: Vec<f64>,
    pub v_min: Vec<f64>,
    pub v_max: Vec<f64>,
    pub t_min: Vec<f64>,
    pub t_max: Vec<f64>,
    /// Block indices of each node's heave and roll DOFs (`usize::MAX`: constrained).
    node_idx: Vec<[usize; 2]>,
    /// The same into the recovery's padded copy of `u` (constrained: its trailing zero), so
    /// the per-step envelope update reads without a branch.
    node_pad: Vec<[usize; 2]>,
    pub forces: NodeForces,
    /// Force-recovery rows, precomputed from the elements (see [`Recovery`]).
    recovery: Recovery,
}

/// One element's force recovery, precomputed: its six VT indices into the padded displacement
/// vector (constrained or released DOFs read the trailing zero) and the rows of k_vt that give
/// the node values it contributes, already carrying the sign and the ½ of the nodal mean.
#[derive(Debug, Clone)]
struct ElementRecovery {
    idx: [usize; 6],
    /// Heave–pitch rows (over VT_LOCAL 0, 1, 3, 4): moment at node 1, moment at node 2,
    /// shear right of node 1, shear left of node 2.
    hp: [[f64; 4]; 4],
    /// Roll rows (over VT_LOCAL 2, 5): torque right of node 1, torque left of node 2.
    roll: [[f64; 2]; 2],
    /// The same signs and weights for the element's own loads (f6 entries 1, 4, 0, 3, 2, 5).
    w: [f64; 6],
    length: f64,
}

/// Everything the per-step recovery needs, laid out for one pass over the elements.
#[derive(Debug, Clone)]
struct Recovery {
    elements: Vec<ElementRecovery>,
    /// `u` copied with trailing zeros (scratch), padded to a power-of-two length so that a
    /// gather index masked with `len − 1` (a no-op: every index is at most `u.len()`) needs
    /// no bounds check.
    padded: Vec<f64>,
    /// The length of `u`.
    n: usize,
}

impl Recovery {
    fn new(model: &BridgeModel) -> Self {
        let n = model.vt.n();
        let nn = model.nodes_x.len();
        let elements = model
            .elements
            .iter()
            .enumerate()
            .map(|(e, el)| {
                let idx = el.vt_idx.map(|i| if i == usize::MAX { n } else { i });
                // Node weights of the moment mean (a shore node has one element).
                let w1 = if e == 0 { 1.0 } else { 0.5 };
                let w2 = if e + 1 == nn - 1 { 1.0 } else { 0.5 };
                // Sagging-positive moment M = EI v'': M(0) = −f_θz1 (f6[1]), M(L) = f_θz2 (f6[4]);
                // V(0) = f_y1 (f6[0]), V(L) = −f_y2 (f6[3]); T(0) = −f_θx1 (f6[2]),
                // T(L) = f_θx2 (f6[5]). Scaling by ±1 and ½ is exact in binary floating point.
                let w = [-w1, w2, 1.0, -1.0, -1.0, 1.0];
                let hp_row = |a: usize, s: f64| {
                    let r = &el.k_vt[a];
                    [s * r[0], s * r[1], s * r[3], s * r[4]]
                };
                let roll_row = |a: usize, s: f64| [s * el.k_vt[a][2], s * el.k_vt[a][5]];
                ElementRecovery {
                    idx,
                    hp: [
                        hp_row(1, w[0]),
                        hp_row(4, w[1]),
                        hp_row(0, w[2]),
                        hp_row(3, w[3]),
                    ],
                    roll: [roll_row(2, w[4]), roll_row(5, w[5])],
                    w,
                    length: el.length,
                }
            })
            .collect();
        Self {
            elements,
            padded: vec![0.0; (n + 1).next_power_of_two()],
            n,
        }
    }

    /// Node forces from `u` (the same quantities as [`NodeForces::compute_with_torque`], in
    /// one pass over the elements and without zeroing anything: every entry is written).
    fn compute(
        &mut self,
        f: &mut NodeForces,
        u: &[f64],
        loads: &[ElementLoad],
        torque: Option<&[f64]>,
    ) {
        self.padded[..self.n].copy_from_slice(u);
        let x = &self.padded[..];
        let mask = x.len() - 1;
        let ne = self.elements.len();
        let nn = ne + 1;
        let (moment, shear_left, shear_right, torsion_left, torsion_right) = (
            &mut f.moment[..nn],
            &mut f.shear_left[..nn],
            &mut f.shear_right[..nn],
            &mut f.torsion_left[..nn],
            &mut f.torsion_right[..nn],
        );
        let mut carry = 0.0;
        for (e, r) in self.elements.iter().enumerate() {
            let i = &r.idx;
            let g = |k: usize| x[i[k] & mask];
            let d = [g(0), g(1), g(2), g(3), g(4), g(5)];
            let hp = |row: &[f64; 4]| row[0] * d[0] + row[1] * d[1] + row[2] * d[3] + row[3] * d[4];
            let m1 = hp(&r.hp[0]);
            let m2 = hp(&r.hp[1]);
            moment[e] = carry + m1;
            carry = m2;
            shear_right[e] = hp(&r.hp[2]);
            shear_left[e + 1] = hp(&r.hp[3]);
            let (mut t1, mut t2) = (
                r.roll[0][0] * d[2] + r.roll[0][1] * d[5],
                r.roll[1][0] * d[2] + r.roll[1][1] * d[5],
            );
            if let Some(t) = torque {
                // f_eq = t·L/2 on both roll DOFs: f = k d − f_eq.
                let q = t[e] * r.length / 2.0;
                t1 -= r.w[4] * q;
                t2 -= r.w[5] * q;
            }
            torsion_right[e] = t1;
            torsion_left[e + 1] = t2;
        }
        f.moment[nn - 1] = carry;
        for l in loads {
            // f_eq = −F·N (a downward force); f = k d − f_eq.
            let (e, r) = (l.element, &self.elements[l.element]);
            let g = |a: usize| l.force_down_n * l.shape[VT_LOCAL[a]];
            f.moment[e] += r.w[0] * g(1);
            f.moment[e + 1] += r.w[1] * g(4);
            f.shear_right[e] += r.w[2] * g(0);
            f.shear_left[e + 1] += r.w[3] * g(3);
            f.torsion_right[e] += r.w[4] * g(2);
            f.torsion_left[e + 1] += r.w[5] * g(5);
        }
        f.shear_left[0] = f.shear_right[0];
        f.torsion_left[0] = f.torsion_right[0];
        f.shear_right[nn - 1] = f.shear_left[nn - 1];
        f.torsion_right[nn - 1] = f.torsion_left[nn - 1];
    }
}

impl Recorder {
    pub fn new(model: &BridgeModel) -> Self {
        let n = model.nodes_x.len();
        let lo = vec![f64::INFINITY; n];
        let hi = vec![f64::NEG_INFINITY; n];
        let node_idx: Vec<[usize; 2]> = model
            .node_dofs
            .iter()
            .map(|d| {
                [
                    d[dof::UY].unwrap_or(usize::MAX),
                    d[dof::RX].unwrap_or(usize::MAX),
                ]
            })
            .collect();
        Self {
            half_width: model.bridge.width_m / 2.0,
            defl_min: lo.clone(),
            defl_min_time: vec![0.0; n],
            defl_max: hi.clone(),
            edge_max: hi.clone(),
            edge_time: vec![0.0; n],
            up_max: hi.clone(),
            m_min: lo.clone(),
            m_max: hi.clone(),
            m_abs_time: vec![0.0; n],
            v_min: lo.clone(),
            v_max: hi.clone(),
            t_min: lo,
            t_max: hi,
            node_pad: node_idx
                .iter()
                .map(|d: &[usize; 2]| d.map(|i| if i == usize::MAX { model.vt.n() } else { i }))
                .collect(),
            node_idx,
            forces: NodeForces::new(n),
            recovery: Recovery::new(model),
        }
    }

    /// Record one state: `u` the VT displacements from self-weight equilibrium and the point
    /// loads acting on the deck at time `t`.
    pub fn record(&mut self, model: &BridgeModel, u: &[f64], loads: &[ElementLoad], t: f64) {
        self.record_with_torque(model, u, loads, None, t)
    }

    /// As [`record`](Self::record) with the current's distributed torque per element.
    pub fn record_with_torque(
        &mut self,
        _model: &BridgeModel,
        u: &[f64],
        loads: &[ElementLoad],
        torque: Option<&[f64]>,
        t: f64,
    ) {
        self.recovery.compute(&mut self.forces, u, loads, torque);
        self.update_envelopes(t);
    }

    /// Fold this step's node values (in `self.forces`) and displacements into the envelopes.
    /// `u` is read from the recovery's padded copy, filled by the recovery just before.
    fn update_envelopes(&mut self, t: f64) {
        let nn = self.node_idx.len();
        let hw = self.half_width;
        let f = &self.forces;
        // Every array sliced to the node count once, so the loop indexes without checks.
        let (moment, vl, vr, ql, qr) = (
            &f.moment[..nn],
            &f.shear_left[..nn],
            &f.shear_right[..nn],
            &f.torsion_left[..nn],
            &f.torsion_right[..nn],
        );
        let node_idx = &self.node_pad[..nn];
        let x = &self.recovery.padded[..];
        let mask = x.len() - 1;
        let defl_min = &mut self.defl_min[..nn];
        let defl_min_time = &mut self.defl_min_time[..nn];
        let defl_max = &mut self.defl_max[..nn];
        let edge_max = &mut self.edge_max[..nn];
        let edge_time = &mut self.edge_time[..nn];
        let up_max = &mut self.up_max[..nn];
        let m_min = &mut self.m_min[..nn];
        let m_max = &mut self.m_max[..nn];
        let m_abs_time = &mut self.m_abs_time[..nn];
        let v_min = &mut self.v_min[..nn];
        let v_max = &mut self.v_max[..nn];
        let t_min = &mut self.t_min[..nn];
        let t_max = &mut self.t_max[..nn];
        for i in 0..nn {
            let idx = node_idx[i];
            let w = x[idx[0] & mask];
            let roll = x[idx[1] & mask].abs() * hw;
            if w < defl_min[i] {
                defl_min[i] = w;
                defl_min_time[i] = t;
            }
            defl_max[i] = max(defl_max[i], w);
            let edge = roll - w;
            if edge > edge_max[i] {
                edge_max[i] = edge;
                edge_time[i] = t;
            }
            up_max[i] = max(up_max[i], w + roll);
            let m = moment[i];
            if m < m_min[i] {
                m_min[i] = m;
                if -m >= m_max[i] {
                    m_abs_time[i] = t;
                }
            }
            if m > m_max[i] {
                m_max[i] = m;
                if m >= -m_min[i] {
                    m_abs_time[i] = t;
                }
            }
            v_min[i] = min(min(v_min[i], vl[i]), vr[i]);
            v_max[i] = max(max(v_max[i], vl[i]), vr[i]);
            t_min[i] = min(min(t_min[i], ql[i]), qr[i]);
            t_max[i] = max(max(t_max[i], ql[i]), qr[i]);
        }
    }

    /// The reference recording: [`NodeForces::compute_with_torque`] element by element, then
    /// the envelopes. [`record_with_torque`](Self::record_with_torque) must agree with it.
    #[cfg(test)]
    fn record_reference(
        &mut self,
        model: &BridgeModel,
        u: &[f64],
        loads: &[ElementLoad],
        torque: Option<&[f64]>,
        t: f64,
    ) {
        self.forces.compute_with_torque(model, u, loads, torque);
        self.update_envelopes_reference(u, t);
    }

    #[cfg(test)]
    fn update_envelopes_reference(&mut self, u: &[f64], t: f64) {
        let f = &self.forces;
        let hw = self.half_width;
        let at = |i: usize| if i == usize::MAX { 0.0 } else { u[i] };
        for (i, idx) in self.node_idx.iter().enumerate() {
            let w = at(idx[0]);
            let roll = at(idx[1]).abs() * hw;
            if w < self.defl_min[i] {
                self.defl_min[i] = w;
                self.defl_min_time[i] = t;
            }
            if w > self.defl_max[i] {
                self.defl_max[i] = w;
            }
            let edge = roll - w;
            if edge > self.edge_max[i] {
                self.edge_max[i] = edge;
                self.edge_time[i] = t;
            }
            if w + roll > self.up_max[i] {
                self.up_max[i] = w + roll;
            }
            let m = f.moment[i];
            if m < self.m_min[i] {
                self.m_min[i] = m;
                if -m >= self.m_max[i] {
                    self.m_abs_time[i] = t;
                }
            }
            if m > self.m_max[i] {
                self.m_max[i] = m;
                if m >= -self.m_min[i] {
                    self.m_abs_time[i] = t;
                }
            }
            for v in [f.shear_left[i], f.shear_right[i]] {
                if v < self.v_min[i] {
                    self.v_min[i] = v;
                }
                if v > self.v_max[i] {
                    self.v_max[i] = v;
                }
            }
            for q in [f.torsion_left[i], f.torsion_right[i]] {
                if q < self.t_min[i] {
                    self.t_min[i] = q;
                }
                if q > self.t_max[i] {
                    self.t_max[i] = q;
                }
            }
        }
    }

    /// Largest downward deflection (magnitude), where and when.
    pub fn deflection(&self) -> Peak {
        argmax(self.defl_min.iter().map(|w| -w), &self.defl_min_time)
    }
    /// Largest downward edge deflection.
    pub fn edge(&self) -> Peak {
        argmax(self.edge_max.iter().copied(), &self.edge_time)
    }
    /// Largest |moment| [N·m].
    pub fn moment(&self) -> Peak {
        argmax(
            self.m_min
                .iter()
                .zip(&self.m_max)
                .map(|(a, b)| a.abs().max(b.abs())),
            &self.m_abs_time,
        )
    }
    /// Largest |shear| [N] (time not tracked).
    pub fn shear(&self) -> f64 {
        self.v_min
            .iter()
            .chain(&self.v_max)
            .fold(0.0, |m, v| m.max(v.abs()))
    }
    /// Largest |torque| [N·m] (time not tracked).
    pub fn torsion(&self) -> f64 {
        self.t_min
            .iter()
            .chain(&self.t_max)
            .fold(0.0, |m, v| m.max(v.abs()))
    }
    /// Highest point of the hull relative to its unloaded waterline given the self-weight
    /// displacements `sw` (> 0: out of the water), and where.
    pub fn lift(&self, model: &BridgeModel, sw: &[f64]) -> Peak {
        let v: Vec<f64> = (0..self.up_max.len())
            .map(|i| model.node_value(sw, i, dof::UY) + self.up_max[i])
            .collect();
        argmax(v.into_iter(), &vec![0.0; self.up_max.len()])
    }

    pub fn envelope(&self, model: &BridgeModel) -> Envelope {
        let k = |v: &Vec<f64>| v.iter().map(|x| x / 1000.0).collect::<Vec<f64>>();
        Envelope {
            x_m: model.nodes_x.clone(),
            deflection_min_m: self.defl_min.clone(),
            deflection_max_m: self.defl_max.clone(),
            edge_deflection_max_m: self.edge_max.clone(),
            moment_min_knm: k(&self.m_min),
            moment_max_knm: k(&self.m_max),
            shear_min_kn: k(&self.v_min),
            shear_max_kn: k(&self.v_max),
            torsion_min_knm: k(&self.t_min),
            torsion_max_knm: k(&self.t_max),
        }
    }
}

/// Loads on elements and contact rows for a set of deck positions with their downward forces.
pub fn element_load(
    model: &BridgeModel,
    x: f64,
    e_off: f64,
    force_down_n: f64,
) -> Option<ElementLoad> {
    let (e, xi) = model.locate(x)?;
    let shape = model.elements[e].shape(xi, e_off);
    Some(ElementLoad {
        element: e,
        shape,
        force_down_n,
    })
}

/// Map a condensed local shape row of element `e` onto VT block DOFs.
pub fn block_row(model: &BridgeModel, e: usize, shape: &Vec12) -> super::newmark::SparseRow {
    let mut row = super::newmark::SparseRow::default();
    let el = &model.elements[e];
    for (k, slot) in el.map.iter().enumerate() {
        if let Some(i) = slot
            && super::mesh::block_of(k) == Block::VerticalTorsional
        {
            row.push(*i, shape[k]);
        }
    }
    row
}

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

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-pass recovery (precomputed rows, padded gather, loads and torque added
    /// afterwards) against the element-by-element reference recovery [`NodeForces`], on the
    /// hinged 84 m bridge (released rotations read the padded zero) under a travelling axle
    /// pair, a modal oscillation and a varying current torque: every envelope agrees to 1e-9
    /// of its largest magnitude and every recorded time is the same.
    #[test]
    fn one_pass_recovery_matches_reference_envelopes() {
        let req = r#"{"bridge": "ribbon-84-hinged-steel",
            "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
            "speed_kmh": 15, "eccentricity_m": 0.4, "analysis": {"element_length_m": 1.0}}"#;
        let s = crate::scenario::parse_request(req)
            .unwrap()
            .validate()
            .unwrap();
        let p = crate::fem::prepare(&s.bridge, &s.analysis).unwrap();
        let model = &p.model;
        assert!(
            model
                .elements
                .iter()
                .any(|e| e.vt_idx.contains(&usize::MAX)),
            "the case must have released or constrained DOFs"
        );
        let (mut fast, mut exact) = (Recorder::new(model), Recorder::new(model));
        let n = model.vt.n();
        let mode = &p.vt_modes[0].0.shape;
        let ne = model.elements.len();
        let steps = 400;
        for k in 0..=steps {
            let t = k as f64 * 0.01;
            let x = model.length() * k as f64 / steps as f64;
            let mut loads = Vec::new();
            let mut u = vec![0.0; n];
            for (dx, f) in [(0.0, 2.4e5), (-6.0, 2.5e5)] {
                if let Some(l) = element_load(model, x + dx, 0.4, f) {
                    block_row(model, l.element, &l.shape).axpy(-f, &mut u);
                    loads.push(l);
                }
            }
            p.k_factor.solve_in_place(&mut u);
            let a = 0.02 * (7.3 * t).sin();
            for (ui, m) in u.iter_mut().zip(mode) {
                *ui += a * m;
            }
            let torque: Vec<f64> = (0..ne)
                .map(|e| 800.0 * (0.3 * e as f64 + 2.0 * t).cos())
                .collect();
            let tq = (k % 2 == 0).then_some(torque.as_slice());
            fast.record_with_torque(model, &u, &loads, tq, t);
            exact.record_reference(model, &u, &loads, tq, t);
        }
        let pairs: [(&str, &Vec<f64>, &Vec<f64>); 13] = [
            ("defl_min", &fast.defl_min, &exact.defl_min),
            ("defl_max", &fast.defl_max, &exact.defl_max),
            ("edge_max", &fast.edge_max, &exact.edge_max),
            ("up_max", &fast.up_max, &exact.up_max),
            ("m_min", &fast.m_min, &exact.m_min),
            ("m_max", &fast.m_max, &exact.m_max),
            ("v_min", &fast.v_min, &exact.v_min),
            ("v_max", &fast.v_max, &exact.v_max),
            ("t_min", &fast.t_min, &exact.t_min),
            ("t_max", &fast.t_max, &exact.t_max),
            ("defl_min_time", &fast.defl_min_time, &exact.defl_min_time),
            ("edge_time", &fast.edge_time, &exact.edge_time),
            ("m_abs_time", &fast.m_abs_time, &exact.m_abs_time),
        ];
        for (name, a, b) in pairs {
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 0.0, "{name}: the case must move it");
            for (i, (x, y)) in a.iter().zip(b.iter()).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-9 * scale,
                    "{name} at node {i}: {x} vs reference {y}"
                );
            }
        }
    }
}
