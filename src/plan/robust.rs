//! The robust verdict (issue 26): a GO must hold across the inputs nobody measured
//! (`crate::input::uncertainty`'s box), not only at their nominal values.
//!
//! The worst point of the box × the speed band is searched for, after the nominal plan:
//!
//! 1. **Tornado.** Each varying input alone at each end of its range, the others nominal, on
//!    the nominal governing case. The inputs that carry mass (added-mass coefficient, water
//!    density, bridge mass) move the bridge's frequencies and with them the speed at which a
//!    crossing peaks; so each such solve is made at the governing speed moved with the
//!    bridge's first vertical frequency (the same reduced speed v/f; clamped to the case's
//!    speed band), where the shifted peak is, not at the nominal speed, where it was.
//! 2. **Screen.** With δᵢ the largest rise of the utilisation over the nominal U₀ at either
//!    end of input i (0 when neither rises), the crossing is *screened* — GO without searching
//!    the box's corners — when U₀ + 2·Σ δᵢ ≤ the limit and every tornado solve is GO.
//! 3. **Search.** Otherwise the candidate worst corner takes every input at its worse end
//!    (an input both of whose ends fall stays nominal: its maximum is inside). The whole plan
//!    — every bounding case and the speed refinement — is solved again at that corner, since
//!    the peak moves with the inputs. Then each input of the corner is flipped to its other
//!    end on the corner's governing case (speed-matched as in 1); a flip that is worse moves
//!    the corner there and the plan is solved again, at most [`MAX_ROUNDS`] times. A search
//!    that still finds a worse flip after the last round has not converged: NO-GO.
//!
//! The robust utilisation is the worst of every point solved (the governing rule of the
//! planner: a NO-GO first, then the highest utilisation), or the screen's bound U₀ + 2·Σ δᵢ for
//! a screened crossing. **GO** only when it passes; **NO-GO (not robust)** when the nominal
//! passes and a point of the box fails, naming the inputs of the worst point; **NO-GO** when
//! the nominal fails (no search).
//!
//! What the method can miss, and the bound (docs/service.md, *Robust verdicts*):
//! - in speed, what the refinement can miss (its tolerance, 0.1 km/h either side of a peak);
//! - in the inputs, the corners that a coordinate-wise search does not visit. Write the band's
//!   worst utilisation F over the box as the additive model F̂ fitted by the tornado plus an
//!   interaction remainder. At the final corner every single flip was solved, so the measured
//!   flip effects differ from the tornado's predicted ones by the interactions of that input
//!   with all the others; `interaction` reports the largest such difference, ε. An unvisited
//!   corner differs from the final one in a set S of inputs; its F is at most the final
//!   corner's plus Σ_{i∈S} (its single-flip effect, ≤ 0) plus the interactions among S, which
//!   for a remainder that is a sum of pairwise terms is at most |S|·ε/2... so with k inputs the
//!   miss is at most (k−1)·ε/2 — reported as `miss_bound`, and shown small against the margin
//!   by a denser second method on the hinged bridge (`tests/robust.rs`).
//! - The screen rests on the same additive model: a crossing whose worst point fails has
//!   F_max > limit; the screen passes only if U₀ + 2·Σ δᵢ ≤ limit, i.e. when the interactions
//!   and the moved peak would have to add more than the whole first-order effect Σ δᵢ on top
//!   of it. `tests/robust.rs` searches every screened case of its set in full and holds the
//!   screen's bound above the full search's result.
//!
//! Every solve goes through the planner's [`SolveCase`], so the outcome cache serves repeated
//! points (a capacity study's lines share their corners).

use serde::{Deserialize, Serialize};

use super::cases::TOLERANCE;
use super::{Plan, SolveCase, Solved, SolvedCase, is_worse};
use crate::fem::model::{Mode, Scenario};
use crate::fem::{self, Control, Outcome, SolveError, Verdict};
use crate::input::uncertainty::{Input, InputRange, UncertaintyBox, apply};

/// Rounds of the corner search (each solves the whole plan at a corner).
pub const MAX_ROUNDS: usize = 2;

/// The robust verdict's three answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RobustVerdict {
    #[serde(rename = "GO")]
    Go,
    /// The nominal inputs pass, a point of the box fails.
    #[serde(rename = "NO-GO (not robust)")]
    NoGoNotRobust,
    /// The nominal inputs fail.
    #[serde(rename = "NO-GO")]
    NoGo,
}

impl RobustVerdict {
    pub fn as_str(self) -> &'static str {
        match self {
            RobustVerdict::Go => "GO",
            RobustVerdict::NoGoNotRobust => "NO-GO (not robust)",
            RobustVerdict::NoGo => "NO-GO",
        }
    }
    /// The two-valued verdict a permit and the card read.
    pub fn verdict(self) -> Verdict {
        match self {
            RobustVerdict::Go => Verdict::Go,
            _ => Verdict::NoGo,
        }
    }
}

/// One input's value at a point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InputValue {
    pub input: Input,
    pub value: f64,
}

/// A solved point of the box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointResult {
    /// The inputs off their nominal value (empty: the nominal point).
    pub inputs: Vec<InputValue>,
    /// The case solved (its label in the plan) and its speed.
    pub case: String,
    pub speed_kmh: Option<f64>,
    pub verdict: Verdict,
    pub freeboard_utilisation: f64,
}

/// One end of a tornado bar.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TornadoEnd {
    pub value: f64,
    pub freeboard_utilisation: f64,
    /// The speed solved: the governing speed moved with the first vertical frequency.
    pub speed_kmh: Option<f64>,
    pub verdict: Verdict,
}

/// One input's bar: the governing case at each end of its range, the others nominal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TornadoBar {
    pub input: Input,
    pub nominal: f64,
    /// `None` where the range ends at the nominal value.
    pub low: Option<TornadoEnd>,
    pub high: Option<TornadoEnd>,
    /// Largest |utilisation − nominal utilisation| at either end.
    pub swing: f64,
}

/// How the box was searched.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Search {
    /// Corners whose whole plan was solved, in order.
    pub corners: Vec<PointResult>,
    pub rounds: usize,
    pub converged: bool,
    /// Largest difference between a measured single flip at the final corner and the
    /// tornado's prediction of it (the inputs' interaction), and the bound it gives on what
    /// the coordinate search can miss among the corners (module docs).
    pub interaction: f64,
    pub miss_bound: f64,
}

/// The robust verdict of a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Robust {
    pub verdict: RobustVerdict,
    /// The worst point's utilisation, or the screen's bound for a screened crossing.
    pub freeboard_utilisation: f64,
    pub nominal_utilisation: f64,
    pub freeboard_limit: f64,
    /// GO from the screen, without searching the corners.
    pub screened: bool,
    /// U₀ + 2·Σ δᵢ (module docs).
    pub screen_bound: Option<f64>,
    /// The box verified over.
    #[serde(rename = "box")]
    pub uncertainty: Vec<InputRange>,
    /// The worst point solved.
    pub worst: PointResult,
    /// One bar per varying input, largest swing first.
    pub tornado: Vec<TornadoBar>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<Search>,
    /// The probability of exceeding the limit from sampling the box (`uncertainty.samples`);
    /// it never changes the verdict.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exceedance: Option<Exceedance>,
    /// Crossings solved for the box (the nominal plan's not counted).
    pub solves: usize,
    pub reason: String,
}

/// The most solves [`search`] can add to a plan's: the tornado (two per input), then per
/// round the whole plan again and two flips per input. `(rounds, single solves)`: the plan is
/// solved again at most `rounds` times, and `single solves` more single cases (each at most
/// the plan's costliest case).
pub fn bound(b: &UncertaintyBox) -> (usize, usize) {
    if !b.searched() {
        return (0, 0);
    }
    let k = b.varying().count();
    (MAX_ROUNDS + b.samples, 2 * k + MAX_ROUNDS * 2 * k)
}

/// The probability of exceeding the limit estimated by sampling the box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Exceedance {
    pub samples: usize,
    /// Samples whose whole plan is NO-GO.
    pub exceeded: usize,
    pub probability: f64,
    /// Wilson's 95 % score interval for the probability.
    pub wilson95: [f64; 2],
    /// What the probability assumes.
    pub distribution: String,
}

/// Wilson's score interval for k successes in n trials at z = 1.96 (95 %).
pub fn wilson95(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n, z) = (k as f64, n as f64, 1.96f64);
    let p = k / n;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// `n` Latin-hypercube points of `b` (each varying input's range cut into n strata, one
/// sample in each, the strata in an order of their own per input), from a fixed seed so the
/// estimate repeats.
pub fn latin_hypercube(b: &UncertaintyBox, n: usize) -> Vec<Vec<f64>> {
    // xorshift64*, seeded once: deterministic.
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    };
    let strata: Vec<Vec<usize>> = b
        .inputs
        .iter()
        .map(|_| {
            let mut s: Vec<usize> = (0..n).collect();
            for i in (1..n).rev() {
                let j = ((next() * (i + 1) as f64) as usize).min(i);
                s.swap(i, j);
            }
            s
        })
        .collect();
    (0..n)
        .map(|k| {
            b.inputs
                .iter()
                .zip(&strata)
                .map(|(r, s)| r.min + (s[k] as f64 + next()) / n as f64 * (r.max - r.min))
                .collect()
        })
        .collect()
}

/// Progress shares: the nominal plan, the tornado, the search.
pub const NOMINAL_PROGRESS: f64 = 0.5;
const TORNADO_PROGRESS: f64 = 0.15;

/// The point `b`'s nominal with input `i` at `x`.
fn with(b: &UncertaintyBox, i: usize, x: f64) -> Vec<f64> {
    let mut p = b.nominal();
    p[i] = x;
    p
}

fn describe(b: &UncertaintyBox, p: &[f64]) -> Vec<InputValue> {
    b.describe(p)
        .into_iter()
        .map(|(input, value)| InputValue { input, value })
        .collect()
}

/// The speed band [km/h] of the plan's line that `c` lies on (its grid's slowest and fastest
/// speeds), or `None` for a plan without a speed grid.
fn band(plan: &Plan, c: &SolvedCase) -> Option<(f64, f64)> {
    let v = c.case.speed_kmh?;
    let same = |d: &super::cases::Case| {
        (d.eccentricity_m - c.case.eccentricity_m).abs() <= TOLERANCE
            && d.convoy_count == c.case.convoy_count
            && d.with_current == c.case.with_current
    };
    let speeds = plan
        .cases
        .iter()
        .filter(|(d, _)| same(d))
        .filter_map(|(d, _)| d.speed_kmh);
    let (lo, hi) = speeds.fold((v, v), |(lo, hi), s| (lo.min(s), hi.max(s)));
    Some((lo, hi))
}

/// The first vertical frequency of the bridge `s` is solved on [Hz] (prepared here: the modes
/// are cheap beside a crossing), memoised by bridge and analysis across searches — a capacity
/// study's assessments move to the same few points of the box — in a bounded table
/// ([`FREQUENCY_MEMO`] entries, the oldest dropped first). A pure function of its key, so the
/// memo changes no result.
struct Frequencies;

/// Entries of the first-vertical-frequency memo.
pub const FREQUENCY_MEMO: usize = 64;

static MEMO: std::sync::Mutex<Vec<(String, f64)>> = std::sync::Mutex::new(Vec::new());

impl Frequencies {
    fn of(&mut self, s: &Scenario) -> Result<f64, SolveError> {
        let key = serde_json::to_string(&(&s.bridge, &s.analysis)).expect("bridge serialises");
        if let Some((_, f)) = MEMO
            .lock()
            .expect("frequency memo")
            .iter()
            .find(|(k, _)| *k == key)
        {
            return Ok(*f);
        }
        let f = fem::prepare(&s.bridge, &s.analysis)?.first_vertical_hz();
        let mut m = MEMO.lock().expect("frequency memo");
        if m.len() >= FREQUENCY_MEMO {
            m.remove(0);
        }
        m.push((key, f));
        Ok(f)
    }
}

/// The search's state: every point solved so far.
struct Searcher<'a, 's> {
    plan: &'a Plan,
    b: &'a UncertaintyBox,
    solve: &'a mut SolveCase<'s>,
    freq: Frequencies,
    solves: usize,
    /// The worst point so far and its outcome's verdict and utilisation.
    worst: Option<(PointResult, Outcome)>,
}

impl Searcher<'_, '_> {
    fn consider(&mut self, point: PointResult, outcome: &Outcome) {
        let worse = match &self.worst {
            None => true,
            Some((_, o)) => is_worse(outcome, o),
        };
        if worse {
            self.worst = Some((point, outcome.clone()));
        }
    }

    /// Solve case `c` (its nominal scenario) of a plan solved at point `from` again at point
    /// `to`, at its speed moved with the first vertical frequency (clamped to its line's band).
    fn matched(
        &mut self,
        c: &SolvedCase,
        from: &[f64],
        to: &[f64],
        ctl: &Control,
    ) -> Result<(Outcome, Option<f64>), SolveError> {
        let mut s = apply(&c.scenario, self.b, to);
        let mut speed = c.case.speed_kmh;
        if s.mode == Mode::Dynamic
            && let (Some(v), Some((lo, hi))) = (c.case.speed_kmh, band(self.plan, c))
        {
            let f_from = self.freq.of(&apply(&c.scenario, self.b, from))?;
            let f_to = self.freq.of(&s)?;
            // Speeds as the refinement rounds a vertex (0.001 km/h), so repeated points share
            // a cache entry.
            let moved = ((v * f_to / f_from).clamp(lo, hi) * 1000.0).round() / 1000.0;
            if (moved - v).abs() > TOLERANCE {
                s.speed_ms = moved / 3.6;
                speed = Some(moved);
            }
        }
        let o = (self.solve)(&s, ctl)?;
        self.solves += 1;
        Ok((o, speed))
    }
}

/// A point in words: its inputs off nominal, then the case and speed.
pub fn describe_point(p: &PointResult) -> String {
    let named = if p.inputs.is_empty() {
        "the nominal inputs".to_string()
    } else {
        p.inputs
            .iter()
            .map(|x| {
                format!(
                    "{} {}",
                    x.input.name(),
                    crate::input::resolve::fmt_num(x.value)
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let speed = p.speed_kmh.map_or(String::new(), |v| {
        format!(" at {} km/h", crate::input::resolve::fmt_num(v))
    });
    format!("{named} on case \"{}\"{speed}", p.case)
}

/// The plan solved at point `p` of its box (its cases stay nominal; the planner moves each
/// scenario to `p` when it solves it).
pub fn plan_at(plan: &Plan, p: &[f64]) -> Plan {
    Plan {
        point: Some(p.to_vec()),
        ..plan.clone()
    }
}

/// [`search`], then (with `uncertainty.samples`) the probability of exceeding the limit from
/// that many Latin-hypercube samples of the box, each a whole plan at its point: the share of
/// samples NO-GO, with Wilson's 95 % interval. The samples are uniform over the box — an
/// assumption (the ranges say what is plausible, not how likely): it is stated in the result.
pub fn search_and_sample(
    plan: &Plan,
    nominal: &Solved,
    ctl: &Control,
    solve: &mut SolveCase<'_>,
    execute_plan: &dyn Fn(&Plan, &Control, &mut SolveCase<'_>) -> Result<Solved, SolveError>,
) -> Result<Option<Robust>, SolveError> {
    let Some(mut r) = search(plan, nominal, ctl, solve, execute_plan)? else {
        return Ok(None);
    };
    let n = plan.uncertainty.samples;
    if n > 0 && r.verdict != RobustVerdict::NoGo {
        let quiet = Control {
            progress: None,
            cancel: ctl.cancel,
        };
        let mut exceeded = 0;
        for point in latin_hypercube(&plan.uncertainty, n) {
            let mut counted = |s: &Scenario, c: &Control| {
                r.solves += 1;
                solve(s, c)
            };
            let solved = execute_plan(&plan_at(plan, &point), &quiet, &mut counted)?;
            exceeded += usize::from(solved.governing().outcome.verdict == Verdict::NoGo);
        }
        r.exceedance = Some(Exceedance {
            samples: n,
            exceeded,
            probability: exceeded as f64 / n as f64,
            wilson95: wilson95(exceeded, n),
            distribution: "each input uniform over its range, independent (Latin hypercube)".into(),
        });
    }
    Ok(Some(r))
}

/// The robust verdict of `plan`, whose nominal solve is `nominal`; `None` when the box is not
/// searched (`uncertainty.nominal_only`, or no input varies). `execute_plan` solves a plan
/// (the planner's [`super::execute_with`]: bounding cases and refinement) with the given
/// solve and progress.
pub fn search(
    plan: &Plan,
    nominal: &Solved,
    ctl: &Control,
    solve: &mut SolveCase<'_>,
    execute_plan: &dyn Fn(&Plan, &Control, &mut SolveCase<'_>) -> Result<Solved, SolveError>,
) -> Result<Option<Robust>, SolveError> {
    let b = &plan.uncertainty;
    if !b.searched() {
        return Ok(None);
    }
    let g0 = nominal.governing();
    let gov = &g0.outcome;
    let (u0, limit) = (gov.freeboard_utilisation, gov.freeboard_limit);
    let nominal_point = PointResult {
        inputs: Vec::new(),
        case: g0.case.label.clone(),
        speed_kmh: g0.case.speed_kmh,
        verdict: gov.verdict,
        freeboard_utilisation: u0,
    };
    let ranges = b.inputs.clone();
    if gov.verdict == Verdict::NoGo {
        return Ok(Some(Robust {
            verdict: RobustVerdict::NoGo,
            freeboard_utilisation: u0,
            nominal_utilisation: u0,
            freeboard_limit: limit,
            screened: false,
            screen_bound: None,
            uncertainty: ranges,
            worst: nominal_point,
            tornado: Vec::new(),
            search: None,
            exceedance: None,
            solves: 0,
            reason: "NO-GO at the nominal inputs: the box was not searched".into(),
        }));
    }
    let mut sr = Searcher {
        plan,
        b,
        solve,
        freq: Frequencies,
        solves: 0,
        worst: None,
    };
    sr.consider(nominal_point, gov);
    let nominal_p = b.nominal();
    let varying: Vec<usize> = b.varying().map(|(i, _)| i).collect();
    let k = varying.len();
    let report = |f: f64| ctl.report(NOMINAL_PROGRESS + f * (1.0 - NOMINAL_PROGRESS));
    let quiet = Control {
        progress: None,
        cancel: ctl.cancel,
    };

    // 1. Tornado.
    let mut bars = Vec::with_capacity(k);
    let mut all_go = true;
    for (n, &i) in varying.iter().enumerate() {
        let r = b.inputs[i];
        let end = |x: f64, sr: &mut Searcher| -> Result<Option<TornadoEnd>, SolveError> {
            if x == r.nominal {
                return Ok(None);
            }
            let p = with(b, i, x);
            let (o, speed) = sr.matched(g0, &nominal_p, &p, &quiet)?;
            sr.consider(
                PointResult {
                    inputs: describe(b, &p),
                    case: g0.case.label.clone(),
                    speed_kmh: speed,
                    verdict: o.verdict,
                    freeboard_utilisation: o.freeboard_utilisation,
                },
                &o,
            );
            Ok(Some(TornadoEnd {
                value: x,
                freeboard_utilisation: o.freeboard_utilisation,
                speed_kmh: speed,
                verdict: o.verdict,
            }))
        };
        let low = end(r.min, &mut sr)?;
        let high = end(r.max, &mut sr)?;
        if ctl.cancelled() {
            return Err(SolveError::Cancelled);
        }
        let swing = [low, high]
            .iter()
            .flatten()
            .map(|e| (e.freeboard_utilisation - u0).abs())
            .fold(0.0, f64::max);
        all_go &= [low, high]
            .iter()
            .flatten()
            .all(|e| e.verdict == Verdict::Go);
        bars.push(TornadoBar {
            input: r.input,
            nominal: r.nominal,
            low,
            high,
            swing,
        });
        report(TORNADO_PROGRESS * (n + 1) as f64 / k as f64);
    }
    // δᵢ: the largest rise at either end.
    let rise = |bar: &TornadoBar| {
        [bar.low, bar.high]
            .iter()
            .flatten()
            .map(|e| e.freeboard_utilisation - u0)
            .fold(0.0, f64::max)
    };
    let first_order: f64 = bars.iter().map(rise).sum();
    let screen_bound = u0 + 2.0 * first_order;
    let mut tornado = bars.clone();
    tornado.sort_by(|a, b| b.swing.total_cmp(&a.swing));

    // 2. Screen.
    if all_go && screen_bound <= limit {
        ctl.report(1.0);
        let (worst, _) = sr.worst.clone().expect("the nominal point");
        return Ok(Some(Robust {
            verdict: RobustVerdict::Go,
            freeboard_utilisation: screen_bound,
            nominal_utilisation: u0,
            freeboard_limit: limit,
            screened: true,
            screen_bound: Some(screen_bound),
            uncertainty: ranges,
            worst,
            tornado,
            search: None,
            exceedance: None,
            solves: sr.solves,
            reason: format!(
                "GO across the box, screened: the nominal {:.1}% plus twice the tornado's first-order rise {:.1}% is {:.1}%, within the {:.0}% limit",
                u0 * 100.0,
                first_order * 100.0,
                screen_bound * 100.0,
                limit * 100.0
            ),
        }));
    }

    // 3. Search. The candidate corner: each input at its worse end (nominal when both fall).
    let ends_of = |bar: &TornadoBar| [bar.low, bar.high];
    let mut corner = nominal_p.clone();
    for (bar, &i) in bars.iter().zip(&varying) {
        let best = ends_of(bar)
            .iter()
            .flatten()
            .filter(|e| e.freeboard_utilisation > u0 || e.verdict == Verdict::NoGo)
            .max_by(|a, b| {
                (a.verdict == Verdict::NoGo, a.freeboard_utilisation)
                    .partial_cmp(&(b.verdict == Verdict::NoGo, b.freeboard_utilisation))
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|e| e.value);
        if let Some(x) = best {
            corner[i] = x;
        }
    }
    let mut visited: Vec<Vec<f64>> = Vec::new();
    let mut corners = Vec::new();
    let (mut converged, mut interaction, mut rounds) = (false, 0.0f64, 0);
    while rounds < MAX_ROUNDS {
        rounds += 1;
        visited.push(corner.clone());
        let share = |f: f64| {
            report(
                TORNADO_PROGRESS
                    + (1.0 - TORNADO_PROGRESS) * ((rounds - 1) as f64 + f) / MAX_ROUNDS as f64,
            )
        };
        let sub = ctl.with_progress(&share);
        let at = plan_at(plan, &corner);
        let mut counted = |s: &Scenario, c: &Control| {
            sr.solves += 1;
            (sr.solve)(s, c)
        };
        let solved = execute_plan(&at, &sub, &mut counted)?;
        // The mirrored cases of the plan were not solved: they are counted by the planner.
        let g = solved.governing();
        let here = PointResult {
            inputs: describe(b, &corner),
            case: g.case.label.clone(),
            speed_kmh: g.case.speed_kmh,
            verdict: g.outcome.verdict,
            freeboard_utilisation: g.outcome.freeboard_utilisation,
        };
        corners.push(here.clone());
        sr.consider(here, &g.outcome);
        // Flips of each input at the corner's governing case.
        let u_here = g.outcome.freeboard_utilisation;
        let mut better: Option<(Vec<f64>, Outcome)> = None;
        interaction = 0.0;
        for (bar, &i) in bars.iter().zip(&varying) {
            let r = b.inputs[i];
            let others: Vec<f64> = [r.min, r.nominal, r.max]
                .into_iter()
                .filter(|&x| x != corner[i])
                .filter(|&x| corner[i] == r.nominal || x != r.nominal)
                .collect();
            for x in others {
                let mut q = corner.clone();
                q[i] = x;
                // The governing case of the corner's plan, moved from the corner to q.
                let (o, speed) = sr.matched(g, &corner, &q, &quiet)?;
                let point = PointResult {
                    inputs: describe(b, &q),
                    case: g.case.label.clone(),
                    speed_kmh: speed,
                    verdict: o.verdict,
                    freeboard_utilisation: o.freeboard_utilisation,
                };
                sr.consider(point, &o);
                // The tornado's prediction of this flip: the change between the two values at
                // the nominal point.
                let at_value = |v: f64| {
                    if v == r.nominal {
                        Some(u0)
                    } else {
                        ends_of(bar)
                            .iter()
                            .flatten()
                            .find(|e| e.value == v)
                            .map(|e| e.freeboard_utilisation)
                    }
                };
                if let (Some(a), Some(z)) = (at_value(corner[i]), at_value(x)) {
                    let predicted = z - a;
                    let measured = o.freeboard_utilisation - u_here;
                    interaction = interaction.max((measured - predicted).abs());
                }
                if is_worse(&o, &g.outcome)
                    && better.as_ref().is_none_or(|(_, best)| is_worse(&o, best))
                {
                    better = Some((q, o));
                }
            }
            if ctl.cancelled() {
                return Err(SolveError::Cancelled);
            }
        }
        match better {
            Some((q, _)) if !visited.contains(&q) => corner = q,
            Some(_) => {
                // The worse flip is a corner already solved in full: nothing new to learn.
                converged = true;
                break;
            }
            None => {
                converged = true;
                break;
            }
        }
    }
    ctl.report(1.0);
    let (worst, wo) = sr.worst.clone().expect("the nominal point");
    let miss_bound = (k.saturating_sub(1)) as f64 * interaction / 2.0;
    let passes = wo.verdict == Verdict::Go && worst.freeboard_utilisation <= limit && converged;
    let verdict = if passes {
        RobustVerdict::Go
    } else {
        RobustVerdict::NoGoNotRobust
    };
    let at = describe_point(&worst);
    let reason = match verdict {
        RobustVerdict::Go => format!(
            "GO across the box: the worst point found, {at}, is at {:.1}% of the depth; the limit is {:.0}%",
            worst.freeboard_utilisation * 100.0,
            limit * 100.0
        ),
        _ if !converged => format!(
            "NO-GO (not robust): the search of the box did not settle within {MAX_ROUNDS} rounds (worst found {at}, {:.1}%)",
            worst.freeboard_utilisation * 100.0
        ),
        _ => format!(
            "NO-GO (not robust): GO at the nominal inputs ({:.1}%), but {at} gives {}{:.1}% of the depth; the limit is {:.0}%",
            u0 * 100.0,
            if wo.verdict == Verdict::NoGo && worst.freeboard_utilisation <= limit {
                format!("NO-GO ({}) at ", wo.verdict_reason)
            } else {
                String::new()
            },
            worst.freeboard_utilisation * 100.0,
            limit * 100.0
        ),
    };
    Ok(Some(Robust {
        verdict,
        freeboard_utilisation: worst.freeboard_utilisation,
        nominal_utilisation: u0,
        freeboard_limit: limit,
        screened: false,
        screen_bound: Some(screen_bound),
        uncertainty: ranges,
        worst,
        tornado,
        search: Some(Search {
            corners,
            rounds,
            converged,
            interaction,
            miss_bound,
        }),
        exceedance: None,
        solves: sr.solves,
        reason,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Wilson's 95 % score interval against published values (Newcombe 1998, Table I: 0 of 10
    /// gives 0.0000–0.2775; 5 of 10 gives 0.2366–0.7634), and its edges.
    #[test]
    fn wilson_interval_matches_the_published_values() {
        let close =
            |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4;
        assert!(
            close(wilson95(0, 10), [0.0, 0.2775]),
            "{:?}",
            wilson95(0, 10)
        );
        assert!(
            close(wilson95(5, 10), [0.2366, 0.7634]),
            "{:?}",
            wilson95(5, 10)
        );
        assert_eq!(wilson95(0, 0), [0.0, 1.0]);
        let all = wilson95(10, 10);
        assert!((all[1] - 1.0).abs() < 1e-12 && all[0] > 0.7);
    }

    /// A Latin hypercube puts exactly one sample in each of the n strata of every input, and
    /// every sample inside the box; the same seed gives the same points.
    #[test]
    fn latin_hypercube_fills_every_stratum_once() {
        let b = UncertaintyBox {
            inputs: vec![
                InputRange {
                    input: Input::DampingRatio,
                    min: 0.03,
                    nominal: 0.05,
                    max: 0.07,
                    from: crate::input::uncertainty::RangeSource::Default,
                },
                InputRange {
                    input: Input::BridgeMassScale,
                    min: 0.95,
                    nominal: 1.0,
                    max: 1.05,
                    from: crate::input::uncertainty::RangeSource::Default,
                },
            ],
            nominal_only: false,
            samples: 8,
        };
        let pts = latin_hypercube(&b, 8);
        assert_eq!(pts.len(), 8);
        for (i, r) in b.inputs.iter().enumerate() {
            let mut seen = [false; 8];
            for p in &pts {
                assert!(p[i] >= r.min && p[i] <= r.max);
                let k = ((p[i] - r.min) / (r.max - r.min) * 8.0).floor() as usize;
                assert!(!seen[k.min(7)], "stratum {k} twice");
                seen[k.min(7)] = true;
            }
            assert!(seen.iter().all(|&s| s));
        }
        assert_eq!(pts, latin_hypercube(&b, 8));
    }
}
