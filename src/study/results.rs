//! A study's results: each class's result from its lines, the card (the heaviest tracked and
//! wheeled class per condition and current), the whole `StudyResult` and its text table.

use serde::{Deserialize, Serialize};

use super::request::{Line, Study};
use super::rule::{self, Step};
use super::run::{LineResult, SpeedPoint};
use crate::input::catalogue::{self, Kind};
use crate::input::conditions::Condition;
use crate::plan::cases::TOLERANCE;

/// A column of one class at one grid spacing (the contract's `classes[].columns[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ColumnResult {
    /// Clear gap between the vehicles [m].
    pub spacing_m: f64,
    /// Vehicles in the column assessed (the bridge full of it).
    pub vehicles: usize,
    /// Highest grid speed such that it and every lower one are GO for the column (`null`: not
    /// permitted at the slowest).
    pub max_speed_kmh: Option<f64>,
    /// The column's governing (robust) utilisation at `max_speed_kmh`.
    pub utilisation: Option<f64>,
    /// Vehicles per hour past a point at `max_speed_kmh`.
    pub vehicles_per_hour: Option<f64>,
    /// The next grid speed, solved NO-GO (`null`: the vehicle alone's permitted speed reached).
    pub nogo_speed_kmh: Option<f64>,
    pub reason: String,
}

/// One class × condition × current of a finished study (the contract's `classes[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClassResult {
    pub vehicle_class: String,
    pub kind: Kind,
    pub mlc: u32,
    pub condition: Condition,
    pub current_ms: f64,
    /// `null`: not permitted (even the slowest speed fails; see `reason`).
    pub max_speed_kmh: Option<f64>,
    /// Governing utilisation at `max_speed_kmh` (not permitted: at the speed that failed;
    /// `null` when the class was refused before solving).
    pub utilisation: Option<f64>,
    pub daf_deflection: Option<f64>,
    pub governing_case: String,
    pub reason: String,
    /// The next grid speed above `max_speed_kmh`, solved NO-GO (`null`: the cap was reached).
    pub nogo_speed_kmh: Option<f64>,
    pub nogo_utilisation: Option<f64>,
    /// The column that moves the most vehicles per hour of those permitted (`null`: no
    /// convoy study, or no column permitted): its spacing, speed and throughput.
    #[serde(default)]
    pub column: Option<ColumnResult>,
    /// Every grid spacing's column (empty without a convoy study).
    #[serde(default)]
    pub columns: Vec<ColumnResult>,
    /// Assessments made on this line.
    pub assessments: usize,
    /// Utilisation and DAF against speed, from the line's last assessment of the vehicle
    /// alone ([`curve`]): every grid speed up to the highest assessed and the refined peaks.
    #[serde(default)]
    pub speeds: Vec<SpeedPoint>,
    /// The freeboard limit the utilisation is judged against (a fraction of the depth).
    #[serde(default)]
    pub freeboard_limit: Option<f64>,
    /// The line was cut by robustness: its first NO-GO speed is GO at the nominal inputs and
    /// NO-GO across the uncertain inputs' box; that robust verdict (worst point, tornado).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cut_by_robustness: Option<crate::plan::robust::Robust>,
}

/// The heaviest permitted class of one kind on the card.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CardClass {
    pub vehicle_class: String,
    pub mlc: u32,
    pub max_speed_kmh: f64,
}

/// One row of the card (the contract's `card[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CardEntry {
    pub condition: Condition,
    pub current_ms: f64,
    pub heaviest_tracked: Option<CardClass>,
    pub heaviest_wheeled: Option<CardClass>,
}

/// A finished study's `result`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyResult {
    pub classes: Vec<ClassResult>,
    pub card: Vec<CardEntry>,
    /// Crossings solved by this study.
    pub cases_solved: u64,
    /// Crossings whose outcome was reused (the outcome cache).
    pub cases_reused: u64,
    pub wall_s: f64,
}

/// The class result of a finished line.
pub fn class_result(study: &Study, line: &Line, r: &LineResult) -> ClassResult {
    let class = catalogue::get(&line.vehicle_class).expect("validated class");
    let speeds: Vec<&Step> = r.steps.iter().filter(|s| s.spacing_m.is_none()).collect();
    let permitted = rule::highest_permitted(&line.speeds_kmh, &r.steps);
    let nogo = speeds.iter().find(|s| !s.go).copied();
    let at: Option<&Step> = permitted
        .and_then(|k| {
            speeds
                .iter()
                .find(|s| (s.speed_kmh - line.speeds_kmh[k]).abs() <= TOLERANCE)
                .copied()
        })
        .or(nogo);
    let max_speed_kmh = permitted.map(|k| line.speeds_kmh[k]);
    let mut reason = match (max_speed_kmh, nogo) {
        (Some(v), Some(n)) => format!(
            "GO at every grid speed up to {v} km/h; NO-GO at {} km/h: {}",
            n.speed_kmh, n.reason
        ),
        (Some(v), None) => format!(
            "GO at every grid speed up to {v} km/h, the {} cap",
            if line.condition == Condition::Normal {
                "study's".to_string()
            } else {
                format!("{} condition's", line.condition.as_str())
            }
        ),
        (None, Some(n)) if n.utilisation.is_none() && n.governing_case.is_empty() => {
            format!("not permitted: {}", n.reason)
        }
        (None, Some(n)) => format!(
            "not permitted: NO-GO at the slowest grid speed {} km/h: {}",
            n.speed_kmh, n.reason
        ),
        (None, None) => "not permitted: no speed was solved".to_string(),
    };
    let span = class
        .axle_positions_behind_front_m()
        .last()
        .copied()
        .unwrap_or(0.0);
    let mut columns = Vec::new();
    if let (Some(k), false, Condition::Normal) =
        (permitted, study.spacings_m.is_empty(), line.condition)
    {
        let cap = &line.speeds_kmh[..=k];
        for &s in &study.spacings_m {
            let mine: Vec<&Step> = r
                .steps
                .iter()
                .filter(|x| x.spacing_m.is_some_and(|m| (m - s).abs() <= TOLERANCE))
                .collect();
            let kc = rule::highest_permitted_at(cap, Some(s), &r.steps);
            let v = kc.map(|i| cap[i]);
            let at_v = v.and_then(|v| {
                mine.iter()
                    .find(|x| (x.speed_kmh - v).abs() <= TOLERANCE)
                    .copied()
            });
            let fail = mine.iter().find(|x| !x.go).copied();
            let vehicles = mine.first().and_then(|x| x.vehicles).unwrap_or(0);
            columns.push(ColumnResult {
                spacing_m: s,
                vehicles,
                max_speed_kmh: v,
                utilisation: at_v.and_then(|x| x.utilisation),
                vehicles_per_hour: v.map(|v| rule::vehicles_per_hour(v, span, s)),
                nogo_speed_kmh: fail.map(|x| x.speed_kmh),
                reason: match (v, fail) {
                    (Some(v), Some(f)) => format!(
                        "GO at every grid speed up to {v} km/h; NO-GO at {} km/h: {}",
                        f.speed_kmh, f.reason
                    ),
                    (Some(v), None) => format!(
                        "GO at every grid speed up to {v} km/h, the vehicle alone's permitted speed"
                    ),
                    (None, Some(f)) => format!(
                        "not permitted: NO-GO at the slowest grid speed {} km/h: {}",
                        f.speed_kmh, f.reason
                    ),
                    (None, None) => "not permitted: no speed was solved".into(),
                },
            });
        }
        let pairs: Vec<(f64, Option<f64>)> = columns
            .iter()
            .map(|c| (c.spacing_m, c.max_speed_kmh))
            .collect();
        match rule::best_column(&pairs, span) {
            Some(i) => {
                let c = &columns[i];
                reason.push_str(&format!(
                    "; columns: {} m at {} km/h moves the most, {:.0} vehicles/h",
                    c.spacing_m,
                    c.max_speed_kmh.unwrap_or(0.0),
                    c.vehicles_per_hour.unwrap_or(0.0)
                ));
            }
            None => reason.push_str("; no column on the grid of spacings is GO at any speed"),
        }
    }
    let column = {
        let pairs: Vec<(f64, Option<f64>)> = columns
            .iter()
            .map(|c| (c.spacing_m, c.max_speed_kmh))
            .collect();
        rule::best_column(&pairs, span).map(|i| columns[i].clone())
    };
    ClassResult {
        vehicle_class: line.vehicle_class.clone(),
        kind: class.kind,
        mlc: class.mlc,
        condition: line.condition,
        current_ms: line.current_ms,
        max_speed_kmh,
        utilisation: at.and_then(|s| s.utilisation),
        daf_deflection: at.and_then(|s| s.daf_deflection),
        governing_case: at.map_or_else(String::new, |s| s.governing_case.clone()),
        reason,
        nogo_speed_kmh: nogo.map(|n| n.speed_kmh),
        nogo_utilisation: nogo.and_then(|n| n.utilisation),
        column,
        columns,
        assessments: r.steps.len(),
        speeds: r.curve.clone(),
        freeboard_limit: r.freeboard_limit,
        cut_by_robustness: nogo.and_then(|n| n.not_robust.as_deref().cloned()),
    }
}

/// The card: per condition and current (in the study's order), the heaviest tracked and
/// wheeled class with a permitted speed ([`rule::heaviest`]).
pub fn card(classes: &[ClassResult]) -> Vec<CardEntry> {
    let mut out: Vec<CardEntry> = Vec::new();
    for c in classes {
        if out
            .iter()
            .any(|e| e.condition == c.condition && e.current_ms == c.current_ms)
        {
            continue;
        }
        let pick = |kind: Kind| {
            rule::heaviest(
                classes
                    .iter()
                    .filter(|x| {
                        x.condition == c.condition && x.current_ms == c.current_ms && x.kind == kind
                    })
                    .map(|x| (x, x.mlc, x.max_speed_kmh)),
            )
            .map(|(x, v)| CardClass {
                vehicle_class: x.vehicle_class.clone(),
                mlc: x.mlc,
                max_speed_kmh: v,
            })
        };
        out.push(CardEntry {
            condition: c.condition,
            current_ms: c.current_ms,
            heaviest_tracked: pick(Kind::Tracked),
            heaviest_wheeled: pick(Kind::Wheeled),
        });
    }
    out
}

/// The finished study from every line's result (any order).
pub fn result(
    study: &Study,
    lines: &[LineResult],
    cases_solved: u64,
    cases_reused: u64,
    wall_s: f64,
) -> StudyResult {
    let classes: Vec<ClassResult> = study
        .lines
        .iter()
        .filter_map(|l| {
            lines
                .iter()
                .find(|r| r.line == l.index)
                .map(|r| class_result(study, l, r))
        })
        .collect();
    StudyResult {
        card: card(&classes),
        classes,
        cases_solved,
        cases_reused,
        wall_s,
    }
}

/// The card as a table for people (`pontoon card`).
pub fn table(r: &StudyResult) -> String {
    let mut out = String::new();
    let speed = |v: Option<f64>| v.map_or("not permitted".to_string(), |v| format!("{v} km/h"));
    for e in &r.card {
        let show = |c: &Option<CardClass>| {
            c.as_ref().map_or("none".to_string(), |c| {
                format!(
                    "{} (MLC {}) up to {} km/h",
                    c.vehicle_class, c.mlc, c.max_speed_kmh
                )
            })
        };
        out.push_str(&format!(
            "{:<8} current {} m/s: tracked {}; wheeled {}\n",
            e.condition.as_str(),
            e.current_ms,
            show(&e.heaviest_tracked),
            show(&e.heaviest_wheeled)
        ));
    }
    out.push_str(&format!(
        "\n{:<8} {:<8} {:>7} {:>14} {:>6} {:>9} {:>14} {:>8}\n",
        "class", "cond.", "I m/s", "max speed", "util.", "column", "at", "veh/h"
    ));
    for c in &r.classes {
        let col = c.column.as_ref();
        out.push_str(&format!(
            "{:<8} {:<8} {:>7} {:>14} {:>6} {:>9} {:>14} {:>8}\n",
            c.vehicle_class,
            c.condition.as_str(),
            c.current_ms,
            speed(c.max_speed_kmh),
            c.utilisation.map_or("-".to_string(), |u| format!("{u:.3}")),
            col.map_or("-".to_string(), |x| format!("{} m", x.spacing_m)),
            speed(col.and_then(|x| x.max_speed_kmh)),
            col.and_then(|x| x.vehicles_per_hour)
                .map_or("-".to_string(), |v| format!("{v:.0}"))
        ));
    }
    out.push_str(&format!(
        "\n{} crossings solved, {} reused, {:.1} s\n",
        r.cases_solved, r.cases_reused, r.wall_s
    ));
    out
}
