//! Built-in bridges: the thesis' ribbon bridge (Table 4.1, Appendix B) in its four variants.
//!
//! Presets are read-only; the service lists them beside registered bridges.

use crate::request::{BridgeSpec, MaterialSpec, SectionSpec, WaterSpec};

/// Names of all presets, in listing order.
pub fn names() -> Vec<&'static str> {
    PRESETS.iter().map(|p| p.0).collect()
}

/// A preset by name.
pub fn bridge(name: &str) -> Option<BridgeSpec> {
    PRESETS
        .iter()
        .find(|p| p.0 == name)
        .map(|p| ribbon_84(p.0, p.1, p.2))
}

/// All presets with their specs.
pub fn all() -> Vec<(String, BridgeSpec)> {
    PRESETS
        .iter()
        .map(|p| (p.0.to_string(), ribbon_84(p.0, p.1, p.2)))
        .collect()
}

/// (name, hinged, aluminium)
const PRESETS: [(&str, bool, bool); 4] = [
    ("ribbon-84-rigid-steel", false, false),
    ("ribbon-84-hinged-steel", true, false),
    ("ribbon-84-rigid-aluminium", false, true),
    ("ribbon-84-hinged-aluminium", true, true),
];

/// Thesis Table 4.1: 12 pontoons × 7 m = 84 m, width 8.13 m, depth 1.12 m, A = 0.103 m²,
/// Iz = 0.015 m⁴, Iy = 0.048 m⁴, J = 0.063 m⁴, mass 812 kg/m. Hinged: bays of three pontoons
/// (21 m) hinged to each other. The thesis keeps the mass per metre at 812 kg/m for the
/// aluminium bridge as well (§4.5 compares materials at equal mass), and so do we.
fn ribbon_84(name: &str, hinged: bool, aluminium: bool) -> BridgeSpec {
    BridgeSpec {
        name: Some(name.to_string()),
        pontoon_count: Some(12),
        pontoon_length_m: Some(7.0),
        length_m: None,
        hinge_every: if hinged { Some(3) } else { None },
        hinge_positions_m: None,
        width_m: 8.13,
        depth_m: 1.12,
        section: SectionSpec {
            area_m2: 0.103,
            iz_m4: 0.015,
            iy_m4: 0.048,
            j_m4: 0.063,
        },
        material: MaterialSpec::Named(if aluminium { "aluminium" } else { "steel" }.to_string()),
        mass_per_length_kg_m: Some(812.0),
        water: WaterSpec::default(),
        // The Standard Ribbon Bridge's roadway (mlc-vehicles.md, "Ribbon bridge facts").
        roadway_width_m: Some(crate::conditions::SRB_ROADWAY_WIDTH_M),
    }
}
