//! Built-in bridges: the thesis' ribbon bridge (Table 4.1, Appendix B) in its four variants.
//!
//! Presets are read-only; the service lists them beside registered bridges.

use crate::input::request::{BridgeSpec, MaterialSpec, SectionSpec, WaterSpec};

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

/// Named bridges as a submitted job resolves them: a preset, else the registered bridge's
/// snapshot stored with the job. The one lookup the API's submissions, the worker's
/// re-admission and a study's lines use.
pub fn or_snapshot(
    snapshot: Option<BridgeSpec>,
) -> impl Fn(&str) -> Option<BridgeSpec> + Send + Sync {
    move |name: &str| bridge(name).or_else(|| snapshot.clone())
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
/// Iz = 0.015 m⁴, Iy = 0.048 m⁴, J = 0.063 m⁴. Hinged: bays of three pontoons (21 m) hinged to
/// each other. Steel: the thesis' stated 812 kg/m. Aluminium: the mass follows from the material
/// and section, ρ·A = 2700 × 0.103 = 278 kg/m — the thesis' aluminium self-weight drafts (§4.5:
/// 0.038 m rigid, 0.043 m hinged, "about one third" of steel's) are only reproduced at that mass
/// (reference README item 12); steel's 812 kg/m for aluminium would over-state the bridge's
/// inertia.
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
        // `None`: derived from the material's density and the section (resolve.rs).
        mass_per_length_kg_m: if aluminium { None } else { Some(812.0) },
        water: WaterSpec::default(),
        // The Standard Ribbon Bridge's roadway (mlc-vehicles.md, "Ribbon bridge facts").
        roadway_width_m: Some(crate::input::conditions::SRB_ROADWAY_WIDTH_M),
        // The default box (`crate::input::uncertainty`): the presets' data are the thesis', with the
        // same allowances as any bridge.
        uncertainty: None,
    }
}
