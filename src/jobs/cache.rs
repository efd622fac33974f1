//! The outcome cache: a crossing whose fully resolved scenario (bridge, vehicles, speed,
//! spacing, eccentricity, current, analysis settings) and solver build were solved before is
//! not solved again. The key is the SHA-256 of the solver build's id and the scenario's JSON;
//! the value is the `Outcome` JSON, kept in memory (`pontoon card` without a database) or in
//! the store (the service and `pontoon card --database`: reused across studies, assessments
//! and restarts). The outcome's detail (`fem::OutcomeDetail`: envelopes, histories — nearly
//! all of its size) is kept apart, written and read only for readers that ask for it
//! ([`Detail::Full`], assessments); a study stores and reads the rest ([`Detail::Summary`]).
//!
//! The solver build's id is the crate version with a hash of the running executable's bytes:
//! every node running the same binary shares the cache (a cluster of one image), and any
//! other build starts a fresh one, so an outcome is never reused by a solver that might
//! compute it differently (docs/service.md, *Outcome cache*).
//!
//! Beside the outcomes, the cache memoises a study's assessments ([`crate::study::SummaryMemo`]):
//! the key is the SHA-256 of the solver build's id and the whole plan — the request as
//! submitted and made explicit, the condition's echo, and every planned case with its fully
//! resolved scenario in plan order — and the value the planner's `Summary`. The planner is
//! deterministic on a plan (the same cases, the same outcomes, the same refinement, the same
//! governing case), so a memoised summary is exactly the one executing the plan would give;
//! a repeated study then reads one compact summary per assessment instead of every crossing's
//! full outcome. A memoised assessment's crossings count as reused (`reused`), and so do an
//! executed one's mirror images (`plan::execute_with`), so `solved + reused` is the same
//! whichever way an assessment was answered.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use sha2::{Digest, Sha256};

use crate::fem::model::Scenario;
use crate::fem::{self, Control, Outcome, PreparedBridge, SolveError};
use crate::input::request::ScenarioRequest;
use crate::plan::{Plan, Summary};
use crate::store::{Store, timestamp};

/// The id of this solver build (see the module docs): the crate version and the SHA-256 of
/// the running executable's bytes (`/proc/self/exe`, which is the image this process runs
/// even if the file was replaced since; else the executable's path). Two nodes running the
/// same binary share outcomes; any other binary — another commit, toolchain or build
/// setting — shares none.
pub fn solver_build() -> &'static str {
    static ID: OnceLock<String> = OnceLock::new();
    ID.get_or_init(|| {
        let exe = executable_hash()
            // Unknown executable: a per-process id, so nothing is ever shared.
            .unwrap_or_else(|_| format!("unknown-{}", uuid::Uuid::new_v4().simple()));
        format!("{}+{exe}", crate::signing::SOLVER_VERSION)
    })
}

/// `sha256:` and the first 32 hex digits of the running executable's SHA-256.
fn executable_hash() -> std::io::Result<String> {
    use std::io::Read;
    let mut f = std::fs::File::open("/proc/self/exe")
        .or_else(|_| std::env::current_exe().and_then(std::fs::File::open))?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    let hex: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    Ok(format!("sha256:{}", &hex[..32]))
}

/// The cache key of one crossing. A lone vehicle's clear gap is left out: the solver reads
/// `spacing_m` only to place a vehicle behind the one before it (`fem::model::vehicle::Column::new`)
/// and otherwise only echoes it in the outcome, which [`Cache::solve`] sets from the scenario
/// on a hit — so a single vehicle's crossing under caution (45.7 m gap) and under risk (no
/// gap rule) is one crossing (`tests` below solve both and compare).
pub fn key(s: &Scenario) -> String {
    let mut h = Sha256::new();
    h.update(solver_build().as_bytes());
    h.update(b"\n");
    let json = if s.vehicles.len() == 1 {
        serde_json::to_vec(&Scenario {
            spacing_m: 0.0,
            ..s.clone()
        })
    } else {
        serde_json::to_vec(s)
    };
    h.update(json.expect("scenario serialises"));
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// The memo key of a study assessment: `request` as submitted and its plan `p` (each part
/// length-prefixed, so no two plans share a byte stream).
pub fn plan_key(request: &ScenarioRequest, p: &Plan) -> String {
    fn part(h: &mut Sha256, v: &impl serde::Serialize) {
        let b = serde_json::to_vec(v).expect("plan serialises");
        h.update((b.len() as u64).to_le_bytes());
        h.update(b);
    }
    let mut h = Sha256::new();
    part(&mut h, &"summary-memo-1");
    part(&mut h, &solver_build());
    part(&mut h, request);
    part(&mut h, &p.request);
    part(&mut h, &p.condition);
    part(&mut h, &p.applied);
    for (case, scenario) in &p.cases {
        part(&mut h, case);
        part(&mut h, &case.request);
        part(&mut h, scenario);
    }
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// How much of an outcome a caller of [`Cache::solve`] reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// The whole outcome: an assessment stores each case's outcome with its envelopes and
    /// histories.
    Full,
    /// The outcome without its [`fem::OutcomeDetail`] (those fields empty, whether it was read or
    /// solved): the verdict, the scalars, the warnings and the echoes, all a capacity study
    /// reads. Stored so, an entry is a few kB instead of about 0.17 MB.
    Summary,
}

/// A stored outcome: its JSON without the detail, and the detail's JSON when stored.
type Entry = (String, Option<String>);

enum Backend {
    /// Outcomes, then memoised summaries.
    Memory(
        Mutex<HashMap<String, Entry>>,
        Mutex<HashMap<String, String>>,
    ),
    Store(Arc<dyn Store>, tokio::runtime::Handle),
}

/// The cache with its counters.
pub struct Cache {
    backend: Backend,
    /// Crossings solved.
    pub solved: AtomicU64,
    /// Crossings not solved: outcomes read from the cache, and the crossings of assessments
    /// answered by the summary memo.
    pub reused: AtomicU64,
    /// Assessments answered by the summary memo.
    pub memo_hits: AtomicU64,
}

impl Cache {
    /// Kept in this process only.
    pub fn memory() -> Cache {
        Cache {
            backend: Backend::Memory(Mutex::new(HashMap::new()), Mutex::new(HashMap::new())),
            solved: AtomicU64::new(0),
            reused: AtomicU64::new(0),
            memo_hits: AtomicU64::new(0),
        }
    }

    /// Kept in `store`; lookups run on `rt` (call [`Cache::solve`] from a blocking thread).
    pub fn store(store: Arc<dyn Store>, rt: tokio::runtime::Handle) -> Cache {
        Cache {
            backend: Backend::Store(store, rt),
            solved: AtomicU64::new(0),
            reused: AtomicU64::new(0),
            memo_hits: AtomicU64::new(0),
        }
    }

    /// A store call's value; a failed one is logged and is `None` (a lookup's miss, a write's
    /// lost entry).
    fn logged<T>(what: &str, r: crate::store::StoreResult<T>) -> Option<T> {
        r.map_err(|e| tracing::warn!(error = %e, "{what}")).ok()
    }

    /// The entry stored under `k`, with its detail only when `with_detail`.
    fn read_outcome(&self, k: &str, with_detail: bool) -> Option<Entry> {
        match &self.backend {
            Backend::Memory(outcomes, _) => {
                let m = outcomes.lock().expect("cache");
                let (o, d) = m.get(k)?;
                Some((o.clone(), d.as_ref().filter(|_| with_detail).cloned()))
            }
            Backend::Store(s, rt) => {
                let r = rt.block_on(s.get_outcome(k, with_detail));
                Self::logged("outcome cache lookup failed; solving", r).flatten()
            }
        }
    }

    /// Store an outcome under `k`: a second store of a key keeps the first outcome and only
    /// adds a detail the entry lacked.
    fn write_outcome(&self, k: String, outcome: String, detail: Option<String>) {
        match &self.backend {
            Backend::Memory(outcomes, _) => {
                let mut m = outcomes.lock().expect("cache");
                let e = m.entry(k).or_insert((outcome, None));
                if e.1.is_none() {
                    e.1 = detail;
                }
            }
            Backend::Store(s, rt) => {
                let now = timestamp(chrono::Utc::now());
                let r = rt.block_on(s.put_outcome(&k, &outcome, detail.as_deref(), &now));
                Self::logged("outcome cache write failed; the entry is lost", r);
            }
        }
    }

    /// The summary memoised under `k` (a failed lookup is logged and is a miss).
    fn read_summary(&self, k: &str) -> Option<String> {
        match &self.backend {
            Backend::Memory(_, summaries) => summaries.lock().expect("cache").get(k).cloned(),
            Backend::Store(s, rt) => {
                let r = rt.block_on(s.get_summary_memo(k));
                Self::logged("summary memo lookup failed; executing the plan", r).flatten()
            }
        }
    }

    /// Memoise `text` under `k` (a failed write is logged: the entry is only lost).
    fn write_summary(&self, k: String, text: String) {
        match &self.backend {
            Backend::Memory(_, summaries) => {
                summaries.lock().expect("cache").entry(k).or_insert(text);
            }
            Backend::Store(s, rt) => {
                let now = timestamp(chrono::Utc::now());
                let r = rt.block_on(s.put_summary_memo(&k, &text, &now));
                Self::logged("summary memo write failed; the entry is lost", r);
            }
        }
    }

    fn get(&self, k: &str, detail: Detail) -> Option<Outcome> {
        let full = detail == Detail::Full;
        let (text, detail_text) = self.read_outcome(k, full)?;
        // An entry a study stored has no detail: for a full read it is a miss (the crossing
        // is solved, and its detail added to the entry).
        if full && detail_text.is_none() {
            return None;
        }
        // An unreadable entry (e.g. a non-finite number) is a miss: the crossing is solved.
        let mut o: Outcome = serde_json::from_str(&text).ok()?;
        if let Some(d) = detail_text {
            o.restore_detail(serde_json::from_str(&d).ok()?);
        } else {
            // An entry stored whole, before the detail had a column of its own.
            o.take_detail();
        }
        Some(o)
    }

    fn put(&self, k: String, o: &mut Outcome, detail: Detail) {
        let d = o.take_detail();
        let text = serde_json::to_string(&*o).expect("outcome serialises");
        let detail_text = match detail {
            Detail::Full => {
                let t = serde_json::to_string(&d).expect("outcome detail serialises");
                o.restore_detail(d);
                Some(t)
            }
            Detail::Summary => None,
        };
        self.write_outcome(k, text, detail_text);
    }

    /// The outcome of `s` on `prepared`, with as much of it as `detail` asks for: from the
    /// cache, or solved and stored (with its detail only for [`Detail::Full`]). Blocking.
    pub fn solve(
        &self,
        prepared: &PreparedBridge,
        s: &Scenario,
        ctl: &Control,
        detail: Detail,
    ) -> Result<Outcome, SolveError> {
        let k = key(s);
        if let Some(mut o) = self.get(&k, detail) {
            // The one field a key may leave out (a lone vehicle's gap) is an echo.
            o.spacing_m = s.spacing_m;
            self.reused.fetch_add(1, Ordering::Relaxed);
            ctl.report(1.0);
            return Ok(o);
        }
        let mut o = fem::assess_prepared(prepared, s, ctl)?;
        self.solved.fetch_add(1, Ordering::Relaxed);
        self.put(k, &mut o, detail);
        Ok(o)
    }

    /// (solved, reused) so far.
    pub fn counts(&self) -> (u64, u64) {
        (
            self.solved.load(Ordering::Relaxed),
            self.reused.load(Ordering::Relaxed),
        )
    }
}

impl crate::study::SummaryMemo for Cache {
    fn get(&self, request: &ScenarioRequest, plan: &Plan) -> Option<Summary> {
        let text = self.read_summary(&plan_key(request, plan))?;
        // An unreadable entry is a miss: the plan is executed.
        let summary: Summary = serde_json::from_str(&text).ok()?;
        // Its robust search's solves are crossings of the assessment too.
        let crossings = summary.cases.len()
            + summary.refined_cases.len()
            + summary.robust.as_ref().map_or(0, |r| r.solves);
        self.reused.fetch_add(crossings as u64, Ordering::Relaxed);
        self.memo_hits.fetch_add(1, Ordering::Relaxed);
        Some(summary)
    }

    fn put(&self, request: &ScenarioRequest, plan: &Plan, summary: &Summary) {
        // The executed assessment's mirror images (`plan::execute_with`) were never solved:
        // they count as reused, like a memoised assessment's crossings.
        let mirrored = (summary.cases.iter().chain(&summary.refined_cases))
            .filter(|c| c.mirror_of.is_some())
            .count();
        self.reused.fetch_add(mirrored as u64, Ordering::Relaxed);
        let text = serde_json::to_string(summary).expect("summary serialises");
        self.write_summary(plan_key(request, plan), text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The build id is the crate version and the leading 128 bits of the SHA-256 of this
    /// executable's bytes, as `sha256sum` (an independent implementation) computes them.
    #[test]
    fn the_build_id_is_a_hash_of_the_executables_bytes() {
        let exe = std::env::current_exe().unwrap();
        let out = std::process::Command::new("sha256sum")
            .arg(&exe)
            .output()
            .expect("sha256sum (coreutils)");
        let hex = String::from_utf8(out.stdout).unwrap();
        let hex = hex.split_whitespace().next().unwrap();
        assert_eq!(
            solver_build(),
            format!("{}+sha256:{}", crate::signing::SOLVER_VERSION, &hex[..32])
        );
    }

    fn scenario(body: &str) -> Scenario {
        crate::input::request::parse_request(body)
            .unwrap()
            .validate_with(&|n| crate::input::presets::bridge(n))
            .unwrap()
    }

    /// A lone vehicle's gap is not part of its crossing: MLC 30 tracked alone on the hinged
    /// bridge solved with a 45.7 m and a 30.5 m gap gives the same outcome in every field but
    /// the echoed gap (so the cache may serve one for the other), while a two-vehicle column's
    /// gap is part of the key.
    #[test]
    fn a_lone_vehicles_gap_is_only_an_echo() {
        let body = |gap: f64, count: usize| {
            format!(
                r#"{{"bridge": "ribbon-84-hinged-steel", "vehicles": [{{"vehicle_class": "MLC30T"}}],
                    "speed_kmh": 20, "convoy": {{"count": {count}, "spacing_m": {gap}}},
                    "analysis": {{"element_length_m": 1.0, "time_step_s": 0.01}}}}"#
            )
        };
        let (a, b) = (scenario(&body(45.7, 1)), scenario(&body(30.5, 1)));
        assert_eq!((a.vehicles.len(), a.spacing_m), (1, 45.7));
        assert_eq!(key(&a), key(&b));
        let p = fem::prepare(&a.bridge, &a.analysis).unwrap();
        let oa = fem::assess_prepared(&p, &a, &Control::default()).unwrap();
        let mut ob = fem::assess_prepared(&p, &b, &Control::default()).unwrap();
        assert_eq!(ob.spacing_m, 30.5);
        ob.spacing_m = oa.spacing_m;
        assert_eq!(
            serde_json::to_value(&oa).unwrap(),
            serde_json::to_value(&ob).unwrap()
        );
        // Through the cache: the second is reused, with its own gap echoed.
        let cache = Cache::memory();
        let first = cache
            .solve(&p, &a, &Control::default(), Detail::Full)
            .unwrap();
        let second = cache
            .solve(&p, &b, &Control::default(), Detail::Full)
            .unwrap();
        assert_eq!(cache.counts(), (1, 1));
        assert_eq!((first.spacing_m, second.spacing_m), (45.7, 30.5));
        // Two vehicles: the gap places the second one, so it is part of the key.
        assert_ne!(
            key(&scenario(&body(45.7, 2))),
            key(&scenario(&body(30.5, 2)))
        );
    }

    /// What a study stores serves a study, not an assessment. The expected outcomes are the
    /// solver's own, solved directly: a study's (`Detail::Summary`) is the full outcome with
    /// its detail taken out, solved or read; an assessment's (`Detail::Full`) read of an entry
    /// a study left without its detail solves the crossing again and gives the full outcome,
    /// and from then on the entry serves both whole.
    #[test]
    fn a_studys_entry_has_no_detail_and_an_assessment_fills_it_in() {
        let s = scenario(
            r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC30T"}],
                "speed_kmh": 20, "analysis": {"element_length_m": 1.0, "time_step_s": 0.01}}"#,
        );
        let p = fem::prepare(&s.bridge, &s.analysis).unwrap();
        let full = fem::assess_prepared(&p, &s, &Control::default()).unwrap();
        let mut light = full.clone();
        let detail = light.take_detail();
        assert!(!detail.envelope.x_m.is_empty() && !detail.histories.t_s.is_empty());
        assert!(light.envelope.x_m.is_empty() && light.histories.t_s.is_empty());
        let json = |o: &Outcome| serde_json::to_value(o).unwrap();
        let cache = Cache::memory();
        let solve = |d| cache.solve(&p, &s, &Control::default(), d).unwrap();
        assert_eq!(json(&solve(Detail::Summary)), json(&light));
        assert_eq!(cache.counts(), (1, 0));
        assert_eq!(json(&solve(Detail::Summary)), json(&light));
        assert_eq!(cache.counts(), (1, 1));
        assert_eq!(json(&solve(Detail::Full)), json(&full));
        assert_eq!(cache.counts(), (2, 1));
        assert_eq!(json(&solve(Detail::Full)), json(&full));
        assert_eq!(json(&solve(Detail::Summary)), json(&light));
        assert_eq!(cache.counts(), (2, 3));
        // The stored parts are the outcome without its detail and the detail.
        let (o, d) = cache.read_outcome(&key(&s), true).unwrap();
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&o).unwrap(),
            json(&light)
        );
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&d.unwrap()).unwrap(),
            serde_json::to_value(&detail).unwrap()
        );
    }
}
