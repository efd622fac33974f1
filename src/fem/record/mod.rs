//! What a crossing records: [`recorder`] (per-node envelopes, peaks, internal forces by force
//! recovery), [`lateral`] (the lateral recorder), [`loads`] (point loads and their shape rows
//! on the block's DOFs, which the quasi-static twin shares). Shaping them into the [`Outcome`](crate::fem::Outcome) is `fem/outcome.rs`,
//! above the recorders, the verdict and the water; the HTML pages are `src/report/`.

pub mod lateral;
pub mod loads;
pub mod recorder;
