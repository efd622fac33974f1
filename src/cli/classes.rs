//! `pontoon classes`: the catalogue's vehicle classes, as a table or as JSON (the
//! `GET /v1/vehicle-classes` body).

use std::process::ExitCode;

pub(super) fn classes(json: bool) -> ExitCode {
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(pontoon::catalogue::all()).expect("catalogue serialises")
        );
    } else {
        print!("{}", classes_table());
    }
    ExitCode::SUCCESS
}

/// The catalogue as a text table; `*` marks values interpolated or extrapolated from
/// neighbouring classes.
pub(super) fn classes_table() -> String {
    use std::fmt::Write;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<8} {:>4} {:<8} {:>8} {:>5} {:>9} {:>8}  {:<40} spacings (m)",
        "id",
        "MLC",
        "kind",
        "mass_t",
        "axles",
        "length_m",
        "width_m",
        "axle loads (t), front to rear",
    );
    for c in pontoon::catalogue::all() {
        let mark = |f: &str| {
            if c.interpolated.iter().any(|x| x == f) {
                "*"
            } else {
                " "
            }
        };
        let (len, len_field) = match c.track_contact_length_m {
            Some(l) => (l, "track_contact_length_m"),
            None => (c.wheelbase_m, "axle_spacings_m"),
        };
        let loads = if c.kind == pontoon::catalogue::Kind::Tracked {
            format!(
                "{} stations × {:.3}",
                c.axle_loads_t.len(),
                c.axle_loads_t[0]
            )
        } else {
            c.axle_loads_t
                .iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let spacings = if c.kind == pontoon::catalogue::Kind::Tracked {
            format!("pitch {:.3}", c.axle_spacings_m[0])
        } else {
            c.axle_spacings_m
                .iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let _ = writeln!(
            out,
            "{:<8} {:>4} {:<8} {:>8.2} {:>5} {:>8.3}{} {:>7.3}{}  {:<40} {}{}",
            c.id,
            c.mlc,
            c.kind.as_str(),
            c.mass_t,
            c.axle_loads_t.len(),
            len,
            mark(len_field),
            c.overall_width_m,
            mark("overall_width_m"),
            loads,
            spacings,
            mark("axle_spacings_m"),
        );
    }
    let _ = writeln!(
        out,
        "\nlength: track contact length (tracked) or first to last axle (wheeled).\n* interpolated or extrapolated from neighbouring classes (see docs/vehicles.md).\nTracked masses are the class in short tons (0.9072 t) expressed in tonnes."
    );
    out
}
