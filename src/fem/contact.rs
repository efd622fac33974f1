//! One-sided water contact as a model uncertainty: the added mass of hull out of the water.
//!
//! Whether the water that moves with a hull leaves it when the hull rises clear (`"removed"`,
//! the physical default, `fem/wetted.rs`) or stays (`"kept"`, the thesis' and earlier Pontoon's
//! model) is not validated against measurements, and on the hinged bridge it moves verdicts
//! both ways. Until a robust verdict treats it as an uncertainty, a crossing in which some hull
//! lifted out is solved with both choices and the worse one governs: its result is returned,
//! marked with which choice governed and both utilisations. A request that pins the choice
//! (`analysis.added_mass_when_dry`) or chose the linear water gets that solve alone, and
//! `permit::permit_obstacle` withholds the permit.

use super::analysis::PreparedBridge;
use super::buoyancy::Excursion;
use super::mesh::BridgeModel;
use super::model::{DryAddedMass, Scenario};
use super::result::{Outcome, Verdict, WaterState};
use super::{Control, SolveError};

type Solve = fn(&PreparedBridge, &Scenario, &Control, DryAddedMass) -> Result<Outcome, SolveError>;

/// The worse of two outcomes for the verdict: NO-GO before GO, then the higher utilisation
/// (a non-finite utilisation is the worst). `true` if `b` is worse than `a`.
pub fn worse_of(a: &Outcome, b: &Outcome) -> bool {
    let bad = |o: &Outcome| {
        (
            o.verdict == Verdict::NoGo,
            !o.freeboard_utilisation.is_finite(),
        )
    };
    match bad(b).cmp(&bad(a)) {
        std::cmp::Ordering::Greater => true,
        std::cmp::Ordering::Less => false,
        std::cmp::Ordering::Equal => b.freeboard_utilisation > a.freeboard_utilisation,
    }
}

/// Solve `s` as [`assess_prepared`](super::assess_prepared) documents.
pub fn assess_both(
    p: &PreparedBridge,
    s: &Scenario,
    ctl: &Control,
    solve: Solve,
) -> Result<Outcome, SolveError> {
    let first_choice = s
        .analysis
        .added_mass_when_dry
        .unwrap_or(DryAddedMass::Removed);
    let first = solve(p, s, ctl, first_choice)?;
    let needs_second = s.analysis.added_mass_when_dry.is_none()
        && first
            .added_mass_when_dry
            .as_ref()
            .is_some_and(|d| d.hull_dry);
    if !needs_second {
        return Ok(first);
    }
    // The second solve reports no progress (the first already ran to 1.0) but can be cancelled.
    let quiet = Control {
        progress: None,
        cancel: ctl.cancel,
    };
    let second = solve(p, s, &quiet, DryAddedMass::Kept)?;
    let (u_removed, u_kept) = (first.freeboard_utilisation, second.freeboard_utilisation);
    let (mut gov, other) = if worse_of(&first, &second) {
        (second, first)
    } else {
        (first, second)
    };
    let used = gov
        .added_mass_when_dry
        .as_ref()
        .map_or(
            "removed",
            |d| if d.used == "kept" { "kept" } else { "removed" },
        )
        .to_string();
    if let Some(d) = gov.added_mass_when_dry.as_mut() {
        d.governing = Some(used.clone());
        d.removed_utilisation = Some(u_removed);
        d.kept_utilisation = Some(u_kept);
    }
    gov.verdict_reason = format!(
        "{}; hull lifted out of the water: solved with its added mass removed ({:.1}%) and kept ({:.1}%), \"{used}\" governs",
        gov.verdict_reason,
        u_removed * 100.0,
        u_kept * 100.0
    );
    for w in other.warnings {
        if !gov.warnings.contains(&w) {
            gov.warnings.push(w);
        }
    }
    Ok(gov)
}

/// The range of validity of the water model (issue 10, part 2). Beyond it the reported
/// deflections are not physical and the verdict is NO-GO:
/// - the deck went under water anywhere (the hull displaces no more; water on the deck);
/// - the hull rose out of the water by more than its own depth (a bay standing a whole hull
///   height in the air: the hinges' and ramps' travel, and the small-rotation frame, are left
///   behind). Lesser lift is modelled (no buoyancy there) and only reported.
///
/// Returns the two states for the result and, when outside validity, why.
pub fn water_states(
    model: &BridgeModel,
    lifted: Option<Excursion>,
    submerged: Option<Excursion>,
    dynamic: bool,
) -> (Option<WaterState>, Option<WaterState>, Option<String>) {
    let depth = model.bridge.depth_m;
    let state = |x: Excursion, outside: bool| {
        let mid = |e: usize| model.elements[e].x0 + 0.5 * model.elements[e].length;
        WaterState {
            max_m: x.max_m,
            position_m: mid(x.element),
            time_s: dynamic.then_some(x.time_s),
            from_m: model.elements[x.first].x0,
            to_m: model.elements[x.last].x0 + model.elements[x.last].length,
            outside_validity: outside,
        }
    };
    let lifted = lifted.map(|x| state(x, x.max_m > depth));
    let submerged = submerged.map(|x| state(x, true));
    let mut why = Vec::new();
    let when = |w: &WaterState| {
        w.time_s
            .map_or(String::new(), |t| format!(", t = {t:.2} s"))
    };
    if let Some(w) = &submerged {
        why.push(format!(
            "the deck goes under water ({:.3} m below the surface at {:.1} m{}; {:.1}–{:.1} m): the reported deflections are outside the model's validity",
            w.max_m,
            w.position_m,
            when(w),
            w.from_m,
            w.to_m
        ));
    }
    if let Some(w) = lifted.as_ref().filter(|w| w.outside_validity) {
        why.push(format!(
            "the hull rises {:.3} m out of the water at {:.1} m{} — more than its {:.2} m depth: the reported deflections are outside the model's validity",
            w.max_m,
            w.position_m,
            when(w),
            depth
        ));
    }
    let why = (!why.is_empty()).then(|| why.join("; "));
    (lifted, submerged, why)
}
