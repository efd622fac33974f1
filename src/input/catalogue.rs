//! The STANAG 2021 hypothetical vehicles: 16 tracked and 16 wheeled classes, each resolved into
//! a rigid-body vehicle model of the solver.
//!
//! Planners describe traffic by Military Load Class (MLC), not by spring constants. This module
//! holds the reference table (`../shared/reference/mlc-vehicles.md`, transcribed verbatim in
//! [`TRACKED`] and [`WHEELED`]), fills the values the table lacks, and turns a class into a
//! [`Vehicle`](crate::fem::model::Vehicle) ([`VehicleClass::vehicle`]). The serialisable
//! [`VehicleClass`] is what `pontoon classes` prints and what `GET /v1/vehicle-classes` serves
//! ([`all`], [`get`]).
//!
//! # Mass convention
//! A *tracked* hypothetical vehicle's class number is its weight in **short tons**
//! (2000 lb = 0.907 185 t; FM 3-34.343 App. B): MLC 70 tracked is 63.50 t. A *wheeled*
//! hypothetical vehicle of the same class is heavier (MLC 70 wheeled is 73.02 t) because its
//! loads are more concentrated per tonne on short spans. All masses here are **tonnes**, exactly
//! as the table gives them (rounded to 0.01 t). The thesis uses "MLC 60" loosely for a 60 t
//! vehicle; that vehicle is requested as `{"vehicle_class": "MLC60T", "mass_t": 60}` (the class
//! geometry scaled to 60 t) or as a generic `{"mass_t": 60}`, never by the class id alone.
//!
//! # Tracked vehicles: road-wheel stations
//! The solver carries point axles, so a track's contact length `L` is spread over
//! [`ROAD_WHEEL_STATIONS`] = 7 equal loads, each at the centre of its seventh of the track
//! (pitch `L/7`). Why 7: it is the road-wheel count per side of the MLC 60–70 tanks the
//! hypothetical vehicles stand for (M1 Abrams, Leopard 2), and it makes the point loads a
//! faithful stand-in for the uniform track patch: each station carries its own segment's load at
//! the segment's centroid, so outside the patch the moments are identical, and under it the point
//! loads exceed the patch moment by at most `W·L/(8·N²)`. On a simply supported 7 m span (one
//! pontoon) that is within 2 % of the patch's peak moment for every class (tested:
//! `seven_stations_match_a_uniform_patch_on_a_pontoon`), always on the high (safe) side. On the
//! 84 m floating bridge, a beam on an elastic foundation whose load-spreading length
//! `1/λ = (4EI/k)^¼` is ≈ 20 m, the same excess relative to the peak moment `W/(4λ)` is
//! `λL/(2N²)`, below 0.4 % for every class.
//!
//! # Suspension and inertia defaults (assumptions, per kind)
//! - Wheeled: 90 % sprung / 10 % unsprung (thesis §4), body bounce 2 Hz (the middle of the
//!   1.5–3 Hz of heavy military vehicles, reference README item 4), 10 % of critical damping —
//!   the same defaults as a generic vehicle ([`crate::fem::model::DEFAULT_BODY_FREQUENCY_HZ`] …).
//! - Tracked: 85 % sprung / 15 % unsprung (an assumption: a tank's tracks, road wheels and arms
//!   are a larger share of its weight than a truck's axles), body bounce 1.5 Hz (an assumption:
//!   torsion-bar hulls sit at the soft end of the 1.5–3 Hz range), 10 % damping.
//! - Pitch inertia: the sprung mass as a uniform bar as long as the loaded length (first to last
//!   axle, or the track contact length) plus 1 m overhang at each end (an assumption).
//!
//! README item 4 notes the bridge response hardly depends on these: the loaded bridge is an
//! order of magnitude slower than any vehicle suspension.
//!
//! # Static loads
//! Each axle's spring stiffness and unsprung mass are proportional to its table load and the
//! centre of mass sits at the load centroid, so the static distribution of a rigid body on
//! springs ([`crate::fem::model::distribute_static_loads`]) gives back exactly the table's axle loads.
//!
//! # Values missing from the table
//! Filled as follows and listed per class in [`VehicleClass::interpolated`]:
//! - Track contact length, track width and overall width of tracked classes 50, 70, 90: linear in
//!   class number between the neighbours (the contact lengths are 12, 14, 16, 18, 20 ft at
//!   classes 40–120: exactly linear).
//! - Track contact length and width of tracked classes below 40 and of class 150: a scaled copy
//!   of the nearest tabulated class at the same ground pressure and length/width ratio,
//!   `L = L_ref·√(m/m_ref)`. The tabulated classes all have a nominal ground pressure of
//!   86–88 kPa and L/w ≈ 6, so this continues the table's own pattern; it gives shorter tracks
//!   than a straight-line extrapolation (more concentrated load: the safe side). Track widths
//!   below class 40 are left out (the model does not use them).
//! - Overall width of tracked classes below 40 and 150, and wheel gauge of wheeled classes below
//!   40 and 50, 70, 90: linear in class number (through the two nearest tabulated classes
//!   outside the table). The widths only set how far off-centre a vehicle may drive under a
//!   `normal` crossing; a narrower vehicle drives further out and twists the bridge more, so
//!   the downward extrapolation errs on the safe side.
//! - Wheeled overall width: wheel gauge + 0.30 m (one tyre; an assumption — heavy military
//!   tyres are 0.32–0.45 m wide, so the width is if anything understated, which is safe).
//! - Wheeled axle spacings (tabulated for 40, 60, 80, 100, 120, 150): classes 70 and 90 take the
//!   mean of their neighbours' (same five-axle layout); class 50 (four axles) the mean of class
//!   40 and class 60 with class 60's rear tandem replaced by its centre; classes 12–30 (four
//!   axles) keep class 40's 3.66 / 1.22 / 4.88 m, classes 4 and 8 (three axles) its 3.66 / 1.22 m.
//!   The 3.66 m front spacing is the same in every tabulated class; nothing in the table says
//!   how the lighter layouts shrink, so the nearest tabulated geometry is kept.

use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::fem::model::{Axle, Body, G, Vehicle, distribute_static_loads};
use crate::input::forms::NameOr;

/// One short ton (2000 lb) in tonnes.
pub const SHORT_TON_T: f64 = 0.907_184_74;
/// Road-wheel stations a track's contact length is spread over (see the module docs).
pub const ROAD_WHEEL_STATIONS: usize = 7;
/// Front and rear overhang beyond the loaded length, for the pitch inertia [m] (assumption).
pub const BODY_OVERHANG_M: f64 = 1.0;
/// Width of one tyre added to the wheel gauge for a wheeled vehicle's overall width [m]
/// (assumption, deliberately at the narrow end).
pub const TYRE_WIDTH_M: f64 = 0.30;

/// Tracked or wheeled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    Tracked,
    Wheeled,
}

impl Kind {
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::Tracked => "tracked",
            Kind::Wheeled => "wheeled",
        }
    }
    fn letter(self) -> char {
        match self {
            Kind::Tracked => 'T',
            Kind::Wheeled => 'W',
        }
    }
    /// Suspension and inertia defaults of this kind (module docs: all assumptions).
    pub fn suspension(self) -> Suspension {
        match self {
            Kind::Wheeled => Suspension {
                sprung_fraction: crate::fem::model::DEFAULT_SPRUNG_FRACTION,
                body_frequency_hz: crate::fem::model::DEFAULT_BODY_FREQUENCY_HZ,
                damping_ratio: crate::fem::model::DEFAULT_SUSPENSION_DAMPING_RATIO,
            },
            Kind::Tracked => Suspension {
                sprung_fraction: 0.85,
                body_frequency_hz: 1.5,
                damping_ratio: 0.10,
            },
        }
    }
}

/// Suspension defaults of a class.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Suspension {
    /// Share of the mass carried on the springs (the rest rides on the deck).
    pub sprung_fraction: f64,
    /// Body bounce frequency on a rigid deck [Hz].
    pub body_frequency_hz: f64,
    /// Fraction of critical damping of the body bounce.
    pub damping_ratio: f64,
}

/// A class as a request names it: `"MLC70T"` or `{"mlc": 70, "kind": "tracked"}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ClassRef {
    Id(String),
    Parts { mlc: u32, kind: Kind },
}

impl<'de> Deserialize<'de> for ClassRef {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Parts {
            mlc: u32,
            kind: Kind,
        }
        Ok(match NameOr::<Parts>::deserialize(d)? {
            NameOr::Name(s) => ClassRef::Id(s),
            NameOr::Object(p) => ClassRef::Parts {
                mlc: p.mlc,
                kind: p.kind,
            },
        })
    }
}

impl ClassRef {
    /// The catalogue entry this names, if any.
    pub fn resolve(&self) -> Option<&'static VehicleClass> {
        match self {
            ClassRef::Id(id) => get(id),
            ClassRef::Parts { mlc, kind } => find(*mlc, *kind),
        }
    }
    /// How the request spelled it (for messages).
    pub fn describe(&self) -> String {
        match self {
            ClassRef::Id(id) => format!("{id:?}"),
            ClassRef::Parts { mlc, kind } => format!("MLC {mlc} {}", kind.as_str()),
        }
    }
}

/// One hypothetical vehicle, as listed and served. Units are in the field names; masses are
/// tonnes (see the module docs for the short-ton convention).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleClass {
    /// `MLC70T` / `MLC70W`.
    pub id: String,
    pub label: String,
    pub mlc: u32,
    pub kind: Kind,
    /// Total mass [t] (the table's value).
    pub mass_t: f64,
    /// Wheeled: the table's axle loads, front to rear. Tracked: the loads of the
    /// [`ROAD_WHEEL_STATIONS`] stations the track is spread over.
    pub axle_loads_t: Vec<f64>,
    /// Distances between consecutive axles (or stations), front to rear [m].
    pub axle_spacings_m: Vec<f64>,
    /// First to last axle (or station) [m].
    pub wheelbase_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_contact_length_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_width_m: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub road_wheel_stations: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_gauge_m: Option<f64>,
    /// Overall width, which limits how far off-centre the vehicle can drive on a roadway [m].
    pub overall_width_m: f64,
    /// Distance of the centre of mass behind the first axle (or the track's front end) [m].
    pub centre_of_mass_behind_front_m: f64,
    pub suspension: Suspension,
    /// Pitch inertia of the sprung body [t·m²].
    pub pitch_inertia_tm2: f64,
    /// Thesis Table 1.1 essential crossing speed: 25 km/h up to MLC 30, 16 km/h above.
    pub essential_speed_kmh: f64,
    /// Fields whose values are not in the reference table but interpolated or extrapolated
    /// from neighbouring classes (how: [`VehicleClass::notes`] and the module docs).
    pub interpolated: Vec<String>,
    /// Fields set by a stated assumption rather than the table.
    pub assumed: Vec<String>,
    /// How each non-tabulated value was obtained.
    pub notes: Vec<String>,
    pub source: String,
}

/// Every class: tracked 4…150, then wheeled 4…150.
pub fn all() -> &'static [VehicleClass] {
    static ALL: OnceLock<Vec<VehicleClass>> = OnceLock::new();
    ALL.get_or_init(build_all)
}

/// A class by id (`MLC70T`; case and spaces are ignored: `mlc 70 t`).
pub fn get(id: &str) -> Option<&'static VehicleClass> {
    let norm: String = id
        .chars()
        .filter(|c| !c.is_whitespace() && *c != '-' && *c != '_')
        .collect::<String>()
        .to_ascii_uppercase();
    all().iter().find(|c| c.id == norm)
}

/// A class by number and kind.
pub fn find(mlc: u32, kind: Kind) -> Option<&'static VehicleClass> {
    all().iter().find(|c| c.mlc == mlc && c.kind == kind)
}

/// All ids, in listing order.
pub fn ids() -> Vec<&'static str> {
    all().iter().map(|c| c.id.as_str()).collect()
}

/// The 16 standard class numbers.
pub const CLASSES: [u32; 16] = [
    4, 8, 12, 16, 20, 24, 30, 40, 50, 60, 70, 80, 90, 100, 120, 150,
];

/// A tracked row of the reference table (mlc-vehicles.md, "Tracked hypothetical vehicles").
pub struct TrackedRow {
    pub mlc: u32,
    pub mass_t: f64,
    pub contact_length_m: Option<f64>,
    pub overall_width_m: Option<f64>,
    pub track_width_m: Option<f64>,
}

/// A wheeled row of the reference table (mlc-vehicles.md, "Wheeled hypothetical vehicles").
pub struct WheeledRow {
    pub mlc: u32,
    pub total_t: f64,
    pub axle_loads_t: &'static [f64],
    pub axle_spacings_m: Option<&'static [f64]>,
    pub wheel_gauge_m: Option<f64>,
}

const fn tr(
    mlc: u32,
    mass_t: f64,
    contact_length_m: Option<f64>,
    overall_width_m: Option<f64>,
    track_width_m: Option<f64>,
) -> TrackedRow {
    TrackedRow {
        mlc,
        mass_t,
        contact_length_m,
        overall_width_m,
        track_width_m,
    }
}

/// The reference table, tracked (medium confidence; FM 3-34.343 App. B, Dz.U. 2022 poz. 1518).
pub const TRACKED: [TrackedRow; 16] = [
    tr(4, 3.63, None, None, None),
    tr(8, 7.26, None, None, None),
    tr(12, 10.88, None, None, None),
    tr(16, 14.51, None, None, None),
    tr(20, 18.14, None, None, None),
    tr(24, 21.77, None, None, None),
    tr(30, 27.22, None, None, None),
    tr(40, 36.29, Some(3.66), Some(2.84), Some(0.56)),
    tr(50, 45.36, None, None, None),
    tr(60, 54.43, Some(4.27), Some(3.35), Some(0.71)),
    tr(70, 63.50, None, None, None),
    tr(80, 72.58, Some(4.88), Some(3.66), Some(0.84)),
    tr(90, 81.65, None, None, None),
    tr(100, 90.72, Some(5.49), Some(3.96), Some(0.94)),
    tr(120, 108.86, Some(6.10), Some(4.27), Some(1.02)),
    tr(150, 136.08, None, None, None),
];

const fn wr(
    mlc: u32,
    total_t: f64,
    axle_loads_t: &'static [f64],
    axle_spacings_m: Option<&'static [f64]>,
    wheel_gauge_m: Option<f64>,
) -> WheeledRow {
    WheeledRow {
        mlc,
        total_t,
        axle_loads_t,
        axle_spacings_m,
        wheel_gauge_m,
    }
}

/// The reference table, wheeled (medium confidence; same sources).
pub const WHEELED: [WheeledRow; 16] = [
    wr(4, 4.09, &[0.91, 1.59, 1.59], None, None),
    wr(8, 8.16, &[2.72, 2.72, 2.72], None, None),
    wr(12, 13.61, &[2.72, 4.54, 4.54, 1.81], None, None),
    wr(16, 16.79, &[2.72, 5.90, 5.90, 2.27], None, None),
    wr(20, 21.77, &[3.63, 7.71, 7.71, 2.72], None, None),
    wr(24, 25.40, &[4.54, 9.07, 9.07, 2.72], None, None),
    wr(30, 30.84, &[5.44, 9.98, 9.98, 5.44], None, None),
    wr(
        40,
        42.63,
        &[6.35, 11.79, 11.79, 12.70],
        Some(&[3.66, 1.22, 4.88]),
        Some(2.10),
    ),
    wr(50, 52.62, &[7.26, 13.61, 13.61, 18.14], None, None),
    wr(
        60,
        63.50,
        &[7.26, 16.33, 16.33, 11.79, 11.79],
        Some(&[3.66, 1.52, 4.57, 1.22]),
        Some(2.38),
    ),
    wr(70, 73.02, &[9.52, 19.05, 19.05, 12.70, 12.70], None, None),
    wr(
        80,
        83.45,
        &[10.89, 21.77, 21.77, 14.51, 14.51],
        Some(&[3.66, 1.52, 5.49, 1.52]),
        Some(2.26),
    ),
    wr(90, 93.89, &[12.25, 24.49, 24.49, 16.33, 16.33], None, None),
    wr(
        100,
        104.33,
        &[13.61, 27.22, 27.22, 18.14, 18.14],
        Some(&[3.66, 1.68, 6.25, 1.52]),
        Some(2.58),
    ),
    wr(
        120,
        125.19,
        &[16.33, 32.66, 32.66, 21.77, 21.77],
        Some(&[3.66, 1.83, 6.10, 1.52]),
        Some(2.48),
    ),
    wr(
        150,
        154.22,
        &[19.96, 38.10, 38.10, 29.03, 29.03],
        Some(&[3.66, 2.13, 6.71, 1.83]),
        Some(2.48),
    ),
];

const SOURCE: &str = "STANAG 2021 hypothetical vehicle via ../shared/reference/mlc-vehicles.md (FM 3-34.343 App. B; Dz.U. 2022 poz. 1518 Annex 2); planning data, not certified values";

/// Thesis Table 1.1 (Rosenthal et al. 1996): essential crossing speed by class [km/h].
pub fn essential_speed_kmh(mlc: u32) -> f64 {
    if mlc <= 30 { 25.0 } else { 16.0 }
}

/// Linear interpolation in class number between the two tabulated neighbours of `mlc`, or
/// through the two nearest tabulated classes when `mlc` lies outside them.
fn linear(points: &[(u32, f64)], mlc: u32) -> f64 {
    let x = mlc as f64;
    let (a, b) = if mlc < points[0].0 {
        (points[0], points[1])
    } else if mlc > points[points.len() - 1].0 {
        (points[points.len() - 2], points[points.len() - 1])
    } else {
        let i = points
            .windows(2)
            .position(|w| w[0].0 <= mlc && mlc <= w[1].0)
            .expect("inside the tabulated range");
        (points[i], points[i + 1])
    };
    let (x0, y0, x1, y1) = (a.0 as f64, a.1, b.0 as f64, b.1);
    y0 + (x - x0) / (x1 - x0) * (y1 - y0)
}

/// Round to 0.1 mm, so derived lengths print cleanly (well below the data's precision).
fn round_mm(x: f64) -> f64 {
    (x * 1e4).round() / 1e4
}

fn build_all() -> Vec<VehicleClass> {
    let mut out = Vec::with_capacity(32);
    for row in &TRACKED {
        out.push(build_tracked(row));
    }
    for row in &WHEELED {
        out.push(build_wheeled(row));
    }
    out
}

fn build_tracked(row: &TrackedRow) -> VehicleClass {
    let known = |f: fn(&TrackedRow) -> Option<f64>| -> Vec<(u32, f64)> {
        TRACKED
            .iter()
            .filter_map(|r| f(r).map(|v| (r.mlc, v)))
            .collect()
    };
    let mass_of = |mlc: u32| TRACKED.iter().find(|r| r.mlc == mlc).unwrap().mass_t;
    let mut interpolated = Vec::new();
    let mut notes = Vec::new();
    let lengths = known(|r| r.contact_length_m);
    let widths = known(|r| r.track_width_m);
    let (lo, hi) = (lengths[0], lengths[lengths.len() - 1]);
    // Scaled copy of the nearest tabulated class at equal ground pressure and L/w.
    let similar = |v_ref: f64, mlc_ref: u32| v_ref * (row.mass_t / mass_of(mlc_ref)).sqrt();
    let (contact, track_width) = match row.contact_length_m {
        Some(l) => (l, row.track_width_m),
        None if row.mlc < lo.0 => {
            interpolated.push("track_contact_length_m".to_string());
            notes.push(format!(
                "track_contact_length_m: MLC {} scaled to this mass at equal ground pressure, L = {} m × √({} t / {} t)",
                lo.0,
                lo.1,
                row.mass_t,
                mass_of(lo.0)
            ));
            notes.push(
                "track_width_m: not extrapolated below MLC 40 (not used by the model)".into(),
            );
            (round_mm(similar(lo.1, lo.0)), None)
        }
        None if row.mlc > hi.0 => {
            interpolated.push("track_contact_length_m".to_string());
            interpolated.push("track_width_m".to_string());
            notes.push(format!(
                "track_contact_length_m, track_width_m: MLC {} scaled to this mass at equal ground pressure and length/width ratio (× √({} t / {} t))",
                hi.0,
                row.mass_t,
                mass_of(hi.0)
            ));
            let w_hi = widths[widths.len() - 1].1;
            (
                round_mm(similar(hi.1, hi.0)),
                Some(round_mm(similar(w_hi, hi.0))),
            )
        }
        None => {
            interpolated.push("track_contact_length_m".to_string());
            interpolated.push("track_width_m".to_string());
            notes.push(
                "track_contact_length_m, track_width_m: linear between the neighbouring classes"
                    .into(),
            );
            (
                round_mm(linear(&lengths, row.mlc)),
                Some(round_mm(linear(&widths, row.mlc))),
            )
        }
    };
    let overall_width = match row.overall_width_m {
        Some(w) => w,
        None => {
            interpolated.push("overall_width_m".to_string());
            notes.push(
                if row.mlc > lo.0 && row.mlc < hi.0 {
                    "overall_width_m: linear between the neighbouring classes"
                } else {
                    "overall_width_m: linear through the two nearest tabulated classes (narrower than real vehicles below MLC 40: the safe side for off-centre driving)"
                }
                .into(),
            );
            round_mm(linear(&known(|r| r.overall_width_m), row.mlc))
        }
    };
    let n = ROAD_WHEEL_STATIONS;
    let pitch = contact / n as f64;
    let axle_loads_t = vec![row.mass_t / n as f64; n];
    let axle_spacings_m = vec![pitch; n - 1];
    let kind = Kind::Tracked;
    let susp = kind.suspension();
    let body_len = contact + 2.0 * BODY_OVERHANG_M;
    let pitch_inertia_tm2 = susp.sprung_fraction * row.mass_t * body_len * body_len / 12.0;
    VehicleClass {
        id: format!("MLC{}{}", row.mlc, kind.letter()),
        label: format!("MLC {} tracked", row.mlc),
        mlc: row.mlc,
        kind,
        mass_t: row.mass_t,
        axle_loads_t,
        axle_spacings_m,
        wheelbase_m: round_mm(contact - pitch),
        track_contact_length_m: Some(contact),
        track_width_m: track_width,
        road_wheel_stations: Some(n),
        wheel_gauge_m: None,
        overall_width_m: overall_width,
        centre_of_mass_behind_front_m: contact / 2.0,
        suspension: susp,
        pitch_inertia_tm2,
        essential_speed_kmh: essential_speed_kmh(row.mlc),
        interpolated,
        assumed: vec![
            "road_wheel_stations".into(),
            "suspension".into(),
            "pitch_inertia_tm2".into(),
        ],
        notes,
        source: SOURCE.into(),
    }
}

fn build_wheeled(row: &WheeledRow) -> VehicleClass {
    let mut interpolated = Vec::new();
    let mut notes = Vec::new();
    let spacings_of = |mlc: u32| -> &'static [f64] {
        WHEELED
            .iter()
            .find(|r| r.mlc == mlc)
            .and_then(|r| r.axle_spacings_m)
            .expect("tabulated spacings")
    };
    let mean = |a: &[f64], b: &[f64]| -> Vec<f64> {
        a.iter()
            .zip(b)
            .map(|(x, y)| round_mm((x + y) / 2.0))
            .collect()
    };
    let spacings: Vec<f64> = match row.axle_spacings_m {
        Some(s) => s.to_vec(),
        None => {
            interpolated.push("axle_spacings_m".to_string());
            match row.mlc {
                70 | 90 => {
                    notes.push(
                        "axle_spacings_m: mean of the neighbouring classes (same five-axle layout)"
                            .into(),
                    );
                    mean(spacings_of(row.mlc - 10), spacings_of(row.mlc + 10))
                }
                50 => {
                    // Class 60 as a four-axle vehicle: its rear tandem replaced by the tandem's centre.
                    let s60 = spacings_of(60);
                    let s60_4 = [s60[0], s60[1], s60[2] + s60[3] / 2.0];
                    notes.push("axle_spacings_m: mean of MLC 40 and MLC 60, with MLC 60's rear tandem replaced by its centre (four axles)".into());
                    mean(spacings_of(40), &s60_4)
                }
                _ => {
                    // Below 40: keep class 40's geometry for as many axles as the class has.
                    notes.push("axle_spacings_m: MLC 40's spacings kept (3.66 m front spacing is common to every tabulated class; the table gives no trend for lighter layouts)".into());
                    spacings_of(40)[..row.axle_loads_t.len() - 1].to_vec()
                }
            }
        }
    };
    assert_eq!(
        spacings.len() + 1,
        row.axle_loads_t.len(),
        "MLC {}",
        row.mlc
    );
    let gauges: Vec<(u32, f64)> = WHEELED
        .iter()
        .filter_map(|r| r.wheel_gauge_m.map(|g| (r.mlc, g)))
        .collect();
    let gauge = match row.wheel_gauge_m {
        Some(g) => g,
        None => {
            interpolated.push("wheel_gauge_m".to_string());
            interpolated.push("overall_width_m".to_string());
            notes.push(if row.mlc > gauges[0].0 {
                "wheel_gauge_m: linear between the neighbouring classes".into()
            } else {
                "wheel_gauge_m: linear through MLC 40 and 60 (narrower than real vehicles: the safe side for off-centre driving)".into()
            });
            round_mm(linear(&gauges, row.mlc))
        }
    };
    notes.push(format!(
        "overall_width_m: wheel gauge + {TYRE_WIDTH_M} m (one tyre; assumption)"
    ));
    // Axle positions behind the first axle, and the load centroid.
    let mut behind = vec![0.0];
    for s in &spacings {
        behind.push(behind.last().unwrap() + s);
    }
    let total: f64 = row.axle_loads_t.iter().sum();
    let centroid: f64 = row
        .axle_loads_t
        .iter()
        .zip(&behind)
        .map(|(p, x)| p * x)
        .sum::<f64>()
        / total;
    let wheelbase = *behind.last().unwrap();
    let kind = Kind::Wheeled;
    let susp = kind.suspension();
    let body_len = wheelbase + 2.0 * BODY_OVERHANG_M;
    let pitch_inertia_tm2 = susp.sprung_fraction * row.total_t * body_len * body_len / 12.0;
    VehicleClass {
        id: format!("MLC{}{}", row.mlc, kind.letter()),
        label: format!("MLC {} wheeled", row.mlc),
        mlc: row.mlc,
        kind,
        mass_t: row.total_t,
        axle_loads_t: row.axle_loads_t.to_vec(),
        axle_spacings_m: spacings,
        wheelbase_m: round_mm(wheelbase),
        track_contact_length_m: None,
        track_width_m: None,
        road_wheel_stations: None,
        wheel_gauge_m: Some(gauge),
        overall_width_m: round_mm(gauge + TYRE_WIDTH_M),
        centre_of_mass_behind_front_m: centroid,
        suspension: susp,
        pitch_inertia_tm2,
        essential_speed_kmh: essential_speed_kmh(row.mlc),
        interpolated,
        assumed: vec![
            "overall_width_m".into(),
            "suspension".into(),
            "pitch_inertia_tm2".into(),
        ],
        notes,
        source: SOURCE.into(),
    }
}

impl VehicleClass {
    /// Axle (or station) positions behind the first one [m].
    pub fn axle_positions_behind_front_m(&self) -> Vec<f64> {
        let mut x = vec![0.0];
        for s in &self.axle_spacings_m {
            x.push(x.last().unwrap() + s);
        }
        x
    }

    /// The solver model with the class defaults.
    pub fn vehicle(&self) -> Vehicle {
        self.vehicle_with(&Overrides::default())
    }

    /// The solver model: a rigid body in bounce and pitch on one spring-damper per axle (or
    /// road-wheel station). Stiffness, damping and unsprung mass are shared in proportion to
    /// the axle loads and the centre of mass is at the load centroid, so the static axle loads
    /// are the table's (scaled by `mass_t / self.mass_t` when a mass is given).
    pub fn vehicle_with(&self, o: &Overrides) -> Vehicle {
        let scale = o.mass_t.map_or(1.0, |m| m / self.mass_t);
        let freq = o
            .body_frequency_hz
            .unwrap_or(self.suspension.body_frequency_hz);
        let zeta = o
            .suspension_damping_ratio
            .unwrap_or(self.suspension.damping_ratio);
        let fs = self.suspension.sprung_fraction;
        let total_t: f64 = self.axle_loads_t.iter().sum::<f64>();
        let mass_kg = total_t * 1000.0 * scale;
        let body_kg = fs * mass_kg;
        let omega = 2.0 * std::f64::consts::PI * freq;
        let k_total = body_kg * omega * omega;
        let c_total = 2.0 * zeta * (k_total * body_kg).sqrt();
        // The first-axle-to-centroid distance from the (possibly rounded) loads themselves.
        let behind = self.axle_positions_behind_front_m();
        let centroid = self
            .axle_loads_t
            .iter()
            .zip(&behind)
            .map(|(p, x)| p * x)
            .sum::<f64>()
            / total_t;
        let mut axles: Vec<Axle> = self
            .axle_loads_t
            .iter()
            .zip(&behind)
            .map(|(p, x)| {
                let share = p / total_t;
                Axle {
                    offset_m: centroid - x,
                    unsprung_mass_kg: (1.0 - fs) * mass_kg * share,
                    stiffness_n_m: k_total * share,
                    damping_ns_m: c_total * share,
                    static_load_n: 0.0,
                }
            })
            .collect();
        distribute_static_loads(body_kg, &mut axles);
        Vehicle {
            name: o.name.clone().unwrap_or_else(|| {
                if (scale - 1.0).abs() > 1e-12 {
                    format!("{} scaled to {} t", self.id, total_t * scale)
                } else {
                    self.id.clone()
                }
            }),
            body: Body::Rigid {
                mass_kg: body_kg,
                pitch_inertia_kgm2: self.pitch_inertia_tm2 * 1000.0 * scale,
            },
            axles,
            // Only the class as catalogued carries its id: a scaled or re-tuned variant is a
            // different vehicle, and a permit for it must not answer for the class.
            class_id: (o
                .mass_t
                .is_none_or(|m| (m - self.mass_t).abs() <= 1e-9 * self.mass_t)
                && o.body_frequency_hz.is_none()
                && o.suspension_damping_ratio.is_none()
                && o.width_m.is_none())
            .then(|| self.id.clone()),
            width_m: Some(o.width_m.unwrap_or(self.overall_width_m)),
        }
    }

    /// Static weight of the class [N].
    pub fn weight_n(&self) -> f64 {
        self.mass_t * 1000.0 * G
    }
}

/// Request-level changes to a class's defaults.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overrides {
    pub name: Option<String>,
    /// Scale the class to this total mass [t] (geometry kept, frequencies kept).
    pub mass_t: Option<f64>,
    pub body_frequency_hz: Option<f64>,
    pub suspension_damping_ratio: Option<f64>,
    pub width_m: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sixteen_classes_of_each_kind_with_unique_ids() {
        assert_eq!(all().len(), 32);
        let mut ids = ids();
        ids.sort();
        ids.dedup();
        assert_eq!(ids.len(), 32);
        for k in [Kind::Tracked, Kind::Wheeled] {
            let classes: Vec<u32> = all()
                .iter()
                .filter(|c| c.kind == k)
                .map(|c| c.mlc)
                .collect();
            // FM 3-34.343 App. B: the 16 standard classes.
            assert_eq!(classes, CLASSES.to_vec());
        }
        assert_eq!(get("mlc 70 t").unwrap().id, "MLC70T");
        assert_eq!(find(70, Kind::Wheeled).unwrap().id, "MLC70W");
        assert!(get("MLC65T").is_none());
    }

    #[test]
    fn tracked_mass_is_the_class_in_short_tons() {
        // mlc-vehicles.md: "Masses below are metric tonnes = class × 0.9072", to 0.01 t. The
        // table rounds all but MLC 12, which it truncates (10.886 t → 10.88 t); the catalogue
        // keeps the table's value, so allow the last digit.
        for c in all().iter().filter(|c| c.kind == Kind::Tracked) {
            assert!(
                (c.mass_t - c.mlc as f64 * SHORT_TON_T).abs() < 0.01,
                "{}",
                c.id
            );
        }
    }

    #[test]
    fn tabulated_track_lengths_are_linear_so_interpolation_is_exact_in_feet() {
        // The table's lengths are 12, 14, 16, 18, 20 ft; classes 50/70/90 fall on 13, 15, 17 ft.
        for (mlc, ft) in [(50, 13.0), (70, 15.0), (90, 17.0)] {
            let c = find(mlc, Kind::Tracked).unwrap();
            let l = c.track_contact_length_m.unwrap();
            assert!((l - ft * 0.3048).abs() < 0.005, "MLC {mlc}: {l}");
            assert!(
                c.interpolated
                    .contains(&"track_contact_length_m".to_string())
            );
        }
        // Tabulated classes are not marked.
        assert!(
            !find(60, Kind::Tracked)
                .unwrap()
                .interpolated
                .contains(&"track_contact_length_m".to_string())
        );
    }

    #[test]
    fn extrapolated_tracks_keep_the_tables_ground_pressure() {
        // Nominal ground pressure W / (2·w·L) of the tabulated classes: 86–88 kPa (computed from
        // the reference table). Scaled classes keep MLC 40's (below) or MLC 120's (150).
        let p = |c: &VehicleClass, w: f64| {
            c.mass_t * 1000.0 * G / (2.0 * w * c.track_contact_length_m.unwrap())
        };
        let c150 = find(150, Kind::Tracked).unwrap();
        let c120 = find(120, Kind::Tracked).unwrap();
        let p120 = p(c120, 1.02);
        assert!((p(c150, c150.track_width_m.unwrap()) / p120 - 1.0).abs() < 1e-3);
        // Below 40, L ∝ √m from MLC 40 (3.66 m at 36.29 t).
        let c4 = find(4, Kind::Tracked).unwrap();
        let l4 = 3.66 * (3.63f64 / 36.29).sqrt();
        assert!((c4.track_contact_length_m.unwrap() - l4).abs() < 1e-3);
        assert!(c4.interpolated.contains(&"overall_width_m".to_string()));
    }

    #[test]
    fn wheeled_spacings_fill_and_mark_the_gaps() {
        let c70 = find(70, Kind::Wheeled).unwrap();
        // Mean of MLC 60 (3.66, 1.52, 4.57, 1.22) and MLC 80 (3.66, 1.52, 5.49, 1.52).
        assert_eq!(c70.axle_spacings_m, vec![3.66, 1.52, 5.03, 1.37]);
        assert!(c70.interpolated.contains(&"axle_spacings_m".to_string()));
        let c50 = find(50, Kind::Wheeled).unwrap();
        // MLC 40 (3.66, 1.22, 4.88) and MLC 60 as four axles (3.66, 1.52, 4.57 + 0.61).
        assert_eq!(c50.axle_spacings_m, vec![3.66, 1.37, 5.03]);
        let c4 = find(4, Kind::Wheeled).unwrap();
        assert_eq!(c4.axle_spacings_m, vec![3.66, 1.22]);
        let c80 = find(80, Kind::Wheeled).unwrap();
        assert!(c80.interpolated.is_empty());
        assert_eq!(c80.wheel_gauge_m, Some(2.26));
    }

    /// Peak moment on a simply supported span under equal point loads at `xs` (relative to the
    /// first), moved across in fine steps.
    fn ss_peak_moment(span: f64, loads: &[(f64, f64)]) -> f64 {
        let len = loads.iter().map(|l| l.0).fold(0.0, f64::max);
        let mut best: f64 = 0.0;
        let steps = 4000;
        for s in 0..=steps {
            let lead = -len + (span + 2.0 * len) * s as f64 / steps as f64;
            let on: Vec<(f64, f64)> = loads
                .iter()
                .map(|(x, p)| (lead - x, *p))
                .filter(|(x, _)| *x >= 0.0 && *x <= span)
                .collect();
            let r_left: f64 = on.iter().map(|(x, p)| p * (span - x) / span).sum();
            // The moment peaks under a load.
            for (xi, _) in &on {
                let m = r_left * xi
                    - on.iter()
                        .filter(|(x, _)| x < xi)
                        .map(|(x, p)| p * (xi - x))
                        .sum::<f64>();
                best = best.max(m);
            }
        }
        best
    }

    #[test]
    fn seven_stations_match_a_uniform_patch_on_a_pontoon() {
        // Closed form: a uniform patch W over L on a simply supported span l has its peak
        // moment, centred, W(2l − L)/8 when L ≤ l and (W/L)·l²/8 when L ≥ l.
        let l = 7.0;
        for c in all().iter().filter(|c| c.kind == Kind::Tracked) {
            let big_l = c.track_contact_length_m.unwrap();
            let w = 1.0;
            let patch = if big_l <= l {
                w * (2.0 * l - big_l) / 8.0
            } else {
                w / big_l * l * l / 8.0
            };
            let xs = c.axle_positions_behind_front_m();
            let loads: Vec<(f64, f64)> = xs
                .iter()
                .map(|x| (*x, w / ROAD_WHEEL_STATIONS as f64))
                .collect();
            let m = ss_peak_moment(l, &loads);
            let ratio = m / patch;
            assert!(
                (1.0 - 1e-3..1.02).contains(&ratio),
                "{}: stations {m} vs patch {patch} ({ratio})",
                c.id
            );
        }
    }
}
