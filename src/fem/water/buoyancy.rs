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

use crate::fem::banded::{BandedCholesky, SymBanded};
use crate::fem::model::BuoyancyModel;
use crate::fem::model::mesh::{BridgeModel, GatherRun};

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
    /// Per node: the padded index of its heave, when every element's two heaves are its
    /// nodes' (`heave_pad[e] == [node_pad[e], node_pad[e + 1]]`, a deck of one chain of
    /// elements): the scan then gathers each node once, not once per element end. Empty
    /// otherwise.
    node_pad: Vec<usize>,
    /// `node_pad` as runs of nodes with a constant stride (the per-step gather).
    node_runs: Vec<GatherRun<1>>,
    /// Scratch of the node gather: sw and u at each node's heave.
    node_sw: Vec<f64>,
    node_u: Vec<f64>,
    /// Scratch: u and sw with a trailing zero; each element's mean total heave.
    pad_u: Vec<f64>,
    pad_sw: Vec<f64>,
    up: Vec<f64>,
    /// Scratch of [`static_solve`](Self::static_solve): the previous round's sets and the
    /// current set's key.
    prev_lifted: Vec<bool>,
    prev_submerged: Vec<bool>,
    key: Vec<u64>,
    /// The factors of K − Σ_S Kf_e for the last few sets S ([`FactorCache`]).
    factors: FactorCache,
    /// Scratch of a factor-cache miss: K − Σ_S Kf_e.
    twin_k: SymBanded,
}

/// How many factorisations [`LiftOff::static_solve`] keeps at most (the most recently used
/// sets). Consecutive samples of a crossing's twin and consecutive rounds of one sample meet
/// the same few sets again and again (the linear answer's set, the converged one, one in
/// between). On the dry-hull cases (`examples/dry_hull.rs`) the rounds that factor fall with
/// the capacity as 1,026 (none kept), 257 (4), 223 (8), 195 (16), 159 (32), 159 (64) and 158
/// (unbounded) for hinged steel at 10 km/h; 4,213, 680, 609, 559, 504, 504, 497 for aluminium.
pub const FACTOR_CACHE_SETS: usize = 32;

/// The memory the cache of one [`LiftOff`] may hold, in bytes: it keeps fewer than
/// [`FACTOR_CACHE_SETS`] factors (at least one) where they are larger than this allows.
pub const FACTOR_CACHE_BYTES: usize = 8 << 20;

/// The capacity of the cache for factors of an n-row matrix of half-bandwidth `bw`: a factor
/// holds L, the two pivot-scaled copies of its band and the inverse pivots, ≈ (3·n·(bw+1) + n)
/// numbers.
fn cache_capacity_for(n: usize, bw: usize) -> usize {
    let factor_bytes = (3 * n * (bw + 1) + n) * std::mem::size_of::<f64>();
    (FACTOR_CACHE_BYTES / factor_bytes.max(1)).clamp(1, FACTOR_CACHE_SETS)
}

#[cfg(test)]
thread_local! {
    /// Test hook: the capacity the next [`LiftOff::new`] on this thread gives its cache
    /// (0: every round factors afresh, the uncached path; `None`: the default).
    pub(crate) static FACTOR_CACHE_CAPACITY: std::cell::Cell<Option<usize>> =
        const { std::cell::Cell::new(None) };
    /// Test hook: the rounds of [`LiftOff::static_solve`] on this thread that took a cached
    /// factor and those that factored, [hits, factorisations].
    pub(crate) static FACTOR_CACHE_STATS: std::cell::Cell<[usize; 2]> =
        const { std::cell::Cell::new([0; 2]) };
}

/// Factorisations of K − Σ_S Kf_e keyed by the set S of elements whose foundation is modified
/// (lifted or submerged: the matrix depends on S alone, the load also on which of the two).
/// The same S builds the same matrix by the same additions in the same order, so a cached
/// factor is bitwise the one a new factorisation would give: the cache changes no result.
/// Most recently used first; a clone starts empty (a cache is never shared between runs).
#[derive(Debug)]
struct FactorCache {
    capacity: usize,
    entries: Vec<(Vec<u64>, BandedCholesky)>,
}

impl Clone for FactorCache {
    fn clone(&self) -> Self {
        Self {
            capacity: self.capacity,
            entries: Vec::new(),
        }
    }
}

impl FactorCache {
    fn new(capacity: usize) -> Self {
        Self {
            capacity,
            entries: Vec::new(),
        }
    }

    /// The cached factor for `key`, moved to the front; `None` if it is not cached.
    fn get(&mut self, key: &[u64]) -> Option<&BandedCholesky> {
        if self.capacity == 0 {
            return None;
        }
        let at = self.entries.iter().position(|(k, _)| k == key)?;
        self.entries[..=at].rotate_right(1);
        Some(&self.entries[0].1)
    }

    /// Make room for a new entry: when the cache is full, the least recently used entry is
    /// taken out (uncached: the one factor held), so that the miss refills its buffers
    /// instead of allocating new ones.
    fn evict(&mut self) -> Option<(Vec<u64>, BandedCholesky)> {
        if self.entries.len() >= self.capacity.max(1) {
            self.entries.pop()
        } else {
            None
        }
    }

    /// Keep `factor` for `key` at the front, in `spare`'s key buffer if given ([`Self::evict`]
    /// made the room), and return it.
    fn insert(
        &mut self,
        key: &[u64],
        spare: Option<Vec<u64>>,
        factor: BandedCholesky,
    ) -> &BandedCholesky {
        let k = match spare {
            Some(mut k) => {
                k.clear();
                k.extend_from_slice(key);
                k
            }
            None => key.to_vec(),
        };
        self.entries.push((k, factor));
        self.entries.rotate_right(1);
        &self.entries[0].1
    }
}

impl LiftOff {
    pub fn new(model: &BridgeModel, buoyancy: BuoyancyModel) -> Self {
        let n = model.vt.n();
        // VT_LOCAL[0] and [3]: heave of node 1 and node 2.
        let heave_pad: Vec<[usize; 2]> = model
            .elements
            .iter()
            .map(|el| [el.vt_idx[0], el.vt_idx[3]].map(|i| i.min(n)))
            .collect();
        let mut node_pad: Vec<usize> = heave_pad.iter().map(|h| h[0]).collect();
        node_pad.extend(heave_pad.last().map(|h| h[1]));
        let chain = heave_pad
            .iter()
            .enumerate()
            .all(|(e, h)| *h == [node_pad[e], node_pad[e + 1]]);
        if !chain {
            node_pad.clear();
        }
        let nn = node_pad.len();
        let node_runs = GatherRun::runs(&node_pad.iter().map(|&i| [i]).collect::<Vec<_>>(), n);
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
            heave_pad,
            node_pad,
            node_runs,
            node_sw: vec![0.0; nn],
            node_u: vec![0.0; nn],
            pad_u: vec![0.0; model.vt.n() + 1],
            pad_sw: vec![0.0; model.vt.n() + 1],
            up: vec![0.0; model.elements.len()],
            prev_lifted: vec![false; model.elements.len()],
            prev_submerged: vec![false; model.elements.len()],
            key: vec![0; model.elements.len().div_ceil(64)],
            factors: FactorCache::new(Self::cache_capacity(model)),
            // Sized on the first miss (a crossing without lift-off never has one).
            twin_k: SymBanded::zeros(0, 0),
        }
    }

    #[cfg(not(test))]
    fn cache_capacity(model: &BridgeModel) -> usize {
        cache_capacity_for(model.vt.k.n(), model.vt.k.bandwidth())
    }

    #[cfg(test)]
    fn cache_capacity(model: &BridgeModel) -> usize {
        FACTOR_CACHE_CAPACITY
            .with(|c| c.get())
            .unwrap_or_else(|| cache_capacity_for(model.vt.k.n(), model.vt.k.bandwidth()))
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
        let depth = self.depth;
        let (mut any_lift, mut any_sub) = (false, false);
        if self.node_pad.is_empty() {
            // u and sw copied with a trailing zero that the constrained heaves read: the scan
            // below has no branch per element, and the rare elements in a state are visited
            // in a second pass (in element order, as before, so the excursions are the same).
            let n = u.len();
            self.pad_u[..n].copy_from_slice(u);
            self.pad_sw[..n].copy_from_slice(sw);
            let (pu, ps) = (&self.pad_u[..=n], &self.pad_sw[..=n]);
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
        } else {
            // Each node gathered once, in place (a constrained heave, index u.len(), reads
            // 0), then the same sum per element, ((s₁ + u₁) + s₂) + u₂, and the two tests in
            // loops over contiguous arrays that run in vector lanes.
            let nn = self.node_pad.len();
            let (ns, nu) = (&mut self.node_sw[..nn], &mut self.node_u[..nn]);
            let runs = &self.node_runs;
            crate::fem::banded::simd::dispatch(
                #[inline(always)]
                || {
                    for run in runs {
                        let nodes = run.start..run.start + run.len;
                        run.copy(0, sw, &mut ns[nodes.clone()]);
                        run.copy(0, u, &mut nu[nodes]);
                    }
                },
            );
            let ne = nn - 1;
            let (s1, s2, u1, u2) = (&ns[..ne], &ns[1..], &nu[..ne], &nu[1..]);
            let (up, lifted, submerged) = (
                &mut self.up[..ne],
                &mut self.lifted[..ne],
                &mut self.submerged[..ne],
            );
            crate::fem::banded::simd::dispatch(
                #[inline(always)]
                || {
                    for e in 0..ne {
                        up[e] = 0.5 * (s1[e] + u1[e] + s2[e] + u2[e]);
                    }
                    for (l, &v) in lifted.iter_mut().zip(up.iter()) {
                        *l = v > 0.0;
                    }
                    for (s, &v) in submerged.iter_mut().zip(up.iter()) {
                        *s = v < -depth;
                    }
                    any_lift = lifted.iter().fold(false, |a, &l| a | l);
                    any_sub = submerged
                        .iter()
                        .zip(lifted.iter())
                        .fold(false, |a, (&s, &l)| a | (s & !l));
                },
            );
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
        w_sat(self.submerged[e], self.depth)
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
    /// (f = `load`, K = `model.vt.k`, the matrix of the model this was built for), find the
    /// lifted and submerged sets S and solve
    /// (K − Σ_S Kf_e) u = f + Σ_S Kf_e·(w_sw − w_sat) until the sets no longer change (at most
    /// 30 rounds). Returns the number of rounds taken (0: neither state).
    ///
    /// Each set's factor is kept ([`FactorCache`]): a round whose set was factored before (in
    /// this sample or a recent one) only builds its load and solves; a hit allocates nothing.
    pub fn static_solve(
        &mut self,
        model: &BridgeModel,
        sw: &[f64],
        load: &[f64],
        u: &mut [f64],
    ) -> usize {
        if !self.update(model, sw, u) {
            return 0;
        }
        self.prev_lifted.copy_from_slice(&self.lifted);
        self.prev_submerged.copy_from_slice(&self.submerged);
        for round in 1..=30 {
            self.key.fill(0);
            for (e, (&l, &s)) in self.lifted.iter().zip(&self.submerged).enumerate() {
                self.key[e / 64] |= u64::from(l | s) << (e % 64);
            }
            #[cfg(test)]
            let hit = self.factors.get(&self.key).is_some();
            #[cfg(test)]
            FACTOR_CACHE_STATS.with(|c| {
                let [h, m] = c.get();
                c.set(if hit { [h + 1, m] } else { [h, m + 1] })
            });
            let f = match self.factors.get(&self.key) {
                Some(f) => f,
                None => {
                    let km = &mut self.twin_k;
                    km.copy_from(&model.vt.k);
                    for (e, el) in model.elements.iter().enumerate() {
                        if !self.lifted[e] && !self.submerged[e] {
                            continue;
                        }
                        for (a, &i) in el.vt_idx.iter().enumerate() {
                            if i == usize::MAX {
                                continue;
                            }
                            for (b, &j) in el.vt_idx.iter().enumerate() {
                                if j != usize::MAX && j <= i && el.kf_vt[a][b] != 0.0 {
                                    km.add(i, j, -el.kf_vt[a][b]);
                                }
                            }
                        }
                    }
                    // The whole band, substituted as one chain: a block split or the halves'
                    // columns cost more than they save on a factor used for a few rounds. In
                    // the evicted entry's storage once the cache is full.
                    let (spare_key, f) = match self.factors.evict() {
                        Some((k, mut f)) => (Some(k), f.refill_one_chain(km).map(|()| f)),
                        None => (None, BandedCholesky::factor_one_chain(km)),
                    };
                    let Ok(f) = f else {
                        // A part floats free of both shores and the water: keep the linear
                        // answer, which the lift warning then flags. (The evicted entry is
                        // gone: the cache only saves work, it never changes a factor.)
                        return round;
                    };
                    self.factors.insert(&self.key, spare_key, f)
                }
            };
            // The load, built in u in the same order as ever: f, then each element's term.
            u.copy_from_slice(load);
            for (e, el) in model.elements.iter().enumerate() {
                if !self.lifted[e] && !self.submerged[e] {
                    continue;
                }
                let s = el.gather_vt(sw);
                let w = w_sat(self.submerged[e], self.depth);
                for (a, &i) in el.vt_idx.iter().enumerate() {
                    if i == usize::MAX {
                        continue;
                    }
                    u[i] += (0..6).map(|b| el.kf_vt[a][b] * (s[b] - w[b])).sum::<f64>();
                }
            }
            f.solve_in_place(u);
            self.update(model, sw, u);
            if self.lifted == self.prev_lifted && self.submerged == self.prev_submerged {
                return round;
            }
            self.prev_lifted.copy_from_slice(&self.lifted);
            self.prev_submerged.copy_from_slice(&self.submerged);
        }
        30
    }
}

/// [`LiftOff::w_sat`] of an element that is submerged or not, for a hull of depth `depth`.
fn w_sat(submerged: bool, depth: f64) -> [f64; 6] {
    if submerged {
        let d = -depth;
        [d, 0.0, 0.0, d, 0.0, 0.0]
    } else {
        [0.0; 6]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::banded::SymBanded;

    /// A 1×1 factor of [v]: its one pivot tells the entries apart.
    fn factor_of(v: f64) -> BandedCholesky {
        let mut m = SymBanded::zeros(1, 0);
        m.add(0, 0, v);
        BandedCholesky::factor(&m).unwrap()
    }

    fn pivot(f: &BandedCholesky) -> f64 {
        let mut x = [1.0];
        f.solve_in_place(&mut x);
        1.0 / x[0]
    }

    /// The scan's node-gather path (a deck of one chain of elements) marks the same elements,
    /// with bitwise the same mean heaves and excursions, as the per-element gather it replaced,
    /// on the hinged and the rigid 84 m bridges (constrained shore heaves read 0) through
    /// lifted, submerged and neutral states; and each mark agrees with the mean heave computed
    /// here from the elements' own DOF indices.
    #[test]
    fn node_gather_scan_is_the_element_scan() {
        for bridge in ["ribbon-84-hinged-steel", "ribbon-84-rigid-steel"] {
            let req = format!(
                r#"{{"bridge": "{bridge}", "vehicles": [{{"mass_t": 50}}], "speed_kmh": 10,
                    "analysis": {{"element_length_m": 1.0}}}}"#
            );
            let p = crate::fem::prepared_from_request(&req);
            let model = &p.model;
            let mut fast = LiftOff::new(model, BuoyancyModel::LiftOff);
            assert!(!fast.node_pad.is_empty(), "{bridge}: a chain of elements");
            let mut slow = fast.clone();
            slow.node_pad.clear();
            let n = model.vt.n();
            let depth = model.bridge.depth_m;
            for k in 0..60 {
                let t = k as f64 * 0.1;
                // Heaves from well out of the water to below the deck along the bridge.
                let u: Vec<f64> = (0..n)
                    .map(|i| 1.5 * depth * ((i as f64) * 0.05 + 0.7 * t).sin())
                    .collect();
                fast.set_time(t);
                slow.set_time(t);
                let (a, b) = (
                    fast.update(model, &p.self_weight, &u),
                    slow.update(model, &p.self_weight, &u),
                );
                assert_eq!(a, b, "{bridge} step {k}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fast.up), bits(&slow.up), "{bridge} step {k}");
                assert_eq!(fast.lifted, slow.lifted, "{bridge} step {k}");
                assert_eq!(fast.submerged, slow.submerged, "{bridge} step {k}");
                assert_eq!((fast.lift, fast.submersion), (slow.lift, slow.submersion));
                for (e, el) in model.elements.iter().enumerate() {
                    let w = |i: usize| {
                        if i == usize::MAX {
                            0.0
                        } else {
                            p.self_weight[i] + u[i]
                        }
                    };
                    let mean = 0.5 * (w(el.vt_idx[0]) + w(el.vt_idx[3]));
                    assert!((mean - fast.up[e]).abs() <= 1e-12, "{bridge} element {e}");
                    assert_eq!(fast.lifted[e], mean > 0.0, "{bridge} element {e}");
                    assert_eq!(fast.submerged[e], mean < -depth, "{bridge} element {e}");
                }
            }
            assert!(fast.lift.is_some() && fast.submersion.is_some(), "{bridge}");
        }
    }

    /// Least recently used out first (handed back for its storage), a hit moves to the front,
    /// capacity 0 never hits, and a clone starts empty.
    #[test]
    fn factor_cache_keeps_the_most_recently_used_sets() {
        let mut c = FactorCache::new(2);
        assert!(c.evict().is_none());
        c.insert(&[1], None, factor_of(1.0));
        assert!(c.evict().is_none());
        c.insert(&[2], None, factor_of(4.0));
        assert_eq!(c.get(&[1]).map(pivot), Some(1.0)); // [1] is now the most recent
        let (k, f) = c.evict().unwrap(); // full: [2] goes
        assert_eq!((k.as_slice(), pivot(&f)), (&[2][..], 4.0));
        c.insert(&[3], Some(k), factor_of(9.0));
        assert!(c.get(&[2]).is_none());
        assert_eq!(c.get(&[1]).map(pivot), Some(1.0));
        assert_eq!(c.get(&[3]).map(pivot), Some(9.0));
        assert_eq!(c.entries.len(), 2);
        assert!(c.clone().get(&[3]).is_none());
        let mut none = FactorCache::new(0);
        none.insert(&[1], None, factor_of(1.0));
        assert!(none.get(&[1]).is_none());
        assert_eq!(
            none.evict().map(|(k, f)| (k, pivot(&f))),
            Some((vec![1], 1.0))
        );
    }

    /// 32 sets for the 84 m bridges' few hundred rows; fewer, never none, for long ones: the
    /// bytes stay within the budget (a factor: 3·n·(b+1) + n numbers of 8 bytes).
    #[test]
    fn factor_cache_capacity_is_bounded_in_bytes() {
        assert_eq!(cache_capacity_for(1_006, 5), FACTOR_CACHE_SETS);
        let n = 20_000;
        let cap = cache_capacity_for(n, 5);
        assert_eq!(cap, (8 << 20) / ((3 * n * 6 + n) * 8));
        assert!(cap * (3 * n * 6 + n) * 8 <= FACTOR_CACHE_BYTES);
        assert_eq!(cache_capacity_for(10_000_000, 5), 1);
    }
}
