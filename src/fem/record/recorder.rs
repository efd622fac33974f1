//! Envelopes, maxima and internal forces of the vertical–torsional block, step by step.
//!
//! Internal forces follow the thesis (element stiffness × element displacements) with the
//! element's own point loads subtracted as fixed-end forces, f = k·d − f_eq, so that a moment
//! under an axle inside an element is exact rather than off by P·L/8. The moment at a node is
//! the mean of the two adjacent element ends; shear and torsion envelopes take both sides, so
//! the jump under a load is kept.

use crate::fem::banded::simd;
use crate::fem::model::element::dof;
use crate::fem::model::mesh::{BridgeModel, GatherRun, VT_LOCAL};
use crate::fem::record::loads::ElementLoad;
use crate::fem::result::Envelope;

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
    pub forces: NodeForces,
    /// Force-recovery rows, precomputed from the elements (see [`Recovery`]).
    recovery: Recovery,
}

/// One element's force recovery, precomputed: its six VT indices into the displacement vector
/// (a constrained or released DOF has index n, read as 0) and the rows of k_vt that give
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

/// Everything the per-step recovery needs, laid out for passes over contiguous arrays that
/// vectorise across elements and nodes (each value is still formed by the same operations in
/// the same order as the element-by-element one-pass recovery, so the results are bitwise
/// those of [`Recovery::compute_scalar`]).
#[derive(Debug, Clone)]
struct Recovery {
    elements: Vec<ElementRecovery>,
    /// Per node, the indices into `u` of its heave, pitch and roll (constrained: `n`, read
    /// as 0), as runs of nodes with constant strides.
    gather: Vec<GatherRun<3>>,
    /// Per node (scratch): heave, pitch and roll gathered from `u`.
    heave: Vec<f64>,
    pitch: Vec<f64>,
    roll: Vec<f64>,
    /// The elements in runs of the same recovery rows (a uniform bridge has three: the two
    /// shore elements, whose moment is not a mean, and the rest; each hinge adds two), so
    /// the per-step products broadcast each run's coefficients instead of loading them per
    /// element. Elements whose DOFs are not their nodes' (a released rotation at a hinge) are
    /// computed element by element afterwards (`irregular`).
    runs: Vec<Run>,
    irregular: Vec<usize>,
    /// Scratch, per element: its weighted moments at node 1 and node 2 (summed into the node
    /// moments afterwards). Its shears and torques are written straight into the nodes'.
    out: [Vec<f64>; 2],
}

impl Recovery {
    fn new(model: &BridgeModel) -> Self {
        let n = model.vt.n();
        let nn = model.nodes_x.len();
        let elements: Vec<ElementRecovery> = model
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
        let node_pad: Vec<[usize; 3]> = model
            .node_dofs
            .iter()
            .map(|d| [dof::UY, dof::RZ, dof::RX].map(|k| d[k].unwrap_or(n)))
            .collect();
        let gather = GatherRun::runs(&node_pad, n);
        let irregular = elements
            .iter()
            .enumerate()
            .filter(|(e, r)| {
                let (a, b) = (node_pad[*e], node_pad[e + 1]);
                r.idx != [a[0], a[1], a[2], b[0], b[1], b[2]]
            })
            .map(|(e, _)| e)
            .collect();
        let ne = elements.len();
        let mut runs: Vec<Run> = Vec::new();
        for (e, r) in elements.iter().enumerate() {
            let c = Run::coefficients(r);
            match runs.last_mut() {
                // The same bits: the products are exactly those of the element's own rows.
                Some(run) if run.c.map(f64::to_bits) == c.map(f64::to_bits) => run.end = e + 1,
                _ => runs.push(Run {
                    start: e,
                    end: e + 1,
                    c,
                }),
            }
        }
        Self {
            elements,
            gather,
            heave: vec![0.0; nn],
            pitch: vec![0.0; nn],
            roll: vec![0.0; nn],
            runs,
            irregular,
            out: [vec![0.0; ne], vec![0.0; ne]],
        }
    }

    /// Node forces from `u` (the same quantities as [`NodeForces::compute_with_torque`]),
    /// without zeroing anything: every entry is written. Bitwise the same as
    /// [`compute_scalar`](Self::compute_scalar): the node values are gathered once, the
    /// element rows are applied across elements (the same four products summed in the same
    /// order for each), the elements with a released DOF are redone one by one, and the
    /// torque, the moment means and the loads are added in the scalar pass's order.
    fn compute(
        &mut self,
        f: &mut NodeForces,
        u: &[f64],
        loads: &[ElementLoad],
        torque: Option<&[f64]>,
    ) {
        let ne = self.elements.len();
        let nn = ne + 1;
        // The element-end shears and torques go straight to their nodes (the right end of
        // element e is node e, the left end node e + 1); the moments are summed from `out`.
        let (sr, sl) = (&mut f.shear_right[..ne], &mut f.shear_left[1..nn]);
        let (tr, tl) = (&mut f.torsion_right[..ne], &mut f.torsion_left[1..nn]);
        {
            let (x, runs) = (u, &self.gather);
            let (h, p, r) = (&mut self.heave, &mut self.pitch, &mut self.roll);
            simd::dispatch(
                #[inline(always)]
                || {
                    for run in runs {
                        let nodes = run.start..run.start + run.len;
                        let (b, n) = (run.first[0], run.len);
                        if run.stride[..2] == [2, 2] && run.first[1] == b + 1 {
                            // Heave and pitch interleaved: one pass takes both.
                            let (x, h, p) = (
                                &x[b..b + 2 * n],
                                &mut h[nodes.clone()],
                                &mut p[nodes.clone()],
                            );
                            for j in 0..n {
                                h[j] = x[2 * j];
                                p[j] = x[2 * j + 1];
                            }
                        } else {
                            run.copy(0, x, &mut h[nodes.clone()]);
                            run.copy(1, x, &mut p[nodes.clone()]);
                        }
                        run.copy(2, x, &mut r[nodes]);
                    }
                },
            );
        }
        {
            let (h1, h2) = (&self.heave[..ne], &self.heave[1..nn]);
            let (p1, p2) = (&self.pitch[..ne], &self.pitch[1..nn]);
            let (r1, r2) = (&self.roll[..ne], &self.roll[1..nn]);
            let runs = &self.runs;
            let [o0, o1] = &mut self.out;
            let (o2, o3, o4, o5) = (&mut *sr, &mut *sl, &mut *tr, &mut *tl);
            simd::dispatch(
                #[inline(always)]
                || {
                    for run in runs {
                        let (e, c) = (run.start..run.end, &run.c);
                        let x = [
                            &h1[e.clone()],
                            &p1[e.clone()],
                            &h2[e.clone()],
                            &p2[e.clone()],
                        ];
                        let xr = [&r1[e.clone()], &r2[e.clone()]];
                        row4(&mut o0[e.clone()], [c[0], c[1], c[2], c[3]], x);
                        row4(&mut o1[e.clone()], [c[4], c[5], c[6], c[7]], x);
                        row4(&mut o2[e.clone()], [c[8], c[9], c[10], c[11]], x);
                        row4(&mut o3[e.clone()], [c[12], c[13], c[14], c[15]], x);
                        row2(&mut o4[e.clone()], [c[16], c[17]], xr);
                        row2(&mut o5[e], [c[18], c[19]], xr);
                    }
                },
            );
        }
        let [m1, m2] = &mut self.out;
        if !self.irregular.is_empty() {
            for &e in &self.irregular {
                let r = &self.elements[e];
                // A constrained or released DOF (index n) reads 0.
                let g = |k: usize| u.get(r.idx[k]).copied().unwrap_or(0.0);
                let d = [g(0), g(1), g(2), g(3), g(4), g(5)];
                let hp =
                    |row: &[f64; 4]| row[0] * d[0] + row[1] * d[1] + row[2] * d[3] + row[3] * d[4];
                m1[e] = hp(&r.hp[0]);
                m2[e] = hp(&r.hp[1]);
                sr[e] = hp(&r.hp[2]);
                sl[e] = hp(&r.hp[3]);
                tr[e] = r.roll[0][0] * d[2] + r.roll[0][1] * d[5];
                tl[e] = r.roll[1][0] * d[2] + r.roll[1][1] * d[5];
            }
        }
        if let Some(t) = torque {
            for (e, r) in self.elements.iter().enumerate() {
                // f_eq = t·L/2 on both roll DOFs: f = k d − f_eq.
                let q = t[e] * r.length / 2.0;
                tr[e] -= r.w[4] * q;
                tl[e] -= r.w[5] * q;
            }
        }
        // Node values: the element ends, and the moments as the weighted ends of the two
        // adjacent elements (the first node's left neighbour contributes an exact 0.0, as the
        // scalar pass's initial carry).
        let moment = &mut f.moment[..nn];
        moment[0] = 0.0 + m1[0];
        for (mo, (a, b)) in moment[1..ne]
            .iter_mut()
            .zip(m2[..ne - 1].iter().zip(&m1[1..ne]))
        {
            *mo = a + b;
        }
        moment[nn - 1] = m2[ne - 1];
        Self::add_loads(&self.elements, f, loads);
    }

    /// The element loads' fixed-end forces, f = k d − f_eq with f_eq = −F·N (a downward force).
    fn add_loads(elements: &[ElementRecovery], f: &mut NodeForces, loads: &[ElementLoad]) {
        let nn = elements.len() + 1;
        for l in loads {
            let (e, r) = (l.element, &elements[l.element]);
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

    /// The one-pass element-by-element recovery that [`compute`](Self::compute) replaced
    /// (precomputed rows, padded gather), kept as its bitwise reference.
    #[cfg(test)]
    fn compute_scalar(
        &mut self,
        f: &mut NodeForces,
        u: &[f64],
        loads: &[ElementLoad],
        torque: Option<&[f64]>,
    ) {
        let mut padded = vec![0.0; (u.len() + 1).next_power_of_two()];
        padded[..u.len()].copy_from_slice(u);
        let x = &padded[..];
        let mask = x.len() - 1;
        let ne = self.elements.len();
        let nn = ne + 1;
        let mut carry = 0.0;
        for (e, r) in self.elements.iter().enumerate() {
            let i = &r.idx;
            let g = |k: usize| x[i[k] & mask];
            let d = [g(0), g(1), g(2), g(3), g(4), g(5)];
            let hp = |row: &[f64; 4]| row[0] * d[0] + row[1] * d[1] + row[2] * d[3] + row[3] * d[4];
            let m1 = hp(&r.hp[0]);
            let m2 = hp(&r.hp[1]);
            f.moment[e] = carry + m1;
            carry = m2;
            f.shear_right[e] = hp(&r.hp[2]);
            f.shear_left[e + 1] = hp(&r.hp[3]);
            let (mut t1, mut t2) = (
                r.roll[0][0] * d[2] + r.roll[0][1] * d[5],
                r.roll[1][0] * d[2] + r.roll[1][1] * d[5],
            );
            if let Some(t) = torque {
                let q = t[e] * r.length / 2.0;
                t1 -= r.w[4] * q;
                t2 -= r.w[5] * q;
            }
            f.torsion_right[e] = t1;
            f.torsion_left[e + 1] = t2;
        }
        f.moment[nn - 1] = carry;
        Self::add_loads(&self.elements, f, loads);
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
    /// The node heave and roll are the recovery's, gathered from `u` just before. Branch-free
    /// (selects), so the loop runs across nodes in vector lanes; each envelope and time takes
    /// exactly the value the branching reference update gives (strict comparisons, NaN never
    /// selected).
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
        let heave = &self.recovery.heave[..nn];
        let roll = &self.recovery.roll[..nn];
        let (defl_min, defl_min_time) = (&mut self.defl_min[..nn], &mut self.defl_min_time[..nn]);
        let defl_max = &mut self.defl_max[..nn];
        let (edge_max, edge_time) = (&mut self.edge_max[..nn], &mut self.edge_time[..nn]);
        let up_max = &mut self.up_max[..nn];
        let (m_min, m_max) = (&mut self.m_min[..nn], &mut self.m_max[..nn]);
        let m_abs_time = &mut self.m_abs_time[..nn];
        let (v_min, v_max) = (&mut self.v_min[..nn], &mut self.v_max[..nn]);
        let (t_min, t_max) = (&mut self.t_min[..nn], &mut self.t_max[..nn]);
        // Several short loops, each simple enough to run in vector lanes; branch-free
        // (selects), each envelope and time taking exactly the value the branching reference
        // update gives (strict comparisons, a NaN never selected).
        simd::dispatch(
            #[inline(always)]
            || {
                // `t` by value: a select between a captured reference and an array entry
                // compiles to a select of addresses and a load, which neither vectorises nor
                // predicts well.
                let t: f64 = t;
                for ((lo, at), &w) in defl_min.iter_mut().zip(defl_min_time.iter_mut()).zip(heave) {
                    let lower = w < *lo;
                    *lo = if lower { w } else { *lo };
                    *at = if lower { t } else { *at };
                }
                for (hi, &w) in defl_max.iter_mut().zip(heave) {
                    *hi = max(*hi, w);
                }
                for (((em, et), up), (&w, &r)) in edge_max
                    .iter_mut()
                    .zip(edge_time.iter_mut())
                    .zip(up_max.iter_mut())
                    .zip(heave.iter().zip(roll))
                {
                    let r = r.abs() * hw;
                    let edge = r - w;
                    let higher = edge > *em;
                    *em = if higher { edge } else { *em };
                    *et = if higher { t } else { *et };
                    *up = max(*up, w + r);
                }
                // As the reference: a new minimum stamps the time if it is the larger
                // magnitude, then a new maximum does against the (updated) minimum.
                for (((lo, hi), at), &m) in m_min
                    .iter_mut()
                    .zip(m_max.iter_mut())
                    .zip(m_abs_time.iter_mut())
                    .zip(moment)
                {
                    let below = m < *lo;
                    let l = if below { m } else { *lo };
                    let a = if below & (-m >= *hi) { t } else { *at };
                    let above = m > *hi;
                    *hi = if above { m } else { *hi };
                    *at = if above & (m >= -l) { t } else { a };
                    *lo = l;
                }
                for ((lo, hi), (&a, &b)) in v_min
                    .iter_mut()
                    .zip(v_max.iter_mut())
                    .zip(vl.iter().zip(vr))
                {
                    *lo = min(min(*lo, a), b);
                    *hi = max(max(*hi, a), b);
                }
                for ((lo, hi), (&a, &b)) in t_min
                    .iter_mut()
                    .zip(t_max.iter_mut())
                    .zip(ql.iter().zip(qr))
                {
                    *lo = min(min(*lo, a), b);
                    *hi = max(max(*hi, a), b);
                }
            },
        );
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

/// A run of consecutive elements `start..end` with the same recovery rows `c` (c = 4q + k:
/// [`ElementRecovery::hp`]`[q][k]` for q < 4, over heave 1, pitch 1, heave 2, pitch 2; then the
/// two roll rows' two coefficients).
#[derive(Debug, Clone)]
struct Run {
    start: usize,
    end: usize,
    c: [f64; 20],
}

impl Run {
    fn coefficients(r: &ElementRecovery) -> [f64; 20] {
        let mut c = [0.0; 20];
        for q in 0..4 {
            c[4 * q..4 * q + 4].copy_from_slice(&r.hp[q]);
        }
        for q in 0..2 {
            c[16 + 2 * q..18 + 2 * q].copy_from_slice(&r.roll[q]);
        }
        c
    }
}

/// y = c0·x0 + c1·x1 + c2·x2 + c3·x3 entry by entry (summed left to right).
#[inline(always)]
fn row4(y: &mut [f64], c: [f64; 4], x: [&[f64]; 4]) {
    let n = y.len();
    let (x0, x1, x2, x3) = (&x[0][..n], &x[1][..n], &x[2][..n], &x[3][..n]);
    for i in 0..n {
        y[i] = c[0] * x0[i] + c[1] * x1[i] + c[2] * x2[i] + c[3] * x3[i];
    }
}

/// y = c0·x0 + c1·x1 entry by entry.
#[inline(always)]
fn row2(y: &mut [f64], c: [f64; 2], x: [&[f64]; 2]) {
    let n = y.len();
    let (x0, x1) = (&x[0][..n], &x[1][..n]);
    for i in 0..n {
        y[i] = c[0] * x0[i] + c[1] * x1[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::record::loads::{block_row, element_load, fill_block_row};

    /// A block row lists an element's VT DOFs as its local DOFs come, read here slot by slot
    /// from the element's DOF map (the definition `fill_block_row`'s precomputed order must
    /// agree with), with exact zeros left out; on every element of every preset, at
    /// eccentricity 0 (the torsion entries are -0.0, left out) and 0.4 m, and written over a
    /// row that held another element's entries.
    #[test]
    fn block_rows_list_the_vt_dofs_in_local_order() {
        for (name, p) in crate::fem::each_preset_prepared(|name| {
            format!(r#"{{"bridge": "{name}", "vehicles": [{{"mass_t": 50}}], "speed_kmh": 15}}"#)
        }) {
            let model = &p.model;
            let mut reused = block_row(model, 0, &[1.0; 12]);
            for (e, el) in model.elements.iter().enumerate() {
                for ecc in [0.0, 0.4] {
                    let shape = el.shape(0.3, ecc);
                    let mut expect = Vec::new();
                    for (k, slot) in el.map.iter().enumerate() {
                        if let Some(i) = slot
                            && crate::fem::model::mesh::block_of(k)
                                == crate::fem::model::mesh::Block::VerticalTorsional
                            && shape[k] != 0.0
                        {
                            expect.push((*i, shape[k].to_bits()));
                        }
                    }
                    let entries = |r: &crate::fem::banded::SparseRow| -> Vec<(usize, u64)> {
                        (0..r.len).map(|j| (r.idx[j], r.val[j].to_bits())).collect()
                    };
                    assert_eq!(entries(&block_row(model, e, &shape)), expect, "{name} {e}");
                    fill_block_row(model, e, &shape, &mut reused);
                    assert_eq!(entries(&reused), expect, "{name} {e}");
                }
            }
        }
    }

    /// The loads of an axle pair (240 and 250 kN, 6 m apart, 0.4 m off the centre line) whose
    /// front axle is at `x`, and the static displacement they cause.
    fn axle_pair_state(p: &crate::fem::PreparedBridge, x: f64) -> (Vec<ElementLoad>, Vec<f64>) {
        let model = &p.model;
        let mut loads = Vec::new();
        let mut u = vec![0.0; model.vt.n()];
        for (dx, f) in [(0.0, 2.4e5), (-6.0, 2.5e5)] {
            if let Some(l) = element_load(model, x + dx, 0.4, f) {
                block_row(model, l.element, &l.shape).axpy(-f, &mut u);
                loads.push(l);
            }
        }
        p.k_factor.solve_in_place(&mut u);
        (loads, u)
    }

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
        let p = crate::fem::prepared_from_request(req);
        let model = &p.model;
        assert!(
            model
                .elements
                .iter()
                .any(|e| e.vt_idx.contains(&usize::MAX)),
            "the case must have released or constrained DOFs"
        );
        let (mut fast, mut exact) = (Recorder::new(model), Recorder::new(model));
        let mode = &p.vt_modes[0].0.shape;
        let ne = model.elements.len();
        let steps = 400;
        for k in 0..=steps {
            let t = k as f64 * 0.01;
            let x = model.length() * k as f64 / steps as f64;
            let (loads, mut u) = axle_pair_state(&p, x);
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
    /// The vectorised recovery and branch-free envelopes against the scalar one-pass recovery
    /// (`compute_scalar`) and the branching envelope update, on the hinged bridge (released
    /// rotations: the irregular elements) and the rigid R1 bridge, with and without torque:
    /// every force, envelope and time bitwise the same.
    #[test]
    fn vectorised_recovery_is_bitwise_the_scalar_one() {
        for (bridge, le) in [
            ("ribbon-84-hinged-steel", 1.0),
            ("ribbon-84-rigid-steel", 0.5),
        ] {
            let req = format!(
                r#"{{"bridge": "{bridge}",
                "vehicles": [{{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}}],
                "speed_kmh": 15, "eccentricity_m": 0.4, "analysis": {{"element_length_m": {le}}}}}"#
            );
            let p = crate::fem::prepared_from_request(&req);
            let model = &p.model;
            let (mut fast, mut slow) = (Recorder::new(model), Recorder::new(model));
            assert_eq!(
                fast.recovery.irregular.is_empty(),
                bridge.contains("rigid"),
                "{bridge}: the hinge elements are the irregular ones"
            );
            let ne = model.elements.len();
            let modes = &p.vt_modes;
            for k in 0..=300 {
                let t = k as f64 * 0.013;
                let x = model.length() * k as f64 / 300.0;
                let (loads, mut u) = axle_pair_state(&p, x);
                for (j, (m, _)) in modes.iter().enumerate().take(4) {
                    let a = 0.01 * ((3.1 + j as f64) * t).sin();
                    for (ui, v) in u.iter_mut().zip(&m.shape) {
                        *ui += a * v;
                    }
                }
                let torque: Vec<f64> = (0..ne)
                    .map(|e| 800.0 * (0.3 * e as f64 + 2.0 * t).cos())
                    .collect();
                let tq = (k % 3 == 0).then_some(torque.as_slice());
                fast.record_with_torque(model, &u, &loads, tq, t);
                slow.recovery
                    .compute_scalar(&mut slow.forces, &u, &loads, tq);
                let f = (&fast.forces, &slow.forces);
                for (a, b) in [
                    (&f.0.moment, &f.1.moment),
                    (&f.0.shear_left, &f.1.shear_left),
                    (&f.0.shear_right, &f.1.shear_right),
                    (&f.0.torsion_left, &f.1.torsion_left),
                    (&f.0.torsion_right, &f.1.torsion_right),
                ] {
                    let bits = |v: &Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(a), bits(b), "{bridge}: node forces at step {k}");
                }
                slow.update_envelopes_reference(&u, t);
            }
            for (a, b) in [
                (&fast.defl_min, &slow.defl_min),
                (&fast.defl_max, &slow.defl_max),
                (&fast.edge_max, &slow.edge_max),
                (&fast.up_max, &slow.up_max),
                (&fast.m_min, &slow.m_min),
                (&fast.m_max, &slow.m_max),
                (&fast.v_min, &slow.v_min),
                (&fast.v_max, &slow.v_max),
                (&fast.t_min, &slow.t_min),
                (&fast.t_max, &slow.t_max),
                (&fast.defl_min_time, &slow.defl_min_time),
                (&fast.edge_time, &slow.edge_time),
                (&fast.m_abs_time, &slow.m_abs_time),
            ] {
                let bits = |v: &Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(a), bits(b), "{bridge}: envelopes");
            }
        }
    }
}
