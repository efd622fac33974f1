//! Validation and resolution: a [`ScenarioRequest`] checked field by field against its allowed
//! range and resolved — presets and registered bridges, vehicle shorthands and catalogue
//! classes, a crossing condition's rules — into the solver's [`Scenario`] (SI throughout).
//!
//! Validation reports *all* bad fields at once, each with a JSON path
//! (`vehicles[0].axles[1].stiffness_kn_m`) and a message naming the allowed range. Units are
//! converted here, once, on the way in.

use crate::catalogue::{self, ClassRef, Overrides};
use crate::conditions::{Applied, Condition, DEFAULT_SPACING_M};
use crate::fem::model::element::added_mass_coefficient_for;
use crate::fem::model::{
    Analysis, Axle, Boat, Body, Bridge, Current, DEFAULT_BODY_FREQUENCY_HZ,
    DEFAULT_SUSPENSION_DAMPING_RATIO, G, Mode, Scenario, Vehicle, distribute_static_loads,
    generic_vehicle,
};
use crate::fem::water::current::{
    DEFAULT_DRAG_COEFFICIENT, WATER_KINEMATIC_VISCOSITY_M2_S, ittc57_friction,
};
use crate::limits;
use crate::request::{
    BridgeRef, BridgeSpec, CustomMaterial, FieldError, MAX_SPEED_KMH, MaterialSpec,
    ScenarioRequest, ValidationErrors, VehicleSpec, WaterProps, WaterSpec,
};

/// A validated request: the scenario and every lateral position its crossing condition must be
/// assessed at (the planner builds the cases from it).
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub condition: Option<Condition>,
    /// The scenario at the first position (`eccentricities_m[0]`).
    pub scenario: Scenario,
    pub eccentricities_m: Vec<f64>,
    /// What the condition applied (`None` without a condition).
    pub applied: Option<Applied>,
}

/// Validate and resolve against the built-in presets only.
pub fn resolve(req: &ScenarioRequest) -> Result<Resolved, ValidationErrors> {
    req.resolve_with(&|name| crate::presets::bridge(name))
}

/// Collects field errors while walking a request.
#[derive(Default)]
pub(crate) struct Checker {
    pub errors: Vec<FieldError>,
}

impl Checker {
    pub fn fail(&mut self, field: impl Into<String>, message: impl Into<String>) {
        self.errors.push(FieldError {
            field: field.into(),
            message: message.into(),
        });
    }
    /// `lo < x <= hi` (open below) or `lo <= x <= hi` (closed).
    pub fn range(&mut self, field: &str, x: f64, lo: f64, lo_open: bool, hi: f64) -> bool {
        let ok = x.is_finite() && (if lo_open { x > lo } else { x >= lo }) && x <= hi;
        if !ok {
            let lo_s = if lo_open {
                format!("> {lo}")
            } else {
                format!(">= {lo}")
            };
            let hi_s = if hi.is_finite() {
                format!(" and <= {hi}")
            } else {
                String::new()
            };
            self.fail(field, format!("must be {lo_s}{hi_s}, got {x}"));
        }
        ok
    }
}

/// Validate an inline bridge on its own (the rules `validate` applies to a request's bridge),
/// with field paths under `path`; used to register bridges with the service.
pub fn validate_bridge(spec: &BridgeSpec, path: &str) -> Result<Bridge, ValidationErrors> {
    let mut c = Checker::default();
    match resolve_bridge(spec, path, &mut c) {
        Some(b) if c.errors.is_empty() => Ok(b),
        _ => Err(ValidationErrors { errors: c.errors }),
    }
}

impl ScenarioRequest {
    /// Validate and resolve against the built-in presets only.
    pub fn validate(&self) -> Result<Scenario, ValidationErrors> {
        self.validate_with(&|name| crate::presets::bridge(name))
    }

    /// Validate and resolve; `lookup` resolves a bridge name (preset or registered id).
    ///
    /// With a `condition`, this is the first lateral position only (for `normal`, the vehicles
    /// at the +z edge of the roadway); [`ScenarioRequest::resolve_with`] gives every position,
    /// and the planner every case.
    pub fn validate_with(
        &self,
        lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
    ) -> Result<Scenario, ValidationErrors> {
        self.resolve_with(lookup).map(|p| p.scenario)
    }

    /// Validate and resolve into a [`Resolved`]: the scenario and the lateral positions its
    /// crossing condition must be assessed at.
    pub fn resolve_with(
        &self,
        lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
    ) -> Result<Resolved, ValidationErrors> {
        let mut c = Checker::default();
        let bridge = match &self.bridge {
            BridgeRef::Named(name) => match lookup(name) {
                Some(spec) => resolve_bridge(&spec, "bridge", &mut c),
                None => {
                    c.fail(
                        "bridge",
                        format!(
                            "unknown bridge {name:?}: use a preset ({}), a registered bridge id, or an inline bridge object",
                            crate::presets::names().join(", ")
                        ),
                    );
                    None
                }
            },
            BridgeRef::Inline(spec) => resolve_bridge(spec, "bridge", &mut c),
        };

        // Analysis options.
        let a = &self.analysis;
        let element_length_m = a.element_length_m.unwrap_or(0.5);
        c.range(
            "analysis.element_length_m",
            element_length_m,
            0.01,
            false,
            10.0,
        );
        if let Some(h) = a.time_step_s {
            c.range("analysis.time_step_s", h, 1e-5, false, 0.1);
        }
        let tail_s = a.tail_s.unwrap_or(2.0);
        c.range("analysis.tail_s", tail_s, 0.0, false, 600.0);
        let default_cm = bridge
            .as_ref()
            .map(|b| added_mass_coefficient_for(b.width_m / b.depth_m))
            .unwrap_or(1.0);
        let added_mass_coefficient = a.added_mass_coefficient.unwrap_or(default_cm);
        c.range(
            "analysis.added_mass_coefficient",
            added_mass_coefficient,
            0.0,
            false,
            10.0,
        );
        let added_inertia_coefficient = a.added_inertia_coefficient.unwrap_or(1.0);
        c.range(
            "analysis.added_inertia_coefficient",
            added_inertia_coefficient,
            0.0,
            false,
            10.0,
        );
        let damping_ratio = a.damping_ratio.unwrap_or(0.05);
        c.range("analysis.damping_ratio", damping_ratio, 0.0, false, 0.5);
        if let Some(b) = &bridge {
            check_element_length(b, element_length_m, &mut c);
        }

        let freeboard_fraction = self.limits.freeboard_fraction.unwrap_or(0.8);
        c.range(
            "limits.freeboard_fraction",
            freeboard_fraction,
            0.0,
            true,
            1.0,
        );

        // Vehicles.
        let current_only =
            self.vehicles.is_empty() && self.mode == Mode::Static && self.current.is_some();
        if self.vehicles.is_empty() && !current_only {
            c.fail(
                "vehicles",
                "at least one vehicle is required (none only for a static current-only study)",
            );
        }
        let mut base = Vec::new();
        if self.vehicles.len() > limits::MAX_VEHICLES_PER_REQUEST {
            c.fail(
                "vehicles",
                format!(
                    "at most {} vehicles per request (limit `max_vehicles_per_request`), got {}",
                    limits::MAX_VEHICLES_PER_REQUEST,
                    self.vehicles.len()
                ),
            );
        }
        for (i, v) in self
            .vehicles
            .iter()
            .take(limits::MAX_VEHICLES_PER_REQUEST)
            .enumerate()
        {
            if let Some(v) = resolve_vehicle(v, &format!("vehicles[{i}]"), &mut c) {
                base.push(v);
            }
        }
        let (count, mut spacing_m) = match self.convoy {
            Some(cv) => {
                c.range("convoy.count", cv.count as f64, 1.0, false, 50.0);
                let s = cv.spacing_m.unwrap_or(DEFAULT_SPACING_M);
                c.range("convoy.spacing_m", s, 0.0, false, 1000.0);
                (cv.count.max(1), s)
            }
            None => (1, DEFAULT_SPACING_M),
        };
        // Expand the convoy only once its size is known to be within the limits.
        let column_vehicles = base.len().saturating_mul(count);
        let column_axles = base
            .iter()
            .map(|v| v.axles.len())
            .sum::<usize>()
            .saturating_mul(count);
        let vehicles: Vec<Vehicle> = if count > 50 {
            Vec::new()
        } else if column_vehicles > limits::MAX_COLUMN_VEHICLES {
            c.fail(
                "convoy.count",
                format!(
                    "the column would have {column_vehicles} vehicles ({} per convoy unit × convoy.count {count}); at most {} (limit `max_column_vehicles`)",
                    base.len(),
                    limits::MAX_COLUMN_VEHICLES
                ),
            );
            Vec::new()
        } else if column_axles > limits::MAX_COLUMN_AXLES {
            c.fail(
                "convoy.count",
                format!(
                    "the column would have {column_axles} axles (convoy.count {count}); at most {} (limit `max_column_axles`)",
                    limits::MAX_COLUMN_AXLES
                ),
            );
            Vec::new()
        } else {
            (0..count).flat_map(|_| base.iter().cloned()).collect()
        };

        // Eccentricity within the half-width.
        let mut eccentricity_m = self.eccentricity_m.unwrap_or(0.0);
        if let Some(b) = &bridge {
            let half = b.width_m / 2.0;
            c.range("eccentricity_m", eccentricity_m, -half, false, half);
        } else if !eccentricity_m.is_finite() {
            c.fail("eccentricity_m", "must be a finite number");
        }

        // Speed and positions by mode. A speed given is held to its published range in either
        // mode (openapi.yaml has one schema for both): static mode does not use it, but
        // speed_kmh 0 there was stored and echoed against the schema.
        let speed_in_range = self
            .speed_kmh
            .map(|s| c.range("speed_kmh", s, limits::MIN_SPEED_KMH, false, MAX_SPEED_KMH));
        let mut speed_ms = 0.0;
        let mut positions = Vec::new();
        match self.mode {
            Mode::Dynamic => match self.speed_kmh {
                Some(s) => {
                    if speed_in_range == Some(true) {
                        speed_ms = s / 3.6;
                    }
                }
                // A crossing condition fills it (below).
                None if self.condition.is_some() => {}
                None => c.fail(
                    "speed_kmh",
                    format!(
                        "required in dynamic mode: >= {} and <= {MAX_SPEED_KMH}",
                        limits::MIN_SPEED_KMH
                    ),
                ),
            },
            Mode::Static => match &self.vehicle_positions_m {
                None if current_only => {}
                Some(p) if current_only && !p.is_empty() => c.fail(
                    "vehicle_positions_m",
                    "a current-only study has no vehicle to place: omit it",
                ),
                Some(p) if !p.is_empty() && p.len() <= 1000 => {
                    for (i, x) in p.iter().enumerate() {
                        if x.is_finite() {
                            positions.push(*x);
                        } else {
                            c.fail(
                                format!("vehicle_positions_m[{i}]"),
                                "must be a finite number",
                            );
                        }
                    }
                }
                _ => c.fail(
                    "vehicle_positions_m",
                    "static mode needs 1 to 1000 positions of the leading axle [m]",
                ),
            },
        }
        if self.mode == Mode::Dynamic && self.vehicle_positions_m.is_some() {
            c.fail(
                "vehicle_positions_m",
                "only allowed with \"mode\": \"static\"",
            );
        }
        let current = self.current.as_ref().and_then(|cs| {
            let before = c.errors.len();
            c.range("current.velocity_ms", cs.velocity_ms, 0.0, true, 5.0);
            let span = bridge.as_ref().map_or(1.0, |b| b.length_m);
            let width = cs.channel_width_m.unwrap_or(span);
            c.range("current.channel_width_m", width, 1.0, false, 10_000.0);
            let cd = cs.drag_coefficient.unwrap_or(DEFAULT_DRAG_COEFFICIENT);
            c.range("current.drag_coefficient", cd, 0.0, false, 5.0);
            if let Some(cf) = cs.friction_coefficient {
                c.range("current.friction_coefficient", cf, 0.0, false, 0.1);
            }
            if c.errors.len() > before {
                return None;
            }
            let b = bridge.as_ref().map_or(1.0, |b| b.width_m);
            let cf = cs.friction_coefficient.unwrap_or_else(|| {
                ittc57_friction(cs.velocity_ms * b / WATER_KINEMATIC_VISCOSITY_M2_S)
            });
            Some(Current {
                velocity_ms: cs.velocity_ms,
                profile: cs.profile,
                channel_width_m: width,
                drag_coefficient: cd,
                friction_coefficient: cf,
                friction_from_reynolds: cs.friction_coefficient.is_none(),
            })
        });
        let optimise = self.optimise_boat_forces.unwrap_or(false);
        let mut boats = Vec::new();
        for (i, bs) in self.boats.iter().flatten().enumerate() {
            let span = bridge.as_ref().map_or(f64::INFINITY, |b| b.length_m);
            c.range(
                &format!("boats[{i}].position_m"),
                bs.position_m,
                0.0,
                true,
                span,
            );
            if bs.position_m >= span {
                c.fail(
                    format!("boats[{i}].position_m"),
                    format!("must be inside the bridge (0, {span}) m"),
                );
            }
            let f = match (bs.force_kn, optimise) {
                (Some(f), _) => {
                    c.range(&format!("boats[{i}].force_kn"), f, 0.0, false, 1000.0);
                    f * 1000.0
                }
                (None, true) => 0.0,
                (None, false) => {
                    c.fail(
                        format!("boats[{i}].force_kn"),
                        "required (>= 0 and <= 1000 kN) unless optimise_boat_forces is true",
                    );
                    0.0
                }
            };
            boats.push(Boat {
                position_m: bs.position_m,
                force_n: f,
            });
        }
        if self.boats.as_ref().is_some_and(|b| b.len() > 20) {
            c.fail("boats", "at most 20 boats");
        }
        if optimise && (boats.is_empty() || current.is_none()) {
            c.fail(
                "optimise_boat_forces",
                "needs a current and at least one boat",
            );
        }
        if (!boats.is_empty()) && self.current.is_none() {
            c.fail(
                "boats",
                "boats hold the bridge against a current: give `current` too",
            );
        }

        // Crossing condition: fills and checks speed, spacing and lateral placement.
        let mut eccentricities = vec![eccentricity_m];
        let mut placement = None;
        if let Some(cond) = self.condition
            && base.len() == self.vehicles.len()
        {
            let a = apply_condition(cond, self, bridge.as_ref(), &base, count, &mut c);
            if self.mode == Mode::Dynamic
                && self.speed_kmh.is_none()
                && let Some(v) = a.speed_kmh
            {
                speed_ms = v / 3.6;
            }
            spacing_m = a.spacing_m;
            eccentricities = a.eccentricities_m.clone();
            eccentricity_m = eccentricities[0];
            placement = Some(a);
        }

        // A static placement must put an axle on the bridge: a column entirely off it loads
        // nothing and would be GO at its self-weight draft.
        if let (Some(b), Mode::Static, Some(given)) =
            (&bridge, self.mode, &self.vehicle_positions_m)
            && !vehicles.is_empty()
        {
            let column_m = crate::fem::model::vehicle::Column::new(&vehicles, spacing_m).length_m;
            let hi = b.length_m + column_m;
            for (i, x) in given.iter().enumerate().take(1000) {
                if x.is_finite() && !(0.0..=hi).contains(x) {
                    c.fail(
                        format!("vehicle_positions_m[{i}]"),
                        format!(
                            "must be >= 0 and <= {} (the bridge's {} m plus the column's {} m from its leading to its last axle, so that an axle is on the bridge), got {x}",
                            fmt_num(hi),
                            fmt_num(b.length_m),
                            fmt_num(column_m)
                        ),
                    );
                }
            }
        }

        if !c.errors.is_empty() {
            return Err(ValidationErrors { errors: c.errors });
        }
        let scenario = Scenario {
            bridge: bridge.expect("bridge resolved when no errors"),
            vehicles,
            spacing_m,
            speed_ms,
            eccentricity_m,
            mode: self.mode,
            vehicle_positions_m: positions,
            analysis: Analysis {
                element_length_m,
                time_step_s: a.time_step_s,
                tail_s,
                added_mass_coefficient,
                added_inertia_coefficient,
                damping_ratio,
                buoyancy: a.buoyancy.unwrap_or_default(),
                added_mass_when_dry: a.added_mass_when_dry,
                wheel_contact: a.wheel_contact.unwrap_or_default(),
                tyre: a.tyre.unwrap_or_default(),
            },
            freeboard_fraction,
            current,
            boats,
            optimise_boat_forces: optimise,
        };
        Ok(Resolved {
            condition: self.condition,
            scenario,
            eccentricities_m: eccentricities,
            applied: placement,
        })
    }
}

fn check_element_length(b: &Bridge, le: f64, c: &mut Checker) {
    let divides = |len: f64| {
        let n = (len / le).round();
        n >= 1.0 && (n * le - len).abs() < 1e-6 * len.max(1.0)
    };
    if !divides(b.pontoon_length_m) {
        c.fail(
            "analysis.element_length_m",
            format!(
                "must divide the pontoon length {} m exactly, got {le}",
                b.pontoon_length_m
            ),
        );
        return;
    }
    let n_el = (b.length_m / le).round() as usize;
    if !(4..=20_000).contains(&n_el) {
        c.fail(
            "analysis.element_length_m",
            format!(
                "gives {n_el} elements; allowed 4 to 20000 over the bridge length {} m",
                b.length_m
            ),
        );
    }
    for (i, x) in b.hinge_positions_m.iter().enumerate() {
        let k = (x / le).round();
        if (k * le - x).abs() > 1e-6 {
            c.fail(
                format!("bridge.hinge_positions_m[{i}]"),
                format!("hinge at {x} m must lie on an element boundary (multiple of {le} m)"),
            );
        }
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

fn resolve_bridge(spec: &BridgeSpec, path: &str, c: &mut Checker) -> Option<Bridge> {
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

/// Which fields each vehicle model accepts (for "not used by this model" errors).
fn used_fields(v: &VehicleSpec) -> Vec<&'static str> {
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

const MAX_MASS_T: f64 = 1000.0;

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

/// `x` with at most 4 decimals and no trailing zeros (12.9, 30, 0.0001): how a message shows a
/// value that went through unit arithmetic (30 km/h → m/s → km/h is 30.000000000000004).
pub(crate) fn fmt_num(x: f64) -> String {
    let s = format!("{x:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

/// Apply a condition's rules to a request (called from validation once the bridge
/// and the vehicles are resolved). Explicit values are checked, missing ones filled.
pub(crate) fn apply_condition(
    cond: Condition,
    req: &ScenarioRequest,
    bridge: Option<&Bridge>,
    base: &[Vehicle],
    count: usize,
    c: &mut Checker,
) -> Applied {
    let rules = cond.rules();
    let name = cond.as_str();
    let mut filled = Vec::new();
    let mut warnings = Vec::new();

    // How many vehicles go on the bridge.
    let n = base.len().saturating_mul(count);
    if let Some(max) = rules.max_vehicles_on_bridge
        && n > max
    {
        let field = if count > 1 {
            "convoy.count"
        } else {
            "vehicles"
        };
        c.fail(
            field,
            format!(
                "condition \"{name}\" allows {max} vehicle on the bridge, but this request puts {n} on it ({} in `vehicles` × convoy.count {count}); assess each vehicle as its own risk crossing, or use condition \"caution\"",
                base.len()
            ),
        );
    }

    // Spacing.
    let explicit_spacing = req.convoy.and_then(|cv| cv.spacing_m);
    let spacing_m = match (explicit_spacing, rules.min_spacing_m) {
        (Some(s), Some(min)) => {
            if s < min {
                c.fail(
                    "convoy.spacing_m",
                    format!(
                        "condition \"{name}\" needs at least {} m clear between vehicles, got {} m",
                        fmt_num(min),
                        fmt_num(s)
                    ),
                );
            }
            s
        }
        (Some(s), None) => s,
        (None, min) => {
            let s = min.unwrap_or(DEFAULT_SPACING_M);
            if n > 1 {
                filled.push(format!("spacing_m = {} (condition \"{name}\")", fmt_num(s)));
            }
            s
        }
    };

    // Speed (dynamic mode only).
    let mut speed_kmh = None;
    if req.mode == Mode::Dynamic {
        match (req.speed_kmh, rules.max_speed_kmh) {
            (Some(s), Some(max)) => {
                if s > max {
                    c.fail(
                        "speed_kmh",
                        format!(
                            "condition \"{name}\" allows at most {} km/h, got {} km/h",
                            fmt_num(max),
                            fmt_num(s)
                        ),
                    );
                }
                speed_kmh = Some(s);
            }
            (Some(s), None) => speed_kmh = Some(s),
            (None, Some(max)) => {
                speed_kmh = Some(max);
                filled.push(format!(
                    "speed_kmh = {} (condition \"{name}\": its maximum)",
                    fmt_num(max)
                ));
            }
            (None, None) => {
                // Normal: the thesis Table 1.1 essential speed of the heaviest class.
                let mut top = 0;
                let mut unknown = None;
                for (i, v) in base.iter().enumerate() {
                    match v
                        .class_id
                        .as_deref()
                        .and_then(crate::catalogue::get)
                        .filter(|k| (v.total_mass_kg() / (k.mass_t * 1000.0) - 1.0).abs() < 1e-9)
                    {
                        Some(k) => top = top.max(k.mlc),
                        None => unknown = unknown.or(Some(i)),
                    }
                }
                if let Some(i) = unknown {
                    c.fail(
                        "speed_kmh",
                        format!(
                            "condition \"{name}\" takes its speed from the vehicle class (thesis Table 1.1: 25 km/h up to MLC 30, 16 km/h above), but vehicles[{i}] is not an unscaled catalogue class: give speed_kmh"
                        ),
                    );
                } else {
                    let s = crate::catalogue::essential_speed_kmh(top);
                    speed_kmh = Some(s);
                    filled.push(format!(
                        "speed_kmh = {} (condition \"{name}\": thesis Table 1.1 essential speed for MLC {top})",
                        fmt_num(s)
                    ));
                }
            }
        }
    }

    // Lateral placement.
    let roadway = bridge.map(|b| b.roadway_width_m);
    for (i, v) in base.iter().enumerate() {
        if let (Some(w), Some(r)) = (v.width_m, roadway)
            && w > r
        {
            c.fail(
                format!("vehicles[{i}]"),
                format!(
                    "{} is {} m wide, wider than the {} m roadway (bridge.roadway_width_m): it cannot cross under condition \"{name}\"",
                    v.name,
                    fmt_num(w),
                    fmt_num(r)
                ),
            );
        }
    }
    let mut vehicle_width_m = None;
    let mut eccentricity_limit_m = None;
    let eccentricities_m = if rules.centre_line {
        if let Some(e) = req.eccentricity_m
            && e != 0.0
        {
            c.fail(
                "eccentricity_m",
                format!(
                    "condition \"{name}\" keeps vehicles on the centre line: eccentricity_m must be 0 or omitted, got {} m",
                    fmt_num(e)
                ),
            );
        }
        vec![0.0]
    } else {
        let widths: Vec<Option<f64>> = base.iter().map(|v| v.width_m).collect();
        let w = if widths.iter().all(Option::is_some) {
            widths.iter().flatten().copied().reduce(f64::min)
        } else {
            None
        };
        if let Some(i) = widths.iter().position(Option::is_none) {
            warnings.push(format!(
                "vehicles[{i}] has no known width (give width_m): a normal crossing places it with its centre line on the roadway edge"
            ));
        }
        if let (Some(wmin), Some(wmax)) = (w, widths.iter().flatten().copied().reduce(f64::max))
            && wmax - wmin > 1e-9
        {
            warnings.push(format!(
                "the column's vehicles are {}–{} m wide; all are placed at the narrowest one's extreme position (the solver uses one eccentricity per crossing)",
                fmt_num(wmin),
                fmt_num(wmax)
            ));
        }
        vehicle_width_m = w;
        if let Some(e) = req.eccentricity_m {
            c.fail(
                "eccentricity_m",
                format!(
                    "condition \"{name}\" lets vehicles use the whole roadway and is assessed at both extreme eccentricities; omit eccentricity_m (got {} m), or omit condition to assess one lateral position",
                    fmt_num(e)
                ),
            );
        }
        match roadway {
            Some(r) => {
                let e = ((r - w.unwrap_or(0.0)) / 2.0).max(0.0);
                eccentricity_limit_m = Some(e);
                filled.push(format!(
                    "eccentricity_m = ±{} (condition \"{name}\": (roadway {} m − vehicle width {} m)/2)",
                    fmt_num(e),
                    fmt_num(r),
                    w.map_or("unknown, taken as 0".to_string(), fmt_num)
                ));
                if e > 0.0 { vec![e, -e] } else { vec![0.0] }
            }
            None => vec![0.0],
        }
    };

    Applied {
        rules,
        speed_kmh,
        spacing_m,
        eccentricities_m,
        roadway_width_m: roadway,
        vehicle_width_m,
        eccentricity_limit_m,
        filled,
        warnings,
    }
}

/// Resolve a request vehicle that names a `vehicle_class` .
/// Only `name`, `mass_t` (scales the class), `body_frequency_hz`, `suspension_damping_ratio`
/// and `width_m` may accompany it.
fn resolve_class(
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::request::request_from_value;
    use serde_json::json;

    fn errors(v: serde_json::Value) -> Vec<FieldError> {
        match request_from_value(v) {
            Err(e) => e.errors,
            Ok(r) => r.validate().err().map(|e| e.errors).unwrap_or_default(),
        }
    }

    fn has(errs: &[FieldError], field: &str, needle: &str) -> bool {
        errs.iter()
            .any(|e| e.field == field && e.message.contains(needle))
    }

    /// Static mode does not use `speed_kmh`, but a value outside the published range (the one
    /// schema of openapi.yaml, 1–120 km/h) is refused there too: the fuzzer's case, speed 0
    /// with `"mode": "static"`, was stored and echoed against the schema.
    #[test]
    fn a_static_request_holds_a_given_speed_to_its_range() {
        let base = json!({
            "bridge": "ribbon-84-rigid-steel", "mode": "static",
            "vehicle_positions_m": [0.0], "vehicles": [{"model": "force", "mass_t": 40}]
        });
        assert!(errors(base.clone()).is_empty());
        for bad in [0.0, 0.5, 121.0] {
            let mut r = base.clone();
            r["speed_kmh"] = json!(bad);
            assert!(has(&errors(r), "speed_kmh", ">= 1 and <= 120"), "{bad}");
        }
        let mut r = base;
        r["speed_kmh"] = json!(10);
        assert!(
            errors(r).is_empty(),
            "a speed in range is allowed and unused"
        );
    }

    #[test]
    fn every_bad_field_is_named_with_its_range() {
        let errs = errors(json!({
            "bridge": "ribbon-84-rigid-steel",
            "vehicles": [{"model": "sprung", "sprung_mass_t": 0, "unsprung_mass_t": -1, "stiffness_kn_m": 100}],
            "speed_kmh": 130, "eccentricity_m": 5.0,
            "analysis": {"tail_s": -1, "element_length_m": 0.3}
        }));
        assert!(has(&errs, "speed_kmh", ">= 1 and <= 120"), "{errs:?}");
        assert!(has(&errs, "vehicles[0].sprung_mass_t", "> 0"), "{errs:?}");
        assert!(
            has(&errs, "vehicles[0].unsprung_mass_t", ">= 0"),
            "{errs:?}"
        );
        assert!(has(&errs, "analysis.tail_s", ">= 0"), "{errs:?}");
        // Half-width of the 8.13 m deck.
        assert!(has(&errs, "eccentricity_m", "<= 4.065"), "{errs:?}");
        assert!(
            has(
                &errs,
                "analysis.element_length_m",
                "divide the pontoon length 7"
            ),
            "{errs:?}"
        );
    }

    #[test]
    fn unknown_fields_and_wrong_types_name_their_path() {
        let errs = errors(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"model": "force", "mass_t": "heavy"}], "speed_kmh": 10}),
        );
        assert_eq!(errs[0].field, "vehicles[0].mass_t");
        let errs =
            errors(json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [], "sped_kmh": 10}));
        assert!(errs[0].message.contains("sped_kmh"), "{errs:?}");
        let errs = errors(
            json!({"bridge": "no-such", "vehicles": [{"model": "force", "mass_t": 1}], "speed_kmh": 10}),
        );
        assert!(has(&errs, "bridge", "ribbon-84-rigid-steel"), "{errs:?}");
        let errs = errors(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"model": "force", "mass_t": 1, "stiffness_kn_m": 5}], "speed_kmh": 10}),
        );
        assert!(
            has(&errs, "vehicles[0].stiffness_kn_m", "not used"),
            "{errs:?}"
        );
    }

    /// Lever rule: a 40 t body with axles 1 m ahead of and 3 m behind its centre of mass puts
    /// 3/4 of its weight on the front axle; each axle adds its own unsprung weight.
    #[test]
    fn two_axle_static_loads_follow_the_lever_rule() {
        let mut axles = vec![
            Axle {
                offset_m: 1.0,
                unsprung_mass_kg: 1000.0,
                stiffness_n_m: 1e6,
                damping_ns_m: 0.0,
                static_load_n: 0.0,
            },
            Axle {
                offset_m: -3.0,
                unsprung_mass_kg: 2000.0,
                stiffness_n_m: 3e6,
                damping_ns_m: 0.0,
                static_load_n: 0.0,
            },
        ];
        distribute_static_loads(40_000.0, &mut axles);
        let w = 40_000.0 * G;
        assert!((axles[0].static_load_n - (0.75 * w + 1000.0 * G)).abs() < 1e-6 * w);
        assert!((axles[1].static_load_n - (0.25 * w + 2000.0 * G)).abs() < 1e-6 * w);
    }

    #[test]
    fn generic_vehicle_defaults_are_documented_values() {
        let v = generic_vehicle(
            "g".into(),
            50_000.0,
            2,
            6.0,
            DEFAULT_BODY_FREQUENCY_HZ,
            DEFAULT_SUSPENSION_DAMPING_RATIO,
        );
        assert!((v.total_mass_kg() - 50_000.0).abs() < 1e-9);
        let Body::Rigid { mass_kg, .. } = v.body else {
            panic!("two axles give a rigid body")
        };
        assert!((mass_kg - 45_000.0).abs() < 1e-9, "90 % sprung");
        // Bounce frequency sqrt(Σk / M) = 2 Hz.
        let k: f64 = v.axles.iter().map(|a| a.stiffness_n_m).sum();
        assert!(((k / mass_kg).sqrt() / (2.0 * std::f64::consts::PI) - 2.0).abs() < 1e-9);
        let total: f64 = v.axles.iter().map(|a| a.static_load_n).sum();
        assert!((total - 50_000.0 * G).abs() < 1e-6);
    }
}
