//! From a pontoon layout to nodes, elements, DOF numbering, supports and global matrices.
//!
//! Nodes are numbered along the bridge. Because a straight frame element never couples its
//! vertical-plane DOFs (heave uy, pitch θz, roll θx) with its lateral ones (uz, θy) or with the
//! axial one (ux), the global DOFs split into three independent blocks, each numbered node by
//! node so that its matrices are narrow bands: the **vertical–torsional** block (half-bandwidth
//! 5) carries vehicles and eccentricity, the **lateral** block (3) the future current loads, the
//! **axial** block (1) nothing. Assembly asserts that no element entry couples two blocks.
//!
//! Supports: at both shores translations and torsion are fixed, rotations about y and z free.

use crate::fem::banded::SymBanded;
use crate::fem::model::element::{self, Hinge, Mat12, Section, Vec12, WaterTerms, dof};
use crate::fem::model::{Analysis, Bridge, G};

/// The three independent DOF blocks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Block {
    VerticalTorsional = 0,
    Lateral = 1,
    Axial = 2,
}

/// Which block a local DOF (0..6) belongs to.
pub fn block_of(local: usize) -> Block {
    match local % 6 {
        dof::UY | dof::RZ | dof::RX => Block::VerticalTorsional,
        dof::UZ | dof::RY => Block::Lateral,
        _ => Block::Axial,
    }
}

/// What a DOF is, for labelling mode shapes and reading results.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DofId {
    pub node: usize,
    pub local: usize,
}

/// Matrices of one block.
#[derive(Debug, Clone)]
pub struct BlockMatrices {
    pub k: SymBanded,
    pub m: SymBanded,
    pub dofs: Vec<DofId>,
}

impl BlockMatrices {
    pub fn n(&self) -> usize {
        self.dofs.len()
    }
}

#[derive(Debug, Clone)]
pub struct ElementData {
    pub length: f64,
    pub x0: f64,
    pub hinge: Option<Hinge>,
    /// Elastic stiffness (condensed for a hinge element), for internal-force recovery.
    pub k_elastic: Mat12,
    /// Block index of each local DOF, `None` where constrained or released.
    pub map: [Option<usize>; 12],
    /// The VT-block part of `k_elastic` over [`VT_LOCAL`], and those DOFs' block indices
    /// (`usize::MAX` where constrained or released), for fast force recovery.
    pub k_vt: [[f64; 6]; 6],
    pub vt_idx: [usize; 6],
    /// The element's buoyancy (Winkler foundation, heave and roll) over [`VT_LOCAL`], condensed
    /// like everything else: removed where the hull lifts out of the water.
    pub kf_vt: [[f64; 6]; 6],
    /// The same for the lateral block over [`LAT_LOCAL`].
    pub k_lat: [[f64; 4]; 4],
    pub lat_idx: [usize; 4],
}

/// Local DOFs of the lateral block, node 1 then node 2.
pub const LAT_LOCAL: [usize; 4] = [dof::UZ, dof::RY, dof::N2 + dof::UZ, dof::N2 + dof::RY];

/// Local DOFs of the vertical–torsional block, node 1 then node 2.
pub const VT_LOCAL: [usize; 6] = [
    dof::UY,
    dof::RZ,
    dof::RX,
    dof::N2 + dof::UY,
    dof::N2 + dof::RZ,
    dof::N2 + dof::RX,
];

impl ElementData {
    /// Shape row of a deck point, condensed for a hinge element.
    pub fn shape(&self, xi: f64, e: f64) -> Vec12 {
        let n = element::point_shape(self.length, xi, e);
        match &self.hinge {
            Some(h) => h.condense_vec(&n),
            None => n,
        }
    }
    /// The element's VT-block values of `u` over [`VT_LOCAL`] (0 where constrained or released:
    /// a released rotation carries no stiffness in the condensed matrices, so 0 is exact there).
    pub fn gather_vt(&self, u: &[f64]) -> [f64; 6] {
        let mut d = [0.0; 6];
        for (a, &i) in self.vt_idx.iter().enumerate() {
            if i != usize::MAX {
                d[a] = u[i];
            }
        }
        d
    }
}

/// The meshed bridge: everything a crossing needs that does not depend on the vehicles.
#[derive(Debug, Clone)]
pub struct BridgeModel {
    pub bridge: Bridge,
    pub element_length: f64,
    pub nodes_x: Vec<f64>,
    pub elements: Vec<ElementData>,
    pub section: Section,
    pub water: WaterTerms,
    pub vt: BlockMatrices,
    pub lateral: BlockMatrices,
    pub axial: BlockMatrices,
    /// Index within its block of each node's local DOF, `None` where constrained.
    pub node_dofs: Vec<[Option<usize>; 6]>,
}

impl BridgeModel {
    pub fn build(bridge: &Bridge, analysis: &Analysis) -> Self {
        let le_target = analysis.element_length_m;
        let n_el = (bridge.length_m / le_target).round().max(1.0) as usize;
        let le = bridge.length_m / n_el as f64;
        let nodes_x: Vec<f64> = (0..=n_el).map(|i| i as f64 * le).collect();
        let n_nodes = nodes_x.len();
        let section = Section {
            e: bridge.e_pa,
            g: bridge.g_pa,
            area: bridge.area_m2,
            iz: bridge.iz_m4,
            iy: bridge.iy_m4,
            j: bridge.j_m4,
            mass_per_length: bridge.mass_per_length_kg_m,
            // ρ·J with ρ the mass per length over the area, so a custom mass per metre scales it.
            polar_mass_per_length: bridge.mass_per_length_kg_m / bridge.area_m2 * bridge.j_m4,
        };
        let water = match bridge.water_density_kg_m3 {
            None => WaterTerms::default(),
            Some(rho) => {
                let (b, d) = (bridge.width_m, bridge.depth_m);
                WaterTerms {
                    heave_stiffness: rho * G * b,
                    roll_stiffness: rho * G * b * b * b / 12.0,
                    heave_added_mass: analysis.added_mass_coefficient
                        * std::f64::consts::PI
                        * rho
                        * (b / 2.0).powi(2),
                    roll_added_inertia: analysis.added_inertia_coefficient
                        * rho
                        * b
                        * d
                        * (b * b + d * d)
                        / 12.0,
                }
            }
        };
        // Hinged nodes (interior nodes at hinge positions).
        let mut hinge_at_node = vec![false; n_nodes];
        for &x in &bridge.hinge_positions_m {
            let i = (x / le).round() as usize;
            if i > 0 && i < n_nodes - 1 {
                hinge_at_node[i] = true;
            }
        }
        // DOF numbering per block, node by node. In the vertical–torsional block all heave and
        // pitch DOFs come first and the roll DOFs after them: the two never couple through the
        // element matrices (only through an eccentric axle's contact row), so the band stays 3
        // wide instead of the 5 a node-by-node (uy, θz, θx) order would need.
        let mut counters = [0usize; 3];
        let mut node_dofs = vec![[None; 6]; n_nodes];
        let mut block_dofs: [Vec<DofId>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        let passes: [&[usize]; 4] = [
            &[dof::UY, dof::RZ],
            &[dof::RX],
            &[dof::UZ, dof::RY],
            &[dof::UX],
        ];
        for pass in passes {
            for (node, nd) in node_dofs.iter_mut().enumerate() {
                let shore = node == 0 || node == n_nodes - 1;
                for &local in pass {
                    let fixed = shore && matches!(local, dof::UX | dof::UY | dof::UZ | dof::RX);
                    if fixed {
                        continue;
                    }
                    let b = block_of(local) as usize;
                    nd[local] = Some(counters[b]);
                    block_dofs[b].push(DofId { node, local });
                    counters[b] += 1;
                }
            }
        }
        // Elements.
        let mut elements = Vec::with_capacity(n_el);
        let mut k_e = Vec::with_capacity(n_el);
        let mut m_e = Vec::with_capacity(n_el);
        for e in 0..n_el {
            let k_el = element::stiffness(&section, le);
            let hinge = if hinge_at_node[e + 1] {
                Some(Hinge::from_stiffness(&k_el))
            } else {
                None
            };
            let cond = |x: Mat12| match &hinge {
                Some(h) => h.condense(&x),
                None => x,
            };
            let kf_only = cond(element::foundation(&water, le));
            let mut kf_vt = [[0.0; 6]; 6];
            for (a, &la) in VT_LOCAL.iter().enumerate() {
                for (b, &lb) in VT_LOCAL.iter().enumerate() {
                    kf_vt[a][b] = kf_only[la][lb];
                }
            }
            let mut kf = element::foundation(&water, le);
            let mut mm = element::mass(&section, le);
            let ma = element::added_mass(&water, le);
            for i in 0..12 {
                for j in 0..12 {
                    kf[i][j] += k_el[i][j];
                    mm[i][j] += ma[i][j];
                }
            }
            let mut map = [None; 12];
            for (k, slot) in map.iter_mut().enumerate() {
                let node = e + k / 6;
                *slot = node_dofs[node][k % 6];
            }
            if hinge.is_some() {
                map[element::HINGE_DOF] = None;
            }
            k_e.push(cond(kf));
            m_e.push(cond(mm));
            let k_elastic = cond(k_el);
            let mut k_vt = [[0.0; 6]; 6];
            let mut vt_idx = [usize::MAX; 6];
            for (a, &la) in VT_LOCAL.iter().enumerate() {
                vt_idx[a] = map[la].unwrap_or(usize::MAX);
                for (b, &lb) in VT_LOCAL.iter().enumerate() {
                    k_vt[a][b] = k_elastic[la][lb];
                }
            }
            // Force recovery relies on heave–pitch and roll being uncoupled within an element.
            for a in [0, 1, 3, 4] {
                for b in [2, 5] {
                    assert!(
                        k_vt[a][b] == 0.0 && k_vt[b][a] == 0.0,
                        "element couples heave/pitch with roll"
                    );
                }
            }
            let mut k_lat = [[0.0; 4]; 4];
            let mut lat_idx = [usize::MAX; 4];
            for (a, &la) in LAT_LOCAL.iter().enumerate() {
                lat_idx[a] = map[la].unwrap_or(usize::MAX);
                for (b, &lb) in LAT_LOCAL.iter().enumerate() {
                    k_lat[a][b] = k_elastic[la][lb];
                }
            }
            elements.push(ElementData {
                length: le,
                x0: nodes_x[e],
                hinge,
                k_elastic,
                map,
                k_vt,
                kf_vt,
                vt_idx,
                k_lat,
                lat_idx,
            });
        }
        // Half-bandwidth of a block: the widest coupling any element's stiffness or mass has.
        let bandwidth = |block: Block| -> usize {
            let mut bw = 0;
            for (el, (k, m)) in elements.iter().zip(k_e.iter().zip(&m_e)) {
                for a in 0..12 {
                    for b in 0..12 {
                        if let (Some(i), Some(j)) = (el.map[a], el.map[b])
                            && block_of(a) == block
                            && block_of(b) == block
                            && (k[a][b] != 0.0 || m[a][b] != 0.0)
                        {
                            bw = bw.max(i.abs_diff(j));
                        }
                    }
                }
            }
            bw
        };
        let assemble = |block: Block, mats: &[Mat12]| -> SymBanded {
            let n = counters[block as usize];
            let bw = bandwidth(block);
            let mut g = SymBanded::zeros(n, bw);
            for (el, m) in elements.iter().zip(mats) {
                for a in 0..12 {
                    for b in 0..=a {
                        let v = m[a][b];
                        if v == 0.0 {
                            continue;
                        }
                        let (ba, bb) = (block_of(a), block_of(b));
                        assert!(ba == bb, "element entry ({a},{b}) couples two DOF blocks");
                        if ba != block {
                            continue;
                        }
                        if let (Some(i), Some(j)) = (el.map[a], el.map[b]) {
                            if a == b || i != j {
                                g.add(i, j, v);
                            } else {
                                g.add(i, j, 2.0 * v);
                            }
                        }
                    }
                }
            }
            g
        };
        let mk = |block: Block| BlockMatrices {
            k: assemble(block, &k_e),
            m: assemble(block, &m_e),
            dofs: block_dofs[block as usize].clone(),
        };
        let vt = mk(Block::VerticalTorsional);
        let lateral = mk(Block::Lateral);
        let axial = mk(Block::Axial);
        BridgeModel {
            bridge: bridge.clone(),
            element_length: le,
            nodes_x,
            elements,
            section,
            water,
            vt,
            lateral,
            axial,
            node_dofs,
        }
    }

    pub fn length(&self) -> f64 {
        self.bridge.length_m
    }

    /// Element index and local coordinate of a deck position, `None` off the bridge.
    pub fn locate(&self, x: f64) -> Option<(usize, f64)> {
        let l = self.length();
        if !(0.0..=l).contains(&x) {
            return None;
        }
        let n = self.elements.len();
        let e = ((x / self.element_length).floor() as usize).min(n - 1);
        let xi = ((x - self.elements[e].x0) / self.element_length).clamp(0.0, 1.0);
        Some((e, xi))
    }

    /// Consistent VT-block load of the self-weight (downward).
    pub fn self_weight_load(&self) -> Vec<f64> {
        let q = -self.section.mass_per_length * G;
        let mut f = vec![0.0; self.vt.n()];
        for el in &self.elements {
            let fe = element::uniform_vertical_load(q, el.length);
            let fe = match &el.hinge {
                Some(h) => h.condense_vec(&fe),
                None => fe,
            };
            for (k, slot) in el.map.iter().enumerate() {
                if let Some(i) = slot
                    && block_of(k) == Block::VerticalTorsional
                {
                    f[*i] += fe[k];
                }
            }
        }
        f
    }

    /// Value of a node's local DOF from a VT-block vector (0 where constrained).
    pub fn node_value(&self, u: &[f64], node: usize, local: usize) -> f64 {
        self.node_dofs[node][local].map_or(0.0, |i| u[i])
    }

    /// Node nearest to mid-span.
    pub fn midspan_node(&self) -> usize {
        (self.nodes_x.len() - 1) / 2
    }
}

/// Nodes `start..start + len` whose K entries' indices into a DOF vector each advance by a
/// constant stride from node to node (the VT block keeps heave–pitch interleaved, stride 2,
/// and roll apart, stride 1), so a per-step gather is K strided copies instead of K indexed
/// reads per node.
#[derive(Debug, Clone)]
pub struct GatherRun<const K: usize> {
    pub start: usize,
    pub len: usize,
    pub first: [usize; K],
    pub stride: [usize; K],
}

impl<const K: usize> GatherRun<K> {
    /// The maximal runs covering every node in order. An index ≥ `n` (a constrained DOF) reads
    /// as 0; its node is a run of its own.
    pub fn runs(idx: &[[usize; K]], n: usize) -> Vec<Self> {
        let mut runs: Vec<Self> = Vec::new();
        for (i, id) in idx.iter().enumerate() {
            let free = id.iter().all(|&j| j < n);
            if let Some(r) = runs
                .last_mut()
                .filter(|r| free && r.first.iter().all(|&j| j < n))
            {
                if r.len == 1 && (0..K).all(|k| id[k] > r.first[k]) {
                    r.stride = std::array::from_fn(|k| id[k] - r.first[k]);
                    r.len = 2;
                    continue;
                }
                if r.len > 1 && (0..K).all(|k| id[k] == r.first[k] + r.len * r.stride[k]) {
                    r.len += 1;
                    continue;
                }
            }
            runs.push(Self {
                start: i,
                len: 1,
                first: *id,
                stride: [0; K],
            });
        }
        runs
    }

    /// `out[j] = x[first[k] + j·stride[k]]` over the run's nodes (`out` is theirs).
    #[inline(always)]
    pub fn copy(&self, k: usize, x: &[f64], out: &mut [f64]) {
        let (b, s, n) = (self.first[k], self.stride[k], self.len);
        if n == 1 {
            out[0] = x.get(b).copied().unwrap_or(0.0);
            return;
        }
        let (out, x) = (&mut out[..n], &x[b..=b + (n - 1) * s]);
        match s {
            1 => out.copy_from_slice(x),
            // The VT block's heave or pitch alone: a constant stride, so no check per entry.
            2 => {
                // Pairs, then the last entry alone: the pairs' loop runs in vector lanes.
                let (body, last) = (&x[..2 * (n - 1)], x[2 * (n - 1)]);
                for (o, p) in out[..n - 1].iter_mut().zip(body.chunks_exact(2)) {
                    *o = p[0];
                }
                out[n - 1] = last;
            }
            _ => {
                for j in 0..n {
                    out[j] = x[j * s];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The strided runs gather what indexing each node's entries gathers, on a pattern with
    /// every kind of break: constrained entries (index ≥ n, read as 0), interleaved
    /// heave–pitch (stride 2), stride 3, a node alone, and a stride change.
    #[test]
    fn gather_runs_gather_the_indexed_entries() {
        let n = 40;
        let idx: Vec<[usize; 3]> = vec![
            [n, 0, n],
            [1, 2, 20],
            [3, 4, 21],
            [5, 6, 22],
            [7, 9, 23],
            [10, 12, 26],
            [13, 15, 29],
            [usize::MAX, 16, n],
            [17, 18, 30],
        ];
        let x: Vec<f64> = (0..n).map(|i| i as f64 + 0.5).collect();
        let runs = GatherRun::runs(&idx, n);
        assert!(runs.len() < idx.len(), "some nodes must share a run");
        let mut got = vec![[f64::NAN; 3]; idx.len()];
        for run in &runs {
            for k in 0..3 {
                let mut out = vec![f64::NAN; run.len];
                run.copy(k, &x, &mut out);
                for (j, v) in out.into_iter().enumerate() {
                    got[run.start + j][k] = v;
                }
            }
        }
        for (i, id) in idx.iter().enumerate() {
            assert_eq!(
                got[i],
                id.map(|j| x.get(j).copied().unwrap_or(0.0)),
                "node {i}"
            );
        }
    }
    use crate::input::request::ScenarioRequest;

    fn model(preset: &str) -> BridgeModel {
        let req: ScenarioRequest = serde_json::from_value(serde_json::json!({
            "bridge": preset, "vehicles": [{"model": "force", "mass_t": 1}], "speed_kmh": 10
        }))
        .unwrap();
        let s = req.validate().unwrap();
        BridgeModel::build(&s.bridge, &s.analysis)
    }

    #[test]
    fn ribbon_bridge_mesh_and_bandwidths() {
        let m = model("ribbon-84-hinged-steel");
        assert_eq!(m.elements.len(), 168);
        assert_eq!(m.elements.iter().filter(|e| e.hinge.is_some()).count(), 3);
        // 169 nodes × 3 VT DOFs, minus heave and roll at both shores.
        assert_eq!(m.vt.n(), 169 * 3 - 4);
        // Heave/pitch node by node, then roll: half-bandwidth 3.
        assert_eq!(m.vt.k.bandwidth(), 3);
        assert_eq!(m.lateral.k.bandwidth(), 3);
        // Total mass in heave: mass + added mass over the length, minus what sits on the
        // constrained shore DOFs (consistent mass: that share is not in the free block).
        let ones: Vec<f64> =
            m.vt.dofs
                .iter()
                .map(|d| if d.local == dof::UY { 1.0 } else { 0.0 })
                .collect();
        let mut y = vec![0.0; m.vt.n()];
        m.vt.m.mul_into(&ones, &mut y);
        let total: f64 = y.iter().zip(&ones).map(|(a, b)| a * b).sum();
        let per_m = 812.0 + m.water.heave_added_mass;
        assert!(total < per_m * 84.0 && total > per_m * 83.0, "{total}");
    }
}
