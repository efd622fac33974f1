//! A bridge of a request resolved: a preset or registered name, or a custom bridge with its
//! material and water, each field against its range.

use super::checker::Checker;
use crate::fem::model::Bridge;
use crate::input::request::{
    BridgeSpec, CustomMaterial, MaterialSpec, ValidationErrors, WaterProps, WaterSpec,
};

/// Validate an inline bridge on its own (the rules `validate` applies to a request's bridge),
/// with field paths under `path`; used to register bridges with the service.
pub fn validate_bridge(spec: &BridgeSpec, path: &str) -> Result<Bridge, ValidationErrors> {
    let mut c = Checker::default();
    match resolve_bridge(spec, path, &mut c) {
        Some(b) if c.errors.is_empty() => Ok(b),
        _ => Err(ValidationErrors { errors: c.errors }),
    }
}

/// Young's modulus [Pa]: from below HDPE's (about 0.8 GPa, the softest material pontoons are
/// made of) to above tungsten carbide's (about 0.6 TPa, stiffer than any structural metal).
pub const MIN_E_PA: f64 = 1.0e8;

pub const MAX_E_PA: f64 = 1.0e12;

/// Shear modulus over Young's modulus: at most 1/2 (G = E / (2(1 + ν)) with Poisson's ratio
/// ν ≥ 0, as every structural material has); at least 1/100, below the orthotropic woods and
/// fibre composites (G/E about 1/16 to 1/8).
pub const MIN_G_OVER_E: f64 = 0.01;

pub const MAX_G_OVER_E: f64 = 0.5;

/// Density of the section's material [kg/m³]: balsa (about 100) to osmium (22,590).
pub const MIN_DENSITY_KG_M3: f64 = 100.0;

pub const MAX_DENSITY_KG_M3: f64 = 25_000.0;

/// Section area [m²]: a 1 cm² rod to a solid 3 × 3 m block.
pub const MIN_AREA_M2: f64 = 1.0e-4;

pub const MAX_AREA_M2: f64 = 10.0;

/// Second moments and torsion constant [m⁴]: from a 10 cm solid square (8.3e-6) down by a
/// margin, up to twice a 10 m deep box with 10 m² in each flange (500 m⁴).
pub const MIN_INERTIA_M4: f64 = 1.0e-6;

pub const MAX_INERTIA_M4: f64 = 1.0e3;

/// Mass per length [kg/m]: 1 kg/m (a footbridge of plastic) to 100 t/m (about three times a
/// double-track railway bridge's).
pub const MIN_MASS_PER_LENGTH_KG_M: f64 = 1.0;

pub const MAX_MASS_PER_LENGTH_KG_M: f64 = 1.0e5;

pub(super) fn resolve_bridge(spec: &BridgeSpec, path: &str, c: &mut Checker) -> Option<Bridge> {
    let before = c.errors.len();
    let p = |f: &str| format!("{path}.{f}");
    let (length_m, pontoon_length_m, pontoon_count) = match (
        spec.length_m,
        spec.pontoon_count,
        spec.pontoon_length_m,
    ) {
        (Some(l), None, None) => {
            c.range(&p("length_m"), l, 1.0, false, 5000.0);
            (l, l, 1)
        }
        (None, Some(n), Some(lp)) => {
            c.range(&p("pontoon_count"), n as f64, 1.0, false, 500.0);
            c.range(&p("pontoon_length_m"), lp, 0.5, false, 200.0);
            (n as f64 * lp, lp, n)
        }
        _ => {
            c.fail(
                    path,
                    "give either `pontoon_count` with `pontoon_length_m`, or `length_m` for a plain beam",
                );
            (1.0, 1.0, 1)
        }
    };
    let mut hinges = Vec::new();
    match (spec.hinge_every, &spec.hinge_positions_m) {
        (Some(_), Some(_)) => c.fail(
            p("hinge_every"),
            "give `hinge_every` or `hinge_positions_m`, not both",
        ),
        (Some(n), None) => {
            if n == 0 || n > pontoon_count {
                c.fail(
                    p("hinge_every"),
                    format!("must be >= 1 and <= pontoon_count ({pontoon_count}), got {n}"),
                );
            } else {
                let mut k = n;
                while k < pontoon_count {
                    hinges.push(k as f64 * pontoon_length_m);
                    k += n;
                }
            }
        }
        (None, Some(list)) => {
            for (i, &x) in list.iter().enumerate() {
                if c.range(
                    &format!("{path}.hinge_positions_m[{i}]"),
                    x,
                    0.0,
                    true,
                    length_m,
                ) && x < length_m
                {
                    hinges.push(x);
                } else if x >= length_m {
                    c.fail(
                        format!("{path}.hinge_positions_m[{i}]"),
                        format!("must be inside the bridge (0, {length_m}) m"),
                    );
                }
            }
            hinges.sort_by(f64::total_cmp);
            hinges.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        }
        (None, None) => {}
    }
    c.range(&p("width_m"), spec.width_m, 0.1, false, 100.0);
    c.range(&p("depth_m"), spec.depth_m, 0.05, false, 50.0);
    // The physical ranges of a bridge's section and material (docs/scenario.md, *Ranges*,
    // gives the reason for each bound).
    let s = spec.section;
    c.range(
        &p("section.area_m2"),
        s.area_m2,
        MIN_AREA_M2,
        false,
        MAX_AREA_M2,
    );
    for (f, x) in [("iz_m4", s.iz_m4), ("iy_m4", s.iy_m4), ("j_m4", s.j_m4)] {
        c.range(
            &p(&format!("section.{f}")),
            x,
            MIN_INERTIA_M4,
            false,
            MAX_INERTIA_M4,
        );
    }
    let (e_pa, g_pa, density) = match &spec.material {
        MaterialSpec::Named(n) => match n.as_str() {
            "steel" => (2.0e11, 0.793e11, 7850.0),
            "aluminium" | "aluminum" => (7.0e10, 2.7e10, 2700.0),
            other => {
                c.fail(p("material"), format!("unknown material {other:?}: \"steel\", \"aluminium\" or {{e_pa, g_pa, density_kg_m3}}"));
                (1.0, 1.0, 1.0)
            }
        },
        MaterialSpec::Custom(CustomMaterial {
            e_pa,
            g_pa,
            density_kg_m3,
        }) => {
            let e = if c.range(&p("material.e_pa"), *e_pa, MIN_E_PA, false, MAX_E_PA) {
                *e_pa
            } else {
                f64::NAN
            };
            let (lo, hi) = (MIN_G_OVER_E * e, MAX_G_OVER_E * e);
            let g_ok = if e.is_nan() {
                g_pa.is_finite()
                    && (MIN_G_OVER_E * MIN_E_PA..=MAX_G_OVER_E * MAX_E_PA).contains(g_pa)
            } else {
                (lo..=hi).contains(g_pa)
            };
            if !g_ok {
                c.fail(
                    p("material.g_pa"),
                    format!(
                        "must be >= {MIN_G_OVER_E} × e_pa and <= {MAX_G_OVER_E} × e_pa ({}), got {g_pa}",
                        if e.is_nan() {
                            format!("{:e} to {:e} Pa for any allowed e_pa", MIN_G_OVER_E * MIN_E_PA, MAX_G_OVER_E * MAX_E_PA)
                        } else {
                            format!("{lo:e} to {hi:e} Pa")
                        }
                    ),
                );
            }
            c.range(
                &p("material.density_kg_m3"),
                *density_kg_m3,
                MIN_DENSITY_KG_M3,
                false,
                MAX_DENSITY_KG_M3,
            );
            (*e_pa, *g_pa, *density_kg_m3)
        }
    };
    let mass_per_length = spec.mass_per_length_kg_m.unwrap_or(density * s.area_m2);
    c.range(
        &p("mass_per_length_kg_m"),
        mass_per_length,
        MIN_MASS_PER_LENGTH_KG_M,
        false,
        MAX_MASS_PER_LENGTH_KG_M,
    );
    let water = match &spec.water {
        WaterSpec::Named(n) if n == "none" => None,
        WaterSpec::Named(n) => {
            c.fail(
                p("water"),
                format!("must be \"none\" or {{density_kg_m3}}, got {n:?}"),
            );
            None
        }
        WaterSpec::Props(WaterProps { density_kg_m3 }) => {
            c.range(
                &p("water.density_kg_m3"),
                *density_kg_m3,
                500.0,
                false,
                1500.0,
            );
            Some(*density_kg_m3)
        }
    };
    let roadway_width_m = spec.roadway_width_m.unwrap_or(spec.width_m);
    if spec.roadway_width_m.is_some() {
        c.range(
            &p("roadway_width_m"),
            roadway_width_m,
            0.0,
            true,
            spec.width_m,
        );
    }
    if c.errors.len() > before {
        return None;
    }
    Some(Bridge {
        name: spec.name.clone().unwrap_or_else(|| "inline".to_string()),
        length_m,
        pontoon_length_m,
        pontoon_count,
        hinge_positions_m: hinges,
        width_m: spec.width_m,
        depth_m: spec.depth_m,
        area_m2: s.area_m2,
        iz_m4: s.iz_m4,
        iy_m4: s.iy_m4,
        j_m4: s.j_m4,
        e_pa,
        g_pa,
        density_kg_m3: density,
        mass_per_length_kg_m: mass_per_length,
        water_density_kg_m3: water,
        roadway_width_m,
    })
}
