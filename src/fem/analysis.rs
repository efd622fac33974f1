//! One crossing from a validated scenario: prepare the bridge (mesh, self-weight, modes,
//! damping), step the coupled system, solve the same crossing quasi-statically, and collect.

use super::banded::{BandedCholesky, DenseInverse};
use super::buoyancy::{Excursion, LiftOff};
use super::current::CurrentLoads;
use super::mesh::BridgeModel;
use super::modal::{self, Mode};
use super::newmark::{Contact, CoupledStepper};
use super::recorder::{self, ElementLoad, LateralRecorder, Recorder};
use super::result::*;
use super::vehicle::Column;
use super::wetted::WettedMass;
use super::{Control, SolveError};
use crate::scenario::{
    Analysis, Boat, Body, Bridge, BuoyancyModel, Current, DryAddedMass, Mode as RunMode, Scenario,
};

/// Everything about a bridge that every crossing of it can reuse.
#[derive(Debug, Clone)]
pub struct PreparedBridge {
    pub model: BridgeModel,
    /// Cholesky factor of the VT block's stiffness (static solves).
    pub k_factor: BandedCholesky,
    /// K⁻¹ of the VT block when small enough: a static placement is then a few axpys.
    pub k_inv: Option<DenseInverse>,
    /// Cholesky factor of the lateral block's stiffness (current and boats).
    pub lat_factor: BandedCholesky,
    pub vt_modes: Vec<(Mode, &'static str)>,
    pub frequencies: Vec<ModeInfo>,
    pub damping: Damping,
    /// VT displacements under self-weight.
    pub self_weight: Vec<f64>,
    pub self_weight_draft_m: f64,
    pub warnings: Vec<String>,
}

fn numerical(e: impl std::fmt::Display) -> SolveError {
    SolveError::Numerical(e.to_string())
}

/// Mesh the bridge, solve its self-weight, find its lowest modes and Rayleigh coefficients.
pub fn prepare(bridge: &Bridge, analysis: &Analysis) -> Result<PreparedBridge, SolveError> {
    let model = BridgeModel::build(bridge, analysis);
    let k_factor = BandedCholesky::factor(&model.vt.k).map_err(numerical)?;
    let mut self_weight = model.self_weight_load();
    k_factor.solve_in_place(&mut self_weight);
    let self_weight_draft_m = (0..model.nodes_x.len())
        .map(|i| -model.node_value(&self_weight, i, super::element::dof::UY))
        .fold(0.0, f64::max);

    let mut warnings = Vec::new();
    let label = |m: &Mode| -> &'static str {
        let mut mphi = vec![0.0; m.shape.len()];
        model.vt.m.mul_into(&m.shape, &mut mphi);
        let (mut roll, mut all) = (0.0, 0.0);
        for (i, d) in model.vt.dofs.iter().enumerate() {
            let e = m.shape[i] * mphi[i];
            all += e;
            if d.local == super::element::dof::RX {
                roll += e;
            }
        }
        if roll > 0.5 * all {
            "torsional"
        } else {
            "vertical"
        }
    };
    let mut vt_modes = Vec::new();
    for q in [8, 16, 32] {
        let modes = modal::lowest_modes(&k_factor, &model.vt.m, q).map_err(numerical)?;
        vt_modes = modes
            .into_iter()
            .map(|m| {
                let l = label(&m);
                (m, l)
            })
            .collect::<Vec<_>>();
        if vt_modes.iter().filter(|m| m.1 == "vertical").count() >= 2 || q >= model.vt.n() {
            break;
        }
    }
    let lat_factor = BandedCholesky::factor(&model.lateral.k).map_err(numerical)?;
    let lateral = modal::lowest_modes(&lat_factor, &model.lateral.m, 3).map_err(numerical)?;
    let mut frequencies: Vec<ModeInfo> = vt_modes
        .iter()
        .map(|(m, l)| ModeInfo {
            frequency_hz: hz(m.omega),
            kind: l.to_string(),
        })
        .chain(lateral.iter().map(|m| ModeInfo {
            frequency_hz: hz(m.omega),
            kind: "lateral".into(),
        }))
        .collect();
    frequencies.sort_by(|a, b| a.frequency_hz.total_cmp(&b.frequency_hz));

    let vertical: Vec<f64> = vt_modes
        .iter()
        .filter(|m| m.1 == "vertical")
        .map(|m| m.0.omega)
        .collect();
    let xi = analysis.damping_ratio;
    let (w1, w2) = match vertical.as_slice() {
        [a, b, ..] => (*a, *b),
        [a] => {
            warnings
                .push("only one vertical mode found: Rayleigh damping fitted to it alone".into());
            (*a, *a)
        }
        [] => return Err(SolveError::Numerical("no vertical mode found".into())),
    };
    let (alpha_m, beta_k) = if xi > 0.0 {
        modal::rayleigh(xi, w1, w2)
    } else {
        (0.0, 0.0)
    };
    let k_inv = DenseInverse::new(&k_factor);
    Ok(PreparedBridge {
        model,
        k_factor,
        k_inv,
        lat_factor,
        vt_modes,
        frequencies,
        damping: Damping {
            damping_ratio: xi,
            alpha_m,
            beta_k,
            anchor_frequencies_hz: vec![hz(w1), hz(w2)],
        },
        self_weight,
        self_weight_draft_m,
        warnings,
    })
}

fn hz(omega: f64) -> f64 {
    omega / (2.0 * std::f64::consts::PI)
}

/// Prepare the bridge and run the scenario.
pub fn assess(s: &Scenario, ctl: &Control) -> Result<super::Outcome, SolveError> {
    let p = prepare(&s.bridge, &s.analysis)?;
    assess_prepared(&p, s, ctl)
}

/// The time step used when the scenario gives none: 40 steps per period of the fastest motion
/// that matters (the vehicles' body modes, the first six vertical and first two torsional
/// bridge modes), at most
/// 0.01 s, and short enough that an axle never jumps an element.
pub fn default_time_step(p: &PreparedBridge, column: &Column, speed_ms: f64) -> f64 {
    let first = |kind: &str, n: usize| {
        p.vt_modes
            .iter()
            .filter(|m| m.1 == kind)
            .take(n)
            .map(|m| hz(m.0.omega))
            .fold(0.0, f64::max)
    };
    // Roll drives the deck-edge deflection under eccentric loads: its first modes count too.
    let f_bridge = first("vertical", 6).max(first("torsional", 2));
    let f = column.max_body_frequency_hz().max(f_bridge).max(1e-3);
    let mut h = (1.0 / (40.0 * f)).min(0.01);
    if speed_ms > 0.0 {
        h = h.min(p.model.element_length / speed_ms);
    }
    h
}

struct Loads {
    contacts: Vec<Contact>,
    dyn_loads: Vec<ElementLoad>,
    static_loads: Vec<ElementLoad>,
}

impl Loads {
    fn new(n_axles: usize) -> Self {
        Self {
            contacts: Vec::with_capacity(n_axles),
            dyn_loads: Vec::with_capacity(n_axles),
            static_loads: Vec::with_capacity(n_axles),
        }
    }
    /// Place the column with its leading axle at `x_lead`: contacts and static element loads.
    fn place(&mut self, model: &BridgeModel, column: &Column, x_lead: f64, ecc: f64) {
        self.contacts.clear();
        self.static_loads.clear();
        for (j, ax) in column.axles.iter().enumerate() {
            let x = x_lead - ax.behind_lead_m;
            if let Some(l) = recorder::element_load(model, x, ecc, ax.p_static) {
                let row = recorder::block_row(model, l.element, &l.shape);
                self.contacts.push(Contact { axle: j, row });
                self.static_loads.push(l);
            }
        }
    }

    /// The static response with lift-off: the linear answer of [`solve_static`](Self::solve_static),
    /// then, if part of the hull rose out of the water, the active-set solve without its buoyancy.
    fn solve_static_lifting(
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
            lift.static_solve(&p.model, &p.model.vt.k, &p.self_weight, f, u);
            // Record the converged state only, not the active-set iterates.
            (lift.lift, lift.submersion) = seen;
            lift.update(&p.model, &p.self_weight, u);
        }
    }

    /// The static response to the placed axles' static loads, into `u` (linear buoyancy).
    fn solve_static(&mut self, p: &PreparedBridge, column: &Column, u: &mut [f64]) {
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

/// The current's loads and the lateral response, beside the vertical crossing.
struct Water {
    /// Loads on the dynamic state.
    dynamic: CurrentLoads,
    /// Loads on a static state (placements, the quasi-static twin).
    statics: CurrentLoads,
    f_lat: Vec<f64>,
    f_tor: Vec<f64>,
    u_lat: Vec<f64>,
    rec: LateralRecorder,
    echo: CurrentEcho,
    boats: Vec<BoatEcho>,
}

impl Water {
    fn new(p: &PreparedBridge, current: &Current, boats: &[Boat], optimised: bool) -> Self {
        let model = &p.model;
        let loads = CurrentLoads::new(model, current, boats, &p.self_weight);
        let boats = boats
            .iter()
            .map(|b| {
                let node = ((b.position_m / model.element_length).round() as usize)
                    .min(model.nodes_x.len() - 1);
                BoatEcho {
                    position_m: b.position_m,
                    applied_at_m: model.nodes_x[node],
                    force_kn: b.force_n / 1000.0,
                    optimised,
                }
            })
            .collect();
        let echo = CurrentEcho {
            velocity_ms: current.velocity_ms,
            profile: format!("{:?}", current.profile).to_lowercase(),
            channel_width_m: current.channel_width_m,
            drag_coefficient: current.drag_coefficient,
            friction_coefficient: current.friction_coefficient,
            friction_from_reynolds: current.friction_from_reynolds,
            x_m: model.nodes_x.clone(),
            velocity_profile_ms: loads.node_velocity.clone(),
        };
        Self {
            statics: loads.clone(),
            dynamic: loads,
            f_lat: vec![0.0; model.lateral.n()],
            f_tor: vec![0.0; model.vt.n()],
            u_lat: vec![0.0; model.lateral.n()],
            rec: LateralRecorder::new(model),
            echo,
            boats,
        }
    }

    /// Add the static response to the current on the deflected shape `u` (VT, vehicle only) to
    /// `u` (the current's roll), and put the lateral static response in `self.u_lat`.
    fn static_response(&mut self, p: &PreparedBridge, u: &mut [f64]) {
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
        super::newmark::solve_dense_in_place(&mut a, &mut b, m);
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

/// Run a scenario on a prepared bridge. Unless the request pins `added_mass_when_dry` (or
/// chose the linear water), a crossing in which some hull lifted out of the water is solved
/// with the added mass of dry hull both removed and kept, and the worse governs
/// ([`super::contact::worse_of`]).
pub fn assess_prepared(
    p: &PreparedBridge,
    s: &Scenario,
    ctl: &Control,
) -> Result<super::Outcome, SolveError> {
    super::contact::assess_both(p, s, ctl, assess_with)
}

/// One crossing with the given treatment of the added mass of dry hull.
pub(super) fn assess_with(
    p: &PreparedBridge,
    s: &Scenario,
    ctl: &Control,
    dry: DryAddedMass,
) -> Result<super::Outcome, SolveError> {
    let model = &p.model;
    let column = Column::new(&s.vehicles, s.spacing_m);
    let mut warnings = p.warnings.clone();
    let n = model.vt.n();
    let mut loads = Loads::new(column.axles.len());
    let mut lift = LiftOff::new(model, s.analysis.buoyancy);
    let mut f_scratch = vec![0.0; n];
    let mut u_static = vec![0.0; n];
    let mut static_rec = Recorder::new(model);
    let mut dyn_rec = Recorder::new(model);
    let mut histories = Histories::default();
    let mut placements = Vec::new();
    let (mut max_acc, mut min_contact): (Option<f64>, Option<f64>) = (None, None);
    let (time_step, steps, duration);
    let (mut ever_lifted, mut mass_changes) = (false, 0);
    let mut dyn_states = (None, None);
    let mut water = s.current.as_ref().map(|c| {
        let boats: Vec<Boat> = if s.optimise_boat_forces {
            let f = optimise_boat_forces(p, c, &s.boats);
            s.boats
                .iter()
                .zip(f)
                .map(|(b, f)| Boat { force_n: f, ..*b })
                .collect()
        } else {
            s.boats.clone()
        };
        Water::new(p, c, &boats, s.optimise_boat_forces)
    });

    match s.mode {
        RunMode::Static if s.vehicles.is_empty() => {
            // Current-only study: the bridge at rest under its self-weight, current and boats.
            let w = water
                .as_mut()
                .expect("validation: a current-only study has a current");
            u_static.fill(0.0);
            w.static_response(p, &mut u_static);
            static_rec.record_with_torque(model, &u_static, &[], Some(&w.statics.t_torsion), 0.0);
            w.rec.record(model, &w.u_lat, &w.statics.q_lateral);
            time_step = None;
            steps = 1;
            duration = None;
        }
        RunMode::Static => {
            for (k, &x) in s.vehicle_positions_m.iter().enumerate() {
                loads.place(model, &column, x, s.eccentricity_m);
                loads.solve_static_lifting(p, &column, &mut lift, &mut f_scratch, &mut u_static);
                let torque = match water.as_mut() {
                    Some(w) => {
                        w.static_response(p, &mut u_static);
                        w.rec.record(model, &w.u_lat, &w.statics.q_lateral);
                        Some(w.statics.t_torsion.as_slice())
                    }
                    None => None,
                };
                let mut one = Recorder::new(model);
                one.record_with_torque(model, &u_static, &loads.static_loads, torque, 0.0);
                static_rec.record_with_torque(
                    model,
                    &u_static,
                    &loads.static_loads,
                    torque,
                    k as f64,
                );
                placements.push(Placement {
                    leading_axle_m: x,
                    max_deflection_m: one.deflection().value,
                    max_deflection_position_m: model.nodes_x[one.deflection().node],
                    max_moment_knm: one.moment().value / 1000.0,
                    max_moment_position_m: model.nodes_x[one.moment().node],
                    max_edge_deflection_m: one.edge().value,
                    x_m: model.nodes_x.clone(),
                    deflection_m: one.defl_min.clone(),
                    moment_knm: one.m_min.iter().map(|m| m / 1000.0).collect(),
                });
                if ctl.cancelled() {
                    return Err(SolveError::Cancelled);
                }
            }
            time_step = None;
            steps = s.vehicle_positions_m.len();
            duration = None;
        }
        RunMode::Dynamic => {
            let v = s.speed_ms;
            let h = s
                .analysis
                .time_step_s
                .unwrap_or_else(|| default_time_step(p, &column, v));
            let total = (model.length() + column.length_m) / v + s.analysis.tail_s;
            let nsteps = (total / h).ceil() as usize;
            let mut stepper = CoupledStepper::new(
                &model.vt.m,
                &model.vt.k,
                p.damping.alpha_m,
                p.damping.beta_k,
                h,
                column.clone(),
            )
            .map_err(numerical)?;
            // The lateral block, stepped only when a current loads it.
            let mut lat_stepper = match &water {
                Some(_) => Some(
                    CoupledStepper::new(
                        &model.lateral.m,
                        &model.lateral.k,
                        p.damping.alpha_m,
                        p.damping.beta_k,
                        h,
                        Column::new(&[], 0.0),
                    )
                    .map_err(numerical)?,
                ),
                None => None,
            };
            // Before the first vehicle enters, the bridge stands in the current at rest.
            if let (Some(w), Some(ls)) = (water.as_mut(), lat_stepper.as_mut()) {
                let mut u0 = vec![0.0; n];
                w.static_response(p, &mut u0);
                stepper.d.copy_from_slice(&u0);
                ls.d.copy_from_slice(&w.u_lat);
            }
            let stride = nsteps.div_ceil(2000).max(1);
            // Lift-off correction for the dynamic state (explicit, from the shape at t).
            let mut dyn_lift = LiftOff::new(model, s.analysis.buoyancy);
            let mut wetted = (dry == DryAddedMass::Removed
                && s.analysis.buoyancy == BuoyancyModel::LiftOff)
                .then(|| WettedMass::new(model));
            let mut f_vt = vec![0.0; n];
            let mid = model.midspan_node();
            let mid_dof = model.node_dofs[mid][super::element::dof::UY];
            let bounce_dofs: Vec<usize> = column
                .vehicle_dofs
                .iter()
                .filter(|(_, nd)| *nd > 0)
                .map(|(d0, _)| *d0)
                .collect();
            let report_every = (nsteps / 100).max(1);
            // The static twin is smooth in the load position: sample it every 1/8 element.
            let static_stride = ((model.element_length / 8.0 / (v * h)).floor() as usize).max(1);
            for i in 1..=nsteps {
                let t = i as f64 * h;
                loads.place(model, &column, v * t, s.eccentricity_m);
                dyn_lift.set_time(t - h);
                let lifted_now = dyn_lift.update(model, &p.self_weight, &stepper.d);
                ever_lifted |= dyn_lift.any_lifted();
                // Added mass follows the wetted hull (fem/wetted.rs), from the shape at t.
                if let Some(wm) = wetted.as_mut()
                    && (dyn_lift.any_lifted() || wm.any_dry())
                    && wm.follow(dyn_lift.lifted())
                {
                    stepper.change_mass(&wm.m, &wm.arrived).map_err(numerical)?;
                }
                match (water.as_mut(), lat_stepper.as_mut()) {
                    (Some(w), Some(ls)) => {
                        // Current loads for t + h from the shape at t (thesis §3.11.4).
                        w.dynamic
                            .assemble(model, &stepper.d, &mut w.f_lat, &mut w.f_tor);
                        f_vt.copy_from_slice(&w.f_tor);
                        if lifted_now {
                            dyn_lift.add_correction(model, &p.self_weight, &stepper.d, &mut f_vt);
                        }
                        stepper.step(&loads.contacts, Some(&f_vt));
                        ls.step(&[], Some(&w.f_lat));
                        w.rec.record(model, &ls.d, &w.dynamic.q_lateral);
                    }
                    _ => {
                        if lifted_now {
                            f_vt.fill(0.0);
                            dyn_lift.add_correction(model, &p.self_weight, &stepper.d, &mut f_vt);
                            stepper.step(&loads.contacts, Some(&f_vt));
                        } else {
                            stepper.step(&loads.contacts, None);
                        }
                    }
                }
                // Quasi-static twin at the same positions, every `static_stride` steps.
                if i % static_stride == 0 || i == nsteps {
                    lift.set_time(t);
                    loads.solve_static_lifting(
                        p,
                        &column,
                        &mut lift,
                        &mut f_scratch,
                        &mut u_static,
                    );
                    let torque = match water.as_mut() {
                        Some(w) => {
                            w.static_response(p, &mut u_static);
                            Some(w.statics.t_torsion.as_slice())
                        }
                        None => None,
                    };
                    static_rec.record_with_torque(model, &u_static, &loads.static_loads, torque, t);
                }
                // Dynamic loads: actual contact forces.
                loads.dyn_loads.clear();
                for (ct, sl) in loads.contacts.iter().zip(&loads.static_loads) {
                    let f = stepper.contact_force[ct.axle];
                    loads.dyn_loads.push(ElementLoad {
                        force_down_n: f,
                        ..*sl
                    });
                    min_contact = Some(min_contact.map_or(f, |m: f64| m.min(f)));
                }
                let torque = water.as_ref().map(|w| w.dynamic.t_torsion.as_slice());
                dyn_rec.record_with_torque(model, &stepper.d, &loads.dyn_loads, torque, t);
                for &d0 in &bounce_dofs {
                    let a = stepper.ya[d0].abs();
                    max_acc = Some(max_acc.map_or(a, |m: f64| m.max(a)));
                }
                if i % stride == 0 || i == nsteps {
                    histories.t_s.push(t);
                    histories
                        .midspan_deflection_m
                        .push(mid_dof.map_or(0.0, |k| stepper.d[k]));
                    histories
                        .midspan_acceleration_ms2
                        .push(mid_dof.map_or(0.0, |k| stepper.a[k]));
                }
                if i % report_every == 0 {
                    ctl.report(i as f64 / nsteps as f64);
                }
                if i % 64 == 0 && ctl.cancelled() {
                    return Err(SolveError::Cancelled);
                }
                if i % 64 == 0
                    && !(stepper.d.iter().all(|x| x.is_finite())
                        && stepper.contact_force.iter().all(|x| x.is_finite()))
                {
                    return Err(SolveError::Numerical(format!(
                        "non-finite displacement at t = {t:.3} s"
                    )));
                }
            }
            if !stepper
                .d
                .iter()
                .chain(&stepper.contact_force)
                .all(|x| x.is_finite())
            {
                return Err(SolveError::Numerical(
                    "non-finite state at the end of the crossing".into(),
                ));
            }
            ctl.report(1.0);
            mass_changes = wetted.as_ref().map_or(0, |w| w.changes);
            dyn_states = (dyn_lift.lift, dyn_lift.submersion);
            time_step = Some(h);
            steps = nsteps;
            duration = Some(nsteps as f64 * h);
        }
    }

    // Outside the model's validity no GO is given: an axle that would leave the deck lands with
    // an impact the model cannot predict.
    let mut invalid = None;
    if let Some(f) = min_contact
        && f < 0.0
    {
        let msg = format!(
            "an axle would lose contact with the deck (minimum contact force {:.1} kN); the model assumes contact",
            f / 1000.0
        );
        warnings.push(msg.clone());
        invalid = Some(msg);
    }
    let dynamic = s.mode == RunMode::Dynamic;
    let hull_lifted_out = Excursion::merge(dyn_states.0, lift.lift);
    let deck_submerged = Excursion::merge(dyn_states.1, lift.submersion);
    let (hull_lifted_out, deck_submerged, why) =
        super::contact::water_states(model, hull_lifted_out, deck_submerged, dynamic);
    if let Some(why) = why {
        warnings.push(why.clone());
        invalid = Some(match invalid {
            Some(prev) => format!("{prev}; {why}"),
            None => why,
        });
    }
    if let Some(h) = s.analysis.time_step_s
        && dynamic_speed(s) > 0.0
        && h > model.element_length / dynamic_speed(s)
    {
        warnings.push(format!(
            "the time step {h} s lets an axle pass more than one element per step ({:.3} s would not)",
            model.element_length / dynamic_speed(s)
        ));
    }
    let rec_main = if dynamic { &dyn_rec } else { &static_rec };
    for (rec, what) in [(&dyn_rec, "dynamic"), (&static_rec, "static")] {
        let lift = rec.lift(model, &p.self_weight);
        if (dynamic || what == "static") && lift.value > 0.0 {
            warnings.push(format!(
                "the bridge rises out of the water at {:.1} m ({what} response, {:.3} m above its unloaded waterline): no buoyancy is counted where the hull is out of the water",
                model.nodes_x[lift.node], lift.value
            ));
        }
    }

    // Freeboard (thesis §4, the rule): the model's self-weight draft (its largest value
    // anywhere) plus the largest downward deflection at either deck edge over the crossing,
    // dynamic or static, over the depth. Adding the two maxima even where they occur at
    // different nodes is conservative: it is never below the node-by-node total draft.
    let depth = model.bridge.depth_m;
    let (edge_dyn, edge_static) = (dyn_rec.edge(), static_rec.edge());
    let (edge, gov_node, gov_time) = if dynamic && edge_dyn.value >= edge_static.value {
        (edge_dyn.value, edge_dyn.node, Some(edge_dyn.time_s))
    } else {
        (
            edge_static.value,
            edge_static.node,
            if dynamic {
                Some(edge_static.time_s)
            } else {
                None
            },
        )
    };
    let util = (p.self_weight_draft_m + edge) / depth;
    let limit = s.freeboard_fraction;
    let verdict = if util <= limit && util.is_finite() && invalid.is_none() {
        Verdict::Go
    } else {
        Verdict::NoGo
    };
    let gov_x = model.nodes_x[gov_node];
    let mut verdict_reason = format!(
        "self-weight draft {:.3} m + deck-edge deflection {:.3} m (at {:.1} m{}) = {:.1}% of the {:.2} m depth; the limit is {:.0}%",
        p.self_weight_draft_m,
        edge,
        gov_x,
        gov_time.map_or(String::new(), |t| format!(", t = {t:.2} s")),
        util * 100.0,
        depth,
        limit * 100.0
    );
    if let Some(why) = &invalid {
        verdict_reason = format!("NO-GO outside the model's validity: {why}; {verdict_reason}");
    }

    let smax_d = static_rec.deflection().value;
    let smax_m = static_rec.moment().value / 1000.0;
    let ratio = |a: f64, b: f64| if b > 1e-12 { Some(a / b) } else { None };
    let vehicles = s.vehicles.iter().map(echo).collect();
    let t_of = |pk: &recorder::Peak| if dynamic { Some(pk.time_s) } else { None };
    let out = Outcome {
        mode: if dynamic { "dynamic" } else { "static" }.into(),
        bridge: model.bridge.name.clone(),
        verdict,
        freeboard_utilisation: util,
        freeboard_limit: limit,
        freeboard_margin: limit - util,
        governing_position_m: gov_x,
        governing_time_s: gov_time,
        verdict_reason,
        self_weight_draft_m: p.self_weight_draft_m,
        depth_m: depth,
        max_deflection_m: rec_main.deflection().value,
        max_deflection_position_m: model.nodes_x[rec_main.deflection().node],
        max_deflection_time_s: t_of(&rec_main.deflection()),
        static_max_deflection_m: smax_d,
        daf_deflection: if dynamic {
            ratio(dyn_rec.deflection().value, smax_d)
        } else {
            None
        },
        max_edge_deflection_m: rec_main.edge().value,
        max_moment_knm: rec_main.moment().value / 1000.0,
        max_moment_position_m: model.nodes_x[rec_main.moment().node],
        max_moment_time_s: t_of(&rec_main.moment()),
        static_max_moment_knm: smax_m,
        daf_moment: if dynamic {
            ratio(dyn_rec.moment().value / 1000.0, smax_m)
        } else {
            None
        },
        max_shear_kn: rec_main.shear() / 1000.0,
        max_torsion_knm: rec_main.torsion() / 1000.0,
        max_lateral_deflection_m: water.as_ref().map_or(0.0, |w| w.rec.max_deflection()),
        max_lateral_moment_knm: water.as_ref().map_or(0.0, |w| w.rec.max_moment() / 1000.0),
        max_lateral_shear_kn: water.as_ref().map_or(0.0, |w| w.rec.max_shear() / 1000.0),
        lateral_envelope: water.as_ref().map(|w| {
            let k = |v: &Vec<f64>| v.iter().map(|x| x / 1000.0).collect::<Vec<f64>>();
            LateralEnvelope {
                x_m: model.nodes_x.clone(),
                deflection_min_m: w.rec.defl_min.clone(),
                deflection_max_m: w.rec.defl_max.clone(),
                moment_min_knm: k(&w.rec.m_min),
                moment_max_knm: k(&w.rec.m_max),
                shear_min_kn: k(&w.rec.v_min),
                shear_max_kn: k(&w.rec.v_max),
            }
        }),
        current: water.as_ref().map(|w| w.echo.clone()),
        boats: water.as_ref().map(|w| w.boats.clone()).unwrap_or_default(),
        frequencies_hz: p.frequencies.clone(),
        damping: p.damping.clone(),
        max_vehicle_acceleration_ms2: max_acc,
        min_contact_force_kn: min_contact.map(|f| f / 1000.0),
        speed_kmh: if dynamic {
            Some(s.speed_ms * 3.6)
        } else {
            None
        },
        spacing_m: s.spacing_m,
        eccentricity_m: s.eccentricity_m,
        time_step_s: time_step,
        steps,
        duration_s: duration,
        vehicles,
        envelope: rec_main.envelope(model),
        static_envelope: static_rec.envelope(model),
        self_weight_deflection_m: (0..model.nodes_x.len())
            .map(|i| model.node_value(&p.self_weight, i, super::element::dof::UY))
            .collect(),
        histories,
        placements,
        added_mass_when_dry: (dynamic
            && s.analysis.buoyancy == BuoyancyModel::LiftOff
            && model.bridge.water_density_kg_m3.is_some())
        .then(|| DryHullEcho {
            used: dry.as_str().into(),
            pinned: s.analysis.added_mass_when_dry.is_some(),
            hull_dry: ever_lifted,
            mass_changes,
            governing: None,
            removed_utilisation: None,
            kept_utilisation: None,
        }),
        hull_lifted_out,
        deck_submerged,
        warnings,
    };
    Ok(out)
}

fn dynamic_speed(s: &Scenario) -> f64 {
    if s.mode == RunMode::Dynamic {
        s.speed_ms
    } else {
        0.0
    }
}

fn echo(v: &crate::scenario::Vehicle) -> VehicleEcho {
    let (model, body, pitch) = match v.body {
        Body::None => ("force", 0.0, None),
        Body::Bounce { mass_kg } => ("sprung", mass_kg, None),
        Body::Rigid {
            mass_kg,
            pitch_inertia_kgm2,
        } => ("rigid", mass_kg, Some(pitch_inertia_kgm2 / 1000.0)),
    };
    VehicleEcho {
        name: v.name.clone(),
        vehicle_class: v.class_id.clone(),
        model: model.into(),
        total_mass_t: v.total_mass_kg() / 1000.0,
        body_mass_t: body / 1000.0,
        pitch_inertia_tm2: pitch,
        axles: v
            .axles
            .iter()
            .map(|a| AxleEcho {
                offset_m: a.offset_m,
                unsprung_mass_t: a.unsprung_mass_kg / 1000.0,
                stiffness_kn_m: a.stiffness_n_m / 1000.0,
                damping_kns_m: a.damping_ns_m / 1000.0,
                static_load_kn: a.static_load_n / 1000.0,
            })
            .collect(),
    }
}
