//! The added mass of hull out of the water, decided by evidence (issue 31; docs/scenario.md,
//! *Water contact*).
//!
//! Two models were solved side by side: the added mass *removed* where the hull is out of the
//! water and brought up to speed again on re-entry (`fem/water/wetted.rs`), and *kept* on a hull in
//! the air (the thesis' model, which never lets the hull leave the water). These tests check
//! each against physics that does not share the stepper's assumptions:
//!
//! 1. Water entry of a flat-bottomed section (von Kármán 1929, the momentum approach; Wagner
//!    1932, the wetted width of a wedge): whatever the deadrise, the water a section sets
//!    moving as it enters takes the momentum of the full added mass, m_a·V; for a flat bottom
//!    the wetting time goes to zero, so the entry is an impulse. "Removed" applies that
//!    impulse; "kept" applies none.
//! 2. Energy through a lift-off and re-entry of a floating section (closed form, piecewise):
//!    in the air the only force on the hull is its weight, so it decelerates at g (Newton's
//!    second law with no water to push). "Removed" does; "kept" decelerates at g·m/(m + m_a),
//!    about g/76 for the ribbon bridge's section, so a hull that leaves at a few cm/s rises as
//!    if it carried 61 t of water per metre into the air — the kept model's "hull 1.37 m out of
//!    the water" in columns.
//!
//! So "kept" is excluded (it leaves the worst-of-both rule and the uncertainty box), and the
//! stepper is held to the "removed" closed forms here.

use pontoon::fem::banded::SymBanded;
use pontoon::fem::integrator::newmark::CoupledStepper;
use pontoon::fem::model::G;
use pontoon::fem::model::element::added_mass_coefficient_for;
use pontoon::fem::model::vehicle::Column;

/// The ribbon bridge's section per metre of length (thesis Table 4.1): steel 812 kg/m, width
/// 8.13 m, depth 1.12 m, fresh water; heave added mass c_m·π·ρ·(b/2)² with DNV-RP-C205's c_m
/// for b/d = 7.26 (reference README item 4), buoyancy stiffness ρ·g·b.
struct Section {
    m: f64,
    m_a: f64,
    k: f64,
}

fn ribbon_section() -> Section {
    let (rho, b, d) = (1000.0, 8.13, 1.12);
    let c_m = added_mass_coefficient_for(b / d);
    Section {
        m: 812.0,
        m_a: c_m * std::f64::consts::PI * rho * (b / 2.0f64).powi(2),
        k: rho * G * b,
    }
}

fn one_dof(mass: f64) -> SymBanded {
    let mut m = SymBanded::zeros(1, 0);
    m.add(0, 0, mass);
    m
}

/// Wagner's flat-plate water entry as the limit of a wedge: for deadrise β entering at constant
/// speed V the wetted half-width grows as c(t) = (π/2)·V·t / tan β (Wagner 1932), and the force
/// is von Kármán's F = d/dt (m_a(c)·V), m_a(c) = ρ·π·c²/2 (a plate of half-width c on the free
/// surface). Integrated here numerically (not from the closed form): the impulse to full wetting
/// of the half-beam B is m_a(B)·V for every β, while the wetting time (2/π)·B·tan β / V goes to
/// zero — a flat bottom's entry is an impulse of the full added mass times the speed. Pontoon's
/// re-entry (`CoupledStepper::change_mass`, used by "removed") gives a free section exactly the
/// velocity that impulse leaves, V' = m·V/(m + m_a) (momentum); "kept" keeps V.
#[test]
fn a_flat_section_entering_the_water_takes_the_momentum_of_its_added_mass() {
    let (rho, half_beam, v) = (1000.0, 8.13 / 2.0, 0.5);
    let m_a_full = rho * std::f64::consts::PI * half_beam * half_beam / 2.0;
    let mut durations = Vec::new();
    for beta_deg in [10.0f64, 3.0, 1.0, 0.3] {
        let tan_b = beta_deg.to_radians().tan();
        let t_wet = 2.0 / std::f64::consts::PI * half_beam * tan_b / v;
        let n = 20_000;
        let dt = t_wet / n as f64;
        let force = |t: f64| {
            let c = std::f64::consts::FRAC_PI_2 * v * t / tan_b;
            let dc_dt = std::f64::consts::FRAC_PI_2 * v / tan_b;
            // d/dt (ρ π c² / 2 · V) at constant V.
            rho * std::f64::consts::PI * c * dc_dt * v
        };
        let impulse: f64 = (0..n)
            .map(|i| 0.5 * (force(i as f64 * dt) + force((i + 1) as f64 * dt)) * dt)
            .sum();
        assert!(
            (impulse / (m_a_full * v) - 1.0).abs() < 1e-6,
            "β = {beta_deg}°: impulse {impulse} vs m_a·V {}",
            m_a_full * v
        );
        durations.push(t_wet);
    }
    // The wetting time shrinks with tan β: at 0.3° it is under 0.03 s, under a hundredth of
    // the loaded bridge's first vertical period (about 5 s at 0.19 Hz, reference README item 4).
    assert!(durations.windows(2).all(|w| w[1] < w[0]));
    assert!(durations[3] < 0.03, "{durations:?}");

    // The stepper's re-entry for a free section of the ribbon bridge (no spring): the impulse
    // leaves V' = m·V/(m + m_a), within the velocity the step's own integration moves it.
    let s = ribbon_section();
    let h = 1e-3;
    let mut k0 = SymBanded::zeros(1, 0);
    k0.add(0, 0, 0.0);
    let mut st = CoupledStepper::new(&one_dof(s.m), &k0, 0.0, 0.0, h, Column::new(&[], 0.0))
        .expect("a free mass steps");
    st.v[0] = -v;
    st.step(&[], None);
    assert!((st.v[0] + v).abs() < 1e-12, "no force: the speed is kept");
    st.change_mass(&one_dof(s.m + s.m_a), &[s.m_a]).unwrap();
    st.step(&[], None);
    st.step(&[], None);
    let v_after = -s.m * v / (s.m + s.m_a);
    assert!(
        (st.v[0] - v_after).abs() < 1e-9 * v,
        "{} vs {v_after}",
        st.v[0]
    );
    // The water took the momentum m_a·|V'|, what the momentum theory gives a section that
    // enters at V' and stays at it.
    let water = s.m_a * v_after.abs();
    assert!((s.m * (v - v_after.abs()) - water).abs() < 1e-9 * s.m * v);
}

/// A floating section of the ribbon bridge launched upward from its equilibrium fast enough to
/// leave the water, against the closed form of each model (z measured up from equilibrium;
/// draft d = m·g/k, the hull bottom reaches the surface at z = d):
/// - in the water, (m + m_a)·z″ = −k·z: it leaves at V_e = √(V0² − ω²·d²), ω² = k/(m + m_a);
/// - in the air, "removed": m·z″ = −m·g, apex d + V_e²/(2g), flight time 2·V_e/g; re-entry at
///   V_e takes the water's momentum, V⁺ = m·V_e/(m + m_a), and the energy ½·V_e²·m·m_a/(m + m_a)
///   (what a perfectly inelastic impact loses). The energy ledger: at exit the water keeps its
///   own kinetic energy ½·m_a·V_e² (it goes on moving up and falls back: waves), the flight
///   keeps the hull's, the re-entry loses the impact's;
/// - in the air, "kept": (m + m_a)·z″ = −m·g, apex d + V_e²·(m + m_a)/(2·m·g), flight time
///   2·V_e·(m + m_a)/(m·g), no loss: a body with nothing around it but air that does not fall
///   at g.
///
/// The stepper runs the "removed" model as the solver does (buoyancy taken away above the
/// waterline by an explicit correction load from the state at the start of the step, the dry
/// section's added mass removed and restored with `change_mass`) and is held to its closed
/// form; the "kept" closed form's apex is 76 times higher.
#[test]
fn a_hull_in_the_air_falls_at_g_and_pays_the_water_on_re_entry() {
    let s = ribbon_section();
    let d = s.m * G / s.k;
    let w2 = s.k / (s.m + s.m_a);
    // Leaves the water at 0.3 m/s.
    let v_e = 0.3;
    let v0 = (v_e * v_e + w2 * d * d).sqrt();
    let apex_removed = d + v_e * v_e / (2.0 * G);
    let apex_kept = d + v_e * v_e * (s.m + s.m_a) / (2.0 * s.m * G);
    let flight_removed = 2.0 * v_e / G;
    let v_plus = s.m * v_e / (s.m + s.m_a);
    let loss = 0.5 * v_e * v_e * s.m * s.m_a / (s.m + s.m_a);
    let left_with_the_water = 0.5 * s.m_a * v_e * v_e;
    // The kept model's hull rises 76 times as high: 0.35 m against 4.6 mm above the water.
    let ratio = (apex_kept - d) / (apex_removed - d);
    assert!(
        (ratio - (s.m + s.m_a) / s.m).abs() < 1e-9 && ratio > 70.0,
        "{ratio}"
    );

    let h = 1e-4;
    let mut k = SymBanded::zeros(1, 0);
    k.add(0, 0, s.k);
    let mut st = CoupledStepper::new(
        &one_dof(s.m + s.m_a),
        &k,
        0.0,
        0.0,
        h,
        Column::new(&[], 0.0),
    )
    .unwrap();
    st.v[0] = v0;
    let energy = |st: &CoupledStepper, mass: f64| {
        // Kinetic energy of the moving mass, the water's potential (buoyancy) while submerged,
        // the weight's potential above the waterline.
        let z = st.d[0];
        let pot = if z <= d {
            0.5 * s.k * z * z
        } else {
            0.5 * s.k * d * d + s.m * G * (z - d)
        };
        0.5 * mass * st.v[0] * st.v[0] + pot
    };
    let e0 = energy(&st, s.m + s.m_a);
    let (mut dry, mut apex, mut t, mut t_exit, mut t_entry) = (false, 0.0f64, 0.0, None, None);
    let mut after = None;
    let mut f = [0.0];
    for _ in 0..200_000 {
        let z = st.d[0];
        // The solver's lift-off: above the waterline the spring's pull k·(z − d) is cancelled
        // by an explicit correction load (the state at the start of the step).
        f[0] = if z > d { s.k * (z - d) } else { 0.0 };
        let now_dry = z > d;
        if now_dry != dry {
            if now_dry {
                t_exit = Some(t);
                st.change_mass(&one_dof(s.m), &[0.0]).unwrap();
            } else {
                t_entry = Some(t);
                let v_in = st.v[0];
                st.change_mass(&one_dof(s.m + s.m_a), &[s.m_a]).unwrap();
                after = Some((v_in, 0usize));
            }
            dry = now_dry;
        }
        st.step(&[], Some(&f));
        t += h;
        apex = apex.max(st.d[0]);
        if let Some((v_in, n)) = after.as_mut() {
            *n += 1;
            if *n == 2 {
                let v_out = st.v[0];
                let e1 = energy(&st, s.m + s.m_a);
                // Re-entry: the water's momentum (V⁺ = m·V_e/(m + m_a)) and the impact's loss.
                assert!((v_in.abs() - v_e).abs() < 0.01 * v_e, "entry at {v_in}");
                assert!(
                    (v_out.abs() - v_plus).abs() < 0.02 * v_plus,
                    "{v_out} vs {v_plus}"
                );
                assert!(
                    ((e0 - e1) - (left_with_the_water + loss)).abs() < 0.03 * loss,
                    "lost {} vs {} + {loss}",
                    e0 - e1,
                    left_with_the_water
                );
                break;
            }
        }
    }
    let (t_exit, t_entry) = (t_exit.expect("left the water"), t_entry.expect("came back"));
    assert!(
        ((t_entry - t_exit) - flight_removed).abs() < 0.02 * flight_removed,
        "flight {} s vs {flight_removed} s",
        t_entry - t_exit
    );
    assert!(
        ((apex - d) - (apex_removed - d)).abs() < 0.03 * (apex_removed - d),
        "apex {} m above the water vs {} m",
        apex - d,
        apex_removed - d
    );
    assert!(apex < apex_kept - 0.3, "{apex} vs kept {apex_kept}");
}
