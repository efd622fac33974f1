//! The rules a capacity study answers with, on already solved steps: the highest permitted
//! speed ("every speed up to it is GO"), the smallest permitted convoy spacing ("it and every
//! larger grid spacing are GO"), the card's heaviest class, the column's throughput.
//!
//! Pure and small, so a synthetic response can test each rule and the pruning beside it.

use serde::{Deserialize, Serialize};

use crate::plan::cases::TOLERANCE;

/// One assessment a study made: a speed (and, for convoys, a spacing) and its verdict.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    pub speed_kmh: f64,
    /// Clear gap of the convoy assessed [m]; `None`: the vehicle alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing_m: Option<f64>,
    pub go: bool,
    /// The governing freeboard utilisation of the assessment (the planner's); `None` when the
    /// assessment was refused before solving (the class may not cross under the condition) or
    /// the value is not finite.
    pub utilisation: Option<f64>,
    pub daf_deflection: Option<f64>,
    /// Label of the planner's governing case.
    pub governing_case: String,
    /// The planner's verdict reason.
    pub reason: String,
    /// A NO-GO (not robust): the robust verdict that cut the line, with its worst point and
    /// tornado (the card page draws it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_robust: Option<Box<crate::plan::robust::Robust>>,
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOLERANCE
}

/// Index into `grid` (ascending speeds) of the highest permitted speed: the largest `k` such
/// that every `grid[..=k]` was solved and GO. A grid speed without a step (pruned, never
/// solved) ends the run like a NO-GO, so an unsolved speed is never permitted, and neither is
/// any speed above it.
pub fn highest_permitted(grid: &[f64], steps: &[Step]) -> Option<usize> {
    let mut best = None;
    for (k, &v) in grid.iter().enumerate() {
        match steps
            .iter()
            .find(|s| s.spacing_m.is_none() && same(s.speed_kmh, v))
        {
            Some(s) if s.go => best = Some(k),
            _ => break,
        }
    }
    best
}

/// The next speed to solve along `grid` given the steps so far: the lowest grid speed not yet
/// solved, unless a solved speed is NO-GO (pruning: once a speed fails, no higher speed can be
/// permitted by [`highest_permitted`], so none is solved).
pub fn next_speed(grid: &[f64], steps: &[Step]) -> Option<f64> {
    for &v in grid {
        match steps
            .iter()
            .find(|s| s.spacing_m.is_none() && same(s.speed_kmh, v))
        {
            Some(s) if s.go => continue,
            Some(_) => return None,
            None => return Some(v),
        }
    }
    None
}

/// Index into `spacings` (ascending) of the smallest permitted spacing: the smallest `k` such
/// that every `spacings[k..]` was solved (at `speed_kmh`) and GO.
pub fn smallest_permitted_spacing(
    spacings: &[f64],
    speed_kmh: f64,
    steps: &[Step],
) -> Option<usize> {
    let mut best = None;
    for (k, &s) in spacings.iter().enumerate().rev() {
        match steps
            .iter()
            .find(|x| x.spacing_m.is_some_and(|m| same(m, s)) && same(x.speed_kmh, speed_kmh))
        {
            Some(x) if x.go => best = Some(k),
            _ => break,
        }
    }
    best
}

/// The next spacing to solve, largest first, stopping at the first NO-GO (a smaller spacing
/// cannot be permitted by [`smallest_permitted_spacing`] once a larger one fails).
pub fn next_spacing(spacings: &[f64], speed_kmh: f64, steps: &[Step]) -> Option<f64> {
    for &s in spacings.iter().rev() {
        match steps
            .iter()
            .find(|x| x.spacing_m.is_some_and(|m| same(m, s)) && same(x.speed_kmh, speed_kmh))
        {
            Some(x) if x.go => continue,
            Some(_) => return None,
            None => return Some(s),
        }
    }
    None
}

/// Vehicles per hour past a point for a column at `speed_kmh` whose vehicles span `span_m`
/// from first to last axle with `gap_m` clear between the last axle of one and the first of
/// the next (the convoy convention): one vehicle per (span + gap) of road.
pub fn vehicles_per_hour(speed_kmh: f64, span_m: f64, gap_m: f64) -> f64 {
    speed_kmh * 1000.0 / (span_m + gap_m)
}

/// Of `candidates` (class mlc, permitted speed), the heaviest permitted: the highest MLC with
/// a permitted speed; on equal MLC the faster one. `None` when none is permitted.
pub fn heaviest<'a, T>(
    candidates: impl IntoIterator<Item = (&'a T, u32, Option<f64>)>,
) -> Option<(&'a T, f64)> {
    let mut best: Option<(&T, u32, f64)> = None;
    for (t, mlc, speed) in candidates {
        let Some(v) = speed else { continue };
        if best.is_none_or(|(_, m, b)| mlc > m || (mlc == m && v > b)) {
            best = Some((t, mlc, v));
        }
    }
    best.map(|(t, _, v)| (t, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn step(v: f64, go: bool) -> Step {
        Step {
            speed_kmh: v,
            spacing_m: None,
            go,
            utilisation: Some(if go { 0.5 } else { 1.2 }),
            daf_deflection: None,
            governing_case: "requested".into(),
            reason: String::new(),
            not_robust: None,
        }
    }

    /// A synthetic non-monotonic response along the grid — GO at 2.5, NO-GO at 5.0 (a
    /// resonance), GO again at 7.5 — permits 2.5 km/h only: 7.5 is GO but a slower speed on
    /// the way to it is not. Driving the pruning rule ([`next_speed`]) against this response
    /// solves 2.5 and 5.0 and stops: 7.5 is never solved, and is never reported permitted.
    #[test]
    fn every_speed_up_to_it_and_pruning() {
        let grid = [2.5, 5.0, 7.5];
        let response = |v: f64| !same(v, 5.0); // GO, NO-GO, GO
        let mut steps = Vec::new();
        while let Some(v) = next_speed(&grid, &steps) {
            steps.push(step(v, response(v)));
        }
        let solved: Vec<f64> = steps.iter().map(|s| s.speed_kmh).collect();
        assert_eq!(solved, vec![2.5, 5.0], "7.5 km/h is pruned");
        assert_eq!(highest_permitted(&grid, &steps), Some(0));
        // Had 7.5 been solved GO, the rule would still not permit it (5.0 fails below it).
        let mut all = steps.clone();
        all.push(step(7.5, true));
        assert_eq!(highest_permitted(&grid, &all), Some(0));
        // An unsolved speed below a solved GO ends the run: never permitted.
        let gap = [step(2.5, true), step(7.5, true)];
        assert_eq!(highest_permitted(&grid, &gap), Some(0));
        // Nothing solved, or the slowest fails: not permitted.
        assert_eq!(highest_permitted(&grid, &[]), None);
        assert_eq!(highest_permitted(&grid, &[step(2.5, false)]), None);
        assert_eq!(next_speed(&grid, &[step(2.5, false)]), None);
        // All GO: the top, and nothing left to solve.
        let go: Vec<Step> = grid.iter().map(|&v| step(v, true)).collect();
        assert_eq!(highest_permitted(&grid, &go), Some(2));
        assert_eq!(next_speed(&grid, &go), None);
    }

    /// Spacings: solved largest first; the smallest permitted is the end of the run of GO from
    /// the top. A non-monotonic response (GO at 20 m, NO-GO at 30.5 m, GO at 45 m) permits
    /// 45 m only, and 20 m is never solved.
    #[test]
    fn spacing_rule_and_pruning() {
        let grid = [20.0, 30.5, 45.0];
        let v = 10.0;
        let response = |s: f64| !same(s, 30.5);
        let mut steps = vec![step(v, true)];
        while let Some(s) = next_spacing(&grid, v, &steps) {
            steps.push(Step {
                spacing_m: Some(s),
                ..step(v, response(s))
            });
        }
        let solved: Vec<f64> = steps.iter().filter_map(|s| s.spacing_m).collect();
        assert_eq!(solved, vec![45.0, 30.5]);
        assert_eq!(smallest_permitted_spacing(&grid, v, &steps), Some(2));
        // Steps at another speed do not count.
        assert_eq!(smallest_permitted_spacing(&grid, 7.5, &steps), None);
    }

    /// 30 km/h with a 10 m axle span and a 30.5 m gap: one vehicle per 40.5 m of road, and
    /// 30,000 m/h ÷ 40.5 m = 740.7 vehicles per hour (arithmetic by hand).
    #[test]
    fn throughput_and_heaviest() {
        assert!((vehicles_per_hour(30.0, 10.0, 30.5) - 740.740_740_7).abs() < 1e-6);
        let c = [
            ("a", 40, Some(10.0)),
            ("b", 70, None),
            ("c", 60, Some(5.0)),
            ("d", 60, Some(7.5)),
        ];
        let h = heaviest(c.iter().map(|x| (&x.0, x.1, x.2))).unwrap();
        assert_eq!((*h.0, h.1), ("d", 7.5));
        assert!(heaviest(c[1..2].iter().map(|x| (&x.0, x.1, x.2))).is_none());
    }
}
