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
//!
//! Saturation: once the deck goes under (draft beyond the hull's depth d) the hull displaces no
//! more water, so the buoyancy of such an element stops at its fully submerged value: its linear
//! force −Kf_e·(w_sw + u) is replaced by −Kf_e·w_sat with w_sat = −d in heave and 0 in rotation
//! (no waterplane left to resist roll), by the correction load Kf_e·(w_sw + u − w_sat), in the
//! same active-set / explicit way as the lift-off.
//!
//! Both states are tracked ([`Excursion`]): how far, where and when the hull rose out of the
//! water or the deck went under, and the stretch of bridge ever in that state.

use super::banded::{BandedCholesky, SymBanded};
use super::mesh::BridgeModel;
use super::model::BuoyancyModel;

/// The furthest excursion into one state (hull out of the water, deck under water).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excursion {
    /// How far beyond the state's threshold [m] (hull bottom above the waterline; deck below it).
    pub max_m: f64,
    pub element: usize,
    pub time_s: f64,
    /// First and last element ever in the state.
    pub first: usize,
    pub last: usize,
}

impl Excursion {
    fn see(slot: &mut Option<Excursion>, by: f64, e: usize, t: f64) {
        match slot {
            None => {
                *slot = Some(Excursion {
                    max_m: by,
                    element: e,
                    time_s: t,
                    first: e,
                    last: e,
                })
            }
            Some(x) => {
                if by > x.max_m {
                    x.max_m = by;
                    x.element = e;
                    x.time_s = t;
                }
                x.first = x.first.min(e);
                x.last = x.last.max(e);
            }
        }
    }

    /// The further of two excursions, with the union of their stretches.
    pub fn merge(a: Option<Excursion>, b: Option<Excursion>) -> Option<Excursion> {
        match (a, b) {
            (Some(a), Some(b)) => {
                let mut m = if b.max_m > a.max_m { b } else { a };
                m.first = a.first.min(b.first);
                m.last = a.last.max(b.last);
                Some(m)
            }
            (a, None) => a,
            (None, b) => b,
        }
    }
}

/// Which elements are out of the water or under it, and their correction loads.
#[derive(Debug, Clone)]
pub struct LiftOff {
    lifted: Vec<bool>,
    submerged: Vec<bool>,
    any: bool,
    any_lifted: bool,
    /// The hull's depth: the draft at which the deck goes under.
    depth: f64,
    /// Time stamped on excursions seen by the next [`update`](Self::update).
    time_s: f64,
    pub lift: Option<Excursion>,
    pub submersion: Option<Excursion>,
    /// `false` for the thesis' linear water (`buoyancy: "linear"`) or a bridge without water.
    enabled: bool,
    /// Per element: the VT indices of its two nodes' heave (a constrained one: the index of
    /// the padded copies' trailing zero), so the per-step test reads four numbers instead of
    /// gathering two six-vectors.
    heave_pad: Vec<[usize; 2]>,
    /// Scratch: u and sw with a trailing zero; each element's mean total heave.
    pad_u: Vec<f64>,
    pad_sw: Vec<f64>,
    up: Vec<f64>,
}

impl LiftOff {
    pub fn new(model: &BridgeModel, buoyancy: BuoyancyModel) -> Self {
        Self {
            lifted: vec![false; model.elements.len()],
            submerged: vec![false; model.elements.len()],
            any: false,
            any_lifted: false,
            depth: model.bridge.depth_m,
            time_s: 0.0,
            lift: None,
            submersion: None,
            enabled: buoyancy == BuoyancyModel::LiftOff
                && model.bridge.water_density_kg_m3.is_some(),
            // VT_LOCAL[0] and [3]: heave of node 1 and node 2.
            heave_pad: model
                .elements
                .iter()
                .map(|el| [el.vt_idx[0], el.vt_idx[3]].map(|i| i.min(model.vt.n())))
                .collect(),
            pad_u: vec![0.0; model.vt.n() + 1],
            pad_sw: vec![0.0; model.vt.n() + 1],
            up: vec![0.0; model.elements.len()],
        }
    }

    /// The time stamped on the excursions the next updates see.
    pub fn set_time(&mut self, t: f64) {
        self.time_s = t;
    }

    /// Mark the elements whose mean total heave is above the waterline (lifted) or below the
    /// deck's submersion (−depth); `true` if any element is in either state.
    pub fn update(&mut self, _model: &BridgeModel, sw: &[f64], u: &[f64]) -> bool {
        if !self.enabled {
            return false;
        }
        // u and sw copied with a trailing zero that the constrained heaves read: the scan
        // below has no branch per element, and the rare elements in a state are visited in a
        // second pass (in element order, as before, so the excursions are the same).
        let n = u.len();
        self.pad_u[..n].copy_from_slice(u);
        self.pad_sw[..n].copy_from_slice(sw);
        let (pu, ps) = (&self.pad_u[..=n], &self.pad_sw[..=n]);
        let depth = self.depth;
        let (mut any_lift, mut any_sub) = (false, false);
        for (((up, l), s), &[i1, i2]) in self
            .up
            .iter_mut()
            .zip(self.lifted.iter_mut())
            .zip(self.submerged.iter_mut())
            .zip(&self.heave_pad)
        {
            let v = 0.5 * (ps[i1] + pu[i1] + ps[i2] + pu[i2]);
            *up = v;
            *l = v > 0.0;
            *s = v < -depth;
            any_lift |= *l;
            any_sub |= *s & !*l;
        }
        self.any_lifted = any_lift;
        if any_lift || any_sub {
            for e in 0..self.up.len() {
                let up = self.up[e];
                if self.lifted[e] {
                    Excursion::see(&mut self.lift, up, e, self.time_s);
                } else if self.submerged[e] {
                    Excursion::see(&mut self.submersion, -up - self.depth, e, self.time_s);
                }
            }
        }
        self.any = self.any_lifted || any_sub;
        self.any
    }

    pub fn any(&self) -> bool {
        self.any
    }

    /// Whether some element is out of the water now.
    pub fn any_lifted(&self) -> bool {
        self.any_lifted
    }

    pub fn lifted(&self) -> &[bool] {
        &self.lifted
    }

    /// The heave the linear springs are measured against: 0 for a lifted element (no force),
    /// −depth in heave for a submerged one (the fully submerged hull's force), over VT_LOCAL.
    fn w_sat(&self, e: usize) -> [f64; 6] {
        if self.submerged[e] {
            let d = -self.depth;
            [d, 0.0, 0.0, d, 0.0, 0.0]
        } else {
            [0.0; 6]
        }
    }

    /// f += Σ Kf_e·(w_sw + u − w_sat) over the lifted and submerged elements: replaces their
    /// linear buoyancy by none (lifted) or the fully submerged hull's (submerged).
    pub fn add_correction(&self, model: &BridgeModel, sw: &[f64], u: &[f64], f: &mut [f64]) {
        if !self.any {
            return;
        }
        for (e, el) in model.elements.iter().enumerate() {
            if !self.lifted[e] && !self.submerged[e] {
                continue;
            }
            let (s, d, w) = (el.gather_vt(sw), el.gather_vt(u), self.w_sat(e));
            for (a, &i) in el.vt_idx.iter().enumerate() {
                if i == usize::MAX {
                    continue;
                }
                let row = &el.kf_vt[a];
                f[i] += (0..6).map(|b| row[b] * (s[b] + d[b] - w[b])).sum::<f64>();
            }
        }
    }

    /// Static equilibrium with lift-off and saturation: given the linear solution `u` of K u = f
    /// (f = `load`), find the lifted and submerged sets S and solve
    /// (K − Σ_S Kf_e) u = f + Σ_S Kf_e·(w_sw − w_sat) until the sets no longer change (at most
    /// 30 rounds). Returns the number of rounds taken (0: neither state).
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
        let mut prev = (self.lifted.clone(), self.submerged.clone());
        for round in 1..=30 {
            let mut km = k.clone();
            let mut rhs = load.to_vec();
            for (e, el) in model.elements.iter().enumerate() {
                if !self.lifted[e] && !self.submerged[e] {
                    continue;
                }
                let (s, w) = (el.gather_vt(sw), self.w_sat(e));
                for (a, &i) in el.vt_idx.iter().enumerate() {
                    if i == usize::MAX {
                        continue;
                    }
                    rhs[i] += (0..6).map(|b| el.kf_vt[a][b] * (s[b] - w[b])).sum::<f64>();
                    for (b, &j) in el.vt_idx.iter().enumerate() {
                        if j != usize::MAX && j <= i && el.kf_vt[a][b] != 0.0 {
                            km.add(i, j, -el.kf_vt[a][b]);
                        }
                    }
                }
            }
            // One solve per factor: the whole band (a block split costs more than it saves).
            let Ok(f) = BandedCholesky::factor_whole(&km) else {
                // A part floats free of both shores and the water: keep the linear answer,
                // which the lift warning then flags.
                return round;
            };
            u.copy_from_slice(&rhs);
            f.solve_in_place(u);
            self.update(model, sw, u);
            if self.lifted == prev.0 && self.submerged == prev.1 {
                return round;
            }
            prev.0.clone_from(&self.lifted);
            prev.1.clone_from(&self.submerged);
        }
        30
    }
}
