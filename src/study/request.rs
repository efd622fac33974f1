//! The study request: its JSON form, validated into the `Study` (its lines of class ×
//! condition × current, the speed grid, the convoy requests of a line).

use serde::{Deserialize, Serialize};

use crate::input::catalogue;
use crate::input::conditions::Condition;
use crate::input::request::{
    AnalysisSpec, BridgeRef, ConvoySpec, FieldError, ScenarioRequest, ValidationErrors,
};
use crate::limits;
use crate::plan::cases::TOLERANCE;

/// Default grid step of a study [km/h] (the planner's own grid).
pub const DEFAULT_SPEED_STEP_KMH: f64 = 2.5;

/// Default top speed of a study [km/h].
pub const DEFAULT_MAX_SPEED_KMH: f64 = 45.0;

/// `POST /v1/capacity-studies` and `pontoon card`: what to study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyRequest {
    /// A preset name, a registered bridge id, or an inline bridge.
    pub bridge: BridgeRef,
    /// Catalogue class ids (default: the whole catalogue).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle_classes: Option<Vec<String>>,
    /// Default: normal, caution, risk.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub conditions: Option<Vec<Condition>>,
    /// Maximum current velocities [m/s] (default `[0]`: still water).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub currents_ms: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_step_kmh: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed_kmh: Option<f64>,
    /// Clear gaps for the convoy study [m] (normal condition only; none: no convoy study).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacings_m: Option<Vec<f64>>,
    /// Analysis settings of every assessment (as in an assessment request).
    #[serde(default, skip_serializing_if = "is_default")]
    pub analysis: AnalysisSpec,
    /// The uncertain inputs' ranges of every assessment (as in an assessment request).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<crate::input::request::UncertaintySpec>,
}

pub(super) fn is_default(a: &AnalysisSpec) -> bool {
    *a == AnalysisSpec::default()
}

/// Parse a study request with the JSON path of any error (`""`: the body itself).
pub fn parse_study(text: &str) -> Result<StudyRequest, ValidationErrors> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        ValidationErrors::single(
            if path == "." { String::new() } else { path },
            e.into_inner().to_string(),
        )
    })
}

/// One class × condition × current of a study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Line {
    pub index: usize,
    pub vehicle_class: String,
    pub condition: Condition,
    pub current_ms: f64,
    /// The study grid of this line, ascending, the condition's cap the last point.
    pub speeds_kmh: Vec<f64>,
}

/// A validated study: its lines and the spacing grid.
#[derive(Debug, Clone)]
pub struct Study {
    pub request: StudyRequest,
    pub lines: Vec<Line>,
    /// Ascending, without duplicates.
    pub spacings_m: Vec<f64>,
    /// The most assessments the study can make (every line's speeds, and its spacings).
    pub max_assessments: usize,
}

/// The study grid up to `cap`: `step`, 2·`step`, … strictly below `cap`, then `cap`.
pub fn speed_grid(step: f64, cap: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = 1u32;
    while f64::from(k) * step < cap - TOLERANCE {
        // Rounded to the planner's stored precision so 3 × 0.1 prints as 0.3.
        out.push(((f64::from(k) * step) * 1e6).round() / 1e6);
        k += 1;
    }
    out.push(cap);
    out
}

pub(super) fn range(errs: &mut Vec<FieldError>, field: String, x: f64, lo: f64, hi: f64) {
    if !(x.is_finite() && x >= lo && x <= hi) {
        errs.push(FieldError {
            field,
            message: format!("must be >= {lo} and <= {hi}, got {x}"),
        });
    }
}

impl Study {
    /// Validate the study's own fields and build its lines (the assessments themselves are
    /// planned, and priced, by [`admit`]).
    pub fn new(request: &StudyRequest) -> Result<Study, ValidationErrors> {
        let mut errs = Vec::new();
        let classes: Vec<String> = match &request.vehicle_classes {
            None => catalogue::all().iter().map(|c| c.id.clone()).collect(),
            Some(v) => {
                if v.is_empty() || v.len() > limits::MAX_STUDY_CLASSES {
                    errs.push(FieldError {
                        field: "vehicle_classes".into(),
                        message: format!(
                            "give 1 to {} catalogue class ids, or omit it for the whole catalogue",
                            limits::MAX_STUDY_CLASSES
                        ),
                    });
                }
                let mut out: Vec<String> = Vec::new();
                for (i, id) in v.iter().enumerate() {
                    match catalogue::get(id) {
                        Some(c) if !out.contains(&c.id) => out.push(c.id.clone()),
                        Some(_) => {}
                        None => errs.push(FieldError {
                            field: format!("vehicle_classes[{i}]"),
                            message: format!(
                                "unknown vehicle class {id:?}; one of {}",
                                catalogue::ids().join(", ")
                            ),
                        }),
                    }
                }
                out
            }
        };
        let mut conditions: Vec<Condition> = request
            .conditions
            .clone()
            .unwrap_or_else(|| vec![Condition::Normal, Condition::Caution, Condition::Risk]);
        conditions.dedup();
        if conditions.is_empty() {
            errs.push(FieldError {
                field: "conditions".into(),
                message: "give at least one of normal, caution, risk, or omit it for all three"
                    .into(),
            });
        }
        let currents = request.currents_ms.clone().unwrap_or_else(|| vec![0.0]);
        if currents.is_empty() || currents.len() > limits::MAX_STUDY_CURRENTS {
            errs.push(FieldError {
                field: "currents_ms".into(),
                message: format!(
                    "give 1 to {} current velocities, or omit it for still water",
                    limits::MAX_STUDY_CURRENTS
                ),
            });
        }
        for (i, &c) in currents.iter().enumerate() {
            range(
                &mut errs,
                format!("currents_ms[{i}]"),
                c,
                0.0,
                limits::MAX_STUDY_CURRENT_MS,
            );
        }
        let step = request.speed_step_kmh.unwrap_or(DEFAULT_SPEED_STEP_KMH);
        range(
            &mut errs,
            "speed_step_kmh".into(),
            step,
            limits::MIN_STUDY_SPEED_STEP_KMH,
            limits::MAX_STUDY_SPEED_STEP_KMH,
        );
        let top = request.max_speed_kmh.unwrap_or(DEFAULT_MAX_SPEED_KMH);
        range(
            &mut errs,
            "max_speed_kmh".into(),
            top,
            limits::MIN_SPEED_KMH.max(step.min(limits::MAX_STUDY_SPEED_STEP_KMH)),
            crate::input::request::MAX_SPEED_KMH,
        );
        let mut spacings = request.spacings_m.clone().unwrap_or_default();
        if spacings.len() > limits::MAX_STUDY_SPACINGS {
            errs.push(FieldError {
                field: "spacings_m".into(),
                message: format!("at most {} spacings", limits::MAX_STUDY_SPACINGS),
            });
        }
        for (i, &s) in spacings.iter().enumerate() {
            range(
                &mut errs,
                format!("spacings_m[{i}]"),
                s,
                limits::MIN_STUDY_SPACING_M,
                limits::MAX_STUDY_SPACING_M,
            );
        }
        if !spacings.is_empty() && !conditions.contains(&Condition::Normal) {
            errs.push(FieldError {
                field: "spacings_m".into(),
                message:
                    "the convoy study runs under the normal condition; add \"normal\" to conditions"
                        .into(),
            });
        }
        if !errs.is_empty() {
            return Err(ValidationErrors { errors: errs });
        }
        spacings.sort_by(f64::total_cmp);
        spacings.dedup_by(|a, b| (*a - *b).abs() <= TOLERANCE);

        let mut lines = Vec::new();
        let mut max_assessments = 0usize;
        for class in &classes {
            for &condition in &conditions {
                for &current_ms in &currents {
                    let cap = condition.rules().max_speed_kmh.map_or(top, |c| c.min(top));
                    let speeds_kmh = speed_grid(step, cap);
                    max_assessments += speeds_kmh.len();
                    if condition == Condition::Normal {
                        max_assessments += spacings.len();
                    }
                    lines.push(Line {
                        index: lines.len(),
                        vehicle_class: class.clone(),
                        condition,
                        current_ms,
                        speeds_kmh,
                    });
                }
            }
        }
        if lines.len() > limits::MAX_STUDY_LINES || max_assessments > limits::MAX_STUDY_ASSESSMENTS
        {
            return Err(ValidationErrors::single(
                "vehicle_classes",
                format!(
                    "the study has {} class × condition × current lines and up to {max_assessments} assessments; at most {} lines and {} assessments per study (limits `max_study_lines`, `max_study_assessments`): fewer classes, conditions, currents or spacings, or a coarser speed_step_kmh",
                    lines.len(),
                    limits::MAX_STUDY_LINES,
                    limits::MAX_STUDY_ASSESSMENTS
                ),
            ));
        }
        Ok(Study {
            request: request.clone(),
            lines,
            spacings_m: spacings,
            max_assessments,
        })
    }

    /// The assessment of `line` at `speed_kmh` (the vehicle alone), exactly as a client would
    /// submit it to `POST /v1/assessments`.
    pub fn request(&self, line: &Line, speed_kmh: f64) -> ScenarioRequest {
        let mut v = serde_json::json!({
            "bridge": self.request.bridge,
            "vehicles": [{"vehicle_class": line.vehicle_class}],
            "condition": line.condition,
            "speed_kmh": speed_kmh,
        });
        if line.current_ms > 0.0 {
            v["current"] = serde_json::json!({"velocity_ms": line.current_ms});
        }
        if !is_default(&self.request.analysis) {
            v["analysis"] = serde_json::to_value(self.request.analysis).expect("analysis");
        }
        if let Some(u) = &self.request.uncertainty {
            v["uncertainty"] = serde_json::to_value(u).expect("uncertainty");
        }
        serde_json::from_value(v).expect("a study's request is well-formed")
    }
}

/// A convoy of `explicit` (a planned request: condition made explicit) at clear gap `gap_m`:
/// enough vehicles that the bridge is full at once — ⌊L / (span + gap)⌋ + 2 — within the
/// column limit.
pub fn convoy_request(
    explicit: &ScenarioRequest,
    bridge_length_m: f64,
    gap_m: f64,
) -> ScenarioRequest {
    let span = class_span_m(explicit);
    let n = ((bridge_length_m / (span + gap_m)).floor() as usize + 2)
        .min(limits::MAX_COLUMN_VEHICLES / explicit.vehicles.len().max(1));
    ScenarioRequest {
        convoy: Some(ConvoySpec {
            count: n,
            spacing_m: Some(gap_m),
        }),
        ..explicit.clone()
    }
}

/// First to last axle of the request's (single) catalogue vehicle [m].
pub(super) fn class_span_m(req: &ScenarioRequest) -> f64 {
    req.vehicles
        .first()
        .and_then(|v| v.vehicle_class.as_ref())
        .and_then(|c| c.resolve())
        .map_or(0.0, |c| {
            c.axle_positions_behind_front_m()
                .last()
                .copied()
                .unwrap_or(0.0)
        })
}
