//! The worker's side of capacity studies. A study is split into its lines (class × condition
//! × current), each claimed by any idle worker with a lease like a job, so a study's lines run
//! in parallel across the pool and no worker holds a whole study. A line runs
//! `study::run_line` on a blocking thread: each assessment through the planner, each crossing
//! through the outcome cache ([`super::cache`]) on the worker's prepared bridge (prepared once
//! per worker and bridge). The worker that finishes the last line (or any worker, if that one
//! stopped) assembles the result and writes it with the study's permits in one transaction.

use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};

use chrono::{DateTime, Utc};
use tracing::{error, info, warn};

use super::cache::{Cache, Detail};
use super::{Ending, Worker};
use crate::fem::{self, Control, SolveError};
use crate::input::request::{BridgeSpec, ValidationErrors};
use crate::store::{Claim, LineFinished, NewAssessment, Progress, StudyPermitRow, Unit, timestamp};
use crate::study::{self, LineResult, Study, StudyRequest};

/// A worker's prepared bridges (`fem::PreparedBridges`: by bridge and analysis).
pub type PreparedSlot = fem::PreparedBridges;

// Named bridges: presets, else the snapshot stored with the study.
use crate::input::presets::or_snapshot as lookup;

/// What a submission must pass to be queued: the study's own fields, and every line's most
/// demanding assessments planned and priced within `crate::limits` (`study::admit`). Returns
/// the study and each line's expected crossings (`study::expected_cases`).
pub fn admit(
    request: &StudyRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<(Study, Vec<u64>), ValidationErrors> {
    let s = Study::new(request)?;
    let expected = study::admit(&s, lookup)?;
    Ok((s, expected))
}

fn parse(
    request_json: &str,
    bridge_spec_json: Option<&str>,
) -> Result<(Study, Option<BridgeSpec>), String> {
    let req: StudyRequest =
        serde_json::from_str(request_json).map_err(|e| format!("stored study unreadable: {e}"))?;
    let snapshot: Option<BridgeSpec> = bridge_spec_json
        .map(serde_json::from_str)
        .transpose()
        .map_err(|e| format!("stored bridge unreadable: {e}"))?;
    let s = Study::new(&req).map_err(|e| e.to_string())?;
    Ok((s, snapshot))
}

impl Worker {
    /// Complete a study whose lines are all done but whose completing worker stopped. `true`
    /// if there was one.
    pub(super) async fn complete_waiting_study(&self) -> bool {
        match self.store.study_awaiting_completion().await {
            Ok(Some(id)) => {
                self.complete_study(&id).await;
                true
            }
            Ok(None) => false,
            Err(e) => {
                warn!(error = %e, "looking for studies to complete failed");
                false
            }
        }
    }

    pub(super) async fn run_line(&mut self, claim: Claim) {
        info!("line claimed");
        let lease = claim.lease.clone();
        let Unit::Line {
            study: study_id,
            index,
        } = &lease.unit
        else {
            return;
        };
        let parsed = parse(&claim.request_json, claim.bridge_spec_json.as_deref()).and_then(
            |(study, snapshot)| {
                let line = usize::try_from(*index)
                    .ok()
                    .and_then(|i| study.lines.get(i).cloned())
                    .ok_or_else(|| format!("line {index} is not a line of the study"))?;
                Ok((study, snapshot, line))
            },
        );
        let (study, snapshot, line) = match parsed {
            Ok(x) => x,
            Err(m) => {
                self.settle(&lease, &Ending::<()>::Failed(m)).await;
                return;
            }
        };
        let cache = Arc::new(Cache::store(
            self.store.clone(),
            tokio::runtime::Handle::current(),
        ));
        let counts = cache.clone();
        let prepared = self.prepared.clone();
        let ending = self
            .run_leased(
                &lease,
                move || {
                    let (solved, reused) = counts.counts();
                    Progress {
                        solved: solved as i64,
                        reused: reused as i64,
                        ..Progress::default()
                    }
                },
                move |cancel| {
                    let lookup = lookup(snapshot);
                    let ctl = Control {
                        progress: None,
                        cancel: Some(cancel),
                    };
                    let r = study::run_line(&study, &line, &mut |req| {
                        study::assess(req, &lookup, &ctl, &*cache, &mut |s, c| {
                            cache.solve(&*prepared.get(s)?, s, c, Detail::Summary)
                        })
                    })?;
                    Ok((r, cache.counts()))
                },
            )
            .await;
        if self.settle(&lease, &ending).await {
            return;
        }
        let Ending::Done((r, (solved, reused))) = ending else {
            return;
        };
        let json = serde_json::to_string(&r).expect("line result serialises");
        let now = timestamp(Utc::now());
        match self
            .store
            .finish_line(&lease, &now, &json, solved as i64, reused as i64)
            .await
        {
            Ok(LineFinished::Done { remaining }) => {
                info!(solved, reused, remaining, "study line done");
                if remaining == 0 {
                    self.complete_study(study_id).await;
                }
            }
            Ok(LineFinished::Lost) => warn!("line lost before it was stored; discarded"),
            Err(e) => error!(error = %e, "storing the line failed; its lease will expire"),
        }
    }

    /// Assemble a study whose lines are all done, and store it with its permits.
    async fn complete_study(&self, id: &str) {
        match self.assemble(id).await {
            Ok((result_json, rows)) => {
                let n = rows.len();
                match self
                    .store
                    .complete_study(id, &timestamp(Utc::now()), &result_json, &rows)
                    .await
                {
                    Ok(true) => {
                        info!(study = id, permits = n, "study succeeded");
                        self.handle
                            .stats
                            .jobs_finished
                            .fetch_add(1, Ordering::SeqCst);
                    }
                    Ok(false) => info!(study = id, "study completed by another worker"),
                    Err(e) => error!(error = %e, "storing the study failed"),
                }
            }
            Err(m) => {
                error!(study = id, error = %m, "assembling the study failed");
                let _ = self.store.fail_study(id, &timestamp(Utc::now()), &m).await;
            }
        }
    }

    async fn assemble(&self, id: &str) -> Result<(String, Vec<StudyPermitRow>), String> {
        let rec = self
            .store
            .get_study(id)
            .await
            .map_err(|e| e.to_string())?
            .ok_or_else(|| format!("no study {id}"))?;
        let (study, snapshot) = parse(&rec.request_json, rec.bridge_spec_json.as_deref())?;
        let lines: Vec<LineResult> = self
            .store
            .line_results(id)
            .await
            .map_err(|e| e.to_string())?
            .into_iter()
            .map(|(_, j)| serde_json::from_str(&j).map_err(|e| format!("line unreadable: {e}")))
            .collect::<Result<_, _>>()?;
        if lines.len() != study.lines.len() {
            return Err(format!(
                "{} of {} lines have results",
                lines.len(),
                study.lines.len()
            ));
        }
        let now = Utc::now();
        let started = rec
            .started_at
            .as_deref()
            .and_then(|t| DateTime::parse_from_rfc3339(t).ok())
            .map_or(now, |t| t.with_timezone(&Utc));
        let wall_s = (now - started).num_milliseconds() as f64 / 1000.0;
        let result = study::result(
            &study,
            &lines,
            rec.cases_solved as u64,
            rec.cases_reused as u64,
            wall_s,
        );
        let lookup = lookup(snapshot);
        let mut rows = Vec::new();
        for p in lines.iter().flat_map(|l| l.permits.iter()) {
            let jp = super::assessment::plan(&p.request, &lookup).map_err(|e| e.to_string())?;
            let assessment_id = uuid::Uuid::new_v4().to_string();
            let mut permit = super::assessment::permit_record(
                &jp,
                crate::permit::Coverage {
                    bridge_hash: Some(jp.bridge_hash.clone()),
                    ..p.coverage.clone()
                },
                (p.summary.robust_utilisation(), p.summary.freeboard_limit),
                &assessment_id,
                format!("pmt-{}", uuid::Uuid::new_v4().simple()),
                now,
                self.config.permit_validity,
            );
            self.signer.seal(&mut permit);
            let mut summary = p.summary.clone();
            summary.permit_id = Some(permit.id.clone());
            rows.push(StudyPermitRow {
                assessment: NewAssessment {
                    created_by: rec.created_by.clone(),
                    ..super::assessment::new_assessment(
                        &jp,
                        &p.request,
                        assessment_id,
                        rec.bridge_spec_json.clone(),
                        timestamp(now),
                    )
                },
                summary_json: serde_json::to_string(&summary).expect("summary serialises"),
                permit,
            });
        }
        let json = serde_json::to_string(&result).expect("study result serialises");
        Ok((json, rows))
    }
}

/// Run a whole study in this process on `workers` threads (`pontoon card`, the card
/// benchmark): the same lines, assessments and cache as the service, each thread with its own
/// prepared bridge, lines taken longest first (`expected`: each line's expected crossings, as
/// [`admit`] returns them) by whichever thread is free; `line_done(done, total)` after each
/// line. Blocking.
pub fn run_local(
    study: &Study,
    expected: &[u64],
    lookup: &(dyn Fn(&str) -> Option<BridgeSpec> + Sync),
    workers: usize,
    cache: &Cache,
    line_done: &(dyn Fn(usize, usize) + Sync),
) -> Result<study::StudyResult, SolveError> {
    let start = std::time::Instant::now();
    // Longest lines first (the most expected crossings, as the service claims them; the
    // study's order within), so the short lines fill in at the end instead of one long line
    // running alone while the other threads idle. The result lists lines in the study's order.
    let mut order: Vec<&study::Line> = study.lines.iter().collect();
    order.sort_by_key(|l| std::cmp::Reverse(expected.get(l.index).copied().unwrap_or(0)));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Mutex<Vec<LineResult>> = Mutex::new(Vec::with_capacity(study.lines.len()));
    let failed: Mutex<Option<SolveError>> = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers.max(1) {
            scope.spawn(|| {
                let prepared = PreparedSlot::default();
                let ctl = Control::default();
                loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&line) = order.get(i) else {
                        return;
                    };
                    if failed.lock().expect("failed").is_some() {
                        return;
                    }
                    let r = study::run_line(study, line, &mut |req| {
                        study::assess(req, lookup, &ctl, cache, &mut |s, c| {
                            cache.solve(&*prepared.get(s)?, s, c, Detail::Summary)
                        })
                    });
                    match r {
                        Ok(r) => {
                            let mut all = results.lock().expect("results");
                            all.push(r);
                            line_done(all.len(), study.lines.len());
                        }
                        Err(e) => {
                            *failed.lock().expect("failed") = Some(e);
                            return;
                        }
                    }
                }
            });
        }
    });
    if let Some(e) = failed.into_inner().expect("failed") {
        return Err(e);
    }
    let (solved, reused) = cache.counts();
    Ok(study::result(
        study,
        &results.into_inner().expect("results"),
        solved,
        reused,
        start.elapsed().as_secs_f64(),
    ))
}
