//! What a crossing records: the recorders (per-node envelopes, peaks, internal forces by force
//! recovery, the lateral recorder, the load-shape rows the quasi-static twin shares,
//! [`recorder`]). Shaping them into the [`Outcome`](crate::fem::Outcome) is `fem/outcome.rs`,
//! above the recorders, the verdict and the water; the HTML pages are `src/report/`.

pub mod recorder;
