//! The crossing card of a capacity study as a page: per condition and current the heaviest
//! tracked and wheeled class permitted (the posted-sign convention), then every class's
//! permitted speed, governing utilisation, DAF and convoy spacing, and the permitted speed of
//! each class against its weight order as a plot.
//!
//! Rendered from the study's own result type (the issue-11 contract: `classes[…]`, `card[…]`),
//! the one definition of those names.

use std::fmt::Write;

use super::html::{esc, figure, num, page, table};
use super::plot::{Chart, Series, line_chart};

pub use crate::study::{CardClass, CardEntry, ClassResult, StudyResult};

fn heaviest(h: &Option<CardClass>) -> String {
    match h {
        Some(h) => format!("{} at up to {:.1} km/h", h.vehicle_class, h.max_speed_kmh),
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
                    c.condition.as_str().to_string(),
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
    let mut groups: Vec<(crate::conditions::Condition, f64)> = Vec::new();
    for c in &r.classes {
        let key = (c.condition, c.current_ms);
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
            esc(cond.as_str())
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
                        c.governing_case.clone(),
                        c.reason.clone(),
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
            title: format!(
                "{}, {current:.2} m/s: permitted speed by class",
                cond.as_str()
            ),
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
        r.cases_solved,
        r.cases_reused,
        num(Some(r.wall_s), 1)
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
                {"vehicle_class": "MLC40T", "kind": "tracked", "mlc": 40,
                 "condition": "normal", "current_ms": 0.0, "max_speed_kmh": 20.0,
                 "nogo_speed_kmh": 22.5, "nogo_utilisation": 0.81, "assessments": 9, "utilisation": 0.61, "daf_deflection": 1.12,
                 "governing_case": "speed 20 km/h", "reason": "GO", "min_spacing_m": 30.5,
                 "vehicles_per_hour": 120.0},
                {"vehicle_class": "MLC70T", "kind": "tracked", "mlc": 70,
                 "condition": "normal", "current_ms": 0.0, "max_speed_kmh": null,
                 "nogo_speed_kmh": 2.5, "nogo_utilisation": 0.93, "assessments": 1, "utilisation": 0.93, "daf_deflection": null,
                 "governing_case": "speed 5 km/h", "reason": "freeboard", "min_spacing_m": null,
                 "vehicles_per_hour": null}
            ],
            "card": [{"condition": "normal", "current_ms": 0.0,
                      "heaviest_tracked": {"vehicle_class": "MLC40T", "mlc": 40, "max_speed_kmh": 20.0},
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
