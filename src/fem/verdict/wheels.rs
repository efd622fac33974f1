//! Wheels that leave the deck: the separations of one crossing, as the stepper's unilateral
//! contact (fem/integrator/newmark.rs) produces them, and the physical limits the verdict puts on them
//! (issue 26; docs/scenario.md, *Wheels that leave the deck*, gives the sources).
//!
//! A crossing in which axles fly is judged by the freeboard rule plus what a flight does to
//! the bridge and to the vehicle, each a quantity that does not grow with the time an axle
//! hangs (a slow crossing's gentle geometric hang over a hinge kink is not worse than a fast
//! one's short hop):
//! - **the landing force**: on a compliant tyre (`Tyre::Compliant`) a landing compresses the
//!   tyre spring, so its peak force converges with the time step; within
//!   [`LANDING_WINDOW_S`] of touching down it must stay within the dynamic load allowance road
//!   bridges are designed for, (1 + [`DYNAMIC_LOAD_ALLOWANCE`]) × the axle's static load
//!   (AASHTO LRFD 3.6.2.1: 33 %);
//! - **the weight still on the deck**: at every step at least [`MIN_WEIGHT_IN_CONTACT`] of each
//!   vehicle's weight (its axles' static loads) rests on axles in contact, so it can still
//!   brake: UN ECE R13's secondary braking performance for heavy goods vehicles (2.2 m/s²)
//!   needs 2.2 / (0.5 · 9.81) = 45 % of the weight on the deck with a wet deck's tyre friction
//!   of 0.5;
//! - **the gap against the suspension's travel**: the tyre's bottom rises at most
//!   [`MAX_GAP_M`] above the deck. The model's suspension is a linear spring without a
//!   rebound stop; a real one stops after its rebound travel (100–150 mm on heavy trucks), so
//!   beyond a conservative 75 mm the flight is outside the model's validity.
//!
//! On the thesis' rigid tyre (`Tyre::Rigid`, comparison only) a landing is an impulse and its
//! force grows as 1/h; there the landing speed is limited instead ([`MAX_LANDING_SPEED_MS`]).

use crate::fem::integrator::wheels::Wheel;
use crate::fem::model::vehicle::Column;
use crate::fem::result::AxleSeparation;

/// AASHTO LRFD Bridge Design Specifications, 3.6.2.1: the dynamic load allowance on a design
/// vehicle's static effect (33 % for all components but deck joints).
pub const DYNAMIC_LOAD_ALLOWANCE: f64 = 0.33;
/// Least share of a vehicle's weight on axles in contact (braking; module docs).
pub const MIN_WEIGHT_IN_CONTACT: f64 = 0.5;
/// Largest height of a tyre's bottom above the deck [m] (module docs).
pub const MAX_GAP_M: f64 = 0.075;
/// How long after touching down a landing's force is watched [s]: more than a period of the
/// wheel hopping on its tyre (10–15 Hz for these vehicles), far less than the bridge's.
pub const LANDING_WINDOW_S: f64 = 0.2;
/// Rigid tyre only: the fastest an unsprung mass may land on the deck [m/s] (a free fall from
/// 4.6 mm); with a 2 MN/m truck axle's tyres that adds v·√(k_t·μ), 18.5 kN on MLC 70W's third
/// axle, 10 % of its load.
pub const MAX_LANDING_SPEED_MS: f64 = 0.3;

#[derive(Debug, Clone, Copy)]
struct Open {
    position_m: f64,
    start_s: f64,
    start_lead_m: f64,
    max_gap_m: f64,
}

/// A landing whose force is still being watched.
#[derive(Debug, Clone, Copy)]
struct Watch {
    /// Index into `list` (None when the list was full).
    entry: Option<usize>,
    until_s: f64,
    peak_n: f64,
}

/// The separations of one crossing, recorded step by step without allocating.
#[derive(Debug, Clone)]
pub struct Separations {
    /// Per axle: (vehicle, axle within the vehicle).
    ids: Vec<(usize, usize)>,
    behind_lead_m: Vec<f64>,
    p_static: Vec<f64>,
    compliant: Vec<bool>,
    /// Per vehicle: its axles' static loads summed.
    vehicle_load: Vec<f64>,
    open: Vec<Option<Open>>,
    watch: Vec<Option<Watch>>,
    /// Scratch: per vehicle the static load on axles in contact this step.
    on_deck: Vec<f64>,
    pub list: Vec<AxleSeparation>,
    pub truncated: bool,
    /// Over every separation, reported or not.
    pub count: usize,
    pub longest_s: f64,
    pub fastest_landing_ms: f64,
    pub max_gap_m: f64,
    /// The largest landing force over the axle's static load (compliant tyres).
    pub max_landing_ratio: f64,
    /// The least share of a vehicle's weight on axles in contact, and when.
    pub min_weight_in_contact: f64,
    pub min_weight_in_contact_at_s: f64,
}

impl Separations {
    pub fn new(column: &Column) -> Self {
        let mut ids = Vec::with_capacity(column.axles.len());
        let mut vehicle_load = vec![0.0; column.vehicle_dofs.len()];
        for (j, ax) in column.axles.iter().enumerate() {
            let within = column.axles[..j]
                .iter()
                .filter(|a| a.vehicle == ax.vehicle)
                .count();
            ids.push((ax.vehicle, within));
            vehicle_load[ax.vehicle] += ax.p_static;
        }
        Self {
            ids,
            behind_lead_m: column.axles.iter().map(|a| a.behind_lead_m).collect(),
            p_static: column.axles.iter().map(|a| a.p_static).collect(),
            compliant: column.axles.iter().map(|a| a.compliant()).collect(),
            on_deck: vec![0.0; vehicle_load.len()],
            vehicle_load,
            open: vec![None; column.axles.len()],
            watch: vec![None; column.axles.len()],
            list: Vec::with_capacity(crate::limits::MAX_AXLE_SEPARATIONS_REPORTED),
            truncated: false,
            count: 0,
            longest_s: 0.0,
            fastest_landing_ms: 0.0,
            max_gap_m: 0.0,
            max_landing_ratio: 0.0,
            min_weight_in_contact: 1.0,
            min_weight_in_contact_at_s: 0.0,
        }
    }

    /// After the step ending at `t`, the leading axle at `x_lead`; `force` is each axle's
    /// contact force at the end of the step [N].
    pub fn observe(&mut self, t: f64, x_lead: f64, wheels: &[Wheel], force: &[f64]) {
        self.on_deck.fill(0.0);
        for (j, wh) in wheels.iter().enumerate() {
            if let Some(l) = wh.landed
                && let Some(o) = self.open[j].take()
            {
                let entry = self.close(j, o, t, x_lead, Some((l.speed_ms, l.impulse_ns)));
                if self.compliant[j] {
                    self.watch[j] = Some(Watch {
                        entry,
                        until_s: t + LANDING_WINDOW_S,
                        peak_n: force[j],
                    });
                }
            }
            if wh.lifted {
                // A new flight ends the watch of the last landing.
                self.end_watch(j);
                self.open[j] = Some(Open {
                    position_m: x_lead - self.behind_lead_m[j],
                    start_s: t,
                    start_lead_m: x_lead,
                    max_gap_m: 0.0,
                });
            }
            if let Some(o) = self.open[j].as_mut() {
                o.max_gap_m = o.max_gap_m.max(wh.gap);
                self.max_gap_m = self.max_gap_m.max(wh.gap);
            }
            if let Some(w) = self.watch[j].as_mut() {
                w.peak_n = w.peak_n.max(force[j]);
                if t >= w.until_s {
                    self.end_watch(j);
                }
            }
            if !wh.separated {
                let (v, _) = self.ids[j];
                self.on_deck[v] += self.p_static[j];
            }
        }
        for (v, &load) in self.vehicle_load.iter().enumerate() {
            if load > 0.0 {
                let share = self.on_deck[v] / load;
                if share < self.min_weight_in_contact {
                    self.min_weight_in_contact = share;
                    self.min_weight_in_contact_at_s = t;
                }
            }
        }
    }

    fn end_watch(&mut self, j: usize) {
        if let Some(w) = self.watch[j].take() {
            let ratio = w.peak_n / self.p_static[j];
            self.max_landing_ratio = self.max_landing_ratio.max(ratio);
            if let Some(e) = w.entry {
                self.list[e].landing_force_kn = Some(w.peak_n / 1000.0);
            }
        }
    }

    /// The crossing ends at `t`, the leading axle at `x_lead`: axles still in the air are
    /// reported without a landing, and the landings still watched end.
    pub fn finish(&mut self, t: f64, x_lead: f64) {
        for j in 0..self.open.len() {
            if let Some(o) = self.open[j].take() {
                self.close(j, o, t, x_lead, None);
            }
            self.end_watch(j);
        }
    }

    fn close(
        &mut self,
        j: usize,
        o: Open,
        t: f64,
        x_lead: f64,
        landing: Option<(f64, f64)>,
    ) -> Option<usize> {
        let duration_s = t - o.start_s;
        self.count += 1;
        self.longest_s = self.longest_s.max(duration_s);
        if let Some((v, _)) = landing
            && !self.compliant[j]
        {
            self.fastest_landing_ms = self.fastest_landing_ms.max(v);
        }
        if self.list.len() == crate::limits::MAX_AXLE_SEPARATIONS_REPORTED {
            self.truncated = true;
            return None;
        }
        let (vehicle, axle) = self.ids[j];
        self.list.push(AxleSeparation {
            vehicle,
            axle,
            position_m: o.position_m,
            start_s: o.start_s,
            duration_s,
            distance_m: Some(x_lead - o.start_lead_m),
            max_gap_m: o.max_gap_m,
            landing_speed_ms: landing.map(|l| l.0),
            landing_impulse_ns: landing.map(|l| l.1).filter(|_| !self.compliant[j]),
            landing_force_kn: None,
            static_load_kn: self.p_static[j] / 1000.0,
        });
        Some(self.list.len() - 1)
    }

    /// Why the separations rule the crossing out, if they do.
    pub fn beyond_limits(&self) -> Option<String> {
        let mut why = Vec::new();
        if self.max_landing_ratio > 1.0 + DYNAMIC_LOAD_ALLOWANCE {
            why.push(format!(
                "an axle lands with {:.2} times its static load (at most {:.2}: the {:.0} % dynamic load allowance, AASHTO LRFD 3.6.2.1)",
                self.max_landing_ratio,
                1.0 + DYNAMIC_LOAD_ALLOWANCE,
                DYNAMIC_LOAD_ALLOWANCE * 100.0
            ));
        }
        if self.min_weight_in_contact < MIN_WEIGHT_IN_CONTACT {
            why.push(format!(
                "a vehicle has only {:.0} % of its weight on axles in contact at t = {:.2} s (at least {:.0} %, to brake)",
                self.min_weight_in_contact * 100.0,
                self.min_weight_in_contact_at_s,
                MIN_WEIGHT_IN_CONTACT * 100.0
            ));
        }
        if self.max_gap_m > MAX_GAP_M {
            why.push(format!(
                "a tyre rises {:.0} mm above the deck (at most {:.0} mm, within a suspension's rebound travel)",
                self.max_gap_m * 1000.0,
                MAX_GAP_M * 1000.0
            ));
        }
        if self.fastest_landing_ms > MAX_LANDING_SPEED_MS {
            why.push(format!(
                "an axle on a rigid tyre lands at {:.2} m/s (at most {MAX_LANDING_SPEED_MS} m/s)",
                self.fastest_landing_ms
            ));
        }
        (!why.is_empty()).then(|| format!("wheels leave the deck: {}", why.join(", ")))
    }

    /// A warning summarising the separations within the limits, if any.
    pub fn summary(&self) -> Option<String> {
        (self.count > 0).then(|| {
            format!(
                "{} axle separation{} from the deck (longest {:.2} s, highest {:.1} mm; largest landing {:.2} × static load; at least {:.0} % of each vehicle's weight in contact; limits {:.2} ×, {:.0} %, {:.0} mm)",
                self.count,
                if self.count == 1 { "" } else { "s" },
                self.longest_s,
                self.max_gap_m * 1000.0,
                self.max_landing_ratio,
                self.min_weight_in_contact * 100.0,
                1.0 + DYNAMIC_LOAD_ALLOWANCE,
                MIN_WEIGHT_IN_CONTACT * 100.0,
                MAX_GAP_M * 1000.0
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

    /// The braking share's argument (module docs): UN ECE R13's 2.2 m/s² secondary braking on a
    /// wet deck (tyre friction 0.5) needs 45 % of the weight on the deck; the limit is above it.
    /// The rigid tyre's landing-speed limit keeps its old argument: v·√(k_t·μ) on MLC 70W's
    /// third axle (19.05 t, 10 % unsprung) with 2 MN/m of tyres is 18.5 kN, within 33 %.
    #[test]
    fn the_limits_follow_from_their_sources() {
        const { assert!(2.2 / (0.5 * 9.81) < MIN_WEIGHT_IN_CONTACT) };
        let (load_t, mu): (f64, f64) = (19.05, 0.1 * 19_050.0);
        let df = MAX_LANDING_SPEED_MS * (2.0e6 * mu).sqrt();
        assert!((df - 18_516.0).abs() < 10.0, "{df}");
        assert!(df < DYNAMIC_LOAD_ALLOWANCE * load_t * 1000.0 * 9.81);
        assert!(unsettled(0).is_none());
        assert!(unsettled(2).unwrap().contains("in 2 time steps"));
    }
}
