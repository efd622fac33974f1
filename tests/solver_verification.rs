//! The solver against closed forms and independent solutions written here (thesis Chapter 5).

mod common;
use common::{rel, rk4, run};
use serde_json::json;
use std::f64::consts::PI;

/// An inline simply supported beam without water. Its mass per length is given; the density
/// (concrete's, within the material range a bridge may have) only fills its default.
fn dry_beam(length: f64, e: f64, iz: f64, mass: f64) -> serde_json::Value {
    json!({"length_m": length, "width_m": 2.0, "depth_m": 1.0,
           "section": {"area_m2": 1.0, "iz_m4": iz, "iy_m4": iz, "j_m4": iz},
           "material": {"e_pa": e, "g_pa": e / 2.4, "density_kg_m3": 2400.0},
           "mass_per_length_kg_m": mass, "water": "none"})
}

/// Independent modal solution of a simply supported beam (N modes sin(nπx/L)) carrying rigid
/// bodies on springs (no unsprung mass, no damping): axles at x_j(t) = v t − b_j, body
/// displacement over axle j = z + θ·o_j, static loads P_j. Returns (t, mid-span deflection).
struct ModalBeam {
    l: f64,
    ei: f64,
    m: f64,
    modes: usize,
}

impl ModalBeam {
    fn omega(&self, n: usize) -> f64 {
        (n as f64 * PI / self.l).powi(2) * (self.ei / self.m).sqrt()
    }
    /// body: (mass, pitch inertia or 0 for bounce only); axles: (behind lead, offset, k, P).
    fn simulate(
        &self,
        v: f64,
        body: (f64, f64),
        axles: &[(f64, f64, f64, f64)],
        t_end: f64,
        dt: f64,
    ) -> Vec<(f64, f64)> {
        let nm = self.modes;
        let (mb, ib) = body;
        // State: q[nm], qd[nm], z, zd, th, thd.
        let mut s = vec![0.0; 2 * nm + 4];
        let rhs = |t: f64, s: &[f64], ds: &mut [f64]| {
            let w_at = |x: f64| -> f64 {
                if !(0.0..=self.l).contains(&x) {
                    return 0.0;
                }
                (0..nm)
                    .map(|n| s[n] * ((n + 1) as f64 * PI * x / self.l).sin())
                    .sum()
            };
            let (z, th) = (s[2 * nm], s[2 * nm + 2]);
            let mut fz = 0.0;
            let mut fth = 0.0;
            for n in 0..nm {
                ds[n] = s[nm + n];
                ds[nm + n] = -self.omega(n + 1).powi(2) * s[n];
            }
            for &(behind, off, k, p) in axles {
                let x = v * t - behind;
                let f = k * (z + th * off - w_at(x)); // spring extension force (pulls deck up)
                fz -= f;
                fth -= f * off;
                if (0.0..=self.l).contains(&x) {
                    let up = -p + f;
                    for n in 0..nm {
                        ds[nm + n] +=
                            2.0 / (self.m * self.l) * up * ((n + 1) as f64 * PI * x / self.l).sin();
                    }
                }
            }
            ds[2 * nm] = s[2 * nm + 1];
            ds[2 * nm + 1] = fz / mb;
            ds[2 * nm + 2] = s[2 * nm + 3];
            ds[2 * nm + 3] = if ib > 0.0 { fth / ib } else { 0.0 };
        };
        let mut out = Vec::new();
        let steps = (t_end / dt).round() as usize;
        for i in 0..steps {
            rk4(&mut s, i as f64 * dt, dt, &rhs);
            let mid: f64 = (0..nm)
                .map(|n| s[n] * ((n + 1) as f64 * PI / 2.0).sin())
                .sum();
            out.push(((i + 1) as f64 * dt, mid));
        }
        out
    }
}

fn compare_histories(fe: &pontoon::fem::Outcome, modal: &[(f64, f64)], dt: f64, tol: f64) {
    let peak = modal.iter().map(|p| p.1.abs()).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for (t, w) in fe
        .histories
        .t_s
        .iter()
        .zip(&fe.histories.midspan_deflection_m)
    {
        let k = ((t / dt).round() as usize).saturating_sub(1);
        if k >= modal.len() {
            break;
        }
        worst = worst.max((w - modal[k].1).abs());
    }
    eprintln!("history deviation {:.3} % of peak", 100.0 * worst / peak);
    assert!(
        worst < tol * peak,
        "worst deviation {worst:.3e} vs peak {peak:.3e}"
    );
}

/// Thesis §5.1 (Biggs 1964; Yang & Yau 1997): sprung mass 5750 kg, k = 1595 kN/m, at 27.78 m/s on a
/// 25 m simply supported beam (E = 2.87e9 Pa, I = 2.9 m⁴, m = 2303 kg/m; ω1 = 30.02 rad/s). The
/// mid-span history matches an independent 8-mode modal solution (RK4) to 2 % of its peak.
#[test]
fn biggs_sprung_mass_on_simple_beam() {
    let (l, e, i, m) = (25.0, 2.87e9, 2.9, 2303.0);
    let beam = ModalBeam {
        l,
        ei: e * i,
        m,
        modes: 8,
    };
    assert!(rel(beam.omega(1), 30.02) < 1e-3, "the thesis' ω1");
    let v = 27.78;
    let h = 0.0005;
    let fe = run(json!({"bridge": dry_beam(l, e, i, m),
        "vehicles": [{"model": "sprung", "sprung_mass_t": 5.75, "unsprung_mass_t": 0, "stiffness_kn_m": 1595, "damping_kns_m": 0}],
        "speed_kmh": v * 3.6, "analysis": {"damping_ratio": 0, "time_step_s": h, "tail_s": 0.3}}));
    let dt = 1e-5;
    let modal = beam.simulate(
        v,
        (5750.0, 0.0),
        &[(0.0, 0.0, 1595e3, 5750.0 * 9.81)],
        l / v + 0.3,
        dt,
    );
    compare_histories(&fe, &modal, dt, 0.02);
}

/// Thesis §5.2 (Yang & Wu 2001): rigid bar 540 t, 13,800 t·m², two springs of 41,350 kN/m, 17.5 m
/// apart, at 27.78 m/s on a 30 m beam (E = 2.943e10 Pa, I = 8.65 m⁴, m = 36 t/m). Mid-span history
/// against an independent 8-mode modal solution, to 2 % of its peak.
#[test]
fn yang_wu_two_axle_vehicle_on_simple_beam() {
    let (l, e, i, m) = (30.0, 2.943e10, 8.65, 36000.0);
    let beam = ModalBeam {
        l,
        ei: e * i,
        m,
        modes: 8,
    };
    let v = 27.78;
    let d = 17.5;
    let fe = run(json!({"bridge": dry_beam(l, e, i, m),
        "vehicles": [{"model": "rigid", "body_mass_t": 540, "pitch_inertia_tm2": 13800,
            "axles": [{"offset_m": d / 2.0, "unsprung_mass_t": 0, "stiffness_kn_m": 41350, "damping_kns_m": 0},
                      {"offset_m": -d / 2.0, "unsprung_mass_t": 0, "stiffness_kn_m": 41350, "damping_kns_m": 0}]}],
        "speed_kmh": v * 3.6, "analysis": {"damping_ratio": 0, "time_step_s": 0.0005, "tail_s": 0.3}}));
    let dt = 1e-5;
    let p = 540e3 * 9.81 / 2.0;
    let modal = beam.simulate(
        v,
        (540e3, 13800e3),
        &[(0.0, d / 2.0, 41350e3, p), (d, -d / 2.0, 41350e3, p)],
        (l + d) / v + 0.3,
        dt,
    );
    compare_histories(&fe, &modal, dt, 0.02);
}

/// Frýba (1972): a constant force crossing an undamped simply supported beam; the mid-span DAF
/// peaks at ≈ 1.73 near α = v/(2 f1 L) ≈ 0.62. Static reference P L³/(48 E I).
#[test]
fn fryba_moving_force_peak_daf() {
    let (l, e, i, m): (f64, f64, f64, f64) = (25.0, 2.87e9, 0.1, 2303.0);
    let f1 = (PI / l).powi(2) * (e * i / m).sqrt() / (2.0 * PI);
    let v = 0.62 * 2.0 * f1 * l;
    let o = run(
        json!({"bridge": dry_beam(l, e, i, m), "vehicles": [{"model": "force", "mass_t": 1}],
        "speed_kmh": v * 3.6, "analysis": {"damping_ratio": 0, "time_step_s": 0.001, "tail_s": 2.0}}),
    );
    let static_mid = 1000.0 * 9.81 * l.powi(3) / (48.0 * e * i);
    let peak = o
        .histories
        .midspan_deflection_m
        .iter()
        .map(|w| -w)
        .fold(0.0, f64::max);
    let daf = peak / static_mid;
    eprintln!("Frýba DAF {daf:.4}");
    assert!(rel(daf, 1.73) < 0.015, "DAF {daf}");
}

/// A simply supported beam on a Winkler foundation with added mass: ω_n² = (EI(nπ/L)⁴ + k)/(m + m_a)
/// with k = ρ_w g b and m_a = c_m π ρ_w (b/2)², n = 1…5, to 0.5 %.
#[test]
fn floating_beam_frequencies_match_closed_form() {
    let (l, b, ei, m, cm) = (84.0, 8.13, 2e11 * 0.015, 812.0, 1.2);
    let o = run(
        json!({"bridge": {"length_m": l, "width_m": b, "depth_m": 1.12,
            "section": {"area_m2": 0.103, "iz_m4": 0.015, "iy_m4": 0.048, "j_m4": 0.063},
            "material": "steel", "mass_per_length_kg_m": m},
        "vehicles": [{"model": "force", "mass_t": 1}], "mode": "static", "vehicle_positions_m": [42],
        "analysis": {"added_mass_coefficient": cm}}),
    );
    let k = 1000.0 * 9.81 * b;
    let ma = cm * PI * 1000.0 * (b / 2.0) * (b / 2.0);
    let vertical: Vec<f64> = o
        .frequencies_hz
        .iter()
        .filter(|f| f.kind == "vertical")
        .map(|f| f.frequency_hz)
        .collect();
    assert!(vertical.len() >= 5, "{vertical:?}");
    for n in 1..=5 {
        let w2 = (ei * (n as f64 * PI / l).powi(4) + k) / (m + ma);
        let f = w2.sqrt() / (2.0 * PI);
        assert!(
            rel(vertical[n - 1], f) < 0.005,
            "mode {n}: {} vs {f}",
            vertical[n - 1]
        );
    }
}

/// Halving the time step and halving the element length each change the peak deflection and the
/// peak moment by less than 1 % (reference case: rigid bridge, 50 t two-axle vehicle, 15 km/h).
#[test]
fn time_step_and_mesh_convergence() {
    let go = |analysis: serde_json::Value| {
        run(
            json!({"bridge": "ribbon-84-rigid-steel", "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
                   "speed_kmh": 15, "analysis": analysis}),
        )
    };
    let base = go(json!({}));
    let h = base.time_step_s.unwrap();
    let fine_t = go(json!({"time_step_s": h / 2.0}));
    let fine_x = go(json!({"element_length_m": 0.25}));
    for o in [&fine_t, &fine_x] {
        assert!(
            rel(o.max_deflection_m, base.max_deflection_m) < 0.01,
            "{} vs {}",
            o.max_deflection_m,
            base.max_deflection_m
        );
        assert!(
            rel(o.max_moment_knm, base.max_moment_knm) < 0.01,
            "{} vs {}",
            o.max_moment_knm,
            base.max_moment_knm
        );
    }
}

/// An eccentric load P at offset e on a dry shaft fixed against torsion at both shores: the
/// torque P·e splits equally between the two halves (closed form T = P·e/2 for a load at
/// mid-span), and heave is untouched by the offset (vertical and torsional DOFs are uncoupled
/// except through the load).
#[test]
fn eccentric_load_twists_the_deck() {
    let beam = dry_beam(20.0, 2e11, 0.01, 500.0);
    let run_e = |e: f64| {
        run(
            json!({"bridge": beam, "vehicles": [{"model": "force", "mass_t": 10}], "mode": "static",
                   "vehicle_positions_m": [10.0], "eccentricity_m": e}),
        )
    };
    let (centre, ecc, mirrored) = (run_e(0.0), run_e(0.8), run_e(-0.8));
    let p = 10_000.0 * 9.81;
    assert!(
        rel(ecc.max_torsion_knm, p * 0.8 / 2.0 / 1000.0) < 0.005,
        "{}",
        ecc.max_torsion_knm
    );
    assert!(rel(ecc.max_deflection_m, centre.max_deflection_m) < 1e-9);
    assert!(ecc.max_edge_deflection_m > centre.max_edge_deflection_m);
    assert!(rel(mirrored.max_edge_deflection_m, ecc.max_edge_deflection_m) < 1e-9);
}

/// The freeboard rule (total draft ≤ 80 % of the 1.12 m depth): a 300 t single axle on the
/// hinged bridge sinks the centre hinge far past 0.896 m — NO-GO with a negative margin — while
/// 50 t is a GO. The utilisation is the model's self-weight draft (thesis: 0.127 m) plus the
/// largest deflection (thesis: 0.514 m at the hinge), over the depth.
#[test]
fn freeboard_verdicts() {
    let go = run(
        json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"model": "force", "mass_t": 50}], "mode": "static", "vehicle_positions_m": [42]}),
    );
    assert_eq!(go.verdict, pontoon::fem::Verdict::Go);
    // 0.127 m self-weight + 0.514 m (thesis §4) at the hinge = 0.641 m of 1.12 m.
    assert!(
        rel(go.freeboard_utilisation, (0.127 + 0.514) / 1.12) < 0.01,
        "{}",
        go.freeboard_utilisation
    );
    let nogo = run(
        json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"model": "force", "mass_t": 300}], "mode": "static", "vehicle_positions_m": [42]}),
    );
    assert_eq!(nogo.verdict, pontoon::fem::Verdict::NoGo);
    assert!(nogo.freeboard_margin < 0.0);
    assert!((nogo.governing_position_m - 42.0).abs() < 1e-9);
}
