//! Pontoon decides whether a vehicle column may cross a floating (ribbon) bridge.
//!
//! # Layout
//! The input layer, [`input`] (re-exported under its modules' former paths):
//! - [`request`]: the crossing request (JSON) as users send it; parsing with field paths.
//! - [`resolve`]: validation with field paths and allowed ranges, resolution into the solver's
//!   model (SI).
//! - [`presets`]: built-in bridges (thesis Table 4.1).
//! - [`catalogue`]: the STANAG 2021 hypothetical vehicles (MLC classes) as solver vehicles.
//! - `forms`: field shapes shared by request types (a name or an object).
//! - [`conditions`]: crossing conditions (normal, caution, risk): the rules.
//!
//! Above and below it:
//! - [`plan`]: the one planner — bounding cases, refinement between grid speeds, the governing
//!   case, the summary — for the CLI, the service and capacity studies.
//! - [`fem`]: the solver — a pure library owning its input model ([`fem::model`]: mesh,
//!   elements, vehicles), in rooms that show the method: [`fem::banded`] (the system of
//!   equations), [`fem::modal`], [`fem::integrator`] (Newmark), [`fem::water`],
//!   [`fem::record`] (recorders), [`fem::verdict`] (one crossing's verdict and the one
//!   worst-case rule).
//! - [`permit`]: what a GO's permit covers and `check` (pure).
//! - [`store`]: the job service's persistence: a trait and its SQLite and PostgreSQL adapters.
//! - [`jobs`]: the worker pool (claim, lease, heartbeat, solve) and upkeep.
//! - [`webhook`]: webhook destinations (allow-list, address classifier), Standard Webhooks
//!   signing, and the dispatcher that delivers the store's outbox.
//! - [`api`]: the HTTP API (`pontoon serve`): routers, problem+json errors, OpenAPI.
//! - [`config`]: the service's typed configuration.
//! - [`auth`]: API keys, roles, the route policy, rate limits (pure; HTTP side in `api::auth`).
//! - [`signing`]: Ed25519 signatures over permits and revocations; offline verification.
//! - [`offline`]: what is checked with no network: the compact signed permit (the QR code),
//!   the signed crossing-card document and its compact reference.
//! - [`report`]: HTML pages (assessment report, printable permit, crossing card) with SVG plots.
//! - [`validate`]: the validation report against thesis Chapter 4 (`pontoon validate`).
//! - [`study`]: capacity studies — the crossing card on top of the planner (pure).
//! - [`limits`]: every limit on the work one request can cause; [`cost`]: a job's cost estimate.
//! - [`uncertainty`]: the inputs nobody measures (added mass, damping, water density, bridge and
//!   vehicle mass, drag), their ranges and sources; the box a robust verdict holds across.
//!
//! Data flows one way: request JSON → [`request::ScenarioRequest`] → [`resolve`] →
//! [`fem::model::Scenario`] → [`plan`] (cases) → [`fem`] (solve, one crossing's verdict) →
//! [`plan::governing`] → [`plan::Summary`] → permit → store. The module import graph is acyclic,
//! at the top and inside every folder (`tests/module_graph.rs`). The command line is
//! `src/cli/`, in the binary.

pub mod api;
pub mod auth;
pub mod config;
pub mod cost;
pub mod fem;
pub mod input;
pub mod jobs;
pub mod limits;
pub mod offline;
pub mod permit;
pub mod plan;
pub mod report;
pub mod signing;
pub mod store;
pub mod study;
pub mod validate;
pub mod webhook;

// The input layer's modules under their former paths, for tests, benches and tools.
pub use input::{catalogue, conditions, presets, request, resolve, uncertainty};
