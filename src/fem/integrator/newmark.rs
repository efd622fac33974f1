//! Newmark average-acceleration stepping of a structure coupled to moving sprung bodies.
//!
//! The structure is any linear system `M ü + C u̇ + K u = f` with banded symmetric M and K and
//! Rayleigh damping C = α M + β K; the bodies attach to it through point *contacts*, each a
//! sparse shape row N over the structure's DOFs that changes every step. This module knows
//! nothing of pontoons or water.
//!
//! Per step the coupled system (thesis eqs. 3.42/3.46/3.48, generalised to N axles and M
//! vehicles) is
//!
//! ```text
//! [A0 + Σ (μ a0 + α_j) N_j N_jᵀ] d − Σ α_j N_j g_jᵀ y = r_b      A0 = K + a0 M + a1 C
//! [a0 M_v + Σ α_j g_j g_jᵀ]     y − Σ α_j g_j N_jᵀ d = r_v      α_j = k_j + a1 c_j
//! ```
//!
//! The body block is constant and tiny, so it is eliminated exactly; what is left is the
//! constant banded A0 plus a low-rank update U S Uᵀ over the axles on the deck, solved with the
//! Woodbury identity: one banded solve for the load and one per contact, then an m×m system.
//! A0 is factored once; the loop allocates nothing.
//!
//! The wheel–deck contact is one-sided (issue 10, part 4): an axle whose contact force would
//! turn negative separates, its unsprung mass flying on its suspension under gravity (one more
//! DOF per separated axle, eliminated into its vehicle's body block), and lands again when the
//! gap closes. Each step is solved with an active set, re-solved when an axle lifts off or
//! lands (at most `limits::MAX_CONTACT_PASSES` passes). The tyre is rigid, as in the thesis: a
//! landing is a perfectly inelastic impact whose momentum the deck receives over one step, so
//! the landing speed and impulse converge with the time step and the landing force does not
//! (docs/scenario.md, "Wheels that leave the deck").
//!
//! Simplification (as in the thesis' assembled equations): the contact point's convective
//! terms (v·N'·u, v²·N''·u) are neglected; for these bridges they change the contact force by
//! well under 1 %.

use crate::fem::banded::{
    BandedCholesky, DenseInverse, FullBand, NotPositiveDefinite, SymBanded, simd,
};
use crate::fem::model::vehicle::Column;

/// Newmark integration constants (γ = 1/2, β = 1/4: average acceleration, unconditionally
/// stable, no numerical damping).
#[derive(Debug, Clone, Copy)]
pub struct Constants {
    pub h: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
    pub a4: f64,
    pub a5: f64,
    pub a6: f64,
    pub a7: f64,
}

impl Constants {
    /// The effective matrix of a step with Rayleigh damping C = α M + β K:
    /// A0 = K + a0 M + a1 C = (1 + a1 β) K + (a0 + a1 α) M, as the factors of K and M.
    pub fn effective_coefficients(&self, alpha: f64, beta: f64) -> (f64, f64) {
        (1.0 + self.a1 * beta, self.a0 + self.a1 * alpha)
    }
    pub fn average_acceleration(h: f64) -> Self {
        let (gamma, beta) = (0.5, 0.25);
        Self {
            h,
            a0: 1.0 / (beta * h * h),
            a1: gamma / (beta * h),
            a2: 1.0 / (beta * h),
            a3: 1.0 / (2.0 * beta) - 1.0,
            a4: gamma / beta - 1.0,
            a5: h / 2.0 * (gamma / beta - 2.0),
            a6: h * (1.0 - gamma),
            a7: gamma * h,
        }
    }
}

pub use crate::fem::banded::SparseRow;

/// An axle on the deck during this step.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    pub axle: usize,
    pub row: SparseRow,
}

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
    /// Per vehicle: its body block a0 M_v + Σ α g gᵀ over all its axles (row-major 2×2; 1×1
    /// uses [0]) and the inverse in use (separated wheels eliminated into it).
    avv: Vec<[f64; 4]>,
    avv_inv: Vec<[f64; 4]>,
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
    z: Vec<Vec<f64>>,
    hmy: Vec<f64>,
    hcy: Vec<f64>,
    rv: Vec<f64>,
    wv: Vec<f64>,
    small: Vec<f64>,
    rhs: Vec<f64>,
    s_mat: Vec<f64>,
    uy0: Vec<f64>,
    /// Uᵀ A0⁻¹ U over this pass's contacts (m × m).
    utz: Vec<f64>,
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
        let mut avv = Vec::with_capacity(column.vehicle_dofs.len());
        for &(d0, ndof) in &column.vehicle_dofs {
            let mut a = [0.0; 4];
            for i in 0..ndof {
                a[i * 2 + i] += c.a0 * column.body_mass[d0 + i];
            }
            for ax in column
                .axles
                .iter()
                .filter(|x| x.dof0 == d0 && x.ndof == ndof && ndof > 0)
            {
                let al = ax.k + c.a1 * ax.c;
                for i in 0..ndof {
                    for j in 0..ndof {
                        a[i * 2 + j] += al * ax.g[i] * ax.g[j];
                    }
                }
            }
            avv.push(a);
        }
        let avv_inv = vec![[0.0; 4]; avv.len()];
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
            avv,
            avv_inv,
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
            z: vec![vec![0.0; n]; na],
            hmy: vec![0.0; nb],
            hcy: vec![0.0; nb],
            rv: vec![0.0; nb],
            wv: vec![0.0; nb],
            small: vec![0.0; na * na],
            rhs: vec![0.0; na],
            s_mat: vec![0.0; na * na],
            uy0: vec![0.0; na],
            utz: vec![0.0; na * na],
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

    /// out = A_vv⁻¹ r, vehicle by vehicle.
    fn apply_avv_inv(&self, r: &[f64], out: &mut [f64]) {
        for (vi, &(d0, nd)) in self.column.vehicle_dofs.iter().enumerate() {
            let inv = &self.avv_inv[vi];
            match nd {
                0 => {}
                1 => out[d0] = inv[0] * r[d0],
                _ => {
                    let (r0, r1) = (r[d0], r[d0 + 1]);
                    out[d0] = inv[0] * r0 + inv[1] * r1;
                    out[d0 + 1] = inv[2] * r0 + inv[3] * r1;
                }
            }
        }
    }

    /// g_jᵀ A_vv⁻¹ g_k for two axles (zero unless on the same vehicle).
    fn q(&self, j: usize, k: usize) -> f64 {
        let (aj, ak) = (&self.column.axles[j], &self.column.axles[k]);
        if aj.vehicle != ak.vehicle || aj.ndof == 0 {
            return 0.0;
        }
        let inv = &self.avv_inv[aj.vehicle];
        match aj.ndof {
            1 => aj.g[0] * inv[0] * ak.g[0],
            _ => {
                let t0 = inv[0] * ak.g[0] + inv[1] * ak.g[1];
                let t1 = inv[2] * ak.g[0] + inv[3] * ak.g[1];
                aj.g[0] * t0 + aj.g[1] * t1
            }
        }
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

    /// Recompute each vehicle's body block inverse with its wheels eliminated into it: a free
    /// wheel (mass μ, suspension α = k + a1 c to the body) adds α g gᵀ − α² g gᵀ / (a0 μ + α)
    /// instead of α g gᵀ; a wheel on a compliant tyre (α_t = k_t + a1 c_t to the deck point)
    /// α g gᵀ − α² g gᵀ / (a0 μ + α + α_t); a wheel on a rigid tyre in contact rides the deck
    /// point and adds α g gᵀ.
    fn refresh_body_blocks(&mut self) {
        let c = self.c;
        for (vi, &(d0, ndof)) in self.column.vehicle_dofs.iter().enumerate() {
            let mut a = self.avv[vi];
            for (ax, wh) in self.column.axles.iter().zip(&self.wheels) {
                if ax.dof0 != d0 || ax.ndof != ndof || ndof == 0 {
                    continue;
                }
                let al = ax.k + c.a1 * ax.c;
                let b = if wh.separated {
                    c.a0 * ax.mu + al
                } else if ax.compliant() {
                    c.a0 * ax.mu + al + ax.kt + c.a1 * ax.ct
                } else {
                    continue;
                };
                let s = al * al / b;
                for i in 0..ndof {
                    for j in 0..ndof {
                        a[i * 2 + j] -= s * ax.g[i] * ax.g[j];
                    }
                }
            }
            self.avv_inv[vi] = invert_body_block(a, ndof);
        }
    }

    /// An axle in contact's coefficients in the deck's equations once its wheel and body are
    /// eliminated: `(e, κ)`, the deck point's own stiffness e N Nᵀ and the coupling −κ N gᵀ to
    /// its body. A rigid tyre: e = a0 μ + α, κ = α (the unsprung mass moves with the deck
    /// point); a compliant one: e = α_t (a0 μ + α) / b, κ = α_t α / b, b = a0 μ + α + α_t (its
    /// limit for α_t → ∞ is the rigid tyre's).
    fn coupling(&self, ax: &crate::fem::model::vehicle::AxleRt) -> (f64, f64) {
        let c = self.c;
        let al = ax.k + c.a1 * ax.c;
        if ax.compliant() {
            let at = ax.kt + c.a1 * ax.ct;
            let b = c.a0 * ax.mu + al + at;
            (at * (c.a0 * ax.mu + al) / b, at * al / b)
        } else {
            (ax.mu * c.a0 + al, al)
        }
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
        // Wheels with their own DOF, eliminated into the body block (refresh_body_blocks) and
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
        self.apply_avv_inv(&self.rv, &mut wv);
        for ct in &active {
            let ax = self.column.axles[ct.axle];
            if ax.ndof > 0 {
                let (_, kappa) = self.coupling(&ax);
                ct.row.axpy(kappa * ax.body_disp(&wv), &mut self.r);
            }
        }
        // y0 = A0⁻¹ r.
        let mut y0 = std::mem::take(&mut self.r);
        self.eff.solve_in_place(&mut y0);
        // Point forces alone (no unsprung mass, no suspension: `"model": "force"`) make S zero,
        // so the correction below is exactly zero: skip it (and the inverse's rows).
        let coupled = active.iter().any(|ct| {
            let (e, kappa) = self.coupling(&self.column.axles[ct.axle]);
            e != 0.0 || kappa != 0.0
        });
        let m = if coupled { active.len() } else { 0 };
        if let Some(inv) = self.eff_inv.as_mut().filter(|_| coupled) {
            for ct in &active {
                for &i in &ct.row.idx[..ct.row.len] {
                    inv.ensure(&self.eff, i);
                }
            }
        }
        if m > 0 {
            // Z_j = A0⁻¹ N_j (formed only without the explicit inverse, which gives Uᵀ Z and
            // the correction directly).
            if self.eff_inv.is_none() {
                for (jj, ct) in active.iter().enumerate() {
                    let z = &mut self.z[jj];
                    z.fill(0.0);
                    ct.row.axpy(1.0, z);
                    self.eff.solve_in_place(z);
                }
            }
            // S over contacts.
            for (jj, cj) in active.iter().enumerate() {
                let (ej, kj) = self.coupling(&self.column.axles[cj.axle]);
                for (kk, ck) in active.iter().enumerate() {
                    let (_, kk_) = self.coupling(&self.column.axles[ck.axle]);
                    let mut s = -kj * kk_ * self.q(cj.axle, ck.axle);
                    if jj == kk {
                        s += ej;
                    }
                    self.s_mat[jj * m + kk] = s;
                }
                self.uy0[jj] = cj.row.dot(&y0);
            }
            // small = I + S Uᵀ Z ; rhs = S Uᵀ y0.
            // (Each sum in index order, over slices cut to m once, so the loops run without
            // bounds checks.)
            let s_mat = &self.s_mat[..m * m];
            let uy0 = &self.uy0[..m];
            for (rh, srow) in self.rhs[..m].iter_mut().zip(s_mat.chunks_exact(m)) {
                let mut acc = 0.0;
                for (a, b) in srow.iter().zip(uy0) {
                    acc += a * b;
                }
                *rh = acc;
            }
            // P = Uᵀ Z: P_{l,k} = N_l · Z_k = N_l · A0⁻¹ N_k, symmetric because A0⁻¹ is, so
            // each pair is formed once (l ≤ k) and mirrored: half the products, and P exactly
            // symmetric (the two orders differ at round-off only).
            let p = &mut self.utz[..m * m];
            for k in 0..m {
                for l in 0..=k {
                    let v = match &self.eff_inv {
                        Some(inv) => inv.bilinear(&active[l].row, &active[k].row),
                        None => active[l].row.dot(&self.z[k]),
                    };
                    p[l * m + k] = v;
                    p[k * m + l] = v;
                }
            }
            let small = &mut self.small[..m * m];
            // Column kk of P is its row kk.
            for (kk, pcol) in self.utz[..m * m].chunks_exact(m).enumerate() {
                for (jj, srow) in s_mat.chunks_exact(m).enumerate() {
                    let mut s = if jj == kk { 1.0 } else { 0.0 };
                    for (a, b) in srow.iter().zip(pcol) {
                        s += a * b;
                    }
                    small[jj * m + kk] = s;
                }
            }
            solve_dense_in_place(&mut self.small[..m * m], &mut self.rhs[..m], m);
            for jj in 0..m {
                let x = self.rhs[jj];
                if x != 0.0 {
                    match &self.eff_inv {
                        Some(inv) => inv.apply_add(&active[jj].row, -x, &mut y0),
                        None => {
                            for (a, b) in y0.iter_mut().zip(&self.z[jj]) {
                                *a -= x * b;
                            }
                        }
                    }
                }
            }
        }
        // y0 now holds d_{n+1}. Bodies: y = w_v + A_vv⁻¹ Σ κ_j g_j (N_j·d).
        for i in 0..self.rv.len() {
            self.rv[i] = 0.0;
        }
        for ct in &active {
            let ax = self.column.axles[ct.axle];
            if ax.ndof > 0 {
                let nd = ct.row.dot(&y0);
                let (_, kappa) = self.coupling(&ax);
                for i in 0..ax.ndof {
                    self.rv[ax.dof0 + i] += kappa * ax.g[i] * nd;
                }
            }
        }
        let mut ynew = std::mem::take(&mut self.y_next);
        self.apply_avv_inv(&self.rv, &mut ynew);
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

    /// Check the last solve against the unilateral contact: each axle's contact force (in
    /// contact) or gap (separated) at the end of the step, kept for the commit. Returns whether
    /// some axle not yet changed in this step wants to change; with `apply`, changes it.
    ///
    /// On a rigid tyre the contact force is P + μ·s̈ − k·Δ − c·Δ̇ (the unsprung mass moving
    /// with the deck point s, Δ the suspension's stretch), and a landing is an inelastic impact
    /// whose momentum μ·(closing speed) goes to the deck. On a compliant tyre it is the tyre's
    /// force P + k_t·(s − w) + c_t·(ṡ − ẇ); the wheel leaves the deck when it would pull and
    /// lands when its bottom reaches the deck again, w < s + P/k_t, with no impulse: the tyre
    /// compresses from nothing.
    fn active_set_changes(&mut self, contacts: &[Contact], apply: bool) -> bool {
        let c = self.c;
        let next = |dn: f64, d: f64, v: f64, a: f64| {
            let an = c.a0 * (dn - d) - c.a2 * v - c.a3 * a;
            (v + c.a6 * a + c.a7 * an, an)
        };
        let mut changes = false;
        for j in 0..self.column.axles.len() {
            let ax = self.column.axles[j];
            // The surface under the axle: the deck point, or the ground at rest.
            let (s0, sv0, sa0, s1) = match self.row_of[j] {
                OFF_DECK => (0.0, 0.0, 0.0, 0.0),
                i => {
                    let row = &contacts[i].row;
                    (
                        row.dot(&self.d),
                        row.dot(&self.v),
                        row.dot(&self.a),
                        row.dot(&self.r),
                    )
                }
            };
            let (sv1, sa1) = next(s1, s0, sv0, sa0);
            let wh = &mut self.wheels[j];
            wh.surface = s1;
            if !wh.separated {
                wh.force = if ax.compliant() {
                    let (wv1, _) = next(wh.w_next, wh.w, wh.wv, wh.wa);
                    ax.p_static + ax.kt * (s1 - wh.w_next) + ax.ct * (sv1 - wv1)
                } else {
                    let gy = ax.body_disp(&self.y);
                    let gy1 = ax.body_disp(&self.y_next);
                    let (gyv1, _) = next(gy1, gy, ax.body_disp(&self.yv), ax.body_disp(&self.ya));
                    let landing = wh.landed.map_or(0.0, |l| l.impulse_ns / c.h);
                    ax.p_static + ax.mu * sa1 - ax.k * (gy1 - s1) - ax.c * (gyv1 - sv1) + landing
                };
                // A massless point load cannot fly: only an unsprung mass separates.
                if wh.force < 0.0 && ax.mu > 0.0 && !wh.locked && !self.bilateral {
                    changes = true;
                    if apply {
                        wh.separated = true;
                        wh.lifted = true;
                        wh.locked = true;
                        if !ax.compliant() {
                            (wh.w, wh.wv, wh.wa) = (s0, sv0, sa0);
                        }
                    }
                }
            } else {
                wh.force = 0.0;
                let rest = ax.tyre_static_deflection();
                if wh.w_next < s1 + rest && !wh.locked {
                    changes = true;
                    if apply {
                        // The closing speed where the gap closed, interpolated in the step.
                        let (wv1, _) = next(wh.w_next, wh.w, wh.wv, wh.wa);
                        let (gap0, gap1) = (wh.w - s0 - rest, wh.w_next - s1 - rest);
                        let at = (gap0 / (gap0 - gap1)).clamp(0.0, 1.0);
                        let speed_ms = ((1.0 - at) * (sv0 - wh.wv) + at * (sv1 - wv1)).max(0.0);
                        let on_deck = self.row_of[j] != OFF_DECK;
                        wh.separated = false;
                        wh.locked = true;
                        wh.landed = Some(Landing {
                            speed_ms,
                            impulse_ns: if ax.compliant() {
                                0.0
                            } else {
                                ax.mu * speed_ms
                            },
                            on_deck,
                        });
                    }
                }
            }
        }
        changes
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

/// `row_of` for an axle off the deck.
const OFF_DECK: usize = usize::MAX;

/// Inverse of a vehicle's body block (row-major 2×2; 1×1 uses [0]).
fn invert_body_block(a: [f64; 4], ndof: usize) -> [f64; 4] {
    match ndof {
        0 => [0.0; 4],
        1 => [1.0 / a[0], 0.0, 0.0, 0.0],
        _ => {
            let det = a[0] * a[3] - a[1] * a[2];
            [a[3] / det, -a[1] / det, -a[2] / det, a[0] / det]
        }
    }
}

/// One axle's unilateral contact state.
#[derive(Debug, Clone, Copy, Default)]
pub struct Wheel {
    /// The unsprung mass is off the deck (or the ground).
    pub separated: bool,
    /// The unsprung mass's displacement, velocity and acceleration (upward, from its static
    /// equilibrium) [m, m/s, m/s²], while it is separated or rides a compliant tyre (on a rigid
    /// tyre in contact it is the deck point's).
    pub w: f64,
    pub wv: f64,
    pub wa: f64,
    /// Height of the tyre's bottom above the deck point (or ground) after the last step [m].
    pub gap: f64,
    /// The axle lifted off during the last step.
    pub lifted: bool,
    /// The axle landed during the last step.
    pub landed: Option<Landing>,
    locked: bool,
    rhs: f64,
    w_next: f64,
    surface: f64,
    force: f64,
}

/// A landing: the closing speed of the unsprung mass on the deck (or ground) and the momentum
/// a rigid tyre hands over, μ × speed (0 for a compliant tyre, which compresses instead).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    pub speed_ms: f64,
    pub impulse_ns: f64,
    pub on_deck: bool,
}

/// Solve the small dense system A x = b (row-major, m×m) in place by Gaussian elimination with
/// partial pivoting; `b` receives x.
pub fn solve_dense_in_place(a: &mut [f64], b: &mut [f64], m: usize) {
    // Row slices cut once (the same operations in the same order as indexing `a[r * m + k]`).
    let a = &mut a[..m * m];
    let b = &mut b[..m];
    for col in 0..m {
        let mut p = col;
        for r in col + 1..m {
            if a[r * m + col].abs() > a[p * m + col].abs() {
                p = r;
            }
        }
        if p != col {
            let (top, bottom) = a.split_at_mut(p * m);
            top[col * m..(col + 1) * m].swap_with_slice(&mut bottom[..m]);
            b.swap(col, p);
        }
        let (upper, lower) = a.split_at_mut((col + 1) * m);
        let prow = &upper[col * m + col..(col + 1) * m];
        let piv = prow[0];
        let (b_upper, b_lower) = b.split_at_mut(col + 1);
        let bc = b_upper[col];
        for (row, br) in lower.chunks_exact_mut(m).zip(b_lower.iter_mut()) {
            let f = row[col] / piv;
            if f != 0.0 {
                for (x, &y) in row[col..].iter_mut().zip(prow) {
                    *x -= f * y;
                }
                *br -= f * bc;
            }
        }
    }
    for col in (0..m).rev() {
        let row = &a[col * m..(col + 1) * m];
        let mut s = b[col];
        for (x, y) in row[col + 1..].iter().zip(&b[col + 1..]) {
            s -= x * y;
        }
        b[col] = s / row[col];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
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

    #[test]
    fn dense_solver_pivots() {
        let mut a = vec![0.0, 2.0, 1.0, 1.0];
        let mut b = vec![4.0, 3.0];
        solve_dense_in_place(&mut a, &mut b, 2);
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 2.0).abs() < 1e-14);
    }

    /// Partial-pivot elimination written with `a[r * m + k]` indexing, as the solver was
    /// before its loops took row slices: the reference the slices must match bit for bit.
    fn dense_reference(a: &mut [f64], b: &mut [f64], m: usize) {
        for col in 0..m {
            let mut p = col;
            for r in col + 1..m {
                if a[r * m + col].abs() > a[p * m + col].abs() {
                    p = r;
                }
            }
            if p != col {
                for k in 0..m {
                    a.swap(col * m + k, p * m + k);
                }
                b.swap(col, p);
            }
            let piv = a[col * m + col];
            for r in col + 1..m {
                let f = a[r * m + col] / piv;
                if f != 0.0 {
                    for k in col..m {
                        a[r * m + k] -= f * a[col * m + k];
                    }
                    b[r] -= f * b[col];
                }
            }
        }
        for col in (0..m).rev() {
            let mut s = b[col];
            for k in col + 1..m {
                s -= a[col * m + k] * b[k];
            }
            b[col] = s / a[col * m + col];
        }
    }

    /// The slice-based solver is bitwise the indexed reference on systems that pivot (a zero
    /// and small leading entries) and skip zero multipliers, and its answer satisfies A x = b.
    #[test]
    fn dense_solver_is_the_indexed_reference() {
        for m in 1..=9 {
            let a0: Vec<f64> = (0..m * m)
                .map(|i| {
                    let (r, c) = (i / m, i % m);
                    if (r == c && r % 3 == 0) || (r + 2 * c) % 5 == 0 {
                        0.0
                    } else {
                        ((i as f64) * 0.37).sin() + if r == c { 0.5 } else { 0.0 }
                    }
                })
                .collect();
            let b0: Vec<f64> = (0..m).map(|i| (i as f64 * 1.1).cos()).collect();
            let (mut a1, mut b1) = (a0.clone(), b0.clone());
            let (mut a2, mut b2) = (a0.clone(), b0.clone());
            solve_dense_in_place(&mut a1, &mut b1, m);
            dense_reference(&mut a2, &mut b2, m);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&b1), bits(&b2), "m = {m}");
            assert_eq!(bits(&a1), bits(&a2), "m = {m}");
            if b1.iter().all(|x| x.is_finite()) {
                for r in 0..m {
                    let s: f64 = (0..m).map(|c| a0[r * m + c] * b1[c]).sum();
                    assert!(
                        (s - b0[r]).abs() < 1e-9,
                        "m = {m}, row {r}: {s} vs {}",
                        b0[r]
                    );
                }
            }
        }
    }
}
