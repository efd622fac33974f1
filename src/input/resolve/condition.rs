//! A crossing condition's rules applied to a request: explicit values checked, missing ones
//! filled.

use super::checker::{Checker, fmt_num};
use crate::fem::model::{Bridge, Mode, Vehicle};
use crate::input::conditions::{Applied, Condition, DEFAULT_SPACING_M};
use crate::input::request::ScenarioRequest;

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
                        .and_then(crate::input::catalogue::get)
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
                    let s = crate::input::catalogue::essential_speed_kmh(top);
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
