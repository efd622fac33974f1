//! Pages a person reads: self-contained HTML (inline SVG and style, no scripts, nothing
//! fetched) for an assessment's report, a printable permit and a capacity study's crossing
//! card. Pure rendering: it takes the solver's result types, the planner's summary and the
//! signed permit document, and returns a string; the service and the CLI serve or write it.
//!
//! - `plot.rs`: line charts with the `plotters` SVG backend.
//! - `html.rs`: the page shell (one style sheet for screen, phone and print), tables.
//! - `qr.rs`: a QR code as inline SVG (the `qrcode` crate), with its version and size.
//! - `assessment.rs`, `permit.rs`, `card.rs`: one page each.

mod html;
pub use html::CSP;
pub mod plot;
pub mod qr;

pub mod assessment;
pub mod card;
pub mod permit;
