//! Unit shaping at the solver's output edge: the recorders' SI envelopes and peaks become the
//! [`Outcome`] contract (kN, kN·m, t, km/h — units in every name), converted here once.

use crate::fem::model::element::dof;
use crate::fem::model::{Body, Mode as RunMode, Scenario, Vehicle};
use crate::fem::prepared::PreparedBridge;
use crate::fem::record::recorder::{self, Recorder};
use crate::fem::result::*;
use crate::fem::verdict::Freeboard;
use crate::fem::verdict::wheels::Separations;
use crate::fem::water::coupling::Water;

/// What the driver measured beside the recorders (SI).
pub(super) struct Run {
    pub time_step_s: Option<f64>,
    pub steps: usize,
    pub duration_s: Option<f64>,
    pub histories: Histories,
    pub placements: Vec<Placement>,
    pub max_vehicle_acceleration_ms2: Option<f64>,
    pub min_contact_force_n: Option<f64>,
    pub separations: Option<Separations>,
    pub warnings: Vec<String>,
}

/// The result of one crossing, in the contract's units.
pub(super) fn outcome(
    p: &PreparedBridge,
    s: &Scenario,
    fb: &Freeboard,
    dyn_rec: &Recorder,
    static_rec: &Recorder,
    water: Option<&Water>,
    run: Run,
) -> Outcome {
    let model = &p.model;
    let smax_d = static_rec.deflection().value;
    let smax_m = static_rec.moment().value / 1000.0;
    let ratio = |a: f64, b: f64| if b > 1e-12 { Some(a / b) } else { None };
    let vehicles = s.vehicles.iter().map(echo).collect();
    let dynamic = s.mode == RunMode::Dynamic;
    let rec_main = if dynamic { dyn_rec } else { static_rec };
    let t_of = |pk: &recorder::Peak| if dynamic { Some(pk.time_s) } else { None };
    Outcome {
        mode: if dynamic { "dynamic" } else { "static" }.into(),
        bridge: model.bridge.name.clone(),
        verdict: fb.verdict,
        freeboard_utilisation: fb.utilisation,
        freeboard_limit: fb.limit,
        freeboard_margin: fb.limit - fb.utilisation,
        governing_position_m: model.nodes_x[fb.governing_node],
        governing_time_s: fb.governing_time_s,
        verdict_reason: fb.reason.clone(),
        self_weight_draft_m: p.self_weight_draft_m,
        depth_m: model.bridge.depth_m,
        max_deflection_m: rec_main.deflection().value,
        max_deflection_position_m: model.nodes_x[rec_main.deflection().node],
        max_deflection_time_s: t_of(&rec_main.deflection()),
        static_max_deflection_m: smax_d,
        daf_deflection: if dynamic {
            ratio(dyn_rec.deflection().value, smax_d)
        } else {
            None
        },
        max_edge_deflection_m: rec_main.edge().value,
        max_moment_knm: rec_main.moment().value / 1000.0,
        max_moment_position_m: model.nodes_x[rec_main.moment().node],
        max_moment_time_s: t_of(&rec_main.moment()),
        static_max_moment_knm: smax_m,
        daf_moment: if dynamic {
            ratio(dyn_rec.moment().value / 1000.0, smax_m)
        } else {
            None
        },
        max_shear_kn: rec_main.shear() / 1000.0,
        max_torsion_knm: rec_main.torsion() / 1000.0,
        max_lateral_deflection_m: water.map_or(0.0, |w| w.rec.max_deflection()),
        max_lateral_moment_knm: water.map_or(0.0, |w| w.rec.max_moment() / 1000.0),
        max_lateral_shear_kn: water.map_or(0.0, |w| w.rec.max_shear() / 1000.0),
        lateral_envelope: water.map(|w| {
            let k = |v: &Vec<f64>| v.iter().map(|x| x / 1000.0).collect::<Vec<f64>>();
            LateralEnvelope {
                x_m: model.nodes_x.clone(),
                deflection_min_m: w.rec.defl_min.clone(),
                deflection_max_m: w.rec.defl_max.clone(),
                moment_min_knm: k(&w.rec.m_min),
                moment_max_knm: k(&w.rec.m_max),
                shear_min_kn: k(&w.rec.v_min),
                shear_max_kn: k(&w.rec.v_max),
            }
        }),
        current: water.map(|w| current_echo(p, w)),
        boats: water.map(boat_echoes).unwrap_or_default(),
        frequencies_hz: p.frequencies.clone(),
        damping: p.damping.clone(),
        max_vehicle_acceleration_ms2: run.max_vehicle_acceleration_ms2,
        min_contact_force_kn: run.min_contact_force_n.map(|f| f / 1000.0),
        speed_kmh: if dynamic {
            Some(s.speed_ms * 3.6)
        } else {
            None
        },
        spacing_m: s.spacing_m,
        eccentricity_m: s.eccentricity_m,
        time_step_s: run.time_step_s,
        steps: run.steps,
        duration_s: run.duration_s,
        vehicles,
        envelope: rec_main.envelope(model),
        static_envelope: static_rec.envelope(model),
        self_weight_deflection_m: (0..model.nodes_x.len())
            .map(|i| model.node_value(&p.self_weight, i, dof::UY))
            .collect(),
        histories: run.histories,
        placements: run.placements,
        added_mass_when_dry: None,
        max_hull_rise_m: 0.0,
        hull_lifted_out: None,
        deck_submerged: None,
        axle_separations_truncated: run.separations.as_ref().is_some_and(|s| s.truncated),
        axle_separations: run.separations.map(|s| s.list).unwrap_or_default(),
        warnings: run.warnings,
    }
}

fn current_echo(p: &PreparedBridge, w: &Water) -> CurrentEcho {
    let c = &w.current;
    CurrentEcho {
        velocity_ms: c.velocity_ms,
        profile: format!("{:?}", c.profile).to_lowercase(),
        channel_width_m: c.channel_width_m,
        drag_coefficient: c.drag_coefficient,
        friction_coefficient: c.friction_coefficient,
        friction_from_reynolds: c.friction_from_reynolds,
        x_m: p.model.nodes_x.clone(),
        velocity_profile_ms: w.dynamic.node_velocity.clone(),
    }
}

fn boat_echoes(w: &Water) -> Vec<BoatEcho> {
    w.boats
        .iter()
        .map(|(b, at)| BoatEcho {
            position_m: b.position_m,
            applied_at_m: *at,
            force_kn: b.force_n / 1000.0,
            optimised: w.optimised,
        })
        .collect()
}

/// One static placement's response, in the contract's units.
pub(super) fn placement(p: &PreparedBridge, leading_axle_m: f64, one: &Recorder) -> Placement {
    let x = &p.model.nodes_x;
    Placement {
        leading_axle_m,
        max_deflection_m: one.deflection().value,
        max_deflection_position_m: x[one.deflection().node],
        max_moment_knm: one.moment().value / 1000.0,
        max_moment_position_m: x[one.moment().node],
        max_edge_deflection_m: one.edge().value,
        x_m: x.clone(),
        deflection_m: one.defl_min.clone(),
        moment_knm: one.m_min.iter().map(|m| m / 1000.0).collect(),
    }
}

fn echo(v: &Vehicle) -> VehicleEcho {
    let (model, body, pitch) = match v.body {
        Body::None => ("force", 0.0, None),
        Body::Bounce { mass_kg } => ("sprung", mass_kg, None),
        Body::Rigid {
            mass_kg,
            pitch_inertia_kgm2,
        } => ("rigid", mass_kg, Some(pitch_inertia_kgm2 / 1000.0)),
    };
    VehicleEcho {
        name: v.name.clone(),
        vehicle_class: v.class_id.clone(),
        model: model.into(),
        total_mass_t: v.total_mass_kg() / 1000.0,
        body_mass_t: body / 1000.0,
        pitch_inertia_tm2: pitch,
        axles: v
            .axles
            .iter()
            .map(|a| AxleEcho {
                offset_m: a.offset_m,
                unsprung_mass_t: a.unsprung_mass_kg / 1000.0,
                stiffness_kn_m: a.stiffness_n_m / 1000.0,
                damping_kns_m: a.damping_ns_m / 1000.0,
                static_load_kn: a.static_load_n / 1000.0,
            })
            .collect(),
    }
}
