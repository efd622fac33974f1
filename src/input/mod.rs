//! The input layer: a crossing request as users send it, turned into the solver's `Scenario`.
//!
//! - [`request`]: the request types (serde, `deny_unknown_fields`, units in every field name),
//!   parsing with JSON paths.
//! - `forms`: field shapes shared by request types (a name or an object).
//! - [`resolve`]: validation with JSON paths and allowed ranges, and resolution into the SI
//!   scenario, by what it resolves (bridge, vehicle, condition, the whole crossing).
//! - [`catalogue`]: the STANAG 2021 hypothetical vehicles (MLC classes) as solver vehicles.
//! - [`conditions`]: crossing conditions (normal, caution, risk): the rules alone.
//! - [`presets`]: the built-in bridges (thesis Table 4.1).
//! - [`uncertainty`]: the inputs nobody measures, their ranges and sources; the box of a
//!   crossing (`uncertainty::resolve`).
//!
//! No file imports another back (`tests/module_graph.rs`): `conditions` and `forms` are
//! leaves, `catalogue` → `forms`; `request` → `catalogue`, `conditions`, `forms`; `presets` →
//! `request`, `conditions`, `uncertainty`; `uncertainty` → `request`; `resolve` → `catalogue`,
//! `conditions`, `presets`, `request`.

pub mod catalogue;
pub mod conditions;
mod forms;
pub mod presets;
pub mod request;
pub mod resolve;
pub mod uncertainty;
