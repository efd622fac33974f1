//! A whole crossing request validated and resolved: its bridge, vehicles, speed, analysis,
//! current and boats, and its condition, into the solver's `Scenario`.

use super::Resolved;
use super::bridge::resolve_bridge;
use super::checker::{Checker, fmt_num};
use super::condition::apply_condition;
use super::vehicle::resolve_vehicle;
use crate::fem::model::element::added_mass_coefficient_for;
use crate::fem::model::{Analysis, Boat, Bridge, Current, Mode, Scenario, Vehicle};
use crate::fem::water::current::{
    DEFAULT_DRAG_COEFFICIENT, WATER_KINEMATIC_VISCOSITY_M2_S, ittc57_friction,
};
use crate::input::conditions::DEFAULT_SPACING_M;
use crate::input::request::{
    BridgeRef, BridgeSpec, MAX_SPEED_KMH, ScenarioRequest, ValidationErrors,
};
use crate::limits;

impl ScenarioRequest {
    /// Validate and resolve against the built-in presets only.
    pub fn validate(&self) -> Result<Scenario, ValidationErrors> {
        self.validate_with(&|name| crate::input::presets::bridge(name))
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
    /// crossing condition must be assessed at. The fields are checked in this order, each by
    /// its own function, so that the errors come out in the request's order.
    pub fn resolve_with(
        &self,
        lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
    ) -> Result<Resolved, ValidationErrors> {
        let mut c = Checker::default();
        let bridge = self.bridge_of(lookup, &mut c);
        let analysis = self.analysis_of(bridge.as_ref(), &mut c);
        let freeboard_fraction = self.limits.freeboard_fraction.unwrap_or(0.8);
        c.range(
            "limits.freeboard_fraction",
            freeboard_fraction,
            0.0,
            true,
            1.0,
        );

        let column = self.column_of(&mut c);
        let (base, count, mut spacing_m) = (&column.base, column.count, column.spacing_m);
        let mut eccentricity_m = self.eccentricity_of(bridge.as_ref(), &mut c);
        let (mut speed_ms, positions) = self.speed_and_positions(column.current_only, &mut c);
        let current = self.current_of(bridge.as_ref(), &mut c);
        let (optimise, boats) = self.boats_of(bridge.as_ref(), current.is_some(), &mut c);

        // Crossing condition: fills and checks speed, spacing and lateral placement.
        let mut eccentricities = vec![eccentricity_m];
        let mut placement = None;
        if let Some(cond) = self.condition
            && base.len() == self.vehicles.len()
        {
            let a = apply_condition(cond, self, bridge.as_ref(), base, count, &mut c);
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

        self.check_placement_on_bridge(bridge.as_ref(), &column.vehicles, spacing_m, &mut c);

        if !c.errors.is_empty() {
            return Err(ValidationErrors { errors: c.errors });
        }
        let scenario = Scenario {
            bridge: bridge.expect("bridge resolved when no errors"),
            vehicles: column.vehicles,
            spacing_m,
            speed_ms,
            eccentricity_m,
            mode: self.mode,
            vehicle_positions_m: positions,
            analysis,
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

    /// The bridge: a name looked up (preset or registered), or an inline one.
    fn bridge_of(
        &self,
        lookup: &dyn Fn(&str) -> Option<BridgeSpec>,
        c: &mut Checker,
    ) -> Option<Bridge> {
        match &self.bridge {
            BridgeRef::Named(name) => match lookup(name) {
                Some(spec) => resolve_bridge(&spec, "bridge", c),
                None => {
                    c.fail(
                    "bridge",
                    format!(
                        "unknown bridge {name:?}: use a preset ({}), a registered bridge id, or an inline bridge object",
                        crate::input::presets::names().join(", ")
                    ),
                );
                    None
                }
            },
            BridgeRef::Inline(spec) => resolve_bridge(spec, "bridge", c),
        }
    }

    /// The analysis options, with their defaults, and the element length against the bridge.
    fn analysis_of(&self, bridge: Option<&Bridge>, c: &mut Checker) -> Analysis {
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
        if let Some(b) = bridge {
            check_element_length(b, element_length_m, c);
        }

        Analysis {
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
        }
    }

    /// The vehicles and the convoy, expanded into the column once its size is known to be
    /// within the limits.
    fn column_of(&self, c: &mut Checker) -> ColumnOf {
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
            if let Some(v) = resolve_vehicle(v, &format!("vehicles[{i}]"), c) {
                base.push(v);
            }
        }
        let (count, spacing_m) = match self.convoy {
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

        ColumnOf {
            current_only,
            base,
            count,
            spacing_m,
            vehicles,
        }
    }

    /// The eccentricity, within the bridge's half-width.
    fn eccentricity_of(&self, bridge: Option<&Bridge>, c: &mut Checker) -> f64 {
        let eccentricity_m = self.eccentricity_m.unwrap_or(0.0);
        if let Some(b) = bridge {
            let half = b.width_m / 2.0;
            c.range("eccentricity_m", eccentricity_m, -half, false, half);
        } else if !eccentricity_m.is_finite() {
            c.fail("eccentricity_m", "must be a finite number");
        }

        eccentricity_m
    }

    /// The speed (dynamic mode) or the leading axle's positions (static mode).
    fn speed_and_positions(&self, current_only: bool, c: &mut Checker) -> (f64, Vec<f64>) {
        // Speed and positions by mode. A speed given is held to its published range in either
        // mode (openapi.yaml has one schema for both): static mode does not use it, but stores
        // and echoes it.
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
        (speed_ms, positions)
    }

    /// The current, its channel and its drag and friction coefficients.
    fn current_of(&self, bridge: Option<&Bridge>, c: &mut Checker) -> Option<Current> {
        self.current.as_ref().and_then(|cs| {
            let before = c.errors.len();
            c.range("current.velocity_ms", cs.velocity_ms, 0.0, true, 5.0);
            let span = bridge.map_or(1.0, |b| b.length_m);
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
            let b = bridge.map_or(1.0, |b| b.width_m);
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
        })
    }

    /// The boats holding the bridge against the current, and whether their forces are
    /// optimised.
    fn boats_of(
        &self,
        bridge: Option<&Bridge>,
        has_current: bool,
        c: &mut Checker,
    ) -> (bool, Vec<Boat>) {
        let optimise = self.optimise_boat_forces.unwrap_or(false);
        let mut boats = Vec::new();
        for (i, bs) in self.boats.iter().flatten().enumerate() {
            let span = bridge.map_or(f64::INFINITY, |b| b.length_m);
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
        if optimise && (boats.is_empty() || !has_current) {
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

        (optimise, boats)
    }

    /// A static placement must put an axle on the bridge: a column entirely off it loads
    /// nothing and would be GO at its self-weight draft.
    fn check_placement_on_bridge(
        &self,
        bridge: Option<&Bridge>,
        vehicles: &[Vehicle],
        spacing_m: f64,
        c: &mut Checker,
    ) {
        if let (Some(b), Mode::Static, Some(given)) = (bridge, self.mode, &self.vehicle_positions_m)
            && !vehicles.is_empty()
        {
            let column_m = crate::fem::model::vehicle::Column::new(vehicles, spacing_m).length_m;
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
    }
}

/// A request's column: its vehicles as given (`base`), the convoy's count and spacing, and
/// the expanded column (empty when over a limit).
struct ColumnOf {
    current_only: bool,
    base: Vec<Vehicle>,
    count: usize,
    spacing_m: f64,
    vehicles: Vec<Vehicle>,
}

pub(super) fn check_element_length(b: &Bridge, le: f64, c: &mut Checker) {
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
