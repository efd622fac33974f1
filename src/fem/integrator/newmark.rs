//! Newmark average-acceleration stepping of a structure coupled to moving sprung bodies: the
//! step itself ([`CoupledStepper::step`]: histories, the load, the passes of the active set,
//! the Newmark update) and a change of mass between steps ([`CoupledStepper::change_mass`]).
//!
//! The structure is any linear system `M ü + C u̇ + K u = f` with banded symmetric M and K and
//! Rayleigh damping C = α M + β K; the bodies attach to it through point *contacts*, each a
//! sparse shape row N over the structure's DOFs that changes every step. This module knows
//! nothing of pontoons or water. The bodies' coupling and its Woodbury solve are
//! [`super::coupling`]; the wheels' unilateral contact, [`super::wheels`]. A0 is factored once;
//! the loop allocates nothing.

use crate::fem::banded::{
    BandedCholesky, DenseInverse, FullBand, NotPositiveDefinite, SymBanded, simd,
};
use crate::fem::model::vehicle::Column;

use super::constants::Constants;
use super::coupling::{Bodies, Woodbury, coefficients};
use super::wheels::{Contact, OFF_DECK, Pass, Wheel, active_set_changes};

/// Why a stepper could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepperError {
    #[error(transparent)]
    NotPositiveDefinite(#[from] NotPositiveDefinite),
    /// Its buffers would exceed [`crate::limits`]; nothing was allocated.
    #[error("stepper too large: {0}")]
    TooLarge(String),
}

/// The coupled structure–vehicle stepper.
#[derive(Clone)]
pub struct CoupledStepper {
    pub c: Constants,
    /// Two-sided tyre contact (`WheelContact::Bilateral`, for comparison): no axle separates.
    pub bilateral: bool,
    m: FullBand,
    k: FullBand,
    /// The same M and K in symmetric storage, for a change of mass ([`Self::change_mass`]).
    m_sym: SymBanded,
    k_sym: SymBanded,
    /// Load for the next step that brings arrived mass up to speed ([`Self::change_mass`]).
    impulse: Vec<f64>,
    impulse_pending: bool,
    alpha: f64,
    beta: f64,
    eff: BandedCholesky,
    /// M's factor, for the acceleration consistent with a new mass ([`Self::change_mass`]).
    m_fac: BandedCholesky,
    /// A0 in symmetric storage (what `eff` factors), and the rows a change of mass changed.
    eff_sym: SymBanded,
    changed_rows: Vec<usize>,
    /// A0⁻¹ when the block is small enough (contact solves become axpys), its rows filled as
    /// contacts read them and forgotten at a change of mass.
    eff_inv: Option<DenseInverse>,
    column: Column,
    /// Per vehicle: its body block and the inverse in use.
    bodies: Bodies,
    /// Per axle: the unilateral wheel–deck contact.
    wheels: Vec<Wheel>,
    unsettled_steps: usize,
    // State.
    pub d: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub y: Vec<f64>,
    pub yv: Vec<f64>,
    pub ya: Vec<f64>,
    /// Downward contact force of each axle after the last step [N] (static load when off deck).
    pub contact_force: Vec<f64>,
    // Scratch.
    hm: Vec<f64>,
    hc: Vec<f64>,
    r: Vec<f64>,
    tmp: Vec<f64>,
    hmy: Vec<f64>,
    hcy: Vec<f64>,
    rv: Vec<f64>,
    wv: Vec<f64>,
    woodbury: Woodbury,
    /// The contacts of axles not separated, this pass.
    active: Vec<Contact>,
    /// Per axle: its index in this step's contacts, or `OFF_DECK`.
    row_of: Vec<usize>,
    /// The structure's load of this step before the contacts (kept over the passes).
    r_base: Vec<f64>,
    y_next: Vec<f64>,
}

impl CoupledStepper {
    pub fn new(
        m: &SymBanded,
        k: &SymBanded,
        alpha: f64,
        beta: f64,
        h: f64,
        column: Column,
    ) -> Result<Self, StepperError> {
        let (n, na) = (m.n(), column.axles.len());
        if na > crate::limits::MAX_COLUMN_AXLES
            || (na as u64).saturating_mul(n as u64) > crate::limits::MAX_CONTACT_ENTRIES
        {
            return Err(StepperError::TooLarge(format!(
                "{na} axles on {n} DOFs: at most {} axles and {} axles × DOFs",
                crate::limits::MAX_COLUMN_AXLES,
                crate::limits::MAX_CONTACT_ENTRIES
            )));
        }
        let c = Constants::average_acceleration(h);
        let (ck, cm) = c.effective_coefficients(alpha, beta);
        let eff_m = k.combine(ck, m, cm);
        let eff = BandedCholesky::factor(&eff_m)?;
        let m_fac = BandedCholesky::factor(m)?;
        // Rows of A0⁻¹ are filled as contacts first read them (`solve_pass`).
        let eff_inv = if column.axles.is_empty() {
            None
        } else {
            DenseInverse::lazy(&eff)
        };
        let nb = column.n_body_dofs();
        let bodies = Bodies::new(&c, &column);
        let contact_force = column.axles.iter().map(|a| a.p_static).collect();
        let (m_full, k_full) = FullBand::pair(m, k);
        let mut stepper = Self {
            c,
            bilateral: false,
            m: m_full,
            k: k_full,
            m_sym: m.clone(),
            k_sym: k.clone(),
            impulse: vec![0.0; m.n()],
            impulse_pending: false,
            alpha,
            beta,
            eff,
            m_fac,
            eff_sym: eff_m,
            changed_rows: Vec::new(),
            eff_inv,
            bodies,
            wheels: vec![Wheel::default(); na],
            unsettled_steps: 0,
            d: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            y: vec![0.0; nb],
            yv: vec![0.0; nb],
            ya: vec![0.0; nb],
            contact_force,
            hm: vec![0.0; n],
            hc: vec![0.0; n],
            r: vec![0.0; n],
            tmp: vec![0.0; n],
            hmy: vec![0.0; nb],
            hcy: vec![0.0; nb],
            rv: vec![0.0; nb],
            wv: vec![0.0; nb],
            woodbury: Woodbury::new(n, na),
            active: Vec::with_capacity(na),
            row_of: vec![OFF_DECK; na],
            r_base: vec![0.0; n],
            y_next: vec![0.0; nb],
            column,
        };
        // Compliant wheels on their tyres are eliminated into the body blocks from the start.
        stepper.refresh_body_blocks();
        Ok(stepper)
    }

    pub fn column(&self) -> &Column {
        &self.column
    }

    /// Replace the structure's mass matrix between steps (C = α M + β K follows it), for added
    /// mass that leaves or joins the structure. `arrived[i]` is the diagonal mass that joins at
    /// DOF i. Mass that leaves takes its own momentum with it (v is unchanged). Mass that joins
    /// arrives at rest, so bringing it up to the structure's speed takes the momentum
    /// `arrived[i]·v[i]` from the structure: that impulse is applied as the load
    /// −arrived·v / h over the next step (which the average-acceleration rule integrates to
    /// exactly the impulse) rather than as a velocity jump, which would leave v and a
    /// inconsistent and, through the stiffness-proportional damping, excite the element's
    /// highest modes. The acceleration is made consistent with the new mass: the forces on the
    /// structure at this instant are what they were (the load, K d; the damping's α M v part
    /// follows M), so M_new a_new = M_old a_old − α (M_new − M_old) v. Left as it was, a
    /// section that leaves the water would start its flight with the wet acceleration, a
    /// velocity error of h/2 · g in its first step (`tests/dry_hull.rs` measures the flight and
    /// the re-entry against their closed forms). Refactors A0 and M (banded; cheap): when only
    /// diagonal entries of M change (the added mass of hull going dry or wet), only the rows of
    /// the factors and the entries of M's bands that this can change, bitwise what factoring
    /// and storing afresh give (`tests::change_of_mass_equals_a_fresh_stepper_on_every_preset`).
    /// On an error the stepper is as it was.
    pub fn change_mass(
        &mut self,
        m_new: &SymBanded,
        arrived: &[f64],
    ) -> Result<(), NotPositiveDefinite> {
        let c = self.c;
        let (ck, cm) = c.effective_coefficients(self.alpha, self.beta);
        // M_old a − α M_old v, before M changes (α M_new v is added below).
        let mut rhs = std::mem::take(&mut self.tmp);
        self.m_sym.mul_into(&self.a, &mut rhs);
        self.m_sym.mul_add(self.alpha, &self.v, &mut rhs);
        if self.m_sym.diagonal_changes(m_new, &mut self.changed_rows) {
            let rows = &self.changed_rows;
            self.eff_sym
                .recombine_diagonal(&self.k_sym, ck, m_new, cm, rows);
            if let Err(e) = self
                .eff
                .update_diagonal(&self.eff_sym, rows)
                .and_then(|_| self.m_fac.update_diagonal(m_new, rows))
            {
                self.eff_sym
                    .recombine_diagonal(&self.k_sym, ck, &self.m_sym, cm, rows);
                self.eff.revert_diagonal(&self.eff_sym, rows);
                self.m_fac.revert_diagonal(&self.m_sym, rows);
                self.tmp = rhs;
                return Err(e);
            }
            self.m.set_diagonal(m_new, rows);
            self.m_sym.copy_diagonal(m_new, rows);
        } else {
            let eff_m = self.k_sym.combine(ck, m_new, cm);
            let eff = BandedCholesky::factor(&eff_m);
            let m_fac = BandedCholesky::factor(m_new);
            let (eff, m_fac) = match (eff, m_fac) {
                (Ok(e), Ok(f)) => (e, f),
                (Err(e), _) | (_, Err(e)) => {
                    self.tmp = rhs;
                    return Err(e);
                }
            };
            self.eff = eff;
            self.m_fac = m_fac;
            self.eff_sym = eff_m;
            self.m = FullBand::repair(m_new, &self.k_sym, &mut self.k);
            self.m_sym.clone_from(m_new);
        }
        self.m_sym.mul_add(-self.alpha, &self.v, &mut rhs);
        self.m_fac.solve_in_place(&mut rhs);
        std::mem::swap(&mut self.a, &mut rhs);
        self.tmp = rhs;
        // The explicit inverse's rows are stale; each is solved again from the new factor
        // when a contact first reads it (`solve_pass`), which is the rows under the column,
        // not all n.
        if let Some(inv) = &mut self.eff_inv {
            inv.forget();
        }
        self.impulse_pending = false;
        for (i, (&m, &v)) in arrived.iter().zip(&self.v).enumerate() {
            self.impulse[i] = -m * v / c.h;
            self.impulse_pending |= m != 0.0;
        }
        Ok(())
    }

    /// The wheels: which axles are off the deck (or the ground) and where their unsprung
    /// masses are.
    pub fn wheels(&self) -> &[Wheel] {
        &self.wheels
    }

    /// Steps whose wheel–deck active set had not settled within
    /// `limits::MAX_CONTACT_PASSES` passes.
    pub fn unsettled_steps(&self) -> usize {
        self.unsettled_steps
    }

    /// Each vehicle's body block inverse with its wheels, as they now are, eliminated into it.
    fn refresh_body_blocks(&mut self) {
        self.bodies.refresh(&self.c, &self.column, &self.wheels);
    }

    /// The last pass checked against the unilateral contact ([`active_set_changes`]).
    fn active_set_changes(&mut self, contacts: &[Contact], apply: bool) -> bool {
        let pass = Pass {
            c: self.c,
            axles: &self.column.axles,
            row_of: &self.row_of,
            contacts,
            d: &self.d,
            v: &self.v,
            a: &self.a,
            d_next: &self.r,
            y: &self.y,
            yv: &self.yv,
            ya: &self.ya,
            y_next: &self.y_next,
            bilateral: self.bilateral,
        };
        active_set_changes(&mut self.wheels, &pass, apply)
    }

    /// Advance one step with the axles in `contacts` over the deck and an optional external
    /// load on the structure (at the new time). Axles not in `contacts` stand on rigid ground.
    ///
    /// The wheel–deck contact is unilateral: the step is solved with the present active set;
    /// an axle in contact whose contact force at the end of the step would be negative
    /// separates (its unsprung mass then flies under gravity and its suspension, from the deck
    /// point's state at the start of the step), and a separated axle whose gap would close
    /// lands (perfectly inelastic: the tyre is rigid, the unsprung mass joins the deck point,
    /// and the relative momentum μ·(ẇ − N·u̇) is handed to the deck as a load over the step, as
    /// [`Self::change_mass`] does for arriving water); then the step is solved again. Each axle
    /// changes state at most once per step, at most `limits::MAX_CONTACT_PASSES` passes.
    pub fn step(&mut self, contacts: &[Contact], f_ext: Option<&[f64]>) {
        let c = self.c;
        let n = self.d.len();
        // Histories.
        let alpha = self.alpha;
        // Element-wise (AVX2 where the CPU has it: the same operations per entry).
        simd::dispatch(
            #[inline(always)]
            || {
                for (((hm, hc), tmp), ((d, v), a)) in self
                    .hm
                    .iter_mut()
                    .zip(self.hc.iter_mut())
                    .zip(self.tmp.iter_mut())
                    .zip(self.d.iter().zip(&self.v).zip(&self.a))
                {
                    *hm = c.a3.mul_add(*a, c.a2.mul_add(*v, c.a0 * d));
                    *hc = c.a5.mul_add(*a, c.a4.mul_add(*v, c.a1 * d));
                    *tmp = alpha.mul_add(*hc, *hm);
                }
            },
        );
        for i in 0..self.y.len() {
            self.hmy[i] = c.a0 * self.y[i] + c.a2 * self.yv[i] + c.a3 * self.ya[i];
            self.hcy[i] = c.a1 * self.y[i] + c.a4 * self.yv[i] + c.a5 * self.ya[i];
        }
        // r_b = M (hm + α hc) + β K hc + f_ext.
        FullBand::mul2_into(
            &self.m,
            1.0,
            &self.tmp,
            &self.k,
            self.beta,
            &self.hc,
            &mut self.r_base,
        );
        if let Some(f) = f_ext {
            for i in 0..n {
                self.r_base[i] += f[i];
            }
        }
        if self.impulse_pending {
            for i in 0..n {
                self.r_base[i] += self.impulse[i];
            }
            self.impulse_pending = false;
        }
        self.row_of.fill(OFF_DECK);
        for (i, ct) in contacts.iter().enumerate() {
            self.row_of[ct.axle] = i;
        }
        for wh in self.wheels.iter_mut() {
            wh.lifted = false;
            wh.landed = None;
            wh.locked = false;
        }
        let mut pass = 1;
        self.solve_pass(contacts);
        while self.active_set_changes(contacts, pass < crate::limits::MAX_CONTACT_PASSES) {
            if pass == crate::limits::MAX_CONTACT_PASSES {
                self.unsettled_steps += 1;
                break;
            }
            self.refresh_body_blocks();
            self.solve_pass(contacts);
            pass += 1;
        }
        self.commit();
    }

    /// One solve of the step with the present active set: d_{n+1} into `r`, the bodies into
    /// `y_next`, each free or tyre-borne wheel into its `w_next`.
    fn solve_pass(&mut self, contacts: &[Contact]) {
        let c = self.c;
        let mut active = std::mem::take(&mut self.active);
        active.clear();
        active.extend(
            contacts
                .iter()
                .filter(|ct| !self.wheels[ct.axle].separated)
                .copied(),
        );
        self.r.copy_from_slice(&self.r_base);
        // r_v = M_v hm_y + Σ_j g_j c_j (g_j·hc_y − hc_w,j), hc_w the wheel's own history (the
        // deck point's under a rigid tyre, 0 on the ground).
        for i in 0..self.y.len() {
            self.rv[i] = self.column.body_mass[i] * self.hmy[i];
        }
        for j in 0..self.column.axles.len() {
            let ax = self.column.axles[j];
            if ax.ndof > 0 && ax.c != 0.0 {
                let rel = ax.c * ax.body_disp(&self.hcy);
                for i in 0..ax.ndof {
                    self.rv[ax.dof0 + i] += ax.g[i] * rel;
                }
            }
        }
        for ct in &active {
            let ax = self.column.axles[ct.axle];
            if ax.compliant() {
                continue;
            }
            let nhc = ct.row.dot(&self.hc);
            if ax.ndof > 0 && ax.c != 0.0 {
                for i in 0..ax.ndof {
                    self.rv[ax.dof0 + i] -= ax.g[i] * ax.c * nhc;
                }
            }
            // Bridge load: −N [P − μ N·hm + c (g·hc_y − N·hc)], and a landing's impulse.
            let mut load =
                ax.p_static - ax.mu * ct.row.dot(&self.hm) + ax.c * (ax.body_disp(&self.hcy) - nhc);
            if let Some(l) = self.wheels[ct.axle].landed {
                load += l.impulse_ns / c.h;
            }
            ct.row.axpy(-load, &mut self.r);
        }
        // Wheels with their own DOF, eliminated into the body block (`Bodies::refresh`) and
        // its load:
        // - free: (a0 μ + α) w − α g·y = R_w, R_w = −P + μ hm_w + c (hc_w − g·hc_y);
        // - on a compliant tyre: (a0 μ + α + α_t) w − α g·y − α_t s = R_w, R_w = μ hm_w +
        //   c (hc_w − g·hc_y) + c_t (hc_w − N·hc) (s the deck point, N·hc its history; 0 on the
        //   ground), whose deck part loads the deck with −N (P + c_t (hc_w − N·hc) − α_t R_w / b).
        for j in 0..self.column.axles.len() {
            let ax = self.column.axles[j];
            let (separated, row) = (self.wheels[j].separated, self.row_of[j]);
            if !separated && !ax.compliant() {
                continue;
            }
            let wh = &mut self.wheels[j];
            let hm_w = c.a0 * wh.w + c.a2 * wh.wv + c.a3 * wh.wa;
            let hc_w = c.a1 * wh.w + c.a4 * wh.wv + c.a5 * wh.wa;
            let al = ax.k + c.a1 * ax.c;
            let suspension = ax.mu * hm_w + ax.c * (hc_w - ax.body_disp(&self.hcy));
            let b = if separated {
                wh.rhs = -ax.p_static + suspension;
                c.a0 * ax.mu + al
            } else {
                let at = ax.kt + c.a1 * ax.ct;
                let s_hc = match row {
                    OFF_DECK => 0.0,
                    i => contacts[i].row.dot(&self.hc),
                };
                wh.rhs = suspension + ax.ct * (hc_w - s_hc);
                let b = c.a0 * ax.mu + al + at;
                if row != OFF_DECK {
                    let load = ax.p_static + ax.ct * (hc_w - s_hc) - at * wh.rhs / b;
                    contacts[row].row.axpy(-load, &mut self.r);
                }
                b
            };
            for i in 0..ax.ndof {
                self.rv[ax.dof0 + i] += ax.g[i] * (al * wh.rhs / b - ax.c * hc_w);
            }
        }
        let mut wv = std::mem::take(&mut self.wv);
        self.bodies.apply_inv(&self.column, &self.rv, &mut wv);
        for ct in &active {
            let ax = self.column.axles[ct.axle];
            if ax.ndof > 0 {
                let (_, kappa) = coefficients(&c, &ax);
                ct.row.axpy(kappa * ax.body_disp(&wv), &mut self.r);
            }
        }
        // y0 = A0⁻¹ r.
        let mut y0 = std::mem::take(&mut self.r);
        self.eff.solve_in_place(&mut y0);
        let (column, bodies) = (&self.column, &self.bodies);
        self.woodbury.correct(
            &self.eff,
            &mut self.eff_inv,
            &active,
            |axle| coefficients(&c, &column.axles[axle]),
            |j, k| bodies.q(column, j, k),
            &mut y0,
        );
        // y0 now holds d_{n+1}. Bodies: y = w_v + A_vv⁻¹ Σ κ_j g_j (N_j·d).
        for i in 0..self.rv.len() {
            self.rv[i] = 0.0;
        }
        for ct in &active {
            let ax = self.column.axles[ct.axle];
            if ax.ndof > 0 {
                let nd = ct.row.dot(&y0);
                let (_, kappa) = coefficients(&c, &ax);
                for i in 0..ax.ndof {
                    self.rv[ax.dof0 + i] += kappa * ax.g[i] * nd;
                }
            }
        }
        let mut ynew = std::mem::take(&mut self.y_next);
        self.bodies.apply_inv(&self.column, &self.rv, &mut ynew);
        for i in 0..ynew.len() {
            ynew[i] += wv[i];
        }
        for j in 0..self.column.axles.len() {
            let ax = self.column.axles[j];
            let wh = &mut self.wheels[j];
            let al = ax.k + c.a1 * ax.c;
            if wh.separated {
                wh.w_next = (wh.rhs + al * ax.body_disp(&ynew)) / (c.a0 * ax.mu + al);
            } else if ax.compliant() {
                let at = ax.kt + c.a1 * ax.ct;
                let s = match self.row_of[j] {
                    OFF_DECK => 0.0,
                    i => contacts[i].row.dot(&y0),
                };
                wh.w_next = (wh.rhs + al * ax.body_disp(&ynew) + at * s) / (c.a0 * ax.mu + al + at);
            }
        }
        self.y_next = ynew;
        self.r = y0;
        self.wv = wv;
        self.active = active;
    }

    /// Accept the last solve: Newmark updates of the structure, the bodies and the wheels that
    /// have a DOF of their own (free, or on a compliant tyre); the contact forces.
    fn commit(&mut self) {
        let c = self.c;
        let y0 = &mut self.r;
        simd::dispatch(
            #[inline(always)]
            || {
                for ((dn, d), (v, a)) in y0
                    .iter()
                    .zip(&self.d)
                    .zip(self.v.iter_mut().zip(self.a.iter_mut()))
                {
                    let an = (-c.a3).mul_add(*a, (-c.a2).mul_add(*v, c.a0 * (dn - d)));
                    *v += c.a7.mul_add(an, c.a6 * *a);
                    *a = an;
                }
            },
        );
        std::mem::swap(&mut self.d, y0);
        for i in 0..self.y.len() {
            let an = c.a0 * (self.y_next[i] - self.y[i]) - c.a2 * self.yv[i] - c.a3 * self.ya[i];
            self.yv[i] += c.a6 * self.ya[i] + c.a7 * an;
            self.ya[i] = an;
        }
        std::mem::swap(&mut self.y, &mut self.y_next);
        for (j, wh) in self.wheels.iter_mut().enumerate() {
            let ax = self.column.axles[j];
            if wh.separated || ax.compliant() {
                let an = c.a0 * (wh.w_next - wh.w) - c.a2 * wh.wv - c.a3 * wh.wa;
                wh.wv += c.a6 * wh.wa + c.a7 * an;
                wh.wa = an;
                wh.w = wh.w_next;
            }
            wh.gap = if wh.separated {
                wh.w - wh.surface - ax.tyre_static_deflection()
            } else {
                0.0
            };
            // Off the deck an axle on a rigid tyre reports its static load (the ground is rigid).
            self.contact_force[j] = if wh.separated {
                0.0
            } else if self.row_of[j] == OFF_DECK && !ax.compliant() {
                ax.p_static
            } else {
                wh.force
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::banded::SparseRow;
    use crate::fem::model::{Axle, Body, Vehicle};

    /// A single-DOF oscillator (k, m) released from rest under a step load F: u(t) =
    /// F/k (1 − cos ωt). Average acceleration has no amplitude error and a period error of
    /// (ωh)²/12, so after ωt = 40 rad at ωh = 0.02 the phase lags by 1.3e-3 rad: the response
    /// stays within 2e-3·F/k of the closed form.
    #[test]
    fn step_load_on_oscillator_matches_closed_form() {
        let (km, mm, f) = (400.0, 1.0, 10.0);
        let mut k = SymBanded::zeros(1, 0);
        k.add(0, 0, km);
        let mut m = SymBanded::zeros(1, 0);
        m.add(0, 0, mm);
        let h = 0.001;
        let col = Column::new(&[], 0.0);
        let mut s = CoupledStepper::new(&m, &k, 0.0, 0.0, h, col).unwrap();
        // Consistent start: a0 = F/m.
        s.a[0] = f / mm;
        let w = (km / mm).sqrt();
        let mut t = 0.0;
        for _ in 0..2000 {
            s.step(&[], Some(&[f]));
            t += h;
            let exact = f / km * (1.0 - (w * t).cos());
            assert!(
                (s.d[0] - exact).abs() < 2e-3 * f / km,
                "t={t}: {} vs {exact}",
                s.d[0]
            );
        }
    }

    /// A sprung mass resting on a stiff single-DOF "deck": the coupled two-DOF system
    /// (deck mass M, stiffness K; body m on spring k) oscillates at the two closed-form
    /// frequencies; here we check the static limit — under its own weight, after the
    /// transient is damped out, the deck settles at −(m+μ)g/K and the contact force equals the weight.
    #[test]
    fn sprung_mass_settles_to_static_equilibrium() {
        let (kd, md) = (1.0e6, 1000.0);
        let mut k = SymBanded::zeros(1, 0);
        k.add(0, 0, kd);
        let mut m = SymBanded::zeros(1, 0);
        m.add(0, 0, md);
        let (mb, mu, ks, cs) = (500.0, 50.0, 2.0e5, 4.0e3);
        let v = Vehicle {
            name: "t".into(),
            body: Body::Bounce { mass_kg: mb },
            axles: vec![Axle {
                offset_m: 0.0,
                unsprung_mass_kg: mu,
                stiffness_n_m: ks,
                damping_ns_m: cs,
                static_load_n: (mb + mu) * 9.81,
            }],
            class_id: None,
            width_m: None,
        };
        let col = Column::new(&[v], 0.0);
        let mut s = CoupledStepper::new(&m, &k, 2.0, 0.001, 0.002, col).unwrap();
        let mut row = SparseRow::default();
        row.push(0, 1.0);
        let ct = [Contact { axle: 0, row }];
        for _ in 0..20000 {
            s.step(&ct, None);
        }
        let w = (mb + mu) * 9.81;
        assert!((s.d[0] + w / kd).abs() < 1e-6 * w / kd);
        assert!((s.contact_force[0] - w).abs() < 1e-6 * w);
        // The body follows the deck down: spring unstretched relative to its static state.
        assert!((s.y[0] - s.d[0]).abs() < 1e-9);
    }

    /// Added mass leaving and re-joining a one-DOF structure (M_s + m_a on a spring k), against
    /// closed forms: while the added mass is on, the free vibration has ω = √(k/(M_s + m_a));
    /// once it leaves (at the instant of largest velocity, v unchanged: the water keeps its own
    /// momentum) the structure oscillates at ω_dry = √(k/M_s) with amplitude v_max/ω_dry. When it
    /// re-joins at rest the velocity drops as in a perfectly inelastic impact,
    /// v⁺ = M_s v⁻/(M_s + m_a) (momentum), applied over one step.
    #[test]
    fn added_mass_leaves_and_rejoins_with_momentum() {
        let (ks, ms, ma) = (1.0e4, 10.0, 750.0);
        let mk = |mass: f64| {
            let mut m = SymBanded::zeros(1, 0);
            m.add(0, 0, mass);
            m
        };
        let mut k = SymBanded::zeros(1, 0);
        k.add(0, 0, ks);
        let h = 1e-4;
        let mut s =
            CoupledStepper::new(&mk(ms + ma), &k, 0.0, 0.0, h, Column::new(&[], 0.0)).unwrap();
        // Start at rest at u0 and let go: a quarter period later it passes 0 at full speed.
        let u0 = 0.01;
        s.d[0] = u0;
        s.a[0] = -ks * u0 / (ms + ma);
        let w_wet = (ks / (ms + ma)).sqrt();
        let quarter = (std::f64::consts::FRAC_PI_2 / w_wet / h).round() as usize;
        for _ in 0..quarter {
            s.step(&[], None);
        }
        let v_wet = -u0 * w_wet;
        assert!(
            (s.v[0] - v_wet).abs() < 1e-3 * v_wet.abs(),
            "{} vs {v_wet}",
            s.v[0]
        );
        // Dry: v kept, amplitude v/ω_dry, and the displacement is back at 0 after half a period.
        s.change_mass(&mk(ms), &[0.0]).unwrap();
        let w_dry = (ks / ms).sqrt();
        let (mut peak, mut steps) = (0.0_f64, 0);
        let half = (std::f64::consts::PI / w_dry / h).round() as usize;
        for _ in 0..half {
            s.step(&[], None);
            peak = peak.max(s.d[0].abs());
            steps += 1;
        }
        let amp = v_wet.abs() / w_dry;
        assert!((peak - amp).abs() < 2e-3 * amp, "{peak} vs {amp}");
        assert!(s.d[0].abs() < 5e-3 * amp, "{}", s.d[0]);
        assert_eq!(steps, half);
        // Re-entry at full speed (u ≈ 0): momentum is shared with the water brought up to speed.
        let v_before = s.v[0];
        s.change_mass(&mk(ms + ma), &[ma]).unwrap();
        s.step(&[], None);
        s.step(&[], None);
        let v_after = ms * v_before / (ms + ma);
        // Over two steps the spring changes the velocity by at most k·|u|·2h/(M_s+m_a).
        let tol = ks * (2.0 * amp * w_dry * h) * 2.0 * h / (ms + ma) + 1e-3 * v_after.abs();
        assert!((s.v[0] - v_after).abs() < tol, "{} vs {v_after}", s.v[0]);
    }

    /// What a change of mass leaves in the stepper is what a stepper built afresh on the new
    /// M holds, bitwise: A0 and its factor, M's and K's product bands, M itself. On every
    /// preset bridge with its real matrices, over a series of changes of the dry hull's added
    /// mass (fem/water/wetted.rs) on the diagonal path, one that also changes an off-diagonal entry
    /// (the general path: everything built again) and back. A matrix that is not positive
    /// definite is refused with the error a fresh factorisation gives, on either path, and
    /// leaves the stepper as it was.
    #[test]
    fn change_of_mass_equals_a_fresh_stepper_on_every_preset() {
        use crate::fem::banded::tests::{band_bits, factor_bits, storage, sym_bits};
        let state = |s: &CoupledStepper| {
            [
                factor_bits(&s.eff),
                factor_bits(&s.m_fac),
                sym_bits(&s.eff_sym),
                band_bits(&s.m),
                band_bits(&s.k),
                sym_bits(&s.m_sym),
                sym_bits(&s.k_sym),
            ]
        };
        for (name, p) in crate::fem::each_preset_prepared(|name| {
            format!(
                r#"{{"bridge": "{name}", "vehicles": [{{"vehicle_class": "MLC70T"}}],
                "speed_kmh": 10}}"#
            )
        }) {
            let (vt, h) = (&p.model.vt, 0.01);
            let (alpha, beta) = (p.damping.alpha_m, p.damping.beta_k);
            let fresh = |m: &SymBanded| {
                CoupledStepper::new(m, &vt.k, alpha, beta, h, Column::new(&[], 0.0)).unwrap()
            };
            let mut s = fresh(&vt.m);
            let mut wm = crate::fem::water::wetted::WettedMass::new(&p.model);
            let ne = p.model.elements.len();
            let dry = |r: std::ops::Range<usize>| -> Vec<bool> {
                (0..ne).map(|e| r.contains(&e)).collect()
            };
            let zero = vec![0.0; vt.n()];
            for lifted in [dry(ne / 4..ne / 4 + 5), dry(ne / 4 + 3..ne / 2), dry(0..0)] {
                assert!(wm.follow(&lifted));
                let at = (storage(&s.eff), storage(&s.m_fac));
                s.change_mass(&wm.m, &wm.arrived).unwrap();
                assert_eq!(state(&s), state(&fresh(&wm.m)), "{name}");
                // The diagonal path refactors in the factors' own storage, halves included.
                assert_eq!((storage(&s.eff), storage(&s.m_fac)), at, "{name}");
            }
            // An off-diagonal change (heave–pitch coupling of the first node), then back on the
            // diagonal path.
            let mut coupled = wm.m.clone();
            coupled.add(1, 0, 1.0);
            s.change_mass(&coupled, &zero).unwrap();
            assert_eq!(state(&s), state(&fresh(&coupled)), "{name}");
            s.change_mass(&wm.m, &zero).unwrap();
            assert_eq!(state(&s), state(&fresh(&wm.m)), "{name}");
            // Refused, on both paths, with the fresh factorisation's error; nothing changed.
            let before = state(&s);
            let j = vt.n() / 2;
            for off in [0.0, 1.0] {
                let mut bad = wm.m.clone();
                bad.add(j, j, -1e12);
                bad.add(j + 1, j, off);
                let err = s.change_mass(&bad, &zero).unwrap_err();
                let a0 =
                    vt.k.combine(1.0 + s.c.a1 * beta, &bad, s.c.a0 + s.c.a1 * alpha);
                let expect = BandedCholesky::factor(&a0).unwrap_err();
                assert_eq!(
                    (err.row, err.pivot.to_bits()),
                    (expect.row, expect.pivot.to_bits())
                );
                assert_eq!(state(&s), before, "{name}");
            }
        }
    }
}
