//! A vehicle of a request resolved: axles, a body on springs, the generic vehicle from its
//! mass, or a catalogue class (with the few fields that may accompany it).

use super::checker::Checker;
use crate::fem::model::{
    Axle, Body, DEFAULT_BODY_FREQUENCY_HZ, DEFAULT_SUSPENSION_DAMPING_RATIO, G, Vehicle,
    distribute_static_loads, generic_vehicle,
};
use crate::input::catalogue::{self, ClassRef, Overrides};
use crate::input::request::VehicleSpec;

/// Which fields each vehicle model accepts (for "not used by this model" errors).
pub(super) fn used_fields(v: &VehicleSpec) -> Vec<&'static str> {
    let mut f = Vec::new();
    let mut add = |present: bool, name: &'static str| {
        if present {
            f.push(name)
        }
    };
    add(v.mass_t.is_some(), "mass_t");
    add(v.sprung_mass_t.is_some(), "sprung_mass_t");
    add(v.unsprung_mass_t.is_some(), "unsprung_mass_t");
    add(v.stiffness_kn_m.is_some(), "stiffness_kn_m");
    add(v.damping_kns_m.is_some(), "damping_kns_m");
    add(v.body_mass_t.is_some(), "body_mass_t");
    add(v.pitch_inertia_tm2.is_some(), "pitch_inertia_tm2");
    add(v.axles.is_some(), "axles");
    add(v.axle_count.is_some(), "axle_count");
    add(v.axle_spacing_m.is_some(), "axle_spacing_m");
    add(v.body_frequency_hz.is_some(), "body_frequency_hz");
    add(
        v.suspension_damping_ratio.is_some(),
        "suspension_damping_ratio",
    );
    f
}

pub(super) const MAX_MASS_T: f64 = 1000.0;

pub(crate) fn resolve_vehicle(v: &VehicleSpec, path: &str, c: &mut Checker) -> Option<Vehicle> {
    let before = c.errors.len();
    let p = |f: &str| format!("{path}.{f}");
    if let Some(class) = &v.vehicle_class {
        return resolve_class(v, class, path, c);
    }
    if let Some(w) = v.width_m {
        c.range(&p("width_m"), w, 0.0, true, 20.0);
    }
    let model = v.model.as_deref().unwrap_or("generic");
    let allowed: &[&str] = match model {
        "force" => &["mass_t"],
        "sprung" => &[
            "sprung_mass_t",
            "unsprung_mass_t",
            "stiffness_kn_m",
            "damping_kns_m",
        ],
        "rigid" => &["body_mass_t", "pitch_inertia_tm2", "axles"],
        "generic" => &[
            "mass_t",
            "axle_count",
            "axle_spacing_m",
            "body_frequency_hz",
            "suspension_damping_ratio",
        ],
        other => {
            c.fail(p("model"), format!("unknown model {other:?}: \"force\", \"sprung\", \"rigid\", or omit it with mass_t/axle_count/axle_spacing_m"));
            return None;
        }
    };
    for f in used_fields(v) {
        if !allowed.contains(&f) {
            c.fail(
                p(f),
                format!(
                    "not used by vehicle model {model:?} (allowed: {})",
                    allowed.join(", ")
                ),
            );
        }
    }
    let name = v.name.clone().unwrap_or_else(|| model.to_string());
    let need = |c: &mut Checker, x: Option<f64>, f: &str, what: &str| -> f64 {
        match x {
            Some(x) => x,
            None => {
                c.fail(p(f), format!("required for model {model:?}: {what}"));
                f64::NAN
            }
        }
    };
    let vehicle = match model {
        "force" => {
            let m = need(c, v.mass_t, "mass_t", "vehicle mass in tonnes, > 0");
            c.range(&p("mass_t"), m, 0.0, true, MAX_MASS_T);
            Vehicle {
                name,
                body: Body::None,
                axles: vec![Axle {
                    offset_m: 0.0,
                    unsprung_mass_kg: 0.0,
                    stiffness_n_m: 0.0,
                    damping_ns_m: 0.0,
                    static_load_n: m * 1000.0 * G,
                }],
                class_id: None,
                width_m: None,
            }
        }
        "sprung" => {
            let ms = need(c, v.sprung_mass_t, "sprung_mass_t", "> 0 t");
            let mu = need(c, v.unsprung_mass_t, "unsprung_mass_t", ">= 0 t");
            let k = need(c, v.stiffness_kn_m, "stiffness_kn_m", "> 0 kN/m");
            let cd = v.damping_kns_m.unwrap_or(0.0);
            c.range(&p("sprung_mass_t"), ms, 0.0, true, MAX_MASS_T);
            c.range(&p("unsprung_mass_t"), mu, 0.0, false, MAX_MASS_T);
            c.range(&p("stiffness_kn_m"), k, 0.0, true, 1e7);
            c.range(&p("damping_kns_m"), cd, 0.0, false, 1e6);
            Vehicle {
                name,
                body: Body::Bounce {
                    mass_kg: ms * 1000.0,
                },
                axles: vec![Axle {
                    offset_m: 0.0,
                    unsprung_mass_kg: mu * 1000.0,
                    stiffness_n_m: k * 1000.0,
                    damping_ns_m: cd * 1000.0,
                    static_load_n: (ms + mu) * 1000.0 * G,
                }],
                class_id: None,
                width_m: None,
            }
        }
        "rigid" => {
            let mb = need(c, v.body_mass_t, "body_mass_t", "> 0 t");
            let ip = need(c, v.pitch_inertia_tm2, "pitch_inertia_tm2", "> 0 t·m²");
            c.range(&p("body_mass_t"), mb, 0.0, true, MAX_MASS_T);
            c.range(&p("pitch_inertia_tm2"), ip, 0.0, true, 1e6);
            let axles = v.axles.clone().unwrap_or_default();
            if axles.is_empty() || axles.len() > 20 {
                c.fail(p("axles"), "a rigid vehicle needs 1 to 20 axles");
            }
            let mut out = Vec::new();
            for (j, a) in axles.iter().enumerate() {
                let q = |f: &str| format!("{path}.axles[{j}].{f}");
                c.range(&q("offset_m"), a.offset_m, -50.0, false, 50.0);
                c.range(
                    &q("unsprung_mass_t"),
                    a.unsprung_mass_t,
                    0.0,
                    false,
                    MAX_MASS_T,
                );
                c.range(&q("stiffness_kn_m"), a.stiffness_kn_m, 0.0, true, 1e7);
                c.range(&q("damping_kns_m"), a.damping_kns_m, 0.0, false, 1e6);
                out.push(Axle {
                    offset_m: a.offset_m,
                    unsprung_mass_kg: a.unsprung_mass_t * 1000.0,
                    stiffness_n_m: a.stiffness_kn_m * 1000.0,
                    damping_ns_m: a.damping_kns_m * 1000.0,
                    static_load_n: 0.0,
                });
            }
            if c.errors.len() > before {
                return None;
            }
            out.sort_by(|a, b| b.offset_m.total_cmp(&a.offset_m));
            if out.len() == 1 && out[0].offset_m.abs() > 1e-9 {
                c.fail(p("axles"), "a single-axle rigid vehicle must have its axle at offset 0 (under the centre of mass)");
                return None;
            }
            if out.len() >= 2 && out[0].offset_m - out[out.len() - 1].offset_m < 1e-6 {
                c.fail(p("axles"), "axle offsets must differ so the body can pitch");
                return None;
            }
            if !(out[0].offset_m >= 0.0 && out[out.len() - 1].offset_m <= 0.0) {
                c.fail(
                    p("axles"),
                    "the centre of mass (offset 0) must lie between the first and last axle",
                );
                return None;
            }
            distribute_static_loads(mb * 1000.0, &mut out);
            Vehicle {
                name,
                body: Body::Rigid {
                    mass_kg: mb * 1000.0,
                    pitch_inertia_kgm2: ip * 1000.0,
                },
                axles: out,
                class_id: None,
                width_m: None,
            }
        }
        _ => {
            // Generic: mass, axle count and spacing with documented defaults.
            let m = need(c, v.mass_t, "mass_t", "vehicle mass in tonnes, > 0");
            c.range(&p("mass_t"), m, 0.0, true, MAX_MASS_T);
            let n = v.axle_count.unwrap_or(2);
            c.range(&p("axle_count"), n as f64, 1.0, false, 20.0);
            let s = v.axle_spacing_m.unwrap_or(if n > 1 { 6.0 } else { 0.0 });
            if n > 1 {
                c.range(&p("axle_spacing_m"), s, 0.1, false, 30.0);
            }
            let f = v.body_frequency_hz.unwrap_or(DEFAULT_BODY_FREQUENCY_HZ);
            c.range(&p("body_frequency_hz"), f, 0.2, false, 20.0);
            let zeta = v
                .suspension_damping_ratio
                .unwrap_or(DEFAULT_SUSPENSION_DAMPING_RATIO);
            c.range(&p("suspension_damping_ratio"), zeta, 0.0, false, 2.0);
            if c.errors.len() > before {
                return None;
            }
            generic_vehicle(name, m * 1000.0, n, s, f, zeta)
        }
    };
    if c.errors.len() > before {
        None
    } else {
        Some(Vehicle {
            width_m: v.width_m,
            ..vehicle
        })
    }
}

/// Resolve a request vehicle that names a `vehicle_class` .
/// Only `name`, `mass_t` (scales the class), `body_frequency_hz`, `suspension_damping_ratio`
/// and `width_m` may accompany it.
pub(super) fn resolve_class(
    v: &VehicleSpec,
    class: &ClassRef,
    path: &str,
    c: &mut Checker,
) -> Option<Vehicle> {
    let before = c.errors.len();
    let p = |f: &str| format!("{path}.{f}");
    let Some(entry) = class.resolve() else {
        c.fail(
            p("vehicle_class"),
            format!(
                "unknown vehicle class {}: valid ids are {} (or {{\"mlc\": N, \"kind\": \"tracked\" | \"wheeled\"}} with N one of {})",
                class.describe(),
                catalogue::ids().join(", "),
                catalogue::CLASSES.map(|n| n.to_string()).join(", ")
            ),
        );
        return None;
    };
    let allowed = "name, mass_t, body_frequency_hz, suspension_damping_ratio, width_m";
    let not_allowed: [(&str, bool); 10] = [
        ("model", v.model.is_some()),
        ("sprung_mass_t", v.sprung_mass_t.is_some()),
        ("unsprung_mass_t", v.unsprung_mass_t.is_some()),
        ("stiffness_kn_m", v.stiffness_kn_m.is_some()),
        ("damping_kns_m", v.damping_kns_m.is_some()),
        ("body_mass_t", v.body_mass_t.is_some()),
        ("pitch_inertia_tm2", v.pitch_inertia_tm2.is_some()),
        ("axles", v.axles.is_some()),
        ("axle_count", v.axle_count.is_some()),
        ("axle_spacing_m", v.axle_spacing_m.is_some()),
    ];
    for (f, present) in not_allowed {
        if present {
            c.fail(
                p(f),
                format!(
                    "not used with vehicle_class {} (its model comes from the catalogue; allowed beside it: {allowed})",
                    entry.id
                ),
            );
        }
    }
    if let Some(m) = v.mass_t {
        c.range(&p("mass_t"), m, 0.0, true, 1000.0);
    }
    if let Some(f) = v.body_frequency_hz {
        c.range(&p("body_frequency_hz"), f, 0.2, false, 20.0);
    }
    if let Some(z) = v.suspension_damping_ratio {
        c.range(&p("suspension_damping_ratio"), z, 0.0, false, 2.0);
    }
    if let Some(w) = v.width_m {
        c.range(&p("width_m"), w, 0.0, true, 20.0);
    }
    if c.errors.len() > before {
        return None;
    }
    Some(entry.vehicle_with(&Overrides {
        name: v.name.clone(),
        mass_t: v.mass_t,
        body_frequency_hz: v.body_frequency_hz,
        suspension_damping_ratio: v.suspension_damping_ratio,
        width_m: v.width_m,
    }))
}
