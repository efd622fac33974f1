//! Pontoon decides whether a vehicle column may cross a floating (ribbon) bridge.
//!
//! # Layout
//! - [`scenario`]: the crossing request (JSON), validation with field paths, resolution to SI.
//! - [`presets`]: built-in bridges (thesis Table 4.1).
//! - [`catalogue`]: the STANAG 2021 hypothetical vehicles (MLC classes) as solver vehicles.
//! - [`conditions`]: crossing conditions (normal, caution, risk): rules, plan, worst case.
//! - [`fem`]: the solver — a pure library: mesh, elements, modes, vehicles, Newmark, recorder.
//! - [`permit`]: which bounding cases an assessment solves and what its permit covers (pure).
//! - [`store`]: the job service's persistence: a trait and its SQLite adapter.
//! - [`jobs`]: the worker pool (claim, lease, heartbeat, solve) and upkeep.
//! - [`api`]: the HTTP API (`pontoon serve`): routers, problem+json errors, OpenAPI.
//! - [`config`]: the service's typed configuration.
//! - [`limits`]: every limit on the work one request can cause; [`cost`]: a job's cost estimate.
//!
//! Data flows one way: request JSON → [`scenario::Scenario`] → [`fem::BridgeModel`](fem::mesh::BridgeModel)
//! → coupled stepper → recorder → [`fem::Outcome`] (verdict included) → permit conditions → store.

pub mod api;
pub mod catalogue;
pub mod conditions;
pub mod config;
pub mod cost;
pub mod fem;
pub mod jobs;
pub mod limits;
pub mod permit;
pub mod presets;
pub mod scenario;
pub mod store;
