//! Permit conditions: what a GO assessment's permit covers, and whether a permit covers a
//! crossing someone asks about.
//!
//! A permit may answer "covered" only for conditions that were shown safe: the planner
//! (`crate::plan`) decides which cases a verdict solves (the bounding cases, then refinement
//! between grid speeds); a permit's ranges ([`Coverage`]) are the box the bounding cases span,
//! and [`Coverage::check`] answers whether a queried crossing lies inside it.
//! `"verify_envelope": false` opts out: one case, and a permit covering exactly what was solved.
//!
//! Pure: no I/O, no clock, no database, so capacity-study sweeps can reuse it.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::fem::model::{Bridge, Mode, Profile, Vehicle};
use crate::input::request::{BridgeRef, ScenarioRequest};
use crate::plan::cases::{Case, SPEED_GRID_KMH, TOLERANCE, bounding_cases, spacing_m};

pub use crate::plan::cases::{current_ms, verifies_envelope};

/// The conditions a permit covers: a box spanned by the solved cases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    pub min_speed_kmh: f64,
    pub max_speed_kmh: f64,
    /// Whether speeds between min and max were verified on the grid (false: exactly one speed).
    pub speed_grid_kmh: Option<f64>,
    pub min_eccentricity_m: f64,
    pub max_eccentricity_m: f64,
    pub min_current_ms: f64,
    pub max_current_ms: f64,
    /// Convoy counts (repetitions of the vehicle list) that were solved.
    pub vehicle_counts: Vec<usize>,
    /// Clear gap between vehicles; binding whenever the column has more than one vehicle.
    pub spacing_m: f64,
    /// Vehicles in one repetition of the vehicle list.
    pub vehicles_per_unit: usize,
    /// The crossing condition the assessment was made under (normal, caution, risk).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
    /// [`bridge_hash`] of the bridge as assessed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bridge_hash: Option<String>,
    /// The robust verdict the permit rests on: the box of uncertain inputs it was verified
    /// over and the robust utilisation. A permit without it was issued on the nominal inputs
    /// alone, before robust verdicts, and [`Coverage::check`] refuses it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustCoverage>,
}

/// What a permit records of the robust verdict it rests on (signed with the coverage).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustCoverage {
    /// The worst point's utilisation, or the screen's bound (`screened`).
    pub freeboard_utilisation: f64,
    pub nominal_utilisation: f64,
    pub screened: bool,
    /// Every uncertain input's range as verified.
    #[serde(rename = "box")]
    pub uncertainty: Vec<crate::input::uncertainty::InputRange>,
}

impl RobustCoverage {
    /// The robust part of a permit for `summary`: `None` unless its robust verdict is GO.
    pub fn of(summary: &crate::plan::Summary) -> Option<Self> {
        let r = summary.robust.as_ref()?;
        (r.verdict == crate::plan::robust::RobustVerdict::Go).then(|| RobustCoverage {
            freeboard_utilisation: r.freeboard_utilisation,
            nominal_utilisation: r.nominal_utilisation,
            screened: r.screened,
            uncertainty: r.uncertainty.clone(),
        })
    }
}

/// Why an assessment cannot issue a permit even when every case is GO.
pub fn permit_obstacle(req: &ScenarioRequest) -> Option<String> {
    if req.mode == Mode::Static {
        return Some("static analyses place the vehicles at fixed positions and do not cover a moving crossing".into());
    }
    if req.boats.as_ref().is_some_and(|b| !b.is_empty()) {
        return Some(
            "permits cannot describe supporting boats yet, so a crossing that relies on them gets no permit".into(),
        );
    }
    if req
        .current
        .is_some_and(|c| c.drag_coefficient.is_some() || c.friction_coefficient.is_some())
    {
        return Some(
            "the request overrode the current's drag or friction coefficient; permits use the defaults only".into(),
        );
    }
    if let Some(c) = req.current
        && (c.channel_width_m.is_some() || c.profile != Profile::Turbulent)
    {
        return Some(
            "the request narrowed the channel or changed the velocity profile; permits describe a current by its velocity alone, so they use the default full-width turbulent profile only".into(),
        );
    }
    let a = &req.analysis;
    if a.time_step_s.is_some_and(|h| h > 0.01)
        || a.element_length_m.is_some_and(|l| l > 0.5)
        || a.tail_s.is_some_and(|t| t < 2.0)
        || a.added_mass_coefficient.is_some()
        || a.added_inertia_coefficient.is_some()
    {
        return Some(
            "the request overrode the analysis with a coarser time step (> 0.01 s), longer elements (> 0.5 m), a shorter tail (< 2 s) or its own added-mass coefficients; permits come only from solves at least as fine as the defaults".into(),
        );
    }
    if a.buoyancy == Some(crate::fem::model::BuoyancyModel::Linear) {
        return Some(
            "the request chose the thesis' linear water (analysis.buoyancy \"linear\"), which holds a risen hull down; permits come only from the lift-off water".into(),
        );
    }
    if a.wheel_contact == Some(crate::fem::model::WheelContact::Bilateral) {
        return Some(
            "the request chose the two-sided tyre (analysis.wheel_contact \"bilateral\"), which holds an axle on the deck; permits come only from the one-sided contact".into(),
        );
    }
    if a.tyre == Some(crate::fem::model::Tyre::Rigid) {
        return Some(
            "the request chose the thesis' rigid tyre (analysis.tyre \"rigid\"), whose landing force does not converge; permits come only from the compliant tyre".into(),
        );
    }
    if a.added_mass_when_dry == Some(crate::fem::model::DryAddedMass::Kept) {
        return Some(
            "the request kept the added mass on hull out of the water (analysis.added_mass_when_dry \"kept\"), which the evidence excludes (docs/scenario.md, Water contact); permits come only from the added mass leaving with the water".into(),
        );
    }
    if req.analysis.damping_ratio.is_some_and(|z| z > 0.05) {
        return Some(
            "the request raised the damping ratio above the 5 % default, which lowers the response"
                .into(),
        );
    }
    if req.limits.freeboard_fraction.is_some_and(|f| f > 0.8) {
        return Some("the request relaxed the freeboard limit above the 80 % permit limit".into());
    }
    if req.uncertainty.and_then(|u| u.nominal_only) == Some(true) {
        return Some(
            "the request asked for the nominal inputs only (uncertainty.nominal_only); a permit needs the robust verdict over the uncertain inputs".into(),
        );
    }
    None
}

/// The coverage of a permit issued for `req` after its [`cases`] were all solved GO.
/// `None` when [`permit_obstacle`] forbids a permit.
pub fn coverage(req: &ScenarioRequest) -> Option<Coverage> {
    if permit_obstacle(req).is_some() {
        return None;
    }
    let v = req.speed_kmh?;
    let cs = bounding_cases(req);
    let fold = |f: fn(&Case) -> f64, init: f64, pick: fn(f64, f64) -> f64| {
        cs.iter().map(f).fold(init, pick)
    };
    let speed = |c: &Case| c.speed_kmh.unwrap_or(0.0);
    let ecc = |c: &Case| c.eccentricity_m;
    let mut counts: Vec<usize> = cs.iter().map(|c| c.convoy_count).collect();
    counts.sort_unstable();
    counts.dedup();
    let min_speed = fold(speed, f64::INFINITY, f64::min);
    Some(Coverage {
        min_speed_kmh: min_speed,
        max_speed_kmh: fold(speed, f64::NEG_INFINITY, f64::max),
        speed_grid_kmh: (min_speed < v - TOLERANCE).then_some(SPEED_GRID_KMH),
        min_eccentricity_m: fold(ecc, f64::INFINITY, f64::min),
        max_eccentricity_m: fold(ecc, f64::NEG_INFINITY, f64::max),
        min_current_ms: cs
            .iter()
            .map(|c| c.current_ms)
            .fold(f64::INFINITY, f64::min),
        max_current_ms: cs
            .iter()
            .map(|c| c.current_ms)
            .fold(f64::NEG_INFINITY, f64::max),
        vehicle_counts: counts,
        spacing_m: spacing_m(req),
        vehicles_per_unit: req.vehicles.len(),
        condition: None,
        bridge_hash: None,
        robust: None,
    })
}

/// Issued, not expired and not revoked at `now` (timestamps in the store's one RFC 3339 form,
/// which order as strings). The store's queries for valid permits apply the same window in
/// SQL, so that an index picks the candidates; this is the rule they state.
pub fn valid_at(issued_at: &str, valid_until: &str, revoked: bool, now: &str) -> bool {
    issued_at <= now && now < valid_until && !revoked
}

/// A stored permit as the honour rule reads it.
pub struct Held<'a> {
    /// The signature's verdict on the stored row: `Err(why)` when this service's keys did not
    /// sign it as it now reads (the signing module decides it; that module imports this one, so
    /// the verdict comes in as a value).
    pub signature: Result<(), &'a str>,
    /// The permit's [`Coverage`] as stored (JSON).
    pub coverage_json: &'a str,
    /// The bridge it names: a preset's current data must still hash to what was assessed.
    pub bridge: &'a str,
}

/// Why the coverage stored with a permit could not be read.
#[derive(Debug, thiserror::Error)]
#[error("coverage unreadable: {0}")]
pub struct Unreadable(#[from] serde_json::Error);

/// The honour rule: why a held permit does not cover `crossing` (empty: it covers it). A
/// permit whose signature does not hold is refused outright, with that reason alone; then its
/// coverage decides ([`Coverage::check`]), and a preset bridge whose data changed since the
/// permit was issued refuses it too. (Which permits are held at all, the validity window, is
/// [`valid_at`].)
pub fn refusal(held: &Held, crossing: &Crossing) -> Result<Vec<String>, Unreadable> {
    if let Err(why) = held.signature {
        return Ok(vec![format!("refused, {why}")]);
    }
    let cov: Coverage = serde_json::from_str(held.coverage_json)?;
    let mut why = cov.check(crossing);
    let bridge = held.bridge;
    // A preset's data may have changed since the permit was issued.
    if let (Some(h), Some(spec)) = (&cov.bridge_hash, crate::input::presets::bridge(bridge))
        && crate::input::resolve::validate_bridge(&spec, "bridge")
            .map(|b| bridge_hash(&b))
            .ok()
            .as_ref()
            != Some(h)
    {
        why.push(format!(
            "preset {bridge:?} has changed since this permit was issued"
        ));
    }
    Ok(why)
}

/// A crossing a planning tool asks about.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Crossing {
    pub speed_kmh: f64,
    pub eccentricity_m: f64,
    pub current_ms: f64,
    /// Repetitions of the vehicle list (1 = the vehicle alone).
    pub vehicle_count: usize,
    /// Clear gap between vehicles; needed when the column has more than one vehicle.
    pub spacing_m: Option<f64>,
    /// The crossing condition it will be made under; when given, only a permit issued for
    /// that condition covers it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub condition: Option<String>,
}

impl Coverage {
    /// Reasons the crossing is not covered; empty when it is.
    pub fn check(&self, c: &Crossing) -> Vec<String> {
        let t = TOLERANCE;
        let mut why = Vec::new();
        if self.robust.is_none() {
            why.push(
                "issued on the nominal inputs alone, before robust verdicts: its GO was never checked across the inputs nobody measures (damping, added mass, water density, bridge and vehicle mass); assess the crossing again".into(),
            );
        }
        if !(c.speed_kmh >= self.min_speed_kmh - t && c.speed_kmh <= self.max_speed_kmh + t) {
            why.push(if self.speed_grid_kmh.is_some() {
                format!(
                    "speed {} km/h is outside the verified {}–{} km/h",
                    c.speed_kmh, self.min_speed_kmh, self.max_speed_kmh
                )
            } else {
                format!(
                    "speed {} km/h: only {} km/h was assessed",
                    c.speed_kmh, self.max_speed_kmh
                )
            });
        }
        if !(c.eccentricity_m >= self.min_eccentricity_m - t
            && c.eccentricity_m <= self.max_eccentricity_m + t)
        {
            why.push(format!(
                "eccentricity {} m is outside the verified {} to {} m",
                c.eccentricity_m, self.min_eccentricity_m, self.max_eccentricity_m
            ));
        }
        if !(c.current_ms >= self.min_current_ms - t && c.current_ms <= self.max_current_ms + t) {
            why.push(format!(
                "current {} m/s is outside the verified {}–{} m/s",
                c.current_ms, self.min_current_ms, self.max_current_ms
            ));
        }
        if !self.vehicle_counts.contains(&c.vehicle_count) {
            why.push(format!(
                "{} vehicle(s) in column: verified counts are {:?}",
                c.vehicle_count, self.vehicle_counts
            ));
        }
        if let Some(want) = &c.condition
            && self.condition.as_ref() != Some(want)
        {
            why.push(match &self.condition {
                Some(had) => format!("issued for the {had} condition, not {want}"),
                None => format!("issued without a crossing condition, not for {want}"),
            });
        }
        if c.vehicle_count * self.vehicles_per_unit > 1 {
            match c.spacing_m {
                Some(s) if (s - self.spacing_m).abs() <= t => {}
                Some(s) => why.push(format!(
                    "spacing {s} m: only the assessed spacing {} m is covered",
                    self.spacing_m
                )),
                None => why.push(format!(
                    "a column of several vehicles needs spacing_m (covered: {} m)",
                    self.spacing_m
                )),
            }
        }
        why
    }
}

/// A vehicle as permits name it: a stable id and a label for people.
///
/// The id is a hash of the resolved vehicles' physics (masses, axles, springs, dampers; not
/// their names), so the same vehicle described two ways gets one id. Vehicle classes
/// (`"vehicle_class": "MLC70T"`) will set `class` and use the class name as the label.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct VehicleIdentity {
    pub id: String,
    pub label: String,
    #[serde(default)]
    pub class: Option<String>,
}

/// Lower-case hex of the first `n` bytes of SHA-256.
pub fn short_hash(bytes: &[u8], n: usize) -> String {
    Sha256::digest(bytes)
        .iter()
        .take(n)
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Identity of one repetition of the resolved vehicle list (the convoy unit).
pub fn vehicle_identity(unit: &[Vehicle]) -> VehicleIdentity {
    let physics: Vec<Vehicle> = unit
        .iter()
        .map(|v| Vehicle {
            name: String::new(),
            ..v.clone()
        })
        .collect();
    let json = serde_json::to_vec(&physics).expect("vehicles serialise");
    let label = unit
        .iter()
        .map(|v| format!("{} {:.1} t", v.name, v.total_mass_kg() / 1000.0))
        .collect::<Vec<_>>()
        .join(" + ");
    // A column of catalogue classes is named by them (e.g. "MLC70T" or "MLC70T+MLC40W").
    let class = unit
        .iter()
        .map(|v| v.class_id.clone())
        .collect::<Option<Vec<_>>>()
        .filter(|c| !c.is_empty())
        .map(|c| c.join("+"));
    VehicleIdentity {
        id: format!("veh-{}", short_hash(&json, 8)),
        label,
        class,
    }
}

/// How permits name a bridge: the preset name or registered id, or `inline-<hash>` for an
/// inline bridge (a hash of its resolved properties).
pub fn bridge_key(req: &ScenarioRequest, resolved: &Bridge) -> String {
    match &req.bridge {
        BridgeRef::Named(n) => n.clone(),
        BridgeRef::Inline(_) => format!("inline-{}", bridge_hash(resolved)),
    }
}

/// A hash of a resolved bridge's properties (not its name). Permits record it, so that a
/// preset whose data changed since cannot keep answering `check` with an old promise.
pub fn bridge_hash(resolved: &Bridge) -> String {
    let mut b = resolved.clone();
    b.name = String::new();
    let json = serde_json::to_vec(&b).expect("bridge serialises");
    short_hash(&json, 8)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::Verdict;
    use crate::input::request::parse_request;
    use crate::plan::cases::{bounding_cases as cases, speed_grid_kmh};
    use crate::plan::governing;

    /// A coverage as a robust GO leaves it (the box is what `check` reads only for presence).
    fn robust(c: Option<Coverage>) -> Coverage {
        Coverage {
            robust: Some(RobustCoverage {
                freeboard_utilisation: 0.5,
                nominal_utilisation: 0.45,
                screened: true,
                uncertainty: Vec::new(),
            }),
            ..c.unwrap()
        }
    }

    /// A permit issued before robust verdicts (its coverage has no robust part) is refused,
    /// saying why, whatever the crossing.
    #[test]
    fn a_nominal_only_permit_is_refused() {
        let r = req(r#", "speed_kmh": 10"#);
        let q = Crossing {
            speed_kmh: 10.0,
            eccentricity_m: 0.0,
            current_ms: 0.0,
            vehicle_count: 1,
            spacing_m: None,
            condition: None,
        };
        assert!(robust(coverage(&r)).check(&q).is_empty());
        let why = coverage(&r).unwrap().check(&q);
        assert_eq!(why.len(), 1);
        assert!(
            why[0].starts_with("issued on the nominal inputs alone"),
            "{why:?}"
        );
        let nominal = req(r#", "speed_kmh": 10, "uncertainty": {"nominal_only": true}"#);
        assert!(permit_obstacle(&nominal).unwrap().contains("nominal_only"));
    }

    fn req(extra: &str) -> ScenarioRequest {
        let body = format!(
            r#"{{"bridge": "ribbon-84-hinged-steel", "vehicles": [{{"mass_t": 40}}] {extra}}}"#
        );
        parse_request(&body).unwrap()
    }

    /// Anything that makes the solve coarser or the current narrower than what a permit states
    /// bars the permit; the defaults and finer settings do not.
    #[test]
    fn coarse_or_unstated_conditions_bar_the_permit() {
        for extra in [
            r#", "speed_kmh": 8, "analysis": {"time_step_s": 0.05}"#,
            r#", "speed_kmh": 8, "analysis": {"element_length_m": 7}"#,
            r#", "speed_kmh": 8, "analysis": {"buoyancy": "linear"}"#,
            r#", "speed_kmh": 8, "analysis": {"wheel_contact": "bilateral"}"#,
            r#", "speed_kmh": 8, "analysis": {"added_mass_when_dry": "kept"}"#,
            r#", "speed_kmh": 8, "analysis": {"tail_s": 0}"#,
            r#", "speed_kmh": 8, "analysis": {"added_mass_coefficient": 0.5}"#,
            r#", "speed_kmh": 8, "current": {"velocity_ms": 2, "channel_width_m": 1}"#,
            r#", "speed_kmh": 8, "current": {"velocity_ms": 2, "profile": "laminar"}"#,
        ] {
            assert!(permit_obstacle(&req(extra)).is_some(), "{extra}");
        }
        for extra in [
            r#", "speed_kmh": 8"#,
            r#", "speed_kmh": 8, "analysis": {"time_step_s": 0.002, "element_length_m": 0.25, "tail_s": 5}"#,
            r#", "speed_kmh": 8, "current": {"velocity_ms": 2}"#,
            r#", "speed_kmh": 8, "analysis": {"buoyancy": "lift-off"}"#,
            r#", "speed_kmh": 8, "analysis": {"wheel_contact": "unilateral"}"#,
            r#", "speed_kmh": 8, "analysis": {"added_mass_when_dry": "removed"}"#,
        ] {
            assert!(permit_obstacle(&req(extra)).is_none(), "{extra}");
        }
    }

    /// The hash names the bridge's physics: a preset whose data changed no longer matches the
    /// permits issued for it, while its name does not enter.
    #[test]
    fn bridge_hash_follows_the_properties_not_the_name() {
        let spec = crate::input::presets::bridge("ribbon-84-rigid-steel").unwrap();
        let b = crate::input::resolve::validate_bridge(&spec, "bridge").unwrap();
        let renamed = crate::fem::model::Bridge {
            name: "other".into(),
            ..b.clone()
        };
        let heavier = crate::fem::model::Bridge {
            mass_per_length_kg_m: 900.0,
            ..b.clone()
        };
        assert_eq!(bridge_hash(&b), bridge_hash(&renamed));
        assert_ne!(bridge_hash(&b), bridge_hash(&heavier));
    }

    #[test]
    fn grid_is_strictly_below_then_the_requested_speed() {
        assert_eq!(speed_grid_kmh(10.0), vec![2.5, 5.0, 7.5, 10.0]);
        assert_eq!(speed_grid_kmh(11.0), vec![2.5, 5.0, 7.5, 10.0, 11.0]);
        assert_eq!(speed_grid_kmh(2.0), vec![2.0]);
        assert_eq!(speed_grid_kmh(2.5), vec![2.5]);
    }

    #[test]
    fn single_vehicle_without_eccentricity_solves_the_speed_grid() {
        let cs = cases(&req(r#", "speed_kmh": 8"#));
        let speeds: Vec<f64> = cs.iter().map(|c| c.speed_kmh.unwrap()).collect();
        assert_eq!(speeds, vec![8.0, 2.5, 5.0, 7.5]);
        assert!(cs[0].requested && cs[0].label == "requested");
        assert!(cs.iter().all(|c| c.request.verify_envelope == Some(false)));
        assert!(cs.iter().enumerate().all(|(i, c)| c.index == i));
    }

    #[test]
    fn opting_out_solves_the_requested_case_only() {
        let cs = cases(&req(
            r#", "speed_kmh": 20, "eccentricity_m": 1, "verify_envelope": false"#,
        ));
        assert_eq!(cs.len(), 1);
        let cov = robust(coverage(&req(
            r#", "speed_kmh": 20, "eccentricity_m": 1, "verify_envelope": false"#,
        )));
        assert_eq!((cov.min_speed_kmh, cov.max_speed_kmh), (20.0, 20.0));
        assert_eq!(cov.speed_grid_kmh, None);
        assert_eq!((cov.min_eccentricity_m, cov.max_eccentricity_m), (1.0, 1.0));
        let mut q = Crossing {
            speed_kmh: 20.0,
            eccentricity_m: 1.0,
            current_ms: 0.0,
            vehicle_count: 1,
            spacing_m: None,
            condition: None,
        };
        assert!(cov.check(&q).is_empty());
        q.speed_kmh = 17.5;
        assert_eq!(cov.check(&q).len(), 1, "a slower speed was not assessed");
        q.speed_kmh = 20.0;
        q.eccentricity_m = 0.0;
        assert_eq!(
            cov.check(&q).len(),
            1,
            "a smaller eccentricity was not assessed"
        );
    }

    #[test]
    fn convoy_with_eccentricity_is_the_full_cross_product() {
        let r = req(
            r#", "speed_kmh": 5, "eccentricity_m": 0.8, "convoy": {"count": 3, "spacing_m": 40}"#,
        );
        let cs = cases(&r);
        // 2 speeds × 2 eccentricities × 2 counts.
        assert_eq!(cs.len(), 8);
        for s in [2.5, 5.0] {
            for e in [0.8, -0.8] {
                for n in [3, 1] {
                    let hit = cs
                        .iter()
                        .filter(|c| {
                            c.speed_kmh == Some(s) && c.eccentricity_m == e && c.convoy_count == n
                        })
                        .count();
                    assert_eq!(hit, 1, "case {s} km/h, {e} m, {n} vehicles");
                }
            }
        }
        let single = cs.iter().find(|c| c.convoy_count == 1).unwrap();
        assert_eq!(single.request.convoy.unwrap().count, 1);
        assert_eq!(single.request.convoy.unwrap().spacing_m, Some(40.0));
        assert!(single.label.contains("single vehicle"));
        let mirrored = cs.iter().find(|c| c.eccentricity_m < 0.0).unwrap();
        assert_eq!(mirrored.request.eccentricity_m, Some(-0.8));
    }

    #[test]
    fn every_corner_of_the_coverage_box_was_solved() {
        let r = req(
            r#", "speed_kmh": 12, "eccentricity_m": -0.5, "convoy": {"count": 2, "spacing_m": 30}"#,
        );
        let cs = cases(&r);
        let cov = robust(coverage(&r));
        for s in [cov.min_speed_kmh, cov.max_speed_kmh] {
            for e in [cov.min_eccentricity_m, cov.max_eccentricity_m] {
                for &n in &cov.vehicle_counts {
                    assert!(
                        cs.iter().any(|c| c.speed_kmh == Some(s)
                            && c.eccentricity_m == e
                            && c.convoy_count == n),
                        "corner {s} km/h {e} m {n} vehicles not solved"
                    );
                }
            }
        }
    }

    #[test]
    fn a_current_adds_still_water_cases_and_bounds_the_permit() {
        let r = req(r#", "speed_kmh": 5, "current": {"velocity_ms": 1.5}"#);
        let cs = cases(&r);
        assert_eq!(cs.len(), 4);
        let still: Vec<&Case> = cs.iter().filter(|c| !c.with_current).collect();
        assert_eq!(still.len(), 2);
        assert!(
            still
                .iter()
                .all(|c| c.request.current.is_none() && c.current_ms == 0.0)
        );
        let cov = robust(coverage(&r));
        assert_eq!((cov.min_current_ms, cov.max_current_ms), (0.0, 1.5));
        let q = |current_ms| Crossing {
            speed_kmh: 5.0,
            eccentricity_m: 0.0,
            current_ms,
            vehicle_count: 1,
            spacing_m: None,
            condition: None,
        };
        assert!(cov.check(&q(0.7)).is_empty());
        assert_eq!(cov.check(&q(1.6)).len(), 1);
        let exact =
            req(r#", "speed_kmh": 5, "current": {"velocity_ms": 1.5}, "verify_envelope": false"#);
        let cov = robust(coverage(&exact));
        assert_eq!((cov.min_current_ms, cov.max_current_ms), (1.5, 1.5));
        // Boats, tuned drag coefficients and extra damping make the result unpromisable.
        let boats = req(
            r#", "speed_kmh": 5, "current": {"velocity_ms": 1.5}, "boats": [{"position_m": 42, "force_kn": 10}]"#,
        );
        assert!(coverage(&boats).is_none());
        assert!(
            cases(&boats)
                .iter()
                .filter(|c| !c.with_current)
                .all(|c| c.request.boats.is_none())
        );
        let tuned =
            req(r#", "speed_kmh": 5, "current": {"velocity_ms": 1.5, "drag_coefficient": 0.1}"#);
        assert!(coverage(&tuned).is_none());
        let damped = req(r#", "speed_kmh": 5, "analysis": {"damping_ratio": 0.2}"#);
        assert!(coverage(&damped).is_none());
    }

    #[test]
    fn static_and_relaxed_limit_requests_issue_no_permit() {
        let s = req(r#", "mode": "static", "vehicle_positions_m": [10, 20]"#);
        assert_eq!(cases(&s).len(), 1);
        assert!(coverage(&s).is_none());
        let relaxed = req(r#", "speed_kmh": 5, "limits": {"freeboard_fraction": 0.9}"#);
        assert!(coverage(&relaxed).is_none());
        let stricter = req(r#", "speed_kmh": 5, "limits": {"freeboard_fraction": 0.7}"#);
        assert!(coverage(&stricter).is_some());
    }

    #[test]
    fn verified_coverage_checks_speed_counts_and_spacing() {
        let r = req(
            r#", "speed_kmh": 10, "eccentricity_m": 1, "convoy": {"count": 4, "spacing_m": 35}"#,
        );
        let cov = robust(coverage(&r));
        assert_eq!((cov.min_speed_kmh, cov.max_speed_kmh), (2.5, 10.0));
        assert_eq!(cov.vehicle_counts, vec![1, 4]);
        let q = |speed_kmh, eccentricity_m, vehicle_count, spacing_m| Crossing {
            speed_kmh,
            eccentricity_m,
            current_ms: 0.0,
            vehicle_count,
            spacing_m,
            condition: None,
        };
        assert!(cov.check(&q(7.5, -1.0, 4, Some(35.0))).is_empty());
        assert!(cov.check(&q(3.0, 0.3, 1, None)).is_empty());
        assert_eq!(cov.check(&q(10.5, 0.0, 1, None)).len(), 1);
        assert_eq!(cov.check(&q(2.0, 0.0, 1, None)).len(), 1, "below the grid");
        assert_eq!(cov.check(&q(5.0, 1.5, 1, None)).len(), 1);
        assert_eq!(
            cov.check(&q(5.0, 0.0, 2, Some(35.0))).len(),
            1,
            "2 of 4 not solved"
        );
        assert_eq!(
            cov.check(&q(5.0, 0.0, 4, Some(50.0))).len(),
            1,
            "other spacing"
        );
        assert_eq!(cov.check(&q(5.0, 0.0, 4, None)).len(), 1, "spacing missing");
        let mut wet = q(5.0, 0.0, 1, None);
        wet.current_ms = 0.5;
        assert_eq!(cov.check(&wet).len(), 1);
    }

    #[test]
    fn governing_case_prefers_no_go_then_utilisation() {
        let beam = parse_request(
            r#"{"bridge": {"length_m": 20, "width_m": 4, "depth_m": 1,
                "section": {"area_m2": 0.1, "iz_m4": 0.01, "iy_m4": 0.05, "j_m4": 0.02},
                "material": "steel"},
                "vehicles": [{"model": "force", "mass_t": 5}], "speed_kmh": 20,
                "analysis": {"element_length_m": 1.0, "time_step_s": 0.01}}"#,
        )
        .unwrap()
        .validate()
        .unwrap();
        let base = crate::fem::assess(&beam, &Default::default()).unwrap();
        let mut a = base.clone();
        a.freeboard_utilisation = 0.5;
        let mut b = base.clone();
        b.freeboard_utilisation = 0.7;
        let mut c = base.clone();
        c.freeboard_utilisation = 0.6;
        c.verdict = Verdict::NoGo;
        assert_eq!(governing(&[&a, &b]), Some(1));
        assert_eq!(governing(&[&a, &b, &c]), Some(2));
        let mut n = base.clone();
        n.freeboard_utilisation = f64::NAN;
        assert_eq!(governing(&[&a, &n, &b]), Some(1));
        assert_eq!(governing(&[]), None);
    }

    #[test]
    fn vehicle_identity_ignores_names_and_follows_physics() {
        let a = req(r#", "speed_kmh": 5"#).validate().unwrap();
        let named = parse_request(
            r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 40, "name": "truck"}], "speed_kmh": 5}"#,
        )
        .unwrap()
        .validate()
        .unwrap();
        let heavier = parse_request(
            r#"{"bridge": "ribbon-84-hinged-steel", "vehicles": [{"mass_t": 41}], "speed_kmh": 5}"#,
        )
        .unwrap()
        .validate()
        .unwrap();
        let ia = vehicle_identity(&a.vehicles);
        let ib = vehicle_identity(&named.vehicles);
        assert_eq!(ia.id, ib.id);
        assert_eq!(ib.label, "truck 40.0 t");
        assert_ne!(ia.id, vehicle_identity(&heavier.vehicles).id);
        assert!(ia.id.starts_with("veh-") && ia.id.len() == 20);
    }
}
