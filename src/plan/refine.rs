//! Refinement between grid speeds: a permit promises every speed in its band, and the response
//! can peak between two grid points (the hinged bridge's MLC 70T caution crossing: 0.765 at
//! 7.5 km/h on the grid, 0.799 at 8.5 km/h between grid points).
//!
//! The rule: along each line of bounding cases that differ only in speed, every local maximum
//! of the utilisation over the grid (a run of equal values higher than both neighbours; an end
//! point counts when it is higher than its one neighbour) brackets a peak between its two
//! neighbours. A golden-section search shrinks each bracket to [`SPEED_TOLERANCE_KMH`]; every
//! speed it solves is a case of the verdict like the grid's. The search assumes the response is
//! unimodal inside each bracket — a peak that no grid point rises towards is not sought (the
//! 2.5 km/h grid is several times finer than the hinged bridge's resonance widths).
//!
//! The number of solves is bounded before anything is solved ([`max_solves`]): at most
//! ⌈n/2⌉ local maxima on a line of n speeds, each searched with [`evaluations`] solves over at
//! most the line's whole width.
//!
//! Pure: the search calls back for each evaluation, so a synthetic function can test it.

/// Width of the bracket the search stops at [km/h]: the reported peak speed is within this of
/// the true maximiser (for a response unimodal inside the bracket).
pub const SPEED_TOLERANCE_KMH: f64 = 0.1;
/// Refined speeds are rounded to this [km/h], so labels and stored speeds are readable.
pub const SPEED_ROUNDING_KMH: f64 = 0.001;

const INV_PHI: f64 = 0.618_033_988_749_894_8;

/// Ordering key of a utilisation: a non-finite value ranks above every finite one (worst).
pub fn key(u: f64) -> f64 {
    if u.is_finite() { u } else { f64::INFINITY }
}

/// Brackets `(lo, hi)` around every local maximum of `points` (sorted by speed, `(speed,
/// utilisation)`), at most ⌈n/2⌉ of them.
pub fn brackets(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let n = points.len();
    let mut out = Vec::new();
    if n < 2 {
        return out;
    }
    let u = |i: usize| key(points[i].1);
    let mut i = 0;
    while i < n {
        // The run of equal values starting at i.
        let mut j = i;
        while j + 1 < n && u(j + 1) == u(i) {
            j += 1;
        }
        let left = i == 0 || u(i - 1) < u(i);
        let right = j == n - 1 || u(j + 1) < u(j);
        if left && right {
            let lo = points[i.saturating_sub(1)].0;
            let hi = points[(j + 1).min(n - 1)].0;
            if hi > lo {
                out.push((lo, hi));
            }
        }
        i = j + 1;
    }
    out
}

/// Golden-section evaluations that shrink a bracket of `width` to `tol`: after n ≥ 2
/// evaluations the bracket is width · 0.618^(n−1).
pub fn evaluations(width: f64, tol: f64) -> usize {
    if !(width.is_finite() && tol > 0.0 && width > tol) {
        return 0;
    }
    let n = 1.0 + ((width / tol).ln() / (1.0 / INV_PHI).ln()).ceil();
    (n as usize).max(2)
}

/// The most refinement solves a line of `n` grid speeds spanning `width` km/h can need.
pub fn max_solves(n: usize, width: f64) -> usize {
    if n < 2 {
        return 0;
    }
    n.div_ceil(2) * evaluations(width, SPEED_TOLERANCE_KMH)
}

/// `x` to the nearest [`SPEED_ROUNDING_KMH`], as the double nearest that decimal (so it prints
/// as `8.409`, not `8.409000000000001`).
fn round(x: f64) -> f64 {
    let r = (x / SPEED_ROUNDING_KMH).round() * SPEED_ROUNDING_KMH;
    format!("{r:.3}").parse().unwrap_or(r)
}

/// Golden-section search for the largest `f` on `[lo, hi]` down to `tol`; returns every
/// evaluation `(x, f(x))` in order. `f` fails → the search stops with its error.
pub fn golden_max<E>(
    lo: f64,
    hi: f64,
    tol: f64,
    mut f: impl FnMut(f64) -> Result<f64, E>,
) -> Result<Vec<(f64, f64)>, E> {
    let n = evaluations(hi - lo, tol);
    let mut evals = Vec::with_capacity(n);
    if n == 0 {
        return Ok(evals);
    }
    let (mut a, mut b) = (lo, hi);
    let mut x1 = round(b - INV_PHI * (b - a));
    let mut x2 = round(a + INV_PHI * (b - a));
    let mut f1 = f(x1)?;
    evals.push((x1, f1));
    let mut f2 = f(x2)?;
    evals.push((x2, f2));
    while evals.len() < n {
        if key(f1) >= key(f2) {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = round(b - INV_PHI * (b - a));
            f1 = f(x1)?;
            evals.push((x1, f1));
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = round(a + INV_PHI * (b - a));
            f2 = f(x2)?;
            evals.push((x2, f2));
        }
    }
    Ok(evals)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic response peaking between grid points (a resonance-like bump at 8.5 km/h
    /// on a falling background, and a smaller bump at 16.2 km/h): the grid alone sees 0.765 at
    /// 7.5 km/h; the refinement must find the true peaks within the tolerance.
    #[test]
    fn refinement_finds_peaks_between_grid_points() {
        let f = |v: f64| {
            0.3 + 0.5 * (-((v - 8.5) / 2.0).powi(2)).exp()
                + 0.2 * (-((v - 16.2) / 1.5).powi(2)).exp()
                - 0.005 * v
        };
        let grid: Vec<(f64, f64)> = (1..=8).map(|k| k as f64 * 2.5).map(|v| (v, f(v))).collect();
        let b = brackets(&grid);
        assert_eq!(b, vec![(5.0, 10.0), (12.5, 17.5)], "{grid:?}");
        for (lo, hi, peak) in [(5.0, 10.0, 8.5), (12.5, 17.5, 16.2)] {
            let evals = golden_max(lo, hi, SPEED_TOLERANCE_KMH, |v| Ok::<_, ()>(f(v))).unwrap();
            assert_eq!(evals.len(), evaluations(hi - lo, SPEED_TOLERANCE_KMH));
            let best = evals
                .iter()
                .copied()
                .fold((0.0, f64::MIN), |m, e| if e.1 > m.1 { e } else { m });
            // The exact maximiser of f near `peak` (the background's slope shifts it slightly),
            // found by a dense scan here, independently of the search.
            let exact = (0..=50_000)
                .map(|i| lo + (hi - lo) * i as f64 / 50_000.0)
                .fold(
                    (0.0, f64::MIN),
                    |m, v| if f(v) > m.1 { (v, f(v)) } else { m },
                );
            assert!((exact.0 - peak).abs() < 0.1);
            assert!(
                (best.0 - exact.0).abs() <= SPEED_TOLERANCE_KMH,
                "{best:?} vs {exact:?}"
            );
            assert!(exact.1 - best.1 < 1e-3, "{best:?} vs {exact:?}");
        }
        // The grid's best misses the peak by a visible margin; the refined value does not.
        let grid_best = grid.iter().map(|g| g.1).fold(f64::MIN, f64::max);
        assert!(f(8.5) - grid_best > 0.04, "{grid_best}");
    }

    #[test]
    fn end_points_plateaus_and_bounds() {
        // Rising to the top speed: the last interval is searched.
        let rising = [(2.5, 0.1), (5.0, 0.2), (7.5, 0.3)];
        assert_eq!(brackets(&rising), vec![(5.0, 7.5)]);
        // Highest at the slowest speed.
        let falling = [(2.5, 0.3), (5.0, 0.2), (7.5, 0.1)];
        assert_eq!(brackets(&falling), vec![(2.5, 5.0)]);
        // A plateau is one maximum whose bracket spans it.
        let flat = [(2.5, 0.1), (5.0, 0.3), (7.5, 0.3), (10.0, 0.2)];
        assert_eq!(brackets(&flat), vec![(2.5, 10.0)]);
        // A non-finite utilisation is the worst.
        let nan = [(2.5, 0.1), (5.0, f64::NAN), (7.5, 0.3)];
        assert_eq!(brackets(&nan), vec![(2.5, 7.5)]);
        assert!(brackets(&[(5.0, 0.2)]).is_empty());
        // At most ⌈n/2⌉ maxima: alternating values.
        let zig: Vec<(f64, f64)> = (0..9).map(|i| (i as f64, (i % 2) as f64)).collect();
        assert_eq!(brackets(&zig).len(), 4);
        let zag: Vec<(f64, f64)> = (0..9).map(|i| (i as f64, ((i + 1) % 2) as f64)).collect();
        assert_eq!(brackets(&zag).len(), 5);
        assert!(max_solves(9, 8.0) >= 5 * evaluations(2.0, SPEED_TOLERANCE_KMH));
        // 5 km/h to 0.1 km/h: 0.618^9 · 5 = 0.066 ≤ 0.1 < 0.618^8 · 5 = 0.107.
        assert_eq!(evaluations(5.0, 0.1), 10);
        assert_eq!(evaluations(0.05, 0.1), 0);
    }
}
