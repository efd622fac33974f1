//! Webhooks: a subscription's destination checked (`target`: the URL and the allow-list;
//! `address`: the pure classifier of addresses no webhook may reach unless allowed), each
//! delivery signed as the Standard Webhooks specification has it (`sign`), and sent by the
//! dispatcher (`dispatch`) through one outbound path (`http`) that resolves the host itself,
//! checks every address, connects only to a checked one (through TLS, `tls`, for `https://`)
//! and follows no redirect.
//!
//! What is delivered is the store's outbox (`store::events`): deliveries written in the
//! transaction of the state change they report.

pub mod address;
pub mod dispatch;
pub mod http;
pub mod sign;
pub mod target;
pub mod tls;
