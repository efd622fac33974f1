//! The crossing card of a capacity study as a page: per condition and current the heaviest
//! tracked and wheeled class permitted (the posted-sign convention), then every class's
//! permitted speed, governing utilisation, DAF and convoy spacing, and the permitted speed of
//! each class against its weight order as a plot.
//!
//! Read from the study result's JSON contract (issue 11: `classes[…]`, `card[…]`), with its
//! own types so the page does not depend on how the study is computed; fields the contract
//! leaves out read as absent.

use std::fmt::Write;

use serde::Deserialize;

use super::html::{esc, figure, num, page, table};
use super::plot::{Chart, Series, line_chart};

/// One class × condition × current of a study.
#[derive(Debug, Clone, Deserialize)]
pub struct ClassResult {
    pub vehicle_class: String,
    pub condition: String,
    #[serde(default)]
    pub current_ms: f64,
    /// `None`: not permitted at any speed.
    #[serde(default)]
    pub max_speed_kmh: Option<f64>,
    #[serde(default)]
    pub utilisation: Option<f64>,
    #[serde(default)]
    pub daf_deflection: Option<f64>,
    #[serde(default)]
    pub governing_case: Option<String>,
    #[serde(default)]
    pub reason: Option<String>,
    #[serde(default)]
    pub min_spacing_m: Option<f64>,
    #[serde(default)]
    pub vehicles_per_hour: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Heaviest {
    pub vehicle_class: String,
    #[serde(default)]
    pub max_speed_kmh: Option<f64>,
}

/// One line of the card.
#[derive(Debug, Clone, Deserialize)]
pub struct CardLine {
    pub condition: String,
    #[serde(default)]
    pub current_ms: f64,
    #[serde(default)]
    pub heaviest_tracked: Option<Heaviest>,
    #[serde(default)]
    pub heaviest_wheeled: Option<Heaviest>,
}

/// A finished study's `result`.
#[derive(Debug, Clone, Deserialize)]
pub struct StudyResult {
    #[serde(default)]
    pub classes: Vec<ClassResult>,
    #[serde(default)]
    pub card: Vec<CardLine>,
    #[serde(default)]
    pub cases_solved: Option<u64>,
    #[serde(default)]
    pub cases_reused: Option<u64>,
    #[serde(default)]
    pub wall_s: Option<f64>,
}

fn heaviest(h: &Option<Heaviest>) -> String {
    match h {
        Some(h) => format!(
            "{} at up to {} km/h",
            h.vehicle_class,
            num(h.max_speed_kmh, 1)
        ),
        None => "none permitted".into(),
    }
}

/// The card page of study `id` on `bridge`.
pub fn render(id: &str, bridge: &str, r: &StudyResult) -> String {
    let mut body = String::new();
    let _ = write!(
        body,
        "<h1>Crossing card</h1><p class=\"muted\">Bridge <b>{}</b> · study <span class=\"mono\">{}</span></p>",
        esc(bridge),
        esc(id)
    );
    body.push_str("<h2>The card</h2>");
    let rows: Vec<(bool, Vec<String>)> = r
        .card
        .iter()
        .map(|c| {
            (
                false,
                vec![
                    c.condition.clone(),
                    format!("{:.2}", c.current_ms),
                    heaviest(&c.heaviest_tracked),
                    heaviest(&c.heaviest_wheeled),
                ],
            )
        })
        .collect();
    body.push_str(&table(
        &[
            "condition",
            "#current m/s",
            "heaviest tracked",
            "heaviest wheeled",
        ],
        &rows,
    ));
    // Conditions and currents in the order the card lists them.
    let mut groups: Vec<(String, f64)> = Vec::new();
    for c in &r.classes {
        let key = (c.condition.clone(), c.current_ms);
        if !groups.contains(&key) {
            groups.push(key);
        }
    }
    for (cond, current) in &groups {
        let these: Vec<&ClassResult> = r
            .classes
            .iter()
            .filter(|c| &c.condition == cond && c.current_ms == *current)
            .collect();
        let _ = write!(
            body,
            "<h2>{} crossing, current {current:.2} m/s</h2>",
            esc(cond)
        );
        let rows: Vec<(bool, Vec<String>)> = these
            .iter()
            .map(|c| {
                (
                    false,
                    vec![
                        c.vehicle_class.clone(),
                        c.max_speed_kmh
                            .map_or("not permitted".into(), |v| format!("{v:.1}")),
                        num(c.utilisation, 4),
                        num(c.daf_deflection, 3),
                        num(c.min_spacing_m, 1),
                        num(c.vehicles_per_hour, 0),
                        c.governing_case.clone().unwrap_or_default(),
                        c.reason.clone().unwrap_or_default(),
                    ],
                )
            })
            .collect();
        body.push_str(&table(
            &[
                "class",
                "#max speed km/h",
                "#utilisation",
                "#DAF defl.",
                "#min spacing m",
                "#vehicles/h",
                "governing case",
                "reason",
            ],
            &rows,
        ));
        // The contract has one point per class (its permitted speed), not a curve per speed:
        // plot what exists, permitted speed and utilisation against the class order.
        let idx: Vec<f64> = (1..=these.len()).map(|i| i as f64).collect();
        let chart = Chart {
            title: format!("{cond}, {current:.2} m/s: permitted speed by class"),
            x_label: "class, in the study's order".into(),
            y_label: "km/h · utilisation × 100".into(),
            series: vec![
                Series::new(
                    "max speed km/h",
                    &idx,
                    these
                        .iter()
                        .map(|c| c.max_speed_kmh.unwrap_or(f64::NAN))
                        .collect(),
                ),
                Series::new(
                    "utilisation × 100",
                    &idx,
                    these
                        .iter()
                        .map(|c| c.utilisation.map_or(f64::NAN, |u| 100.0 * u))
                        .collect(),
                )
                .dashed(),
            ],
            ..Default::default()
        };
        let names: Vec<String> = these
            .iter()
            .enumerate()
            .map(|(i, c)| format!("{} {}", i + 1, c.vehicle_class))
            .collect();
        body.push_str(&figure(
            line_chart(&chart),
            &format!("Classes: {}", names.join(", ")),
        ));
    }
    let _ = write!(
        body,
        "<p class=\"muted\">{} crossings solved, {} reused, {} s.</p>",
        r.cases_solved.map_or("–".into(), |v| v.to_string()),
        r.cases_reused.map_or("–".into(), |v| v.to_string()),
        num(r.wall_s, 1)
    );
    page(&format!("Crossing card {bridge}"), "card", "", &body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_card_reads_the_issue_11_contract() {
        // The contract's field names, as issue 11 fixes them.
        let v = serde_json::json!({
            "classes": [
                {"vehicle_class": "MLC40T", "condition": "normal", "current_ms": 0.0,
                 "max_speed_kmh": 20.0, "utilisation": 0.61, "daf_deflection": 1.12,
                 "governing_case": "speed 20 km/h", "reason": "GO", "min_spacing_m": 30.5,
                 "vehicles_per_hour": 120.0},
                {"vehicle_class": "MLC70T", "condition": "normal", "current_ms": 0.0,
                 "max_speed_kmh": null, "utilisation": 0.93, "daf_deflection": null,
                 "governing_case": "speed 5 km/h", "reason": "freeboard", "min_spacing_m": null,
                 "vehicles_per_hour": null}
            ],
            "card": [{"condition": "normal", "current_ms": 0.0,
                      "heaviest_tracked": {"vehicle_class": "MLC40T", "max_speed_kmh": 20.0},
                      "heaviest_wheeled": null}],
            "cases_solved": 40, "cases_reused": 2, "wall_s": 3.5
        });
        let r: StudyResult = serde_json::from_value(v).unwrap();
        let html = render("s1", "ribbon-84-hinged-steel", &r);
        assert!(html.contains("MLC40T at up to 20.0 km/h"));
        assert!(html.contains("none permitted"));
        assert!(html.contains("not permitted"));
        assert!(html.contains("<svg"));
    }
}
