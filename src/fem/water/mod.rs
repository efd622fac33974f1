//! The water under the bridge: what it holds up and what it pushes.
//!
//! - [`buoyancy`]: one-sided buoyancy — none where the hull is out of the water (lift-off), no
//!   more than the whole hull's once the deck is under; the excursions into both states.
//! - [`wetted`]: the added mass only where the hull is in the water, brought up to speed on
//!   re-entry.
//! - [`current`]: the current's velocity profile, drag and torque per element.
//! - `coupling`: the current's coupling to a crossing (the lateral response beside the
//!   vertical one) and the boats that hold the bridge against it.
//! - [`validity`]: where the water model stops being valid (deck under water, a hull risen
//!   more than its depth).

pub mod buoyancy;
pub(in crate::fem) mod coupling;
pub mod current;
pub mod validity;
pub mod wetted;
