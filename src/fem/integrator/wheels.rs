//! The wheels' unilateral contact with the deck: which axles are on it this step
//! ([`Contact`]), each axle's state ([`Wheel`]: in contact, or its unsprung mass flying on its
//! suspension), and the check of a solved pass against the contact ([`active_set_changes`]): an
//! axle whose contact force would pull separates, a separated one lands when its tyre's bottom
//! reaches the deck again. The stepper re-solves a step while the active set changes, at most
//! `limits::MAX_CONTACT_PASSES` passes (the stepper's `step`); a separated wheel (or one on a
//! compliant tyre) is a DOF of its own, eliminated into its vehicle's body block (the
//! coupling's body blocks). A rigid tyre's landing is a perfectly inelastic impact whose
//! momentum the deck receives over one step, so the landing speed and impulse converge with
//! the time step and its force does not; a compliant tyre compresses from nothing (docs/scenario.md,
//! "Wheels that leave the deck").

use super::constants::Constants;
use crate::fem::banded::SparseRow;
use crate::fem::model::vehicle::AxleRt;

/// An axle on the deck during this step.
#[derive(Debug, Clone, Copy)]
pub struct Contact {
    pub axle: usize,
    pub row: SparseRow,
}

/// `row_of` for an axle off the deck.
pub(super) const OFF_DECK: usize = usize::MAX;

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
    pub(super) locked: bool,
    pub(super) rhs: f64,
    pub(super) w_next: f64,
    pub(super) surface: f64,
    pub(super) force: f64,
}

/// A landing: the closing speed of the unsprung mass on the deck (or ground) and the momentum
/// a rigid tyre hands over, μ × speed (0 for a compliant tyre, which compresses instead).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing {
    pub speed_ms: f64,
    pub impulse_ns: f64,
    pub on_deck: bool,
}

/// What the check of a pass reads: the structure and the bodies at the start of the step and
/// as the pass solved them.
pub(super) struct Pass<'a> {
    pub c: Constants,
    pub axles: &'a [AxleRt],
    /// Per axle: its index in `contacts`, or [`OFF_DECK`].
    pub row_of: &'a [usize],
    pub contacts: &'a [Contact],
    /// The structure at the start of the step (displacement, velocity, acceleration) and its
    /// displacement at the end as the pass solved it.
    pub d: &'a [f64],
    pub v: &'a [f64],
    pub a: &'a [f64],
    pub d_next: &'a [f64],
    /// The bodies at the start of the step, and as the pass solved them.
    pub y: &'a [f64],
    pub yv: &'a [f64],
    pub ya: &'a [f64],
    pub y_next: &'a [f64],
    /// Two-sided contact: no axle separates.
    pub bilateral: bool,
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
pub(super) fn active_set_changes(wheels: &mut [Wheel], s: &Pass, apply: bool) -> bool {
    let c = s.c;
    let next = |dn: f64, d: f64, v: f64, a: f64| {
        let an = c.a0 * (dn - d) - c.a2 * v - c.a3 * a;
        (v + c.a6 * a + c.a7 * an, an)
    };
    let mut changes = false;
    for j in 0..s.axles.len() {
        let ax = s.axles[j];
        // The surface under the axle: the deck point, or the ground at rest.
        let (s0, sv0, sa0, s1) = match s.row_of[j] {
            OFF_DECK => (0.0, 0.0, 0.0, 0.0),
            i => {
                let row = &s.contacts[i].row;
                (row.dot(s.d), row.dot(s.v), row.dot(s.a), row.dot(s.d_next))
            }
        };
        let (sv1, sa1) = next(s1, s0, sv0, sa0);
        let wh = &mut wheels[j];
        wh.surface = s1;
        if !wh.separated {
            wh.force = if ax.compliant() {
                let (wv1, _) = next(wh.w_next, wh.w, wh.wv, wh.wa);
                ax.p_static + ax.kt * (s1 - wh.w_next) + ax.ct * (sv1 - wv1)
            } else {
                let gy = ax.body_disp(s.y);
                let gy1 = ax.body_disp(s.y_next);
                let (gyv1, _) = next(gy1, gy, ax.body_disp(s.yv), ax.body_disp(s.ya));
                let landing = wh.landed.map_or(0.0, |l| l.impulse_ns / c.h);
                ax.p_static + ax.mu * sa1 - ax.k * (gy1 - s1) - ax.c * (gyv1 - sv1) + landing
            };
            // A massless point load cannot fly: only an unsprung mass separates.
            if wh.force < 0.0 && ax.mu > 0.0 && !wh.locked && !s.bilateral {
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
                    let on_deck = s.row_of[j] != OFF_DECK;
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
