//! One crossing from a validated scenario on a prepared bridge (`prepared`): step the coupled
//! system, solve the same crossing quasi-statically beside it (`statics`), couple the current
//! (`water`), and hand the recorders to the verdict (`verdict`) and the unit shaping
//! (`report`).

use super::integrator::newmark::CoupledStepper;
use super::model::vehicle::Column;
use super::model::{Boat, BuoyancyModel, DryAddedMass, Mode as RunMode, Scenario, WheelContact};
use super::outcome as report;
use super::prepared::{PreparedBridge, default_time_step, numerical, prepare};
use super::record::loads::ElementLoad;
use super::record::recorder::Recorder;
use super::result::*;
use super::statics::Loads;
use super::verdict::wheels::Separations;
use super::water::buoyancy::{Excursion, LiftOff};
use super::water::coupling::{Water, optimise_boat_forces};
use super::water::wetted::WettedMass;
use super::{Control, SolveError, verdict};

/// `Ok` if every value of a response is finite, else the crossing fails as a numerical error
/// (never a GO). The envelope min/max helpers (recorder) pass over NaN without a trace, so
/// every displacement vector that is recorded is checked here: the dynamic states every 64
/// steps and at the end (a NaN persists in the Newmark recursion), each static solve as made.
fn finite(x: &[f64], what: &str) -> Result<(), SolveError> {
    // v·0 is ±0 for a finite v and NaN for NaN or ±∞, and a NaN survives every sum: the sums
    // stay exactly ±0 only if all are finite. Four running sums let the loop run in packed
    // lanes (it runs at every static solve).
    let chunks = x.chunks_exact(4);
    let mut sum: f64 = chunks.remainder().iter().map(|v| v * 0.0).sum();
    let mut acc = [0.0f64; 4];
    for c in chunks {
        for k in 0..4 {
            acc[k] += c[k] * 0.0;
        }
    }
    sum += acc.iter().sum::<f64>();
    if sum == 0.0 {
        Ok(())
    } else {
        Err(SolveError::Numerical(format!("non-finite {what}")))
    }
}

fn stepper_error(e: super::integrator::newmark::StepperError) -> SolveError {
    match e {
        super::integrator::newmark::StepperError::TooLarge(m) => SolveError::Limit(m),
        other => numerical(other),
    }
}

/// Prepare the bridge and run the scenario.
pub fn assess(s: &Scenario, ctl: &Control) -> Result<super::Outcome, SolveError> {
    let p = prepare(&s.bridge, &s.analysis)?;
    assess_prepared(&p, s, ctl)
}

/// Run a scenario on a prepared bridge. Where hull rises out of the water, its added mass
/// leaves with the water and is brought up to speed again on re-entry (`fem/water/wetted.rs`), unless
/// the request pins `analysis.added_mass_when_dry: "kept"` (the thesis' model, for comparison
/// only: docs/scenario.md, *Water contact*, gives the evidence against it).
pub fn assess_prepared(
    p: &PreparedBridge,
    s: &Scenario,
    ctl: &Control,
) -> Result<super::Outcome, SolveError> {
    let dry = s
        .analysis
        .added_mass_when_dry
        .unwrap_or(DryAddedMass::Removed);
    assess_with(p, s, ctl, dry)
}

/// One crossing with the given treatment of the added mass of dry hull.
fn assess_with(
    p: &PreparedBridge,
    s: &Scenario,
    ctl: &Control,
    dry: DryAddedMass,
) -> Result<super::Outcome, SolveError> {
    let model = &p.model;
    let axles: usize = s.vehicles.iter().map(|v| v.axles.len()).sum();
    if axles > crate::limits::MAX_COLUMN_AXLES {
        return Err(SolveError::Limit(format!(
            "{axles} axles in the column; at most {}",
            crate::limits::MAX_COLUMN_AXLES
        )));
    }
    if s.mode == RunMode::Static
        && (s.vehicle_positions_m.len() as u64).saturating_mul(model.nodes_x.len() as u64)
            > crate::limits::MAX_OUTPUT_POINTS_PER_CASE
    {
        return Err(SolveError::Limit(format!(
            "{} placements × {} nodes; at most {} output points",
            s.vehicle_positions_m.len(),
            model.nodes_x.len(),
            crate::limits::MAX_OUTPUT_POINTS_PER_CASE
        )));
    }
    let column = Column::with_tyres(&s.vehicles, s.spacing_m, s.analysis.tyre);
    let water = s.current.as_ref().map(|c| {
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
    if s.mode == RunMode::Static {
        let r = solve_static(p, s, ctl, &column, water)?;
        return Ok(outcome(p, s, dry, r));
    }
    let mut c = Crossing::new(p, s, column, water)?;
    // Added mass follows the wetted hull (fem/water/wetted.rs).
    let mut wetted = (dry == DryAddedMass::Removed
        && s.analysis.buoyancy == BuoyancyModel::LiftOff)
        .then(|| WettedMass::new(model));
    c.run(p, s, ctl, wetted.as_mut())?;
    let r = c.finish(ctl, wetted.as_ref().map_or(0, |w| w.changes))?;
    Ok(outcome(p, s, dry, r))
}

/// What the verdict and the report read of a finished run, static or dynamic.
struct Responses {
    /// The static solves' lift-off (its excursions).
    lift: LiftOff,
    static_rec: Recorder,
    dyn_rec: Recorder,
    water: Option<Water>,
    histories: Histories,
    placements: Vec<Placement>,
    max_acc: Option<f64>,
    min_contact: Option<f64>,
    time_step: Option<f64>,
    steps: usize,
    duration: Option<f64>,
    ever_lifted: bool,
    mass_changes: usize,
    /// The dynamic state's furthest lift and submersion.
    dyn_states: (Option<Excursion>, Option<Excursion>),
    separations: Option<Separations>,
    unsettled_steps: usize,
}

/// The static placements (or the current-only study at rest).
fn solve_static(
    p: &PreparedBridge,
    s: &Scenario,
    ctl: &Control,
    column: &Column,
    mut water: Option<Water>,
) -> Result<Responses, SolveError> {
    let model = &p.model;
    let n = model.vt.n();
    let mut loads = Loads::new(column.axles.len());
    let mut lift = LiftOff::new(model, s.analysis.buoyancy);
    let mut f_scratch = vec![0.0; n];
    let mut u_static = vec![0.0; n];
    let mut static_rec = Recorder::new(model);
    let mut placements = Vec::new();
    let steps = if s.vehicles.is_empty() {
        // Current-only study: the bridge at rest under its self-weight, current and boats.
        let w = water
            .as_mut()
            .expect("validation: a current-only study has a current");
        u_static.fill(0.0);
        w.static_response(p, &mut u_static);
        finite(&u_static, "static displacement")?;
        finite(&w.u_lat, "static lateral displacement")?;
        static_rec.record_with_torque(model, &u_static, &[], Some(&w.statics.t_torsion), 0.0);
        w.rec.record(model, &w.u_lat, &w.statics.q_lateral);
        1
    } else {
        for (k, &x) in s.vehicle_positions_m.iter().enumerate() {
            loads.place(model, column, x, s.eccentricity_m);
            loads.solve_static_lifting(p, column, &mut lift, &mut f_scratch, &mut u_static);
            let torque = match water.as_mut() {
                Some(w) => {
                    w.static_response(p, &mut u_static);
                    finite(&w.u_lat, "static lateral displacement")?;
                    w.rec.record(model, &w.u_lat, &w.statics.q_lateral);
                    Some(w.statics.t_torsion.as_slice())
                }
                None => None,
            };
            finite(&u_static, "static displacement")?;
            let mut one = Recorder::new(model);
            one.record_with_torque(model, &u_static, &loads.static_loads, torque, 0.0);
            static_rec.record_with_torque(model, &u_static, &loads.static_loads, torque, k as f64);
            placements.push(report::placement(p, x, &one));
            if ctl.cancelled() {
                return Err(SolveError::Cancelled);
            }
        }
        s.vehicle_positions_m.len()
    };
    Ok(Responses {
        lift,
        static_rec,
        dyn_rec: Recorder::new(model),
        water,
        histories: Histories::default(),
        placements,
        max_acc: None,
        min_contact: None,
        time_step: None,
        steps,
        duration: None,
        ever_lifted: false,
        mass_changes: 0,
        dyn_states: (None, None),
        separations: None,
        unsettled_steps: 0,
    })
}

/// A dynamic crossing: its constants and the whole state of its time loop. Step `i` reads
/// nothing else (but the prepared bridge and the scenario). The added mass that follows the
/// wetted hull is kept outside (`run`'s `wetted`): a run without it never changes mass.
struct Crossing {
    column: Column,
    v: f64,
    h: f64,
    nsteps: usize,
    /// History samples every `stride` steps.
    stride: usize,
    report_every: usize,
    /// The static twin is smooth in the load position: sampled every 1/8 element.
    static_stride: usize,
    mid_dof: Option<usize>,
    bounce_dofs: Vec<usize>,
    /// The step being run (if `begun`) or to run next, 1-based.
    next: usize,
    /// Step `next` is begun: its loads are placed and the lift-off updated from the shape at t.
    begun: bool,
    /// Whether some hull is out of the water at the start of step `next` (when begun).
    lifted_now: bool,
    ever_lifted: bool,
    loads: Loads,
    /// The static twin's lift-off.
    lift: LiftOff,
    f_scratch: Vec<f64>,
    u_static: Vec<f64>,
    static_rec: Recorder,
    dyn_rec: Recorder,
    histories: Histories,
    max_acc: Option<f64>,
    min_contact: Option<f64>,
    water: Option<Water>,
    stepper: CoupledStepper,
    /// The lateral block, stepped only when a current loads it.
    lat_stepper: Option<CoupledStepper>,
    /// Lift-off correction for the dynamic state (explicit, from the shape at t).
    dyn_lift: LiftOff,
    f_vt: Vec<f64>,
    seps: Separations,
}

impl Crossing {
    fn new(
        p: &PreparedBridge,
        s: &Scenario,
        column: Column,
        mut water: Option<Water>,
    ) -> Result<Self, SolveError> {
        let model = &p.model;
        let n = model.vt.n();
        let v = s.speed_ms;
        let h = s
            .analysis
            .time_step_s
            .unwrap_or_else(|| default_time_step(p, &column, v));
        let total = (model.length() + column.length_m) / v + s.analysis.tail_s;
        let nsteps_f = (total / h).ceil();
        if !(nsteps_f.is_finite()
            && nsteps_f >= 1.0
            && nsteps_f <= crate::limits::MAX_STEPS_PER_CASE as f64)
        {
            return Err(SolveError::Limit(format!(
                "{nsteps_f} time steps of {h} s; at most {} per case",
                crate::limits::MAX_STEPS_PER_CASE
            )));
        }
        let nsteps = nsteps_f as usize;
        let mut stepper = CoupledStepper::new(
            &model.vt.m,
            &model.vt.k,
            p.damping.alpha_m,
            p.damping.beta_k,
            h,
            column.clone(),
        )
        .map_err(stepper_error)?;
        stepper.bilateral = s.analysis.wheel_contact == WheelContact::Bilateral;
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
                .map_err(stepper_error)?,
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
        let mid = model.midspan_node();
        let bounce_dofs = column
            .vehicle_dofs
            .iter()
            .filter(|(_, nd)| *nd > 0)
            .map(|(d0, _)| *d0)
            .collect();
        Ok(Self {
            v,
            h,
            nsteps,
            stride: nsteps.div_ceil(2000).max(1),
            report_every: (nsteps / 100).max(1),
            static_stride: ((model.element_length / 8.0 / (v * h)).floor() as usize).max(1),
            mid_dof: model.node_dofs[mid][super::model::element::dof::UY],
            bounce_dofs,
            next: 1,
            begun: false,
            lifted_now: false,
            ever_lifted: false,
            loads: Loads::new(column.axles.len()),
            lift: LiftOff::new(model, s.analysis.buoyancy),
            f_scratch: vec![0.0; n],
            u_static: vec![0.0; n],
            static_rec: Recorder::new(model),
            dyn_rec: Recorder::new(model),
            histories: Histories::default(),
            max_acc: None,
            min_contact: None,
            water,
            stepper,
            lat_stepper,
            dyn_lift: LiftOff::new(model, s.analysis.buoyancy),
            f_vt: vec![0.0; n],
            seps: Separations::new(&column),
            column,
        })
    }

    /// Step to the end. With `wetted`, the added mass follows the wetted hull.
    fn run(
        &mut self,
        p: &PreparedBridge,
        s: &Scenario,
        ctl: &Control,
        mut wetted: Option<&mut WettedMass>,
    ) -> Result<(), SolveError> {
        loop {
            if !self.begun {
                if self.next > self.nsteps {
                    return Ok(());
                }
                self.begin(p, s);
                // Added mass follows the wetted hull (fem/water/wetted.rs), from the shape at t.
                if let Some(wm) = wetted.as_deref_mut()
                    && (self.dyn_lift.any_lifted() || wm.any_dry())
                    && wm.follow(self.dyn_lift.lifted())
                {
                    self.stepper
                        .change_mass(&wm.m, &wm.arrived)
                        .map_err(numerical)?;
                }
            }
            self.end(p, ctl)?;
        }
    }

    /// Start step `next`: place the column at t and update the lift-off from the shape at t − h.
    fn begin(&mut self, p: &PreparedBridge, s: &Scenario) {
        let model = &p.model;
        let t = self.next as f64 * self.h;
        self.loads
            .place(model, &self.column, self.v * t, s.eccentricity_m);
        self.dyn_lift.set_time(t - self.h);
        self.lifted_now = self.dyn_lift.update(model, &p.self_weight, &self.stepper.d);
        self.ever_lifted |= self.dyn_lift.any_lifted();
        self.begun = true;
    }

    /// Finish step `next` (begun): step the coupled system, the quasi-static twin, record.
    fn end(&mut self, p: &PreparedBridge, ctl: &Control) -> Result<(), SolveError> {
        let model = &p.model;
        let (i, h, nsteps) = (self.next, self.h, self.nsteps);
        let t = i as f64 * h;
        let stepper = &mut self.stepper;
        let (loads, dyn_lift, f_vt) = (&mut self.loads, &mut self.dyn_lift, &mut self.f_vt);
        match (self.water.as_mut(), self.lat_stepper.as_mut()) {
            (Some(w), Some(ls)) => {
                // Current loads for t + h from the shape at t (thesis §3.11.4).
                w.dynamic
                    .assemble(model, &stepper.d, &mut w.f_lat, &mut w.f_tor);
                f_vt.copy_from_slice(&w.f_tor);
                if self.lifted_now {
                    dyn_lift.add_correction(model, &p.self_weight, &stepper.d, f_vt);
                }
                stepper.step(&loads.contacts, Some(f_vt));
                ls.step(&[], Some(&w.f_lat));
                w.rec.record(model, &ls.d, &w.dynamic.q_lateral);
            }
            _ => {
                if self.lifted_now {
                    f_vt.fill(0.0);
                    dyn_lift.add_correction(model, &p.self_weight, &stepper.d, f_vt);
                    stepper.step(&loads.contacts, Some(f_vt));
                } else {
                    stepper.step(&loads.contacts, None);
                }
            }
        }
        self.seps
            .observe(t, self.v * t, stepper.wheels(), &stepper.contact_force);
        // Quasi-static twin at the same positions, every `static_stride` steps. It reads the
        // placed loads and its own state only (never the dynamic state), and writes nothing the
        // dynamic step reads: the current's `f_lat` and `f_tor` are overwritten by
        // `dynamic.assemble` before use.
        if i % self.static_stride == 0 || i == nsteps {
            self.lift.set_time(t);
            loads.solve_static_lifting(
                p,
                &self.column,
                &mut self.lift,
                &mut self.f_scratch,
                &mut self.u_static,
            );
            let torque = match self.water.as_mut() {
                Some(w) => {
                    w.static_response(p, &mut self.u_static);
                    Some(w.statics.t_torsion.as_slice())
                }
                None => None,
            };
            finite(&self.u_static, "static displacement")?;
            self.static_rec.record_with_torque(
                model,
                &self.u_static,
                &loads.static_loads,
                torque,
                t,
            );
        }
        // Dynamic loads: actual contact forces.
        loads.dyn_loads.clear();
        for (ct, sl) in loads.contacts.iter().zip(&loads.static_loads) {
            let f = stepper.contact_force[ct.axle];
            loads.dyn_loads.push(ElementLoad {
                force_down_n: f,
                ..*sl
            });
            self.min_contact = Some(self.min_contact.map_or(f, |m: f64| m.min(f)));
        }
        let torque = self.water.as_ref().map(|w| w.dynamic.t_torsion.as_slice());
        self.dyn_rec
            .record_with_torque(model, &stepper.d, &loads.dyn_loads, torque, t);
        let mut step_acc = 0.0f64;
        for &d0 in &self.bounce_dofs {
            let a = stepper.ya[d0].abs();
            step_acc = step_acc.max(a);
            self.max_acc = Some(self.max_acc.map_or(a, |m: f64| m.max(a)));
        }
        if i % self.stride == 0 || i == nsteps {
            let hs = &mut self.histories;
            hs.t_s.push(t);
            hs.vehicle_acceleration_ms2.push(step_acc);
            hs.midspan_deflection_m
                .push(self.mid_dof.map_or(0.0, |k| stepper.d[k]));
            hs.midspan_acceleration_ms2
                .push(self.mid_dof.map_or(0.0, |k| stepper.a[k]));
        }
        if i % self.report_every == 0 {
            ctl.report(i as f64 / nsteps as f64);
        }
        if i % 64 == 0 && ctl.cancelled() {
            return Err(SolveError::Cancelled);
        }
        if i % 64 == 0
            && !(stepper.d.iter().all(|x| x.is_finite())
                && stepper.contact_force.iter().all(|x| x.is_finite())
                && self
                    .lat_stepper
                    .as_ref()
                    .is_none_or(|ls| ls.d.iter().all(|x| x.is_finite())))
        {
            return Err(SolveError::Numerical(format!(
                "non-finite displacement at t = {t:.3} s"
            )));
        }
        self.begun = false;
        self.next += 1;
        Ok(())
    }

    /// The run's responses once every step is done.
    fn finish(mut self, ctl: &Control, mass_changes: usize) -> Result<Responses, SolveError> {
        let stepper = &self.stepper;
        if !stepper
            .d
            .iter()
            .chain(&stepper.contact_force)
            .chain(self.lat_stepper.as_ref().map_or(&[][..], |ls| &ls.d[..]))
            .all(|x| x.is_finite())
        {
            return Err(SolveError::Numerical(
                "non-finite state at the end of the crossing".into(),
            ));
        }
        ctl.report(1.0);
        let duration = self.nsteps as f64 * self.h;
        self.seps.finish(duration, self.v * duration);
        Ok(Responses {
            unsettled_steps: stepper.unsettled_steps(),
            lift: self.lift,
            static_rec: self.static_rec,
            dyn_rec: self.dyn_rec,
            water: self.water,
            histories: self.histories,
            placements: Vec::new(),
            max_acc: self.max_acc,
            min_contact: self.min_contact,
            time_step: Some(self.h),
            steps: self.nsteps,
            duration: Some(duration),
            ever_lifted: self.ever_lifted,
            mass_changes,
            dyn_states: (self.dyn_lift.lift, self.dyn_lift.submersion),
            separations: Some(self.seps),
        })
    }
}

/// The verdict and the result of a finished run.
fn outcome(p: &PreparedBridge, s: &Scenario, dry: DryAddedMass, r: Responses) -> super::Outcome {
    let model = &p.model;
    let mut warnings = p.warnings.clone();
    let Responses {
        lift,
        static_rec,
        dyn_rec,
        water,
        histories,
        placements,
        max_acc,
        min_contact,
        time_step,
        steps,
        duration,
        ever_lifted,
        mass_changes,
        dyn_states,
        separations,
        unsettled_steps,
    } = r;
    // Outside the model's validity no GO is given (`wheels`, `contact::water_states`).
    let mut invalid = super::verdict::wheels::unsettled(unsettled_steps).or_else(|| {
        (s.analysis.wheel_contact == WheelContact::Bilateral)
            .then(|| super::verdict::wheels::pulled(min_contact))
            .flatten()
    });
    if let Some(msg) = &invalid {
        warnings.push(msg.clone());
    }
    let refused = separations.as_ref().and_then(Separations::beyond_limits);
    if let Some(msg) = separations
        .as_ref()
        .and_then(|s| refused.clone().or_else(|| s.summary()))
    {
        warnings.push(msg);
    }
    let dynamic = s.mode == RunMode::Dynamic;
    let (hull_lifted_out, deck_submerged, why) = super::water::validity::water_states(
        model,
        Excursion::merge(dyn_states.0, lift.lift),
        Excursion::merge(dyn_states.1, lift.submersion),
        dynamic,
    );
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
    for (rec, what) in [(&dyn_rec, "dynamic"), (&static_rec, "static")] {
        let lift = rec.lift(model, &p.self_weight);
        if (dynamic || what == "static") && lift.value > 0.0 {
            warnings.push(format!(
                "the bridge rises out of the water at {:.1} m ({what} response, {:.3} m above its unloaded waterline): no buoyancy is counted where the hull is out of the water",
                model.nodes_x[lift.node], lift.value
            ));
        }
    }
    let fb = verdict::freeboard(
        p.self_weight_draft_m,
        model.bridge.depth_m,
        s.freeboard_fraction,
        dynamic.then(|| dyn_rec.edge()),
        static_rec.edge(),
        invalid.as_deref(),
        refused.as_deref(),
        &model.nodes_x,
    );
    report::outcome(
        p,
        s,
        &fb,
        &dyn_rec,
        &static_rec,
        water.as_ref(),
        report::Run {
            time_step_s: time_step,
            steps,
            duration_s: duration,
            histories,
            placements,
            max_vehicle_acceleration_ms2: max_acc,
            min_contact_force_n: min_contact,
            separations,
            warnings,
        },
    )
    .with_water_contact(
        (dynamic
            && s.analysis.buoyancy == BuoyancyModel::LiftOff
            && model.bridge.water_density_kg_m3.is_some())
        .then(|| DryHullEcho {
            used: dry.as_str().into(),
            pinned: s.analysis.added_mass_when_dry.is_some(),
            hull_dry: ever_lifted,
            mass_changes,
        }),
        hull_lifted_out,
        deck_submerged,
    )
}

fn dynamic_speed(s: &Scenario) -> f64 {
    if s.mode == RunMode::Dynamic {
        s.speed_ms
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The envelope helpers pass over NaN (a NaN static displacement would leave the edge
    /// envelope at an earlier, finite value), so `finite` must refuse NaN and both infinities
    /// and pass every finite vector; the refusal is a numerical error, which gives no verdict.
    #[test]
    fn non_finite_responses_are_refused() {
        assert!(finite(&[0.0, -1.5e3, 2.0e-300], "x").is_ok());
        assert!(finite(&[], "x").is_ok());
        assert!(
            finite(
                &[f64::MAX, -f64::MAX, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0],
                "x"
            )
            .is_ok()
        );
        // Every position, in the packed part and in the remainder (9 values: 8 + 1).
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..9 {
                let mut x = vec![0.25; 9];
                x[at] = bad;
                match finite(&x, "static displacement") {
                    Err(SolveError::Numerical(m)) => {
                        assert_eq!(m, "non-finite static displacement")
                    }
                    other => panic!("{bad} at {at}: {other:?}"),
                }
            }
        }
    }
}
