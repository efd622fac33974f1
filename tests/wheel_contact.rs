//! Wheels that leave the deck (issue 10, part 4): the unilateral wheel–deck contact of the
//! coupled stepper against a closed-form free flight, and MLC 70W on the hinged bridge against
//! the independent model.

mod common;
use common::run;
use pontoon::fem::Verdict;
use pontoon::fem::banded::{SparseRow, SymBanded};
use pontoon::fem::integrator::newmark::CoupledStepper;
use pontoon::fem::integrator::wheels::Contact;
use pontoon::fem::model::vehicle::Column;
use pontoon::fem::model::{Axle, Body, Vehicle};
use serde_json::json;

const G: f64 = 9.81;

/// The sprung axle: body M on a spring k (no damper) over an unsprung mass μ.
const M: f64 = 9000.0;
const MU: f64 = 1000.0;
const K: f64 = 4.0e5;
/// The deck under the axle falls away with a constant downward acceleration A_C: a convex crest
/// of radius R taken at speed v has A_C = v²/R (7 m/s² is R = 11 m at 32 km/h).
const A_C: f64 = 7.0;

/// The closed form, written here from the equations of motion (c = 0, all from the static
/// equilibrium at t = 0, upward positive, P = (M + μ) g):
/// - in contact the wheel follows the deck, w = −A t²/2, and the body on its spring,
///   M ÿ = k (w − y), is y = w + (A/ω_b²)(1 − cos ω_b t), ω_b² = k/M; the contact force
///   F = P + μ ẅ − k (y − w) = P − μ A − M A (1 − cos ω_b t) reaches 0 at
///   cos ω_b t_s = 1 − (P − μ A)/(M A);
/// - in flight the centre of mass falls ballistically (z̈ = −g) and the spring's extension
///   r = w − y obeys r̈ = −P/μ − ω² r, ω² = k (M + μ)/(M μ), so w = z + M/(M + μ) r;
/// - it lands when w meets the deck, −A t²/2 again.
struct FreeFlight {
    t_lift: f64,
    t_land: f64,
    max_gap: f64,
    landing_speed: f64,
}

fn closed_form() -> FreeFlight {
    let p = (M + MU) * G;
    let wb = (K / M).sqrt();
    let t_lift = (1.0 - (p - MU * A_C) / (M * A_C)).acos() / wb;
    let (w0, wv0) = (-A_C * t_lift * t_lift / 2.0, -A_C * t_lift);
    let y0 = w0 + A_C / (wb * wb) * (1.0 - (wb * t_lift).cos());
    let yv0 = wv0 + A_C / wb * (wb * t_lift).sin();
    let (z0, zv0) = (
        (MU * w0 + M * y0) / (M + MU),
        (MU * wv0 + M * yv0) / (M + MU),
    );
    let w2 = K * (M + MU) / (M * MU);
    let om = w2.sqrt();
    let rp = -p / (MU * w2);
    let (r0, rv0) = (w0 - y0, wv0 - yv0);
    let w = |tau: f64| {
        let z = z0 + zv0 * tau - G * tau * tau / 2.0;
        let r = rp + (r0 - rp) * (om * tau).cos() + rv0 / om * (om * tau).sin();
        z + M / (M + MU) * r
    };
    let wv = |tau: f64| {
        let zv = zv0 - G * tau;
        let rv = -(r0 - rp) * om * (om * tau).sin() + rv0 * (om * tau).cos();
        zv + M / (M + MU) * rv
    };
    let deck = |t: f64| -A_C * t * t / 2.0;
    let gap = |tau: f64| w(tau) - deck(t_lift + tau);
    // The first return of the gap to zero: scan, then bisect.
    let (mut a, mut max_gap, dt) = (1e-6, 0.0_f64, 1e-5);
    while gap(a + dt) > 0.0 {
        a += dt;
        max_gap = max_gap.max(gap(a));
        assert!(a < 5.0, "no landing within 5 s");
    }
    let mut b = a + dt;
    for _ in 0..60 {
        let c = 0.5 * (a + b);
        if gap(c) > 0.0 { a = c } else { b = c }
    }
    let tau = 0.5 * (a + b);
    FreeFlight {
        t_lift,
        t_land: t_lift + tau,
        max_gap,
        landing_speed: -A_C * (t_lift + tau) - wv(tau),
    }
}

struct Stepped {
    t_lift: f64,
    t_land: f64,
    max_gap: f64,
    landing_speed: f64,
    landing_impulse: f64,
}

/// The same axle in the coupled stepper: the deck is one DOF of 10⁹ kg without stiffness,
/// driven down at A_C by an external force (the axle's forces change its acceleration by
/// 10⁻⁴ m/s²), so it is the prescribed rigid surface.
fn stepped(h: f64) -> Stepped {
    let md = 1.0e9;
    let mut k = SymBanded::zeros(1, 0);
    k.add(0, 0, 0.0);
    let mut m = SymBanded::zeros(1, 0);
    m.add(0, 0, md);
    let v = Vehicle {
        name: "axle".into(),
        body: Body::Bounce { mass_kg: M },
        axles: vec![Axle {
            offset_m: 0.0,
            unsprung_mass_kg: MU,
            stiffness_n_m: K,
            damping_ns_m: 0.0,
            static_load_n: (M + MU) * G,
        }],
        class_id: None,
        width_m: None,
    };
    let mut s = CoupledStepper::new(&m, &k, 0.0, 0.0, h, Column::new(&[v], 0.0)).unwrap();
    let mut row = SparseRow::default();
    row.push(0, 1.0);
    let ct = [Contact { axle: 0, row }];
    // The external force cancels the axle's static load and drives the deck at −A_C.
    let f = [-md * A_C + (M + MU) * G];
    s.a[0] = -A_C;
    let (mut t_lift, mut t_land, mut max_gap) = (None, None, 0.0_f64);
    let (mut landing_speed, mut landing_impulse) = (0.0, 0.0);
    let mut t = 0.0;
    while t_land.is_none() && t < 3.0 {
        s.step(&ct, Some(&f));
        t += h;
        let wh = s.wheels()[0];
        if wh.lifted {
            assert!(t_lift.is_none(), "lifted twice");
            t_lift = Some(t);
        }
        max_gap = max_gap.max(wh.gap);
        if let Some(l) = wh.landed {
            t_land = Some(t);
            (landing_speed, landing_impulse) = (l.speed_ms, l.impulse_ns);
        }
    }
    assert_eq!(s.unsettled_steps(), 0);
    Stepped {
        t_lift: t_lift.expect("lifts off"),
        t_land: t_land.expect("lands"),
        max_gap,
        landing_speed,
        landing_impulse,
    }
}

/// A sprung axle over a crest on a rigid deck: lift-off instant, airborne time, largest gap and
/// landing speed against the closed form above, at h and h/2 (the error halves or better: the
/// events are resolved to a step, the flight itself to second order).
#[test]
fn sprung_axle_over_a_crest_flies_as_the_closed_form() {
    let cf = closed_form();
    let p = (M + MU) * G;
    // The closed form's own numbers, printed for the record.
    println!(
        "closed form: lift-off {:.4} s, landing {:.4} s, airborne {:.4} s, gap {:.5} m, landing {:.4} m/s (P = {p:.0} N)",
        cf.t_lift,
        cf.t_land,
        cf.t_land - cf.t_lift,
        cf.max_gap,
        cf.landing_speed
    );
    let mut prev_err = f64::INFINITY;
    for h in [1e-3, 5e-4] {
        let s = stepped(h);
        println!(
            "h = {h}: lift-off {:.4} s, landing {:.4} s, gap {:.5} m, landing {:.4} m/s, {:.1} N·s",
            s.t_lift, s.t_land, s.max_gap, s.landing_speed, s.landing_impulse
        );
        // Events land on the step after they happen.
        assert!(
            (s.t_lift - cf.t_lift).abs() <= 1.01 * h,
            "lift-off {} vs {}",
            s.t_lift,
            cf.t_lift
        );
        assert!(
            (s.t_land - cf.t_land).abs() <= 2.01 * h,
            "landing {} vs {}",
            s.t_land,
            cf.t_land
        );
        assert!(
            (s.max_gap - cf.max_gap).abs() < 0.01 * cf.max_gap,
            "gap {} vs {}",
            s.max_gap,
            cf.max_gap
        );
        let err = (s.landing_speed - cf.landing_speed).abs();
        assert!(
            err < 0.03 * cf.landing_speed,
            "landing {} vs {}",
            s.landing_speed,
            cf.landing_speed
        );
        assert!(err < prev_err, "landing-speed error does not shrink with h");
        prev_err = err;
        assert!((s.landing_impulse - MU * s.landing_speed).abs() < 1e-9 * s.landing_impulse);
    }
}

/// MLC 70W on the hinged steel bridge at 10 km/h. Before the unilateral contact the model
/// refused it as "outside the model's validity: an axle would lose contact" (issue 10: minimum
/// contact force −13.7 kN at a freeboard utilisation of 0.66). The independent model of issue 10
/// (a 2-D finite-element bridge with the same no-tension buoyancy and unilateral rigid tyres,
/// the added mass kept on a dry hull) lets the third axle fly 0.2–0.8 s at a time, with gaps
/// ≤ 42 mm and landings ≤ 0.08 m/s, and finds utilisation ≈ 0.673, GO: compared here in that
/// model (`tyre: "rigid"`, `added_mass_when_dry: "kept"`). The time step halved moves the
/// deflection by less than 0.5 %.
#[test]
fn mlc70w_on_the_hinged_bridge_flies_and_is_go() {
    let case = json!({"bridge": "ribbon-84-hinged-steel", "vehicles": [{"vehicle_class": "MLC70W"}],
                      "speed_kmh": 10, "analysis": {"tyre": "rigid", "added_mass_when_dry": "kept"}});
    let o = run(case.clone());
    for s in &o.axle_separations {
        println!("{s:?}");
    }
    println!(
        "utilisation {:.4}, deflection {:.4} m, verdict {:?}: {}",
        o.freeboard_utilisation, o.max_deflection_m, o.verdict, o.verdict_reason
    );
    let mut half = case;
    half["analysis"]["time_step_s"] = json!(o.time_step_s.unwrap() / 2.0);
    let h = run(half);
    for s in &h.axle_separations {
        println!("dt/2 {s:?}");
    }
    println!(
        "dt/2: utilisation {:.4}, deflection {:.4} m",
        h.freeboard_utilisation, h.max_deflection_m
    );
    assert_eq!(o.verdict, Verdict::Go, "{}", o.verdict_reason);
    assert!((o.freeboard_utilisation - 0.673).abs() < 0.01 * 0.673);
    // The third axle flies (the independent model: 0.2–0.8 s, gap ≤ 42 mm, landing ≤ 0.08 m/s);
    // the airborne times are held to that range widened by 0.1 s (the two models' lift-off
    // and landing instants differ by their time steps and tyres).
    assert!(!o.axle_separations.is_empty() && !o.axle_separations_truncated);
    for s in &o.axle_separations {
        assert_eq!((s.vehicle, s.axle), (0, 2), "{s:?}");
        assert!((0.1..=0.9).contains(&s.duration_s), "{s:?}");
        assert!(s.max_gap_m > 0.0 && s.max_gap_m <= 0.042, "{s:?}");
        assert!(s.landing_speed_ms.is_some_and(|v| v <= 0.08), "{s:?}");
        assert!((0.0..=84.0).contains(&s.position_m), "{s:?}");
    }
    // Both tyre models side by side: the thesis' two-sided tyre, which holds the third axle on
    // the deck and so pulls it (issue 10: minimum contact force −13.7 kN), against the one-sided
    // contact. The independent model of issue 10 finds that letting the axle fly moves the
    // deflection by at most 0.3 %; the two-sided run is outside its own validity, never a GO.
    let b = run(json!({"bridge": "ribbon-84-hinged-steel",
        "vehicles": [{"vehicle_class": "MLC70W"}], "speed_kmh": 10,
        "analysis": {"wheel_contact": "bilateral", "tyre": "rigid", "added_mass_when_dry": "kept"}}));
    println!(
        "bilateral: utilisation {:.4}, deflection {:.4} m, min contact {:?} kN: {}",
        b.freeboard_utilisation, b.max_deflection_m, b.min_contact_force_kn, b.verdict_reason
    );
    assert!(b.axle_separations.is_empty());
    // The tyre pulls (issue 10 quotes −13.7 kN for the governing case of the caution
    // assessment, whose speed it does not give; here at 10 km/h it reaches about −71 kN).
    let pull = b.min_contact_force_kn.unwrap();
    assert!(pull < -10.0, "{pull} kN");
    assert_eq!(b.verdict, Verdict::NoGo, "{}", b.verdict_reason);
    assert!(b.verdict_reason.contains("would lose contact"));
    assert!(common::rel(o.max_deflection_m, b.max_deflection_m) <= 0.003);
    // Time-step convergence (the criterion for part 1, 0.5 %, applied here too).
    assert!(common::rel(h.max_deflection_m, o.max_deflection_m) < 0.005);
    assert!(common::rel(h.freeboard_utilisation, o.freeboard_utilisation) < 0.005);
    assert_eq!(h.axle_separations.len(), o.axle_separations.len());
    for (a, b) in o.axle_separations.iter().zip(&h.axle_separations) {
        let dt = o.time_step_s.unwrap();
        assert!((a.start_s - b.start_s).abs() <= 2.0 * dt, "{a:?} {b:?}");
        assert!(
            (a.duration_s - b.duration_s).abs() <= 2.0 * dt,
            "{a:?} {b:?}"
        );
        assert!(common::rel(b.max_gap_m, a.max_gap_m) < 0.05, "{a:?} {b:?}");
    }
}

/// A wheel on a compliant tyre landing on the deck, against two references outside the
/// stepper: a fourth-order Runge–Kutta integration (step 10⁻⁶ s) of the same one-sided tyre,
/// μ ẅ = −μ g + max(0, k_t (δ₀ + s(t) − w)), written here, and the closed form of an undamped
/// spring meeting a resting surface at speed v under a constant weight (energy:
/// F_peak = μ g + √((μ g)² + k_t μ v²)). The deck (one DOF of 10⁹ kg, no stiffness) drops away
/// at 3 g for 0.1 s and is stopped over the next 0.1 s; the wheel — an unsprung mass of 2 t on
/// a 25 mm tyre (k_t = μ g / 0.025 m), no suspension, no damping — leaves it, falls freely and
/// lands on it at rest at about 2.4 m/s. The stepper's peak tyre force converges to the
/// reference as the step shrinks (a rigid tyre's grows as 1/h instead), and the reference's
/// peak is the closed form's.
#[test]
fn a_landing_on_a_compliant_tyre_converges_to_the_closed_form() {
    use pontoon::fem::model::vehicle::AxleRt;
    let mu = 2000.0;
    let delta0 = 0.025;
    let kt = mu * G / delta0;
    let (acc, t1) = (3.0 * G, 0.1);
    // The deck's prescribed acceleration, position and velocity.
    let deck_a = |t: f64| {
        if t < t1 {
            -acc
        } else if t < 2.0 * t1 {
            acc
        } else {
            0.0
        }
    };
    let deck = |t: f64| {
        if t < t1 {
            (-acc * t * t / 2.0, -acc * t)
        } else if t < 2.0 * t1 {
            let tau = t - t1;
            (
                -acc * t1 * t1 / 2.0 - acc * t1 * tau + acc * tau * tau / 2.0,
                -acc * t1 + acc * tau,
            )
        } else {
            (-acc * t1 * t1, 0.0)
        }
    };
    let tyre = |w: f64, t: f64| (kt * (delta0 + deck(t).0 - w)).max(0.0);
    // Reference: RK4 of the wheel alone on the prescribed deck.
    let rhs = |t: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -G + tyre(x[0], t) / mu;
    };
    let (mut x, mut t, dt) = (vec![0.0, 0.0], 0.0, 1e-6);
    let (mut flew, mut v_land, mut peak) = (false, None, 0.0f64);
    while t < 0.6 {
        common::rk4(&mut x, t, dt, &rhs);
        t += dt;
        let f = tyre(x[0], t);
        if f == 0.0 && t < 2.0 * t1 {
            flew = true;
        }
        if flew && f > 0.0 && v_land.is_none() {
            v_land = Some(deck(t).1 - x[1]);
        }
        if v_land.is_some() {
            peak = peak.max(f);
            if f == 0.0 {
                break; // the first compression is over (the undamped tyre rebounds)
            }
        }
    }
    let v_land = v_land.expect("the reference lands");
    assert!(
        t > 2.0 * t1 && (2.0..3.0).contains(&v_land),
        "{t} s, {v_land} m/s"
    );
    let closed = mu * G + ((mu * G).powi(2) + kt * mu * v_land * v_land).sqrt();
    assert!(
        (peak / closed - 1.0).abs() < 1e-3,
        "RK4 {peak} N vs closed form {closed} N"
    );
    println!(
        "reference: lands at {v_land:.4} m/s, peak {:.1} kN",
        peak / 1e3
    );

    // The stepper, at three steps.
    let md = 1.0e9;
    let mut errors = Vec::new();
    for h in [1e-3, 5e-4, 2.5e-4] {
        let column = Column {
            axles: vec![AxleRt {
                vehicle: 0,
                behind_lead_m: 0.0,
                dof0: 0,
                g: [1.0, 0.0],
                ndof: 0,
                k: 0.0,
                c: 0.0,
                mu,
                p_static: mu * G,
                kt,
                ct: 0.0,
            }],
            body_mass: Vec::new(),
            vehicle_dofs: vec![(0, 0)],
            length_m: 0.0,
        };
        let mut k = SymBanded::zeros(1, 0);
        k.add(0, 0, 0.0);
        let mut m = SymBanded::zeros(1, 0);
        m.add(0, 0, md);
        let mut s = CoupledStepper::new(&m, &k, 0.0, 0.0, h, column).unwrap();
        let mut row = SparseRow::default();
        row.push(0, 1.0);
        let ct = [Contact { axle: 0, row }];
        let (mut t, mut landed, mut peak_s, mut speed) = (0.0, false, 0.0f64, 0.0);
        s.a[0] = deck_a(0.0);
        while t < 0.6 {
            // The external force drives the deck and carries the wheel's static load.
            let f = [md * deck_a(t + h) + mu * G];
            s.step(&ct, Some(&f));
            t += h;
            let wh = s.wheels()[0];
            if let Some(l) = wh.landed
                && !landed
            {
                landed = true;
                speed = l.speed_ms;
                assert_eq!(l.impulse_ns, 0.0, "a compliant tyre takes no impulse");
            }
            if landed {
                peak_s = peak_s.max(s.contact_force[0]);
                if wh.separated {
                    break;
                }
            }
        }
        assert!(landed, "h = {h}: no landing");
        println!(
            "h = {h}: lands at {speed:.4} m/s, peak {:.2} kN",
            peak_s / 1e3
        );
        assert!(
            (speed - v_land).abs() < 0.02 * v_land,
            "{speed} vs {v_land}"
        );
        errors.push((peak_s - peak).abs() / peak);
    }
    // Within 3 % at 1 ms (about 26 steps per period of the wheel on its tyre), and closer at
    // each finer step.
    assert!(errors[0] < 0.03, "{errors:?}");
    assert!(errors.windows(2).all(|e| e[1] < e[0]), "{errors:?}");
}

/// MLC 70W on the hinged steel bridge, by the physical limits (fem/verdict/wheels.rs): on its
/// compliant tyres the geometric hang of its third axle over the hinge kinks that made the
/// slow crossing NO-GO (issue 26: 11.8 mm above the deck for 1.24 s at 2.5 km/h on the thesis'
/// rigid tyre, beyond the former 1.0 s airborne limit) is taken up by the tyres' 25 mm static
/// deflection: at 2.5 and 5 km/h no axle leaves the deck. Where axles do fly (10 and 15 km/h:
/// short hops of millimetres) they land with a fraction of their static load and the vehicle
/// keeps about three quarters of its weight on the deck: every speed from 2.5 to 15 km/h is
/// GO, the slow crossing included.
#[test]
fn mlc70w_is_judged_by_what_a_flight_does() {
    for v in [2.5, 5.0, 10.0, 15.0] {
        let o = run(json!({"bridge": "ribbon-84-hinged-steel",
            "vehicles": [{"vehicle_class": "MLC70W"}], "speed_kmh": v}));
        println!(
            "{v} km/h: {:?} {:.3}, {} flights: {:?}",
            o.verdict,
            o.freeboard_utilisation,
            o.axle_separations.len(),
            o.axle_separations
                .iter()
                .map(|s| (s.distance_m, s.max_gap_m, s.landing_force_kn))
                .collect::<Vec<_>>()
        );
        assert_eq!(o.verdict, Verdict::Go, "{v} km/h: {}", o.verdict_reason);
        if v <= 5.0 {
            assert!(o.axle_separations.is_empty(), "{v} km/h");
        }
        for s in &o.axle_separations {
            assert!(s.max_gap_m < 0.075, "{s:?}");
            let f = s.landing_force_kn.unwrap();
            assert!(f < 1.33 * s.static_load_kn, "{s:?}");
        }
    }
}
