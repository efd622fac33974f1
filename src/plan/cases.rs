//! The bounding cases a verdict must solve, before any refinement.
//!
//! By default an assessment solves the full cross product of
//! - every speed on a [`SPEED_GRID_KMH`] grid below the requested one, and the requested one
//!   (the response is not monotonic in speed, so the grid is sampled rather than the top alone;
//!   the planner then refines around every local maximum, see `refine`),
//! - the requested eccentricity and its mirror image (the response is close to linear in the
//!   eccentric load, so the two end cases bound the range between them),
//! - for convoys, the convoy and the single vehicle (a convoy permit covers its assessed
//!   spacing only; spacing ranges are for capacity studies),
//! - when a current is given, that current and still water (the response is close to linear in
//!   the current's load, so the two bound the currents between; boats, which hold the bridge
//!   against the current, stand idle in still water).
//!
//! `"verify_envelope": false` opts out: one case. Static mode: one case.

use serde::Serialize;

use crate::fem::model::Mode;
use crate::input::request::{ConvoySpec, DEFAULT_SPACING_M, ScenarioRequest};

/// Spacing of the verified speed grid [km/h].
pub const SPEED_GRID_KMH: f64 = 2.5;
/// Tolerance when comparing a queried condition with a verified one (speeds in km/h, lengths in m).
pub const TOLERANCE: f64 = 1e-6;

/// One crossing an assessment solves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Position in the job's case list; case 0 is the requested crossing.
    pub index: usize,
    /// Human description, e.g. "7.5 km/h, mirrored eccentricity -1.2 m, single vehicle".
    pub label: String,
    /// The crossing as requested (case 0).
    pub requested: bool,
    pub speed_kmh: Option<f64>,
    pub eccentricity_m: f64,
    /// Repetitions of the request's vehicle list (the convoy count).
    pub convoy_count: usize,
    /// Whether the request's current applies to this case (false: still water).
    pub with_current: bool,
    /// Maximum current velocity of this case [m/s] (0 in still water).
    pub current_ms: f64,
    /// The request that solves exactly this case (`verify_envelope: false`).
    #[serde(skip)]
    pub request: ScenarioRequest,
}

/// Whether a request asks for the bounding cases (the default).
pub fn verifies_envelope(req: &ScenarioRequest) -> bool {
    req.verify_envelope.unwrap_or(true)
}

pub fn convoy_count(req: &ScenarioRequest) -> usize {
    req.convoy.map_or(1, |c| c.count.max(1))
}

/// The request's maximum current velocity [m/s] (0 without a current).
pub fn current_ms(req: &ScenarioRequest) -> f64 {
    req.current.map_or(0.0, |c| c.velocity_ms)
}

pub fn spacing_m(req: &ScenarioRequest) -> f64 {
    req.convoy
        .and_then(|c| c.spacing_m)
        .unwrap_or(DEFAULT_SPACING_M)
}

/// The speeds a verified assessment solves: the 2.5 km/h grid strictly below `v`, then `v`.
pub fn speed_grid_kmh(v: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = 1u32;
    while f64::from(k) * SPEED_GRID_KMH < v - TOLERANCE {
        out.push(f64::from(k) * SPEED_GRID_KMH);
        k += 1;
    }
    out.push(v);
    out
}

/// Every case an assessment of `req` must solve, the requested crossing first.
///
/// Static-mode requests and `verify_envelope: false` give the requested case alone.
pub fn bounding_cases(req: &ScenarioRequest) -> Vec<Case> {
    let n = convoy_count(req);
    let e = req.eccentricity_m.unwrap_or(0.0);
    let requested = Case {
        index: 0,
        label: "requested".into(),
        requested: true,
        speed_kmh: req.speed_kmh,
        eccentricity_m: e,
        convoy_count: n,
        with_current: req.current.is_some(),
        current_ms: current_ms(req),
        request: ScenarioRequest {
            verify_envelope: Some(false),
            ..req.clone()
        },
    };
    if !verifies_envelope(req) || req.mode == Mode::Static {
        return vec![requested];
    }
    let Some(v) = req.speed_kmh else {
        return vec![requested];
    };
    let speeds = speed_grid_kmh(v);
    let eccs: Vec<f64> = if e.abs() > TOLERANCE {
        vec![e, -e]
    } else {
        vec![e]
    };
    let counts: Vec<usize> = if n > 1 { vec![n, 1] } else { vec![n] };
    let currents: Vec<bool> = if req.current.is_some() {
        vec![true, false]
    } else {
        vec![false]
    };

    let mut out = vec![requested];
    // Requested values first in each list so case 0 is the requested crossing.
    let mut speeds_ordered = vec![v];
    speeds_ordered.extend(speeds.iter().copied().filter(|s| (s - v).abs() > TOLERANCE));
    for &s in &speeds_ordered {
        for (ei, &ecc) in eccs.iter().enumerate() {
            for (ci, &count) in counts.iter().enumerate() {
                for (wi, &with_current) in currents.iter().enumerate() {
                    let is_requested = (s - v).abs() <= TOLERANCE && ei == 0 && ci == 0 && wi == 0;
                    if is_requested {
                        continue;
                    }
                    let mut parts = vec![format!("{s} km/h")];
                    if ei == 1 {
                        parts.push(format!("mirrored eccentricity {ecc} m"));
                    }
                    if ci == 1 {
                        parts.push("single vehicle".into());
                    }
                    if wi == 1 {
                        parts.push("still water".into());
                    }
                    let mut r = req.clone();
                    r.speed_kmh = Some(s);
                    r.eccentricity_m = Some(ecc);
                    r.convoy = req.convoy.map(|c| ConvoySpec { count, ..c });
                    if !with_current {
                        r.current = None;
                        r.boats = None;
                        r.optimise_boat_forces = None;
                    }
                    r.verify_envelope = Some(false);
                    out.push(Case {
                        index: out.len(),
                        label: parts.join(", "),
                        requested: false,
                        speed_kmh: Some(s),
                        eccentricity_m: ecc,
                        convoy_count: count,
                        with_current,
                        current_ms: if with_current { current_ms(req) } else { 0.0 },
                        request: r,
                    });
                }
            }
        }
    }
    out
}

/// Relative cost of a case (simulated seconds ∝ 1 / speed), for progress weighting.
pub fn case_weight(case: &Case) -> f64 {
    match case.speed_kmh {
        Some(v) if v > 0.0 => 1.0 / v,
        _ => 1.0,
    }
}
