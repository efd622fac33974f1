//! Capacity studies: the bridge's crossing card — which vehicle classes may cross under which
//! condition and current, how fast, and how close in a convoy.
//!
//! A study is many assessments of one bridge, each made by the one planner (`plan`): the
//! answer for a class at a speed is the planner's governing verdict of the assessment
//! `{bridge, vehicle_class, condition, speed_kmh, current}` — the same cases, refinement and
//! utilisation that `POST /v1/assessments` with that body gets. On top of those verdicts:
//!
//! - **highest permitted speed** ([`rule::highest_permitted`]): per class × condition ×
//!   current ("a line"), the largest speed of the study grid (`speed_step_kmh` up to
//!   `max_speed_kmh`, capped by the condition's own limit, the cap itself the last point)
//!   such that the assessment at it and at every lower grid speed is GO. Each assessment
//!   already covers the planner's 2.5 km/h grid below its speed and the peaks its refinement
//!   finds; requiring every lower study speed too makes a NO-GO anywhere below final.
//! - **pruning** ([`rule::next_speed`]): speeds are solved in ascending order and a line stops
//!   at its first NO-GO — no higher speed can be permitted by the rule above, so none is
//!   solved, and a speed that was not solved is never permitted. No other pruning: every
//!   class the study reports was solved.
//! - **convoys** (normal condition, `spacings_m`): at the class's permitted speed, spacings
//!   are solved largest first until the first NO-GO; the smallest spacing such that it and
//!   every larger grid spacing are GO is reported with the column's throughput.
//! - **the card** ([`card`]): per condition and current, the heaviest tracked and the
//!   heaviest wheeled class with a permitted speed.
//!
//! Pure: the crossing solve comes in as a callback ([`crate::plan::SolveCase`]), so the
//! service puts its outcome cache and the CLI its threads behind it; this module imports the
//! planner and below, never the service.
//!
//! Its files: `request` (the study request and its lines), `run` (a line through the
//! planner), `results` (class results, the card, the study's result and table), `admission`
//! (limits and counts before queueing), `rule` (the rules on solved steps).

mod admission;
mod request;
mod results;
pub mod rule;
mod run;

pub use admission::{admit, expected_cases};
pub use request::{
    DEFAULT_MAX_SPEED_KMH, DEFAULT_SPEED_STEP_KMH, Line, Study, StudyRequest, convoy_request,
    parse_study, speed_grid,
};
pub use results::{
    CardClass, CardEntry, ClassResult, ColumnResult, StudyResult, card, class_result, result, table,
};
pub use rule::Step;
pub use run::{
    AssessFn, Assessed, LineResult, NoMemo, SpeedPoint, StudyPermit, SummaryMemo, assess, curve,
    run_line,
};

#[cfg(test)]
mod tests {
    use super::*;
    use super::{admission::*, request::*};
    use crate::fem::Control;
    use crate::input::catalogue;
    use crate::input::conditions::Condition;

    use crate::input::request::ScenarioRequest;
    use crate::plan;

    fn study(extra: &str) -> Study {
        Study::new(
            &parse_study(&format!(r#"{{"bridge": "ribbon-84-hinged-steel"{extra}}}"#)).unwrap(),
        )
        .unwrap()
    }

    /// The grid up to each condition's cap (caution 12.9 km/h, risk 4.8 km/h: TM 5-5420-209-12
    /// via conditions), the cap itself the last point; the default card is the 32 catalogue
    /// classes × 3 conditions.
    #[test]
    fn lines_and_grids() {
        let s = study("");
        assert_eq!(s.lines.len(), catalogue::all().len() * 3);
        let grid = |c: Condition| {
            s.lines
                .iter()
                .find(|l| l.condition == c)
                .unwrap()
                .speeds_kmh
                .clone()
        };
        assert_eq!(grid(Condition::Risk), vec![2.5, 4.8]);
        assert_eq!(
            grid(Condition::Caution),
            vec![2.5, 5.0, 7.5, 10.0, 12.5, 12.9]
        );
        let n = grid(Condition::Normal);
        assert_eq!((n.len(), n[0], n[17]), (18, 2.5, 45.0));
        assert_eq!(speed_grid(4.0, 10.0), vec![4.0, 8.0, 10.0]);
        // The study's request is an ordinary assessment request.
        let line = &s.lines[0];
        let r = s.request(line, 7.5);
        assert_eq!(r.speed_kmh, Some(7.5));
        assert_eq!(r.condition, Some(Condition::Normal));
        assert!(r.current.is_none());
    }

    /// The issue's `pontoon card --bridge ribbon-84-hinged-steel --current 1.5` (the default
    /// card, 32 classes × 3 conditions, in a 1.5 m/s current) is admitted under the study
    /// limit, and so is the same card in four currents (issue 29: the request a planner makes
    /// before the river rises: 1.4·10¹³ work units with the robust search's bound); the limit
    /// still bounds a study: that card on a 0.003 s time step (4.0·10¹³) is refused. Each
    /// assessment is priced from its own plan: the 18-speed normal line's refinement bound is
    /// Σ over k = 2..18 of ⌈k/2⌉ × 11 solves per plan line (⌈k/2⌉ maxima, each 2·5 halvings of
    /// 2.5 km/h to 0.1 km/h and the vertex; one speed alone has no bracket) = 89 × 11, not
    /// 18 × the top's 9 × 11.
    #[test]
    fn the_default_card_in_a_current_is_admitted() {
        let lookup = |n: &str| crate::input::presets::bridge(n);
        assert!(admit(&study(r#", "currents_ms": [1.5]"#), &lookup).is_ok());
        let four = r#", "currents_ms": [0, 0.5, 1, 1.5]"#;
        assert!(admit(&study(four), &lookup).is_ok());
        let finer = admit(
            &study(&format!(r#"{four}, "analysis": {{"time_step_s": 0.003}}"#)),
            &lookup,
        )
        .unwrap_err();
        assert!(
            finer.errors[0].message.contains("max_work_units_per_study"),
            "{finer:?}"
        );
        let normal: usize = (2..=18).map(|k: usize| k.div_ceil(2) * 11).sum();
        assert_eq!(normal, 89 * 11);
        let s = study(r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"]"#);
        let line = &s.lines[0];
        let sum: usize = line
            .speeds_kmh
            .iter()
            .map(|&v| {
                plan::plan(&s.request(line, v))
                    .unwrap()
                    .max_refinement_solves()
            })
            .sum();
        // Per plan line: the normal condition's two lateral positions (±e) are two.
        assert_eq!(sum, 2 * normal);
    }

    /// The work bound covers every assessment a line can make, priced here independently
    /// (each assessment's own plan and `cost::estimate_with_refinement`, no reuse assumed):
    /// speeds off the 2.5 km/h lattice and below it (1 and 2 km/h: neither is a case of the
    /// top's plan but the 2 km/h one), and convoys at every spacing, the largest (1,000 m: the
    /// longest column) and at the line's slowest permitted speed as well as its top.
    #[test]
    fn the_work_bound_covers_every_assessment() {
        let lookup = |n: &str| crate::input::presets::bridge(n);
        let cost = |r: &ScenarioRequest| {
            let p = plan::plan_with(r, &lookup).unwrap();
            crate::cost::estimate_with_refinement(
                p.cases.iter().map(|(_, s)| s),
                &p.refinement_bound(),
                p.robust_bound(),
            )
            .work_units
        };
        let s = study(
            r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"], "max_speed_kmh": 2, "speed_step_kmh": 1, "spacings_m": [30.5, 1000]"#,
        );
        let line = &s.lines[0];
        assert_eq!(line.speeds_kmh, vec![1.0, 2.0]);
        let (_, work) = priced(&s, &lookup).unwrap();
        let speeds: f64 = [1.0, 2.0].iter().map(|&v| cost(&s.request(line, v))).sum();
        // Convoys at whichever speed is the highest permitted, at each spacing.
        let l = 84.0;
        let convoys = [1.0, 2.0]
            .iter()
            .map(|&v| {
                let explicit = plan::plan_with(&s.request(line, v), &lookup)
                    .unwrap()
                    .request;
                s.spacings_m
                    .iter()
                    .map(|&g| cost(&convoy_request(&explicit, l, g)))
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        assert!(speeds > 0.0 && convoys > 0.0);
        assert!(
            work >= speeds + convoys,
            "{work:e} < {speeds:e} + {convoys:e}"
        );
    }

    /// Every assessment a line makes passes the per-job limits before the study is queued,
    /// not only the top's: at a 5·10⁻⁵ s step the 84 m crossing at 2 km/h is about 3.4 M steps
    /// (under the 5 M per case), at 1 km/h about 6.8 M (over), so the study is refused, naming
    /// the 1 km/h assessment, instead of failing when its line reaches it. (Nominal inputs
    /// only: the robust search's solves would take the 2 km/h assessment over the work limit
    /// on their own.)
    #[test]
    fn a_lower_speed_over_the_job_limits_refuses_the_study() {
        let lookup = |n: &str| crate::input::presets::bridge(n);
        let top = study(
            r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"], "max_speed_kmh": 2, "speed_step_kmh": 2, "analysis": {"time_step_s": 5e-5}, "uncertainty": {"nominal_only": true}"#,
        );
        assert!(admit(&top, &lookup).is_ok());
        let s = study(
            r#", "vehicle_classes": ["MLC30T"], "conditions": ["normal"], "max_speed_kmh": 2, "speed_step_kmh": 1, "analysis": {"time_step_s": 5e-5}, "uncertainty": {"nominal_only": true}"#,
        );
        let e = admit(&s, &lookup).unwrap_err();
        assert!(e.errors[0].message.contains("at 1 km/h"), "{e:?}");
    }

    /// MLC 120 tracked is 4.27 m wide, wider than the SRB's 4.09 m roadway (catalogue and
    /// conditions), so `normal` refuses it before anything is solved: the study is admitted
    /// and reports it "not permitted" with the reason; a study of it alone is refused.
    #[test]
    fn a_class_refused_by_the_condition_is_not_permitted() {
        let lookup = |n: &str| crate::input::presets::bridge(n);
        let s = study(
            r#", "vehicle_classes": ["MLC120T", "MLC30T"], "conditions": ["normal"], "max_speed_kmh": 5"#,
        );
        assert!(admit(&s, &lookup).is_ok());
        let alone = study(r#", "vehicle_classes": ["MLC120T"], "conditions": ["normal"]"#);
        assert!(admit(&alone, &lookup).is_err());
        let line = &s.lines[0];
        let r = run_line(&s, line, &mut |req| {
            assess(req, &lookup, &Control::default(), &NoMemo, &mut |_, _| {
                panic!("a refused class is not solved")
            })
        })
        .unwrap();
        assert_eq!(r.steps.len(), 1, "the line stops at its refusal");
        let c = class_result(&s, line, &r);
        assert_eq!((c.max_speed_kmh, c.utilisation), (None, None));
        assert!(c.reason.contains("wider than"), "{}", c.reason);
        assert!(r.permits.is_empty());
    }

    #[test]
    fn bad_fields_are_named() {
        let bad = |body: &str| {
            Study::new(
                &parse_study(&format!(
                    r#"{{"bridge": "ribbon-84-hinged-steel", {body}}}"#
                ))
                .unwrap(),
            )
            .unwrap_err()
            .errors[0]
                .field
                .clone()
        };
        assert_eq!(
            bad(r#""vehicle_classes": ["MLC70T", "MLC999X"]"#),
            "vehicle_classes[1]"
        );
        assert_eq!(bad(r#""currents_ms": [0, 9]"#), "currents_ms[1]");
        assert_eq!(bad(r#""speed_step_kmh": 0.01"#), "speed_step_kmh");
        // The grid's first speed is the step: below 1 km/h no assessment would accept it.
        assert_eq!(bad(r#""speed_step_kmh": 0.5"#), "speed_step_kmh");
        assert_eq!(bad(r#""max_speed_kmh": 500"#), "max_speed_kmh");
        assert_eq!(bad(r#""spacings_m": [-1]"#), "spacings_m[0]");
        assert_eq!(
            bad(r#""conditions": ["risk"], "spacings_m": [30.5]"#),
            "spacings_m"
        );
        assert_eq!(
            parse_study(r#"{"bridge": "x", "speeds": 1}"#)
                .unwrap_err()
                .errors[0]
                .field,
            "speeds"
        );
    }
}
