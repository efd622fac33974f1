//! Crossing conditions on floating bridges — `normal`, `caution`, `risk` — and the assessment
//! of a crossing under one.
//!
//! This module is the rules alone (pure data, importing nothing from the crate): validation
//! applies them to a request (`resolve`), and the planner (`plan`) turns the resolved
//! placement into the cases a verdict must solve.
//!
//! A condition is a set of traffic rules (Standard Ribbon Bridge manual TM 5-5420-209-12, §2-24,
//! via `../shared/reference/mlc-vehicles.md`):
//!
//! | condition | placement | speed | clear spacing |
//! |---|---|---|---|
//! | normal | anywhere on the roadway | any; default the thesis Table 1.1 essential speed | ≥ 30.5 m |
//! | caution | centre line | ≤ 12.9 km/h | ≥ 45.7 m |
//! | risk | centre line | ≤ 4.8 km/h | one vehicle on the bridge |
//!
//! A request naming a condition may omit `speed_kmh`, `convoy.spacing_m` and `eccentricity_m`;
//! the condition fills them (speed: the condition's maximum, or for `normal` 25 km/h up to
//! MLC 30 and 16 km/h above; spacing: the condition's minimum). Explicit values that break the
//! rules are field errors naming the field and the condition.
//!
//! "Anywhere on the roadway" is assessed at the two extreme lateral positions the roadway
//! allows, `±(roadway width − vehicle width)/2`, and the worse one is reported.
//! The solver places every vehicle of a column at one eccentricity, so a column of different
//! widths is placed at the narrowest vehicle's limit (wider vehicles are then modelled further
//! out than they can drive: the safe side). A vehicle of unknown width (not a catalogue class,
//! no `width_m`) is placed with its centre line on the roadway edge, again the safe side, with
//! a warning.

use serde::{Deserialize, Serialize};

/// Default clear gap between successive vehicles [m] (100 ft, the field convention).
pub const DEFAULT_SPACING_M: f64 = 30.5;
/// Clear spacing of a normal crossing [m] (100 ft; the classification tables assume it too).
pub const NORMAL_SPACING_M: f64 = DEFAULT_SPACING_M;
/// Clear spacing of a caution crossing, tail to head [m] (150 ft).
pub const CAUTION_SPACING_M: f64 = 45.7;
/// Highest speed of a caution crossing [km/h] (8 mph).
pub const CAUTION_MAX_SPEED_KMH: f64 = 12.9;
/// Highest speed of a risk crossing [km/h] (3 mph).
pub const RISK_MAX_SPEED_KMH: f64 = 4.8;
/// Roadway width of the Standard Ribbon Bridge [m] (the presets' roadway).
pub const SRB_ROADWAY_WIDTH_M: f64 = 4.09;

/// A crossing condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    Normal,
    Caution,
    Risk,
}

/// The traffic rules of a condition.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rules {
    /// `true`: on the centre line; `false`: anywhere on the roadway.
    pub centre_line: bool,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_kmh: Option<f64>,
    /// Least clear gap between successive vehicles [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_spacing_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_vehicles_on_bridge: Option<usize>,
}

impl Condition {
    pub fn as_str(self) -> &'static str {
        match self {
            Condition::Normal => "normal",
            Condition::Caution => "caution",
            Condition::Risk => "risk",
        }
    }

    pub fn rules(self) -> Rules {
        match self {
            Condition::Normal => Rules {
                centre_line: false,
                max_speed_kmh: None,
                min_spacing_m: Some(NORMAL_SPACING_M),
                max_vehicles_on_bridge: None,
            },
            Condition::Caution => Rules {
                centre_line: true,
                max_speed_kmh: Some(CAUTION_MAX_SPEED_KMH),
                min_spacing_m: Some(CAUTION_SPACING_M),
                max_vehicles_on_bridge: None,
            },
            Condition::Risk => Rules {
                centre_line: true,
                max_speed_kmh: Some(RISK_MAX_SPEED_KMH),
                min_spacing_m: None,
                max_vehicles_on_bridge: Some(1),
            },
        }
    }
}

/// What a condition set and why (echoed in the result).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Applied {
    pub rules: Rules,
    /// Speed used [km/h] (`None` in static mode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_kmh: Option<f64>,
    /// Clear spacing used [m].
    pub spacing_m: f64,
    /// The lateral positions assessed: `[+e, −e]` for normal, `[0]` otherwise.
    pub eccentricities_m: Vec<f64>,
    pub roadway_width_m: Option<f64>,
    /// The width the eccentricity limit was computed with (`None`: unknown, taken as 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_width_m: Option<f64>,
    /// `(roadway − vehicle width)/2` for normal crossings.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity_limit_m: Option<f64>,
    /// Values the condition filled in, in words.
    pub filled: Vec<String>,
    pub warnings: Vec<String>,
}
