//! The rules a capacity study answers with, on already solved steps: the highest permitted
//! speed of the vehicle alone and of a column at each grid spacing ("it and every lower grid
//! speed are GO"), the column that moves the most vehicles per hour, the card's heaviest class.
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
    /// Vehicles in the column assessed (1: the vehicle alone; `None`: refused before solving).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicles: Option<usize>,
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= TOLERANCE
}

/// Whether step `s` is at `spacing` (`None`: the vehicle alone).
fn at(s: &Step, spacing: Option<f64>) -> bool {
    match (s.spacing_m, spacing) {
        (None, None) => true,
        (Some(a), Some(b)) => same(a, b),
        _ => false,
    }
}

/// Index into `grid` (ascending speeds) of the highest permitted speed of the vehicle alone
/// (`spacing` `None`) or of the column at `spacing`: the largest `k` such that every
/// `grid[..=k]` was solved there and GO. A grid speed without a step (pruned, never solved)
/// ends the run like a NO-GO, so an unsolved speed is never permitted, and neither is any
/// speed above it.
pub fn highest_permitted_at(grid: &[f64], spacing: Option<f64>, steps: &[Step]) -> Option<usize> {
    let mut best = None;
    for (k, &v) in grid.iter().enumerate() {
        match steps
            .iter()
            .find(|s| at(s, spacing) && same(s.speed_kmh, v))
        {
            Some(s) if s.go => best = Some(k),
            _ => break,
        }
    }
    best
}

/// The vehicle alone's [`highest_permitted_at`].
pub fn highest_permitted(grid: &[f64], steps: &[Step]) -> Option<usize> {
    highest_permitted_at(grid, None, steps)
}

/// The next speed to solve along `grid` for the vehicle alone or the column at `spacing`
/// given the steps so far: the lowest grid speed not yet solved there, unless a solved speed
/// is NO-GO (pruning: once a speed fails, no higher speed can be permitted by
/// [`highest_permitted_at`], so none is solved).
pub fn next_speed_at(grid: &[f64], spacing: Option<f64>, steps: &[Step]) -> Option<f64> {
    for &v in grid {
        match steps
            .iter()
            .find(|s| at(s, spacing) && same(s.speed_kmh, v))
        {
            Some(s) if s.go => continue,
            Some(_) => return None,
            None => return Some(v),
        }
    }
    None
}

/// The vehicle alone's [`next_speed_at`].
pub fn next_speed(grid: &[f64], steps: &[Step]) -> Option<f64> {
    next_speed_at(grid, None, steps)
}

/// Of the columns `(spacing, highest permitted speed)`, the index of the one that moves the
/// most vehicles per hour ([`vehicles_per_hour`] with the vehicle's span `span_m`); on equal
/// throughput the larger spacing. `None` when no column is permitted.
pub fn best_column(columns: &[(f64, Option<f64>)], span_m: f64) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &(gap, speed)) in columns.iter().enumerate() {
        let Some(v) = speed else { continue };
        let vph = vehicles_per_hour(v, span_m, gap);
        if best.is_none_or(|(j, b)| vph > b || (vph == b && gap > columns[j].0)) {
            best = Some((i, vph));
        }
    }
    best.map(|b| b.0)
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
            vehicles: Some(1),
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

    /// Columns: each grid spacing has its own line of speeds under the same rule and pruning
    /// as the vehicle alone, capped by the vehicle alone's permitted speed (a column's
    /// assessment contains the vehicle alone). A synthetic response:
    /// - in speed at one spacing: the column at 30.5 m is GO at 2.5, NO-GO at 5 (a resonance of
    ///   the vehicles' pitch with the bays), GO at 7.5 — permitted at 2.5 km/h only, 7.5 never
    ///   solved;
    /// - in spacing at one speed: at 7.5 km/h GO at 30.5 m (but not its lower speed 5), NO-GO at
    ///   50 m, GO at 100 m — so 50 m is permitted below 7.5 km/h only and 100 m at 7.5 km/h: no
    ///   spacing is pruned because another failed.
    ///
    /// The card's column is the pair that moves the most vehicles per hour (span 5 m): 100 m at
    /// 7.5 km/h is 7500 / 105 = 71.4 /h, 50 m at 5 km/h 5000 / 55 = 90.9 /h, 30.5 m at 2.5 km/h
    /// 2500 / 35.5 = 70.4 /h (arithmetic by hand): 50 m.
    #[test]
    fn column_rule_and_pruning() {
        let grid = [2.5, 5.0, 7.5];
        let spacings = [30.5, 50.0, 100.0];
        let go = |s: f64, v: f64| match (s, v) {
            (s, v) if same(s, 30.5) => !same(v, 5.0),
            (s, v) if same(s, 50.0) => !same(v, 7.5),
            _ => true,
        };
        let mut steps: Vec<Step> = grid.iter().map(|&v| step(v, true)).collect();
        for &s in &spacings {
            while let Some(v) = next_speed_at(&grid, Some(s), &steps) {
                steps.push(Step {
                    spacing_m: Some(s),
                    ..step(v, go(s, v))
                });
            }
        }
        let solved = |s: f64| -> Vec<f64> {
            steps
                .iter()
                .filter(|x| x.spacing_m.is_some_and(|m| same(m, s)))
                .map(|x| x.speed_kmh)
                .collect()
        };
        assert_eq!(solved(30.5), vec![2.5, 5.0], "7.5 km/h pruned at 30.5 m");
        assert_eq!(solved(50.0), vec![2.5, 5.0, 7.5]);
        assert_eq!(solved(100.0), vec![2.5, 5.0, 7.5]);
        let permitted: Vec<(f64, Option<f64>)> = spacings
            .iter()
            .map(|&s| {
                (
                    s,
                    highest_permitted_at(&grid, Some(s), &steps).map(|k| grid[k]),
                )
            })
            .collect();
        assert_eq!(
            permitted,
            vec![(30.5, Some(2.5)), (50.0, Some(5.0)), (100.0, Some(7.5))]
        );
        assert_eq!(best_column(&permitted, 5.0), Some(1));
        // The vehicle alone's steps are not a column's, and a column's are not the vehicle
        // alone's.
        assert_eq!(highest_permitted(&grid, &steps), Some(2));
        assert_eq!(highest_permitted_at(&grid, Some(75.0), &steps), None);
        // The cap: a grid cut at the vehicle alone's permitted speed solves nothing above it.
        let mut capped = vec![step(2.5, true)];
        while let Some(v) = next_speed_at(&grid[..1], Some(100.0), &capped) {
            capped.push(Step {
                spacing_m: Some(100.0),
                ..step(v, true)
            });
        }
        assert_eq!(capped.len(), 2);
        // No column permitted: none chosen; equal throughput: the larger spacing.
        assert_eq!(best_column(&[(30.5, None)], 5.0), None);
        // 2000 / 10 = 2500 / 12.5 = 200 /h.
        assert_eq!(
            best_column(&[(10.0, Some(2.0)), (12.5, Some(2.5))], 0.0),
            Some(1)
        );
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
