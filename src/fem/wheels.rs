//! Wheels that leave the deck (issue 10, part 4): the separations of one crossing, as the
//! stepper's unilateral contact (fem/newmark.rs) produces them, and the limit the verdict puts
//! on them.
//!
//! The verdict does not rest on the contact assumption any more: a crossing in which axles fly
//! is judged by the freeboard rule, plus these limits on every separation (docs/scenario.md,
//! "Wheels that leave the deck", gives the reasoning):
//! - airborne at most [`MAX_AIRBORNE_S`] at a time: an axle off the deck neither steers nor
//!   brakes, and the model's rigid tyre and point contact are not evidence for longer flights;
//! - landing at most [`MAX_LANDING_SPEED_MS`]: the model's tyre is rigid, so a landing force has
//!   no converged value; with a truck tyre's compliance (k_t = [`TYRE_STIFFNESS_N_M`] per axle)
//!   a landing at v adds about v·√(k_t·μ) to the axle load, at this speed ~10 % of a heavy axle's
//!   load, within the 33 % dynamic load allowance bridges are designed for (AASHTO LRFD 3.6.2.1).

use super::newmark::Wheel;
use super::result::AxleSeparation;
use super::vehicle::Column;

/// Longest one separation may last [s].
pub const MAX_AIRBORNE_S: f64 = 1.0;
/// Fastest an unsprung mass may land on the deck [m/s] (free fall from 4.6 mm).
pub const MAX_LANDING_SPEED_MS: f64 = 0.3;
/// Radial stiffness of one axle's tyres for the landing-force estimate [N/m]: two truck tyres
/// of about 1 MN/m each (a typical heavy truck tyre's vertical stiffness is 0.8–1.2 MN/m).
pub const TYRE_STIFFNESS_N_M: f64 = 2.0e6;

#[derive(Debug, Clone, Copy)]
struct Open {
    position_m: f64,
    start_s: f64,
    max_gap_m: f64,
}

/// The separations of one crossing, recorded step by step without allocating.
#[derive(Debug, Clone)]
pub struct Separations {
    /// Per axle: (vehicle, axle within the vehicle).
    ids: Vec<(usize, usize)>,
    behind_lead_m: Vec<f64>,
    open: Vec<Option<Open>>,
    pub list: Vec<AxleSeparation>,
    pub truncated: bool,
    /// Over every separation, reported or not.
    pub count: usize,
    pub longest_s: f64,
    pub fastest_landing_ms: f64,
}

impl Separations {
    pub fn new(column: &Column) -> Self {
        let mut ids = Vec::with_capacity(column.axles.len());
        for (j, ax) in column.axles.iter().enumerate() {
            let within = column.axles[..j]
                .iter()
                .filter(|a| a.vehicle == ax.vehicle)
                .count();
            ids.push((ax.vehicle, within));
        }
        Self {
            ids,
            behind_lead_m: column.axles.iter().map(|a| a.behind_lead_m).collect(),
            open: vec![None; column.axles.len()],
            list: Vec::with_capacity(crate::limits::MAX_AXLE_SEPARATIONS_REPORTED),
            truncated: false,
            count: 0,
            longest_s: 0.0,
            fastest_landing_ms: 0.0,
        }
    }

    /// After the step ending at `t`, the leading axle at `x_lead`.
    pub fn observe(&mut self, t: f64, x_lead: f64, wheels: &[Wheel]) {
        for (j, wh) in wheels.iter().enumerate() {
            if let Some(l) = wh.landed
                && let Some(o) = self.open[j].take()
            {
                self.close(j, o, t, Some((l.speed_ms, l.impulse_ns)));
            }
            if wh.lifted {
                self.open[j] = Some(Open {
                    position_m: x_lead - self.behind_lead_m[j],
                    start_s: t,
                    max_gap_m: 0.0,
                });
            }
            if let Some(o) = self.open[j].as_mut() {
                o.max_gap_m = o.max_gap_m.max(wh.gap);
            }
        }
    }

    /// The crossing ends at `t`: axles still in the air are reported without a landing.
    pub fn finish(&mut self, t: f64) {
        for j in 0..self.open.len() {
            if let Some(o) = self.open[j].take() {
                self.close(j, o, t, None);
            }
        }
    }

    fn close(&mut self, j: usize, o: Open, t: f64, landing: Option<(f64, f64)>) {
        let duration_s = t - o.start_s;
        self.count += 1;
        self.longest_s = self.longest_s.max(duration_s);
        if let Some((v, _)) = landing {
            self.fastest_landing_ms = self.fastest_landing_ms.max(v);
        }
        if self.list.len() == crate::limits::MAX_AXLE_SEPARATIONS_REPORTED {
            self.truncated = true;
            return;
        }
        let (vehicle, axle) = self.ids[j];
        self.list.push(AxleSeparation {
            vehicle,
            axle,
            position_m: o.position_m,
            start_s: o.start_s,
            duration_s,
            max_gap_m: o.max_gap_m,
            landing_speed_ms: landing.map(|l| l.0),
            landing_impulse_ns: landing.map(|l| l.1),
        });
    }

    /// Why the separations rule the crossing out, if they do.
    pub fn beyond_limits(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.longest_s > MAX_AIRBORNE_S {
            why.push(format!(
                "an axle leaves the deck for {:.2} s (at most {MAX_AIRBORNE_S} s)",
                self.longest_s
            ));
        }
        if self.fastest_landing_ms > MAX_LANDING_SPEED_MS {
            why.push(format!(
                "an axle lands at {:.2} m/s (at most {MAX_LANDING_SPEED_MS} m/s)",
                self.fastest_landing_ms
            ));
        }
        (!why.is_empty()).then(|| format!("wheels leave the deck: {}", why.join(", ")))
    }

    /// A warning summarising the separations within the limits, if any.
    pub fn summary(&self) -> Option<String> {
        (self.count > 0).then(|| {
            format!(
                "{} axle separation{} from the deck (longest {:.2} s, fastest landing {:.3} m/s; limits {MAX_AIRBORNE_S} s and {MAX_LANDING_SPEED_MS} m/s)",
                self.count,
                if self.count == 1 { "" } else { "s" },
                self.longest_s,
                self.fastest_landing_ms
            )
        })
    }
}

/// Outside the model's validity under the two-sided tyre (`WheelContact::Bilateral`): an axle
/// pulled on the deck. `min_contact_n`: the least contact force of the crossing.
pub fn pulled(min_contact_n: Option<f64>) -> Option<String> {
    match min_contact_n {
        Some(f) if f < 0.0 => Some(format!(
            "an axle would lose contact with the deck (minimum contact force {:.1} kN); the two-sided tyre (analysis.wheel_contact \"bilateral\") holds it down",
            f / 1000.0
        )),
        _ => None,
    }
}

/// Outside the model's validity: steps in which the wheel–deck active set did not settle.
pub fn unsettled(steps: usize) -> Option<String> {
    (steps > 0).then(|| {
        format!(
            "in {steps} time step{} the wheel–deck contact did not settle within {} passes",
            if steps == 1 { "" } else { "s" },
            crate::limits::MAX_CONTACT_PASSES
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The landing limit's argument (docs/scenario.md): an undamped tyre spring k_t meeting the
    /// deck at v under an unsprung mass μ peaks at v·√(k_t·μ) (energy: ½ μ v² = ½ k_t x²). For
    /// MLC 70W's third axle (catalogue: 19.05 t, 10 % unsprung) at the limit that is 18.5 kN,
    /// within 33 % of the axle load (AASHTO LRFD 3.6.2.1 dynamic load allowance).
    #[test]
    fn landing_limit_stays_within_the_dynamic_load_allowance() {
        let (load_t, mu) = (19.05, 0.1 * 19_050.0);
        let df = MAX_LANDING_SPEED_MS * (TYRE_STIFFNESS_N_M * mu).sqrt();
        assert!((df - 18_516.0).abs() < 10.0, "{df}");
        assert!(df < 0.33 * load_t * 1000.0 * 9.81);
        assert!(unsettled(0).is_none());
        assert!(unsettled(2).unwrap().contains("in 2 time steps"));
    }
}
