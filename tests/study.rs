//! Capacity studies on the hinged 84 m bridge (thesis Table 4.1, `ribbon-84-hinged-steel`),
//! through the library as `pontoon card` runs them. To keep CI cheap the studies are reduced
//! (two tracked classes, speeds 2.5 and 5 km/h, an analysis coarser than the permits'
//! defaults: 1 m elements, 0.01 s steps — no permits come from it, none are needed here).
//!
//! What must hold, whatever the numbers: a heavier tracked class never gets a higher permitted
//! speed (the MLC classes' axle loads grow with the class, STANAG 2021 via the catalogue); the
//! card's heaviest class under `risk` (centre line, one vehicle, ≤ 4.8 km/h — TM 5-5420-209-12)
//! is at least as heavy as under `normal`; a stronger current never raises a permitted speed
//! (it only adds load: the still-water cases are part of every assessment in a current). And
//! the study answers exactly what one assessment answers: the governing utilisation at the
//! permitted speed, re-solved here without the cache, is the study's.

use pontoon::conditions::Condition;
use pontoon::jobs::cache::Cache;
use pontoon::study::{self, Study, StudyResult};

fn lookup(name: &str) -> Option<pontoon::request::BridgeSpec> {
    pontoon::presets::bridge(name)
}

const COARSE: &str = r#""analysis": {"element_length_m": 1.0, "time_step_s": 0.01}"#;

/// The study and each line's expected crossings (`jobs::study::admit`).
fn study_of(body: &str) -> (Study, Vec<u64>) {
    let req = study::parse_study(&format!(
        r#"{{"bridge": "ribbon-84-hinged-steel", "vehicle_classes": ["MLC30T", "MLC70T"],
             "speed_step_kmh": 2.5, "max_speed_kmh": 5, {COARSE}, {body}}}"#
    ))
    .unwrap();
    pontoon::jobs::study::admit(&req, &lookup).unwrap()
}

/// `pontoon card`'s run of a study on 2 workers through `cache`.
fn run(study: &Study, expected: &[u64], cache: &Cache) -> StudyResult {
    pontoon::jobs::study::run_local(study, expected, &lookup, 2, cache, &|_, _| {}).unwrap()
}

fn speed(r: &StudyResult, class: &str, c: Condition, current: f64) -> Option<f64> {
    r.classes
        .iter()
        .find(|x| x.vehicle_class == class && x.condition == c && x.current_ms == current)
        .unwrap_or_else(|| panic!("{class} {c:?} {current}"))
        .max_speed_kmh
}

#[test]
fn hinged_card_properties_and_agreement_with_one_assessment() {
    // Normal and risk in still water; risk in still water and a 1.5 m/s current (the
    // risk/still-water lines are shared through the cache).
    let (conditions, conditions_expected) = study_of(r#""conditions": ["normal", "risk"]"#);
    let (currents, currents_expected) =
        study_of(r#""conditions": ["risk"], "currents_ms": [0, 1.5]"#);
    assert_eq!((conditions.lines.len(), currents.lines.len()), (4, 4));
    let cache = Cache::memory();
    let r = run(&conditions, &conditions_expected, &cache);
    print!("{}", study::table(&r));
    let rc = run(&currents, &currents_expected, &cache);
    print!("{}", study::table(&rc));

    for c in [Condition::Normal, Condition::Risk] {
        // Heavier tracked → lower or equal permitted speed ("not permitted" is lowest).
        let light = speed(&r, "MLC30T", c, 0.0).unwrap_or(0.0);
        let heavy = speed(&r, "MLC70T", c, 0.0).unwrap_or(0.0);
        assert!(heavy <= light, "{c:?}: MLC70T {heavy} > MLC30T {light}");
    }
    // Risk's heaviest tracked ≥ normal's heaviest tracked.
    let row = |c: Condition| r.card.iter().find(|e| e.condition == c).unwrap().clone();
    let mlc = |x: &Option<study::CardClass>| x.as_ref().map_or(0, |c| c.mlc);
    let (n, k) = (row(Condition::Normal), row(Condition::Risk));
    assert!(
        mlc(&k.heaviest_tracked) >= mlc(&n.heaviest_tracked),
        "{n:?} {k:?}"
    );
    // A stronger current never raises a permitted speed.
    for class in ["MLC30T", "MLC70T"] {
        let still = speed(&rc, class, Condition::Risk, 0.0).unwrap_or(0.0);
        let with = speed(&rc, class, Condition::Risk, 1.5).unwrap_or(0.0);
        assert!(
            with <= still,
            "{class}: {with} km/h in 1.5 m/s > {still} in still water"
        );
    }
    // A permitted speed rests on a solved GO: its governing utilisation is within the
    // freeboard limit (80 % of the depth, the default and the permit limit: docs/scenario.md).
    for x in r
        .classes
        .iter()
        .chain(&rc.classes)
        .filter(|x| x.max_speed_kmh.is_some())
    {
        assert!(x.utilisation.is_some_and(|u| u <= 0.8), "{x:?}");
    }

    // The study's answer is one assessment's: re-plan and re-solve MLC70T under risk at its
    // permitted speed with the solver itself (no cache) through `pontoon assess`'s path.
    let x = r
        .classes
        .iter()
        .find(|x| x.vehicle_class == "MLC70T" && x.condition == Condition::Risk)
        .unwrap();
    let v = x
        .max_speed_kmh
        .expect("MLC 70 tracked crosses the hinged bridge under risk");
    let req = pontoon::request::parse_request(&format!(
        r#"{{"bridge": "ribbon-84-hinged-steel", "vehicles": [{{"vehicle_class": "MLC70T"}}],
             "condition": "risk", "speed_kmh": {v}, {COARSE}}}"#
    ))
    .unwrap();
    let plan = pontoon::plan::plan(&req).unwrap();
    let solved = pontoon::plan::execute(&plan, &Default::default()).unwrap();
    let summary = pontoon::plan::summarise(&plan, &solved);
    assert_eq!(summary.verdict, pontoon::fem::Verdict::Go);
    // The card's utilisation is the robust one the verdict rests on.
    assert_eq!(Some(summary.robust_utilisation()), x.utilisation);
    assert_eq!(summary.governing_case.label, x.governing_case);

    // Repeating a study reuses every crossing: nothing is solved again. Every assessment is
    // answered by the summary memo (the same plan under the same solver build), and its
    // crossings count as reused: as many as the first run solved and reused together.
    let (solved_once, reused_before) = cache.counts();
    let memo_before = cache.memo_hits.load(std::sync::atomic::Ordering::Relaxed);
    let again = run(&conditions, &conditions_expected, &cache);
    assert_eq!(cache.counts().0, solved_once, "a repeat solves nothing");
    assert_eq!(again.classes, r.classes);
    let assessments: usize = r.classes.iter().map(|c| c.assessments).sum();
    let memo = cache.memo_hits.load(std::sync::atomic::Ordering::Relaxed) - memo_before;
    assert_eq!(memo as usize, assessments, "every assessment from the memo");
    assert_eq!(
        cache.counts().1 - reused_before,
        r.cases_solved + r.cases_reused
    );
}
