//! The limits that bound the work one request can cause: one place for every number.
//!
//! A request is refused with 422 before it is queued when it exceeds any of these (validation in
//! `resolve` checks the request-shape limits before it expands anything; the cost estimate in
//! `cost` checks the work limits on every case a job would solve). The solver checks the sizes it
//! allocates against the same numbers (`fem` returns `SolveError::Limit` instead of allocating),
//! so a stored job that somehow got past validation fails cleanly instead of taking the process
//! down.
//!
//! A leaf module: it imports nothing from the crate, so the request validation, the solver and
//! the service can all use it without an import cycle. `docs/service.md` ("Limits") and
//! `openapi/openapi.yaml` state every number here.

/// Longest river name of a bridge's site [characters].
pub const MAX_SITE_RIVER_CHARS: usize = 100;
/// Longest free label of a bridge's site [characters].
pub const MAX_SITE_LABEL_CHARS: usize = 200;
/// Widest gap a bridge's site may name [m] (the longest floating bridges span a few km).
pub const MAX_SITE_GAP_WIDTH_M: f64 = 10_000.0;

/// Lowest crossing speed [km/h]. Below it a crossing takes hours of simulated time.
pub const MIN_SPEED_KMH: f64 = 1.0;
/// Vehicles in a request's `vehicles` list.
pub const MAX_VEHICLES_PER_REQUEST: usize = 20;
/// Vehicles in the column a job solves: `vehicles` × `convoy.count`.
pub const MAX_COLUMN_VEHICLES: usize = 100;
/// Axles (tracked road-wheel stations included) in the column a job solves.
pub const MAX_COLUMN_AXLES: usize = 500;
/// Finite elements over the bridge length.
pub const MAX_ELEMENTS: usize = 20_000;
/// Cases (bounding cases included) one job solves. The largest envelope the rules allow
/// (120 km/h on the 2.5 km/h grid × mirrored eccentricity × convoy and single × current and
/// still water) is 48 × 8 = 384 cases.
pub const MAX_CASES_PER_JOB: usize = 400;
/// Time steps of one dynamic case (or placements of one static case).
pub const MAX_STEPS_PER_CASE: u64 = 5_000_000;
/// Axles × stepped vertical–torsional DOFs: the coupled stepper keeps one structure-sized
/// vector per axle (8 bytes per entry, so 160 MB at the limit).
pub const MAX_CONTACT_ENTRIES: u64 = 20_000_000;
/// Static placements × bridge nodes: each placement's deflection and moment lines are
/// stored with the result.
pub const MAX_OUTPUT_POINTS_PER_CASE: u64 = 500_000;
/// Work units of one job: Σ over its cases of steps × (stepped DOFs + axles²). The reference
/// crossing R1 is 4,720 × (503 + 4) ≈ 2.4·10⁶ units; the limit is about 2·10⁴ R1s, half an
/// hour of solving on one core at R1's measured rate (docs/performance.md, *Figures the
/// code's comments used to carry*).
pub const MAX_WORK_UNITS_PER_JOB: f64 = 5.0e10;

/// Active-set passes of one time step of the unilateral wheel–deck contact (`fem::integrator::wheels`):
/// each pass after the first re-solves the step with axles separated or landed. Each axle
/// changes state at most once per step, so a step needs at most one pass more than the axles
/// that change in it; a step that has not settled within this many passes keeps its last
/// solve and is counted (`fem` then gives no GO). Only steps in which some axle lifts off or
/// lands take more than one pass, so the cost estimate counts one per step.
pub const MAX_CONTACT_PASSES: usize = 8;
/// Axle separations one crossing reports (`axle_separations`); beyond it the list is marked
/// truncated, the verdict still counts every one.
pub const MAX_AXLE_SEPARATIONS_REPORTED: usize = 200;
/// Capacity studies (`study`): catalogue classes one study names.
pub const MAX_STUDY_CLASSES: usize = 64;
/// Current velocities one study names.
pub const MAX_STUDY_CURRENTS: usize = 4;
/// Highest current velocity of a study [m/s] (the assessments' own `current.velocity_ms` limit).
pub const MAX_STUDY_CURRENT_MS: f64 = 5.0;
/// Convoy spacings one study names.
pub const MAX_STUDY_SPACINGS: usize = 12;
/// Range of a convoy spacing [m].
pub const MIN_STUDY_SPACING_M: f64 = 1.0;
pub const MAX_STUDY_SPACING_M: f64 = 1000.0;
/// Range of a study's speed step [km/h].
/// At least [`MIN_SPEED_KMH`]: the step is the grid's first speed, which must be one an
/// assessment accepts (at 0.5 km/h every line was refused at its first speed).
pub const MIN_STUDY_SPEED_STEP_KMH: f64 = MIN_SPEED_KMH;
pub const MAX_STUDY_SPEED_STEP_KMH: f64 = 10.0;
/// Class × condition × current lines of one study (the whole catalogue × 3 conditions × 4
/// currents is 384).
pub const MAX_STUDY_LINES: usize = 400;
/// Assessments one study can make (every line's grid speeds and its convoy spacings).
pub const MAX_STUDY_ASSESSMENTS: usize = 20_000;
/// Work units of one study (`study::admit`'s bound): a ceiling on what one request may ask
/// for, 800 times the per-job limit. The default card of the hinged bridge in four currents
/// (0, 0.5, 1, 1.5 m/s), which an ordinary planner must be able to submit, is 1.4·10¹³ with
/// the robust search's bound (the plan again twice and single solves: `plan::robust::bound`). What protects the queue is [`DEFAULT_MAX_KEY_CROSSINGS`]: the work one key may
/// hold queued at once.
pub const MAX_WORK_UNITS_PER_STUDY: f64 = 4.0e13;

/// Default per-job wall-time limit (`PONTOON_JOB_TIMEOUT`).
pub const DEFAULT_JOB_TIMEOUT_S: u64 = 3600;
/// Default queue-depth limit (`PONTOON_MAX_QUEUED`).
pub const DEFAULT_MAX_QUEUED: u64 = 1000;
/// Default crossings one API key may hold queued or running
/// (`PONTOON_MAX_QUEUED_CROSSINGS_PER_KEY`): an assessment counts its cases and its
/// refinement bound, a study its unfinished lines' expected crossings. About two default cards
/// of the hinged bridge in four currents (147,450 expected crossings each), so one planner's
/// request before the river rises is admitted while no one key can fill the queue for
/// everyone else.
pub const DEFAULT_MAX_KEY_CROSSINGS: u64 = 300_000;

/// One limit a request exceeds: the request field to change and a message naming the limit
/// and the request's value.
#[derive(Debug, Clone, PartialEq)]
pub struct Exceeded {
    pub field: String,
    pub message: String,
}

/// What a job would cost, from its resolved cases (`cost::estimate`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Estimate {
    pub cases: usize,
    /// Time steps (or static placements) of each case, in case order.
    pub steps: Vec<u64>,
    /// The case with the most steps.
    pub max_steps_case: usize,
    pub max_steps: u64,
    /// Σ steps × (stepped DOFs + axles²), refinement solves included.
    pub work_units: f64,
    /// The most refinement solves the planner can add (priced in `work_units`).
    pub refinement_solves: usize,
    /// The most solves the robust search can add (priced in `work_units`).
    pub robust_solves: usize,
    pub axles: usize,
    pub stepped_dofs: u64,
    /// Axles × vertical–torsional DOFs (the stepper's contact vectors).
    pub contact_entries: u64,
    /// Largest static placements × nodes of a case.
    pub output_points: u64,
    pub elements: u64,
}

impl Estimate {
    /// Every limit this estimate exceeds. `steps_field` names what controls the step count
    /// (`speed_kmh` or `analysis.time_step_s`) and `steps_hint` how to reduce it, with the
    /// request's values.
    pub fn exceeded(&self, steps_field: &str, steps_hint: &str) -> Vec<Exceeded> {
        let mut out = Vec::new();
        let mut push = |field: &str, message: String| {
            out.push(Exceeded {
                field: field.into(),
                message,
            })
        };
        if self.cases > MAX_CASES_PER_JOB {
            push(
                "verify_envelope",
                format!(
                    "the request needs {} cases; at most {MAX_CASES_PER_JOB} cases per job (limit `max_cases_per_job`)",
                    self.cases
                ),
            );
        }
        if self.axles > MAX_COLUMN_AXLES {
            push(
                "vehicles",
                format!(
                    "the column has {} axles; at most {MAX_COLUMN_AXLES} (limit `max_column_axles`)",
                    self.axles
                ),
            );
        }
        if self.elements > MAX_ELEMENTS as u64 {
            push(
                "analysis.element_length_m",
                format!(
                    "gives {} elements; at most {MAX_ELEMENTS} (limit `max_elements`)",
                    self.elements
                ),
            );
        }
        if self.contact_entries > MAX_CONTACT_ENTRIES {
            push(
                "vehicles",
                format!(
                    "{} axles on a bridge of {} stepped DOFs need {} contact entries; at most {MAX_CONTACT_ENTRIES} (limit `max_contact_entries`): fewer axles or longer elements",
                    self.axles, self.stepped_dofs, self.contact_entries
                ),
            );
        }
        if self.output_points > MAX_OUTPUT_POINTS_PER_CASE {
            push(
                "vehicle_positions_m",
                format!(
                    "placements × bridge nodes is {}; at most {MAX_OUTPUT_POINTS_PER_CASE} (limit `max_output_points_per_case`): fewer positions or longer elements",
                    self.output_points
                ),
            );
        }
        if self.max_steps > MAX_STEPS_PER_CASE {
            push(
                steps_field,
                format!(
                    "case {} needs {} time steps; at most {MAX_STEPS_PER_CASE} per case (limit `max_steps_per_case`); {steps_hint}",
                    self.max_steps_case, self.max_steps
                ),
            );
        }
        if self.work_units > MAX_WORK_UNITS_PER_JOB {
            push(
                steps_field,
                format!(
                    "the job's {} cases need {:.3e} work units (steps × (stepped DOFs + axles²)); at most {MAX_WORK_UNITS_PER_JOB:.1e} per job (limit `max_work_units_per_job`); {steps_hint}",
                    self.cases, self.work_units
                ),
            );
        }
        out
    }
}

/// Progress events of one assessment or capacity study: at most one per whole percent step
/// (0–99 %; 100 % is the terminal event), written by a heartbeat that moves the progress past
/// the last step reported, never twice for one step (a retried job reports no step again).
pub const PROGRESS_EVENT_STEPS: i64 = 100;
/// Events one `events` read returns (a stream reads on from the last one).
pub const MAX_EVENTS_PER_READ: i64 = 500;
/// Webhook subscriptions one API key may hold.
pub const MAX_WEBHOOKS_PER_KEY: i64 = 20;
/// Webhook subscriptions over all keys: an event fans out to at most this many deliveries.
pub const MAX_WEBHOOKS: i64 = 200;
/// Bytes of a subscription's `url`.
pub const MAX_WEBHOOK_URL_BYTES: usize = 2048;
/// Characters of a subscription's `description`.
pub const MAX_WEBHOOK_DESCRIPTION_CHARS: usize = 500;
/// Attempts of one delivery before its dead letter: the most `PONTOON_WEBHOOK_MAX_ATTEMPTS`
/// may be, and the attempts a delivery log lists per delivery.
pub const MAX_WEBHOOK_ATTEMPTS: u32 = 20;
/// Bytes of a receiver's response read (the rest is not read; the connection is closed).
pub const MAX_WEBHOOK_RESPONSE_BYTES: usize = 16 * 1024;
/// Addresses one webhook host may resolve to that are checked (the first ones, in order).
pub const MAX_WEBHOOK_ADDRESSES: usize = 16;
/// The file of extra trusted roots for `https://` receivers (`PONTOON_WEBHOOK_CA_FILE`): a CA
/// bundle is tens of kilobytes; the whole Mozilla set as PEM is about 200 kB.
pub const MAX_WEBHOOK_CA_FILE_BYTES: u64 = 1024 * 1024;

/// Default of `PONTOON_MAX_CONNECTIONS_PER_PEER`: connections one client address (an IPv4
/// address or an IPv6 /64) may hold of `PONTOON_MAX_CONNECTIONS` (512), an eighth of it, so
/// one client cannot take the budget, and still the 64 connections `benches/load.rs` opens.
pub const DEFAULT_MAX_CONNECTIONS_PER_PEER: usize = 64;
/// The probe lane (`api::server`): connections accepted beyond the connection limits, each
/// answering one request, `/v1/health` and `/v1/ready` only. When it is full, a newcomer with
/// a request waiting evicts the oldest that has sent nothing; one without waits for its first
/// byte first ([`PROBE_AUDITIONS`]), so idle sockets that reconnect as fast as they are closed
/// cannot turn the lane over before a probe has written its request.
pub const PROBE_CONNECTIONS: usize = 256;
/// Connections that found the probe lane full and wait for their first byte before they may
/// take an idle connection's slot in it (`api::server`); past it a newcomer is closed at once.
/// With the lane, a flood of idle connections from one client must exceed its
/// `PONTOON_MAX_CONNECTIONS_PER_PEER` + 256 + 512 sockets before a probe can find no room.
pub const PROBE_AUDITIONS: usize = 512;
/// How long such a connection may take to send its first byte [ms].
pub const PROBE_AUDITION_MS: u64 = 500;
/// Probe-lane connections with a request under way (a byte received) one client address may
/// hold; past it that client's further connections are closed at once.
pub const PROBE_CONNECTIONS_PER_PEER: usize = 8;
/// Time for a probe-lane connection's request header to arrive [s].
pub const PROBE_HEADER_TIMEOUT_S: u64 = 2;

/// Event streams (`api::events`) one API key may hold open on one node; past it, 429.
pub const MAX_EVENT_STREAMS_PER_KEY: usize = 8;
/// How often an open event stream looks for new events in the log [ms].
pub const EVENT_STREAM_POLL_MS: u64 = 250;
/// Events an event stream reads from the log at once.
pub const EVENT_STREAM_BATCH: i64 = 100;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_estimate_inside_every_limit_passes() {
        let e = Estimate {
            cases: 1,
            steps: vec![4720],
            max_steps: 4720,
            work_units: 2.4e6,
            axles: 2,
            stepped_dofs: 503,
            contact_entries: 1006,
            elements: 168,
            ..Default::default()
        };
        assert!(e.exceeded("speed_kmh", "").is_empty());
    }

    #[test]
    fn each_limit_is_named_with_the_value() {
        let e = Estimate {
            cases: MAX_CASES_PER_JOB + 1,
            max_steps: MAX_STEPS_PER_CASE + 1,
            axles: MAX_COLUMN_AXLES + 1,
            ..Default::default()
        };
        let x = e.exceeded("speed_kmh", "raise the speed");
        assert_eq!(x.len(), 3, "{x:?}");
        assert!(x.iter().any(|x| x.message.contains("401 cases")));
        assert!(
            x.iter()
                .any(|x| x.field == "speed_kmh" && x.message.contains("5000001 time steps"))
        );
    }
}
