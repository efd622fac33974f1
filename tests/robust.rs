//! Robust verdicts (issue 26): the robust search (`plan::robust`) against independent solves of
//! points of the box.
//!
//! The search is checked from outside, never against its own numbers:
//! - every point sampled at random inside the box, solved as a whole plan at that point (its
//!   bounding cases and speed refinement), is no worse than the robust utilisation;
//! - a denser second method — the full grid of three levels of every two-sided input and both
//!   ends of the one-sided ones, each grid point a whole plan — finds no worse point;
//! - each tornado end is the crossing a client would submit with that input changed
//!   (`analysis.added_mass_coefficient`, an inline bridge's mass, …) at the speed the tornado
//!   names, solved on its own;
//! - a screened crossing's bound is above what the full search finds for it.
//!
//! The crossings use 1 m elements and 0.01 s steps (coarser than a permit's defaults, to keep
//! CI cheap: the search does not depend on the mesh).

use pontoon::plan::{self, Solved, robust};
use pontoon::request::parse_request;
use serde_json::{Value, json};

const COARSE: &str = r#"{"element_length_m": 1.0, "time_step_s": 0.01}"#;

fn planned(v: &Value) -> plan::Plan {
    plan::plan(&parse_request(&v.to_string()).unwrap()).unwrap()
}

/// The worst utilisation of the whole plan solved at point `p` (no search).
fn at_point(p: &plan::Plan, point: &[f64]) -> f64 {
    let s: Solved = plan::execute(&robust::plan_at(p, point), &Default::default()).unwrap();
    assert!(s.robust.is_none());
    s.governing().outcome.freeboard_utilisation
}

/// The hinged bridge near the limit: MLC 70T's vehicle at 65 t (a stated mass, so it may be
/// heavier or lighter than stated by the default tolerance) under `caution` — GO at the
/// nominal inputs and, searched, GO across the box; and the catalogue MLC 70T in a 1 m/s
/// current on the rigid bridge, far from it (screened).
fn near() -> Value {
    json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70T", "mass_t": 65}],
           "condition": "caution", "analysis": serde_json::from_str::<Value>(COARSE).unwrap()})
}

/// A tiny deterministic generator (xorshift64*), so the samples are the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Property: the robust utilisation is never below the utilisation of a point sampled inside
/// the box. Latin-hypercube samples (each input's range cut into n strata, one sample in each,
/// the strata shuffled per input), on the searched case near the limit and on a screened case
/// in a current.
#[test]
fn no_sampled_point_is_worse_than_the_robust_utilisation() {
    let cases = [
        near(),
        json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"vehicle_class": "MLC70T"}],
               "condition": "normal", "current": {"velocity_ms": 1.0},
               "analysis": serde_json::from_str::<Value>(COARSE).unwrap()}),
    ];
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for case in cases {
        let p = planned(&case);
        let solved = plan::execute(&p, &Default::default()).unwrap();
        let r = solved.robust.as_ref().expect("searched or screened");
        let b = &p.uncertainty;
        let n = 8;
        // One permutation of the strata per input.
        let strata: Vec<Vec<usize>> = b
            .inputs
            .iter()
            .map(|_| {
                let mut s: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    let j = (rng.next() * (i + 1) as f64) as usize;
                    s.swap(i, j);
                }
                s
            })
            .collect();
        for k in 0..n {
            let point: Vec<f64> = b
                .inputs
                .iter()
                .zip(&strata)
                .map(|(range, s)| {
                    let u = (s[k] as f64 + rng.next()) / n as f64;
                    range.min + u * (range.max - range.min)
                })
                .collect();
            let u = at_point(&p, &point);
            println!("{point:?}: {u:.4} (robust {:.4})", r.freeboard_utilisation);
            assert!(
                u <= r.freeboard_utilisation,
                "{case}: the sample {point:?} gives {u}, above the robust {}",
                r.freeboard_utilisation
            );
        }
    }
}

/// A denser second method on the searched case: the grid of three levels (both ends and the
/// nominal) of every two-sided input and the two ends of every one-sided one — 3³ × 2² = 108
/// points of the box, each a whole plan at that point — has no point worse than the robust
/// utilisation, and the search's worst corner is the grid's.
#[test]
fn a_dense_grid_finds_no_worse_point() {
    let p = planned(&near());
    let solved = plan::execute(&p, &Default::default()).unwrap();
    let r = solved.robust.as_ref().unwrap();
    assert!(!r.screened && r.search.is_some(), "{r:?}");
    let levels: Vec<Vec<f64>> = p
        .uncertainty
        .inputs
        .iter()
        .map(|x| {
            let mut l = vec![x.min, x.nominal, x.max];
            l.dedup();
            l
        })
        .collect();
    let mut grid: Vec<Vec<f64>> = vec![Vec::new()];
    for l in &levels {
        grid = grid
            .into_iter()
            .flat_map(|g| {
                l.iter().map(move |&x| {
                    let mut g = g.clone();
                    g.push(x);
                    g
                })
            })
            .collect();
    }
    assert_eq!(grid.len(), 3 * 3 * 3 * 2 * 2);
    let (mut worst, mut at) = (f64::NEG_INFINITY, Vec::new());
    for point in &grid {
        let u = at_point(&p, point);
        if u > worst {
            (worst, at) = (u, point.clone());
        }
    }
    println!(
        "grid worst {worst:.4} at {at:?}; robust {:.4} at {:?}",
        r.freeboard_utilisation, r.worst.inputs
    );
    assert!(
        worst <= r.freeboard_utilisation + 1e-12,
        "{worst} at {at:?}"
    );
    // The search's reported miss bound covers the difference (here none).
    let s = r.search.as_ref().unwrap();
    assert!(r.freeboard_utilisation - worst <= s.miss_bound + 1e-9);
}

/// Each tornado end is the crossing a client would submit with that one input changed, solved
/// on its own (`verify_envelope: false`) at the speed the tornado names: the added-mass
/// coefficient through `analysis` (the roll coefficient in proportion), the damping ratio
/// likewise, the water and the bridge's mass through an inline copy of the preset. The
/// vehicle's mass has no request field that keeps its springs (a class's `mass_t` re-tunes
/// them to its body frequency), so the lighter vehicle is built here from the resolved one —
/// every mass, inertia and axle load × the factor, springs and dampers as they are — and
/// solved by the solver directly.
#[test]
fn the_tornado_is_one_input_at_a_time() {
    let p = planned(&near());
    let solved = plan::execute(&p, &Default::default()).unwrap();
    let r = solved.robust.as_ref().unwrap();
    let gov = &solved.governing().case;
    let preset: Value =
        serde_json::to_value(pontoon::presets::bridge("ribbon-84-hinged-steel").unwrap()).unwrap();
    let c_m = p.requested().analysis.added_mass_coefficient;
    let c_i = p.requested().analysis.added_inertia_coefficient;
    for bar in &r.tornado {
        for end in [bar.low, bar.high].into_iter().flatten() {
            let speed = end.speed_kmh.unwrap();
            let mut analysis: Value = serde_json::from_str(COARSE).unwrap();
            let mut bridge = json!("ribbon-84-hinged-steel");
            let mass_t = 65.0;
            match bar.input.name() {
                "added_mass_coefficient" => {
                    analysis["added_mass_coefficient"] = json!(end.value);
                    analysis["added_inertia_coefficient"] = json!(c_i * end.value / c_m);
                }
                "damping_ratio" => analysis["damping_ratio"] = json!(end.value),
                "water_density_kg_m3" => {
                    let mut b = preset.clone();
                    b["water"] = json!({"density_kg_m3": end.value});
                    bridge = b;
                }
                "bridge_mass_scale" => {
                    let mut b = preset.clone();
                    b["mass_per_length_kg_m"] = json!(812.0 * end.value);
                    bridge = b;
                }
                "vehicle_mass_scale" => {
                    let mut sc = solved.governing().scenario.clone();
                    sc.speed_ms = speed / 3.6;
                    let k = end.value;
                    for v in &mut sc.vehicles {
                        v.body = match v.body {
                            pontoon::fem::model::Body::Rigid {
                                mass_kg,
                                pitch_inertia_kgm2,
                            } => pontoon::fem::model::Body::Rigid {
                                mass_kg: mass_kg * k,
                                pitch_inertia_kgm2: pitch_inertia_kgm2 * k,
                            },
                            other => panic!("a tracked class is a rigid body: {other:?}"),
                        };
                        for a in &mut v.axles {
                            a.unsprung_mass_kg *= k;
                            a.static_load_n *= k;
                        }
                    }
                    let o = pontoon::fem::assess(&sc, &Default::default()).unwrap();
                    assert!(
                        (o.freeboard_utilisation - end.freeboard_utilisation).abs() < 1e-9,
                        "vehicle mass × {k}: {} vs the tornado's {}",
                        o.freeboard_utilisation,
                        end.freeboard_utilisation
                    );
                    continue;
                }
                other => panic!("unexpected input {other}"),
            }
            let req = json!({"bridge": bridge, "vehicles": [{"vehicle_class": "MLC70T", "mass_t": mass_t}],
                             "speed_kmh": speed, "eccentricity_m": gov.eccentricity_m,
                             "verify_envelope": false, "analysis": analysis,
                             "uncertainty": {"nominal_only": true}});
            let one = planned(&req);
            let o = plan::execute(&one, &Default::default()).unwrap();
            let u = o.governing().outcome.freeboard_utilisation;
            assert!(
                (u - end.freeboard_utilisation).abs() < 1e-9,
                "{} = {}: {u} vs the tornado's {}",
                bar.input.name(),
                end.value,
                end.freeboard_utilisation
            );
        }
    }
    // Largest swing first.
    assert!(r.tornado.windows(2).all(|w| w[0].swing >= w[1].swing));
}

/// A screened crossing far from the limit (the catalogue MLC 40T under `normal` on the rigid
/// bridge, in still water and in a 1 m/s current): GO across the box from the tornado alone —
/// no corner searched, at most two solves per input beyond the nominal plan — and the screen's
/// bound is above what the full search of the same box finds (the search forced here by a
/// limit of 0.2, below the bound; the search's worst point is compared with the bound, not the
/// verdict).
#[test]
fn a_far_crossing_is_screened_cheaply_and_the_screen_is_above_the_search() {
    for current in [None, Some(1.0)] {
        let mut case = json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"vehicle_class": "MLC40T"}],
                              "condition": "normal",
                              "analysis": serde_json::from_str::<Value>(COARSE).unwrap()});
        if let Some(c) = current {
            case["current"] = json!({"velocity_ms": c});
        }
        let p = planned(&case);
        let solved = plan::execute(&p, &Default::default()).unwrap();
        let r = solved.robust.as_ref().unwrap();
        assert_eq!(r.verdict, robust::RobustVerdict::Go);
        assert!(r.screened && r.search.is_none(), "{r:?}");
        let inputs = p.uncertainty.varying().count();
        assert!(r.solves <= 2 * inputs, "{} solves", r.solves);
        let bound = r.screen_bound.unwrap();
        // The full search of the same box, forced by a limit below the bound.
        let mut strict = case.clone();
        strict["limits"] =
            json!({"freeboard_fraction": (bound - 0.001).max(r.nominal_utilisation + 1e-3)});
        let ps = planned(&strict);
        let full = plan::execute(&ps, &Default::default()).unwrap();
        let rs = full.robust.as_ref().unwrap();
        assert!(rs.search.is_some(), "{rs:?}");
        println!(
            "{current:?}: screened bound {bound:.4}, full search {:.4} ({} solves)",
            rs.freeboard_utilisation, rs.solves
        );
        assert!(
            rs.freeboard_utilisation <= bound,
            "{} > {bound}",
            rs.freeboard_utilisation
        );
    }
}
