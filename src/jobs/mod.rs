//! The worker pool: `workers` tokio tasks that claim queued jobs from the store, solve them on
//! the blocking thread pool (`spawn_blocking`, never on the runtime's threads) and store the
//! outcome, plus the upkeep timer ([`upkeep`]).
//!
//! A job's life: `claim` (one `UPDATE … RETURNING`, a lease) → [`assessment::plan`] on the stored
//! request → `prepare` the bridge once → solve every case with progress and a cancellation
//! flag → `complete` (results, summary, permit in one transaction, only if the lease is still
//! ours). While it runs, a heartbeat renews the lease, stores progress and picks up
//! cancellation requests. A worker that dies leaves an expiring lease; upkeep requeues it.

pub mod assessment;
pub mod cache;
pub mod node;
pub mod study;
pub mod upkeep;

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use chrono::Utc;
use serde::Serialize;
use tokio::sync::{Notify, watch};
use tokio::task::JoinHandle;
use tracing::{Instrument, error, info, info_span, warn};

use crate::config::Config;
use crate::fem::{Control, SolveError};
use crate::input::request::{BridgeSpec, ScenarioRequest};
use crate::plan::Solved;
use crate::store::{
    Claim, Completed, Kind, Lease, Progress, Renewal, Store, StoreResult, Unit, timestamp,
};

/// Live counters of the pool, shown by `GET /v1/ready`.
#[derive(Debug, Default)]
pub struct PoolStats {
    pub configured: usize,
    /// Worker tasks currently in their loop.
    pub alive: AtomicUsize,
    /// Solves running right now (inside `spawn_blocking`).
    pub solving: AtomicUsize,
    /// The largest `solving` seen since start.
    pub max_solving: AtomicUsize,
    pub jobs_finished: AtomicU64,
}

#[derive(Debug, Clone, Copy, Serialize)]
pub struct StatsView {
    pub configured: usize,
    pub alive: usize,
    pub solving: usize,
    pub max_solving: usize,
    pub jobs_finished: u64,
}

impl PoolStats {
    pub fn view(&self) -> StatsView {
        StatsView {
            configured: self.configured,
            alive: self.alive.load(Ordering::SeqCst),
            solving: self.solving.load(Ordering::SeqCst),
            max_solving: self.max_solving.load(Ordering::SeqCst),
            jobs_finished: self.jobs_finished.load(Ordering::SeqCst),
        }
    }
}

/// Shared between the API and the workers.
pub struct JobsHandle {
    pub stats: Arc<PoolStats>,
    /// This process as a node of the service.
    pub node: node::Node,
    wake: Arc<Notify>,
    /// Cancellation flags of the units this process is working on.
    running: Arc<Mutex<HashMap<Unit, Arc<AtomicBool>>>>,
}

impl JobsHandle {
    /// A job was queued: wake an idle worker.
    pub fn wake(&self) {
        self.wake.notify_one();
    }
    /// Stop a job this process is solving right away (the heartbeat would within seconds).
    pub fn cancel_local(&self, id: &str) {
        let unit = Unit::Assessment(id.to_string());
        if let Some(f) = self.running.lock().expect("running map").get(&unit) {
            f.store(true, Ordering::SeqCst);
        }
    }
}

/// The running pool: its handle and its tasks.
pub struct Pool {
    pub handle: Arc<JobsHandle>,
    tasks: Vec<JoinHandle<()>>,
    listener: Option<JoinHandle<()>>,
    shutdown: watch::Sender<bool>,
}

struct Worker {
    store: Arc<dyn Store>,
    signer: Arc<crate::signing::Signer>,
    config: Config,
    handle: Arc<JobsHandle>,
    shutdown: watch::Receiver<bool>,
    owner: String,
    /// The bridge this worker prepared last (studies: prepared once per worker and bridge).
    prepared: Arc<study::PreparedSlot>,
}

impl Pool {
    /// Run upkeep once, then start the workers, the upkeep timer and the node's heartbeat
    /// (the node is registered already). Permits are signed with `signer`.
    pub async fn start(
        store: Arc<dyn Store>,
        config: &Config,
        signer: Arc<crate::signing::Signer>,
        node: node::Node,
    ) -> Pool {
        upkeep::run_all(
            store.as_ref(),
            Utc::now(),
            config.idempotency_ttl,
            config.result_retention,
        )
        .await;
        let handle = Arc::new(JobsHandle {
            stats: Arc::new(PoolStats {
                configured: config.workers,
                ..Default::default()
            }),
            node: node.clone(),
            wake: Arc::new(Notify::new()),
            running: Arc::new(Mutex::new(HashMap::new())),
        });
        let (tx, rx) = watch::channel(false);
        let mut tasks = Vec::new();
        for n in 0..config.workers {
            let w = Worker {
                store: store.clone(),
                signer: signer.clone(),
                config: config.clone(),
                handle: handle.clone(),
                shutdown: rx.clone(),
                owner: format!("{}/w{n}", node.id),
                prepared: Arc::default(),
            };
            tasks.push(tokio::spawn(w.run()));
        }
        tasks.push(tokio::spawn(node::heartbeat(
            store.clone(),
            node.id.clone(),
            config.heartbeat,
            rx.clone(),
        )));
        // Every node delivers webhooks (claims are safe across nodes: the one lease protocol).
        tasks.extend(crate::webhook::dispatch::spawn(
            store.clone(),
            config.webhooks.clone(),
            &node.id,
            rx.clone(),
        ));
        tasks.push(tokio::spawn(upkeep_loop(store.clone(), config.clone(), rx)));
        // Work queued by any node wakes this node's idle workers (PostgreSQL's NOTIFY).
        let listener = store.listen_for_work(handle.wake.clone());
        Pool {
            handle,
            tasks,
            listener,
            shutdown: tx,
        }
    }

    /// Stop claiming, hand running jobs back to the queue, and wait for the tasks.
    pub async fn shutdown(self) {
        let _ = self.shutdown.send(true);
        for t in self.tasks {
            let _ = t.await;
        }
        if let Some(l) = self.listener {
            l.abort();
        }
    }
}

async fn upkeep_loop(store: Arc<dyn Store>, config: Config, mut shutdown: watch::Receiver<bool>) {
    let mut tick = tokio::time::interval(config.upkeep_interval);
    tick.tick().await; // the first tick is immediate; upkeep already ran at start
    loop {
        tokio::select! {
            _ = tick.tick() => upkeep::run_all(store.as_ref(), Utc::now(), config.idempotency_ttl, config.result_retention).await,
            _ = shutdown.changed() => break,
        }
    }
}

/// What a heartbeat's lease renewal means for the solve: a cancel request or a lost lease
/// stops it (`lost` also set: the worker then writes nothing); a store error is retried at the
/// next beat. Returns whether the lease is lost (the heartbeat ends).
fn heed(renewed: StoreResult<Renewal>, cancel: &AtomicBool, lost: &AtomicBool) -> bool {
    match renewed {
        Ok(Renewal::Held { cancel_requested }) => {
            if cancel_requested {
                cancel.store(true, Ordering::SeqCst);
            }
            false
        }
        Ok(Renewal::Lost) => {
            lost.store(true, Ordering::SeqCst);
            cancel.store(true, Ordering::SeqCst);
            true
        }
        Err(e) => {
            warn!(error = %e, "heartbeat failed; retrying");
            false
        }
    }
}

fn lease_until(config: &Config) -> String {
    timestamp(Utc::now() + chrono::Duration::from_std(config.lease).unwrap_or_default())
}

/// How a unit's run ended, seen from the worker ([`Worker::run_leased`]).
enum Ending<T> {
    Done(T),
    /// Stopped on a cancel request.
    Cancelled,
    /// Stopped because this node shuts down: hand the unit back.
    Released,
    Failed(String),
    /// The lease was lost while it ran: write nothing.
    Lost,
}

impl Worker {
    async fn run(mut self) {
        self.handle.stats.alive.fetch_add(1, Ordering::SeqCst);
        while !*self.shutdown.borrow() {
            let now = timestamp(Utc::now());
            match self
                .store
                .claim(&Kind::JOBS, &self.owner, &now, &lease_until(&self.config))
                .await
            {
                Ok(Some(claim)) => {
                    let span = match &claim.lease.unit {
                        Unit::Assessment(id) => {
                            info_span!("job", id = %id, attempt = claim.attempts)
                        }
                        Unit::Line { study, index } => {
                            info_span!("study", id = %study, line = index, attempt = claim.attempts)
                        }
                        // Never claimed here (`Kind::JOBS`): the webhook dispatcher's.
                        Unit::Delivery(id) => info_span!("delivery", id = %id),
                    };
                    self.run_unit(claim).instrument(span).await;
                }
                Ok(None) => {
                    // Nothing queued: a study whose lines are all done, if its completing
                    // worker stopped.
                    if self.complete_waiting_study().await {
                        continue;
                    }
                    tokio::select! {
                        _ = self.handle.wake.notified() => {}
                        _ = tokio::time::sleep(self.config.idle_poll) => {}
                        _ = self.shutdown.changed() => {}
                    }
                }
                Err(e) => {
                    error!(error = %e, "claiming work failed");
                    tokio::time::sleep(self.config.idle_poll).await;
                }
            }
        }
        self.handle.stats.alive.fetch_sub(1, Ordering::SeqCst);
    }

    async fn run_unit(&mut self, claim: Claim) {
        match claim.lease.unit {
            Unit::Assessment(_) => self.run_job(claim).await,
            Unit::Line { .. } => self.run_line(claim).await,
            Unit::Delivery(_) => {
                let now = timestamp(Utc::now());
                let _ = self.store.release(&claim.lease, &now).await;
            }
        }
    }

    /// The one worker path of every unit: its heartbeat (renewing the lease with `progress`,
    /// picking up cancellation), the wall-time limit (`PONTOON_JOB_TIMEOUT`), and `work` on
    /// a blocking thread with panics caught (a panic fails the unit once, not retried; the
    /// worker and the process carry on). `work` gets the flag that stops it.
    async fn run_leased<T: Send + 'static>(
        &self,
        lease: &Lease,
        progress: impl Fn() -> Progress + Send + Sync + 'static,
        work: impl FnOnce(&AtomicBool) -> Result<T, SolveError> + Send + 'static,
    ) -> Ending<T> {
        let cancel = Arc::new(AtomicBool::new(false));
        let lost = Arc::new(AtomicBool::new(false));
        let released = Arc::new(AtomicBool::new(false));
        self.handle
            .running
            .lock()
            .expect("running map")
            .insert(lease.unit.clone(), cancel.clone());
        let heartbeat = tokio::spawn(
            heartbeat(
                self.store.clone(),
                self.config.clone(),
                lease.clone(),
                Box::new(progress),
                Flags {
                    cancel: cancel.clone(),
                    lost: lost.clone(),
                    released: released.clone(),
                },
                self.shutdown.clone(),
            )
            .in_current_span(),
        );
        // The wall-time limit: stops the work like a cancellation, then fails the unit.
        let timed_out = Arc::new(AtomicBool::new(false));
        let timer = {
            let (cancel, timed_out) = (cancel.clone(), timed_out.clone());
            let limit = self.config.job_timeout;
            tokio::spawn(async move {
                tokio::time::sleep(limit).await;
                timed_out.store(true, Ordering::SeqCst);
                cancel.store(true, Ordering::SeqCst);
            })
        };
        let stats = self.handle.stats.clone();
        let span = tracing::Span::current();
        let hook = self.config.solve_hook.clone();
        let hook_id = match &lease.unit {
            Unit::Assessment(id) => id.clone(),
            Unit::Line { study, index } => format!("{study}#{index}"),
            Unit::Delivery(id) => id.clone(),
        };
        let flag = cancel.clone();
        let joined = tokio::task::spawn_blocking(move || {
            let _g = span.enter();
            let now = stats.solving.fetch_add(1, Ordering::SeqCst) + 1;
            stats.max_solving.fetch_max(now, Ordering::SeqCst);
            // The solver's allocations are bounded by `crate::limits`, so it cannot abort the
            // process by running out of memory either.
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                if let Some(h) = &hook.0 {
                    h(&hook_id);
                }
                work(&flag)
            }));
            stats.solving.fetch_sub(1, Ordering::SeqCst);
            r.map_err(|payload| {
                payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "unknown panic".into())
            })
        })
        .await;
        timer.abort();
        heartbeat.abort();
        self.handle
            .running
            .lock()
            .expect("running map")
            .remove(&lease.unit);
        if lost.load(Ordering::SeqCst) {
            warn!("lease lost while working; another worker owns the unit, discarding");
            return Ending::Lost;
        }
        // A line's messages name it (its study shows them).
        let what = match &lease.unit {
            Unit::Assessment(_) | Unit::Delivery(_) => String::new(),
            Unit::Line { index, .. } => format!("line {index}: "),
        };
        match joined {
            Ok(Ok(Ok(t))) => Ending::Done(t),
            Ok(Ok(Err(SolveError::Cancelled))) if timed_out.load(Ordering::SeqCst) => {
                Ending::Failed(format!(
                    "{what}the job exceeded the per-job wall-time limit of {} s (PONTOON_JOB_TIMEOUT); not retried",
                    self.config.job_timeout.as_secs_f64()
                ))
            }
            Ok(Ok(Err(SolveError::Cancelled)))
                if released.load(Ordering::SeqCst) || *self.shutdown.borrow() =>
            {
                Ending::Released
            }
            Ok(Ok(Err(SolveError::Cancelled))) => Ending::Cancelled,
            Ok(Ok(Err(SolveError::Numerical(m)))) => {
                Ending::Failed(format!("{what}solver failed: {m}"))
            }
            Ok(Ok(Err(SolveError::Limit(m)))) => {
                Ending::Failed(format!("{what}solver refused the job: limit exceeded: {m}"))
            }
            Ok(Err(panic)) => {
                error!(panic = %panic, "the solver panicked; failing the unit");
                Ending::Failed(format!(
                    "{what}internal error: the solver panicked ({panic}); the job is failed, not retried"
                ))
            }
            Err(e) => {
                error!(error = %e, "solver task failed");
                Ending::Failed(format!("{what}internal error in the solver (logged)"))
            }
        }
    }

    /// The endings every kind shares: hand back, cancelled, failed. `true` if `ending` was one.
    async fn settle<T>(&self, lease: &Lease, ending: &Ending<T>) -> bool {
        let now = timestamp(Utc::now());
        let (what, r) = match ending {
            Ending::Done(_) => return false,
            Ending::Lost => return true,
            Ending::Released => (
                "handed back to the queue",
                self.store.release(lease, &now).await,
            ),
            Ending::Cancelled => ("cancelled", self.store.cancelled(lease, &now).await),
            Ending::Failed(m) => {
                warn!(error = %m, "failed");
                ("failed", self.store.fail(lease, &now, m).await)
            }
        };
        match r {
            Ok(true) => {
                info!(unit = %lease.unit, "{what}");
                if !matches!(ending, Ending::Released) {
                    self.handle
                        .stats
                        .jobs_finished
                        .fetch_add(1, Ordering::SeqCst);
                }
            }
            Ok(false) => warn!(unit = %lease.unit, "lease lost before the unit could be {what}"),
            Err(e) => {
                error!(error = %e, "storing that the unit was {what} failed; its lease will expire")
            }
        }
        true
    }

    async fn run_job(&mut self, claim: Claim) {
        info!("job claimed");
        let lease = claim.lease.clone();
        let Unit::Assessment(id) = &lease.unit else {
            return;
        };
        let plan = match parse_plan(&claim) {
            Ok(p) => p,
            Err(msg) => {
                warn!(error = %msg, "stored request no longer validates");
                self.settle(&lease, &Ending::<()>::Failed(msg)).await;
                return;
            }
        };
        let fraction = Arc::new(AtomicU64::new(0f64.to_bits()));
        let solve_plan = plan.clone();
        let cache = cache::Cache::store(self.store.clone(), tokio::runtime::Handle::current());
        let shown = fraction.clone();
        let ending = self
            .run_leased(
                &lease,
                move || Progress {
                    fraction: f64::from_bits(shown.load(Ordering::Relaxed)),
                    ..Progress::default()
                },
                move |cancel| solve(&solve_plan, cancel, &fraction, &cache),
            )
            .await;
        if self.settle(&lease, &ending).await {
            return;
        }
        let Ending::Done(solved) = ending else {
            return;
        };
        let permit_id = format!("pmt-{}", uuid::Uuid::new_v4().simple());
        let mut c = assessment::completion(
            &plan,
            &solved,
            id,
            permit_id,
            Utc::now(),
            self.config.permit_validity,
        );
        if let Some(p) = c.permit.as_mut() {
            self.signer.seal(p);
        }
        let now = timestamp(Utc::now());
        match self.store.complete(&lease, &now, &c).await {
            Ok(Completed::Succeeded) => {
                info!(verdict = %c.verdict, permit = c.permit.is_some(), "job succeeded");
                self.handle
                    .stats
                    .jobs_finished
                    .fetch_add(1, Ordering::SeqCst);
            }
            Ok(Completed::Cancelled) => info!("job cancelled before its results were stored"),
            Ok(Completed::LeaseLost) => warn!("lease lost before completion; discarded"),
            Err(e) => {
                // Lease still ours: upkeep will requeue the job once it expires.
                error!(error = %e, "storing the results failed");
            }
        }
    }
}

/// What a submission must pass to be queued, and a stored job to be solved: the plan (every
/// case validated) and its cost estimate within [`crate::limits`].
pub fn admit(
    request: &ScenarioRequest,
    lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
) -> Result<assessment::AssessmentPlan, crate::input::request::ValidationErrors> {
    let p = assessment::plan(request, lookup)?;
    p.within_limits()?;
    Ok(p)
}

/// Re-validate the stored request against the bridge snapshot taken at submission.
fn parse_plan(job: &Claim) -> Result<assessment::AssessmentPlan, String> {
    let req: ScenarioRequest = serde_json::from_str(&job.request_json)
        .map_err(|e| format!("stored request unreadable: {e}"))?;
    let snapshot: Option<BridgeSpec> = match &job.bridge_spec_json {
        Some(s) => {
            Some(serde_json::from_str(s).map_err(|e| format!("stored bridge unreadable: {e}"))?)
        }
        None => None,
    };
    let lookup = crate::input::presets::or_snapshot(snapshot);
    admit(&req, &lookup).map_err(|e| e.to_string())
}

/// Solve a plan (the planner's bounding cases, refinement and robust search, each crossing on
/// its bridge prepared once), every crossing through the outcome cache ([`cache`]). Blocking:
/// call on a blocking thread.
pub fn solve(
    plan: &assessment::AssessmentPlan,
    cancel: &AtomicBool,
    progress: &AtomicU64,
    cache: &cache::Cache,
) -> Result<Solved, SolveError> {
    let report = |p: f64| progress.store(p.clamp(0.0, 1.0).to_bits(), Ordering::Relaxed);
    let ctl = Control {
        progress: Some(&report),
        cancel: Some(cancel),
    };
    let prepared = crate::fem::PreparedBridges::default();
    crate::plan::execute_with(plan, &ctl, &mut |s, c| {
        cache.solve(&*prepared.get(s)?, s, c, cache::Detail::Full)
    })
}

/// The flags a unit's run shares with its heartbeat.
struct Flags {
    cancel: Arc<AtomicBool>,
    lost: Arc<AtomicBool>,
    released: Arc<AtomicBool>,
}

/// Renew `lease` every `config.heartbeat` with what `progress` reports, until the lease is
/// lost or the node shuts down (which stops the work, to be handed back).
async fn heartbeat(
    store: Arc<dyn Store>,
    config: Config,
    lease: Lease,
    progress: Box<dyn Fn() -> Progress + Send + Sync>,
    flags: Flags,
    mut shutdown: watch::Receiver<bool>,
) {
    let mut tick = tokio::time::interval(config.heartbeat);
    tick.tick().await;
    loop {
        tokio::select! {
            _ = tick.tick() => {}
            _ = shutdown.changed() => {
                flags.released.store(true, Ordering::SeqCst);
                flags.cancel.store(true, Ordering::SeqCst);
                return;
            }
        }
        let now = timestamp(Utc::now());
        let renewed = store
            .renew(&lease, &now, &lease_until(&config), progress())
            .await;
        if heed(renewed, &flags.cancel, &flags.lost) {
            return;
        }
    }
}
