//! Refinement between grid speeds: a permit promises every speed in its band, and the response
//! can peak between two grid points (the hinged bridge's MLC 70T caution crossing: 0.765 at
//! 7.5 km/h on the grid, 0.799 near 8.5 km/h between grid points).
//!
//! The rule: along each line of bounding cases that differ only in speed, every local maximum
//! of the utilisation over the grid (a run of equal values higher than both neighbours; an end
//! point counts when it is higher than its one neighbour) brackets a peak between its two
//! neighbours. The search ([`search`]) starts from the bracket's best solved speed (the grid's
//! maximum, the leftmost of equal ones) and splits one of the two intervals next to the best
//! speed found so far; a solve that beats the best becomes the best. It splits an interval at
//! the coarsest point of the grid's dyadic lattice inside it ([`split`]: a grid interval's
//! midpoint, then its quarter points, …), and of the two the one that needs more splits to
//! reach the tolerance ([`depth`]; for grid intervals, the wider; the right one when equal). It
//! stops when both intervals next to the best are at most [`SPEED_TOLERANCE_KMH`] wide, so the
//! reported peak speed is within the tolerance of the true maximiser. Then, when the best is
//! not at an end of the bracket, it solves once more at the vertex of the parabola through the
//! best and its two neighbours, which puts a smooth peak's value far closer than the speed's
//! tolerance alone promises. Every speed it solves is a case of the verdict like the grid's.
//! The search assumes the response is strictly unimodal inside each bracket (it rises, then
//! falls) — a peak that no grid point rises towards is not sought (the 2.5 km/h grid is several
//! times finer than the hinged bridge's resonance widths).
//!
//! Every speed the search splits at is a lattice point, whichever bracket asks for it: the
//! search from the top speed v of one assessment and the search from v of the next one, whose
//! line reaches v + 2.5 km/h, ask for the same speeds below v, and a risk crossing's search up
//! to its 4.8 km/h cap asks for three of those a caution crossing's search up to 5 km/h does,
//! so a solver behind a content-hashed cache solves them once.
//!
//! The number of solves is bounded before anything is solved ([`max_solves`]): at most
//! ⌈n/2⌉ local maxima on a line of n speeds; each search at most two solves per level of the
//! deeper interval next to its best speed, and the vertex ([`max_evaluations`]). Each piece of
//! a split interval is at least one level shallower than it ([`depth`]), so a solve either
//! becomes the best, and both intervals next to it are pieces of the one it split, or leaves
//! that interval's piece next to the best; after at most two solves the deeper side is one
//! level shallower.
//!
//! Pure: the search calls back for each evaluation, so a synthetic function can test it.

/// The widest interval either side of the reported peak speed [km/h] when the search stops:
/// the reported speed is within this of the true maximiser (for a response strictly unimodal
/// inside the bracket).
pub const SPEED_TOLERANCE_KMH: f64 = 0.1;
/// The coarsest spacing of the lattice the search splits on [km/h]: the planner's grid step,
/// so its points are a grid interval's midpoint, quarter points, … (multiples of 2.5 / 2^j
/// km/h), exact in binary.
pub const LATTICE_KMH: f64 = super::cases::SPEED_GRID_KMH;
/// Slack on the stopping width for the rounding [km/h] (far below any physical difference).
const SLACK_KMH: f64 = 1e-6;
/// A parabola's vertex is rounded to this [km/h], and not solved this close to a solved speed:
/// it would add nothing.
const VERTEX_MIN_KMH: f64 = 1e-3;

/// Ordering key of a utilisation ([`crate::fem::verdict::utilisation_rank`]).
pub use crate::fem::verdict::utilisation_rank as key;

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

/// Whether an interval of `width` is still wider than `tol` (by more than the slack): the one
/// stopping test of [`halvings`], [`depth`] and [`rising`], and so of [`search`]. False for a
/// NaN width.
fn wider_than(width: f64, tol: f64) -> bool {
    width > tol + SLACK_KMH
}

/// Halvings that take an interval of `width` to at most `tol` (0 when it already is).
pub fn halvings(width: f64, tol: f64) -> usize {
    let mut k = 0;
    let mut w = width;
    // Finite widths only; 64 halvings take any finite f64 width below a positive tolerance.
    while w.is_finite() && tol > 0.0 && wider_than(w, tol) && k < 64 {
        w /= 2.0;
        k += 1;
    }
    k
}

/// Where the search splits the interval `(a, b)`: the coarsest point of the lattice
/// (multiples of [`LATTICE_KMH`] / 2^j) strictly inside it — a grid interval's midpoint, and
/// for an interval ending at a condition's cap (2.5–4.8 km/h) the points a grid interval
/// (2.5–5 km/h) is split at (3.75, 4.375, 4.6875), so the two searches share them.
pub fn split(a: f64, b: f64) -> f64 {
    let mut s = LATTICE_KMH;
    for _ in 0..64 {
        // The first multiple of s above a: inside when below b, by more than the slack (an
        // end given as 7.500000000000001 km/h is 7.5 km/h, not split there).
        let p = ((a / s).floor() + 1.0) * s;
        if p > a + SLACK_KMH && p < b - SLACK_KMH {
            return p;
        }
        s /= 2.0;
    }
    0.5 * (a + b)
}

/// Whether `(a, b)` is a lattice interval: its width [`LATTICE_KMH`] / 2^j and its ends
/// multiples of it, so every split halves it.
fn aligned(a: f64, b: f64) -> bool {
    let w = b - a;
    let m = (LATTICE_KMH / w).log2();
    w > 0.0 && m >= 0.0 && m == m.round() && (a / w) == (a / w).round()
}

/// Splits ([`split`]) along the deepest branch that take `(a, b)` to intervals of at most `tol`.
pub fn depth(a: f64, b: f64, tol: f64) -> usize {
    depth_within(a, b, tol, 64)
}

fn depth_within(a: f64, b: f64, tol: f64, levels: usize) -> usize {
    // A NaN width has nothing to split.
    if levels == 0 || !wider_than(b - a, tol) {
        return 0;
    }
    if aligned(a, b) {
        return halvings(b - a, tol);
    }
    let p = split(a, b);
    1 + depth_within(a, p, tol, levels - 1).max(depth_within(p, b, tol, levels - 1))
}

/// The solves [`search`] makes on `(a, b)` when `b` stays the best (a response that rises with
/// speed): each split keeps the part next to `b`, until it is within `tol`, and there is no
/// vertex at an end. At most [`depth`]; fewer on an interval ending off the lattice (a
/// condition's cap). What a study's progress expects of a line's top interval.
pub fn rising(a: f64, b: f64, tol: f64) -> usize {
    let (mut a, mut k) = (a, 0);
    // A NaN width has nothing to split; 64 splits take any finite interval below `tol`.
    while wider_than(b - a, tol) && k < 64 {
        a = split(a, b);
        k += 1;
    }
    k
}

/// The most solves [`search`] makes on a bracket whose solved speeds are `speeds` (ascending):
/// two per level of its deepest interval ([`depth`]), and the parabola's vertex.
pub fn max_evaluations(speeds: impl IntoIterator<Item = f64>, tol: f64) -> usize {
    let (_, deepest) = speeds.into_iter().fold((None, 0), |(prev, d), v| {
        (Some(v), prev.map_or(d, |p| d.max(depth(p, v, tol))))
    });
    2 * deepest + 1
}

/// The most refinement solves a line of grid speeds `speeds` (ascending) can need: ⌈n/2⌉
/// local maxima, each searched from intervals no deeper than the line's deepest.
pub fn max_solves(speeds: &[f64]) -> usize {
    let n = speeds.len();
    if n < 2 {
        return 0;
    }
    n.div_ceil(2) * max_evaluations(speeds.iter().copied(), SPEED_TOLERANCE_KMH)
}

/// `x` to the nearest [`VERTEX_MIN_KMH`] (0.001 km/h), as the double nearest that decimal: a
/// parabola's vertex is no dyadic point, and prints as `8.402`.
fn round_vertex(x: f64) -> f64 {
    let r = (x / VERTEX_MIN_KMH).round() * VERTEX_MIN_KMH;
    format!("{r:.3}").parse().unwrap_or(r)
}

/// Search one bracket for its peak: `known` are the solved points `(speed, utilisation)` of
/// the bracket, ascending, its two ends included (the grid's speeds from `lo` to `hi`). Starts
/// at the leftmost best of them and splits ([`split`]) the deeper interval next to the best so
/// far ([`depth`]; the right one when they are equal) until both are at most `tol`, then solves
/// the parabola's vertex; returns every evaluation `(x, f(x))` in order, at most
/// [`max_evaluations`] of `known`'s speeds.
/// A non-finite best is already the worst there is: nothing is solved. `f` fails → the search
/// stops with its error.
pub fn search<E>(
    known: &[(f64, f64)],
    tol: f64,
    mut f: impl FnMut(f64) -> Result<f64, E>,
) -> Result<Vec<(f64, f64)>, E> {
    let mut evals = Vec::new();
    let mut pts = known.to_vec();
    let Some(mut c) = (0..pts.len()).fold(None, |b: Option<usize>, i| match b {
        Some(j) if key(pts[j].1) >= key(pts[i].1) => Some(j),
        _ => Some(i),
    }) else {
        return Ok(evals);
    };
    if !pts[c].1.is_finite() {
        return Ok(evals);
    }
    // The depth of the intervals left and right of the best (0 where there is none).
    let depths = |pts: &[(f64, f64)], c: usize| {
        let d = |a: usize| depth(pts[a].0, pts[a + 1].0, tol);
        let left = if c > 0 { d(c - 1) } else { 0 };
        let right = if c + 1 < pts.len() { d(c) } else { 0 };
        (left, right)
    };
    let (left, right) = depths(&pts, c);
    // The proof's bound, also a hard stop: the loop cannot outrun what was priced.
    let budget = 2 * left.max(right);
    while evals.len() < budget {
        let (left, right) = depths(&pts, c);
        if left.max(right) == 0 {
            break;
        }
        // Split the interval (pts[a], pts[a + 1]): the deeper one, the right one when equal.
        let a = if right >= left { c } else { c - 1 };
        let v = split(pts[a].0, pts[a + 1].0);
        let u = f(v)?;
        evals.push((v, u));
        pts.insert(a + 1, (v, u));
        // The new point went in at a + 1; the best moves up one when it was at or after it.
        if a < c {
            c += 1;
        }
        if key(u) > key(pts[c].1) {
            c = a + 1;
        }
    }
    // The last solve: the vertex of the parabola through the best and its two neighbours, when
    // the best is not at an end and the vertex is a new speed.
    if c > 0
        && c + 1 < pts.len()
        && let Some(v) = vertex(pts[c - 1], pts[c], pts[c + 1])
    {
        evals.push((v, f(v)?));
    }
    Ok(evals)
}

/// The abscissa of the vertex of the parabola through `l`, `m`, `r` (ascending speeds, `m` at
/// least as high as both), rounded; `None` when the three are not finite, the parabola is
/// not concave, or the vertex is within [`VERTEX_MIN_KMH`] of a solved speed.
fn vertex(l: (f64, f64), m: (f64, f64), r: (f64, f64)) -> Option<f64> {
    let (a, b) = (m.0 - l.0, m.0 - r.0);
    let (fa, fb) = (m.1 - r.1, m.1 - l.1);
    let den = a * fa - b * fb;
    if !(l.1.is_finite() && m.1.is_finite() && r.1.is_finite()) || den.abs() < f64::MIN_POSITIVE {
        return None;
    }
    let v = round_vertex(m.0 - 0.5 * (a * a * fa - b * b * fb) / den);
    let new = [l.0, m.0, r.0]
        .iter()
        .all(|x| (v - x).abs() >= VERTEX_MIN_KMH);
    (new && v > l.0 && v < r.0).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The search on a bracket of `f` over the grid points `grid` (ascending): the bracket's
    /// known points and the evaluations.
    fn run(f: impl Fn(f64) -> f64, lo: f64, hi: f64, grid: &[f64]) -> Vec<(f64, f64)> {
        let known: Vec<(f64, f64)> = grid
            .iter()
            .filter(|&&v| v >= lo && v <= hi)
            .map(|&v| (v, f(v)))
            .collect();
        search(&known, SPEED_TOLERANCE_KMH, |v| Ok::<_, ()>(f(v))).unwrap()
    }

    /// The exact maximiser of `f` on [lo, hi] by a dense scan, independent of the search.
    fn dense_max(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> (f64, f64) {
        (0..=50_000)
            .map(|i| lo + (hi - lo) * i as f64 / 50_000.0)
            .fold(
                (0.0, f64::MIN),
                |m, v| if f(v) > m.1 { (v, f(v)) } else { m },
            )
    }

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
        let speeds: Vec<f64> = (1..=8).map(|k| k as f64 * 2.5).collect();
        let grid: Vec<(f64, f64)> = speeds.iter().map(|&v| (v, f(v))).collect();
        let b = brackets(&grid);
        assert_eq!(b, vec![(5.0, 10.0), (12.5, 17.5)], "{grid:?}");
        for (lo, hi, peak) in [(5.0, 10.0, 8.5), (12.5, 17.5, 16.2)] {
            let evals = run(f, lo, hi, &speeds);
            assert!(evals.len() <= 2 * halvings(2.5, SPEED_TOLERANCE_KMH) + 1);
            // Every solve but the parabola's vertex (the last) is a dyadic point of a grid
            // interval: a multiple of 2.5 / 2^5.
            let (halving, last) = evals.split_at(evals.len() - 1);
            assert!(last[0].1 > halving.iter().map(|e| e.1).fold(f64::MIN, f64::max));
            for e in halving {
                let k = e.0 / (2.5 / 32.0);
                assert_eq!(k, k.round(), "{e:?}");
            }
            let best = evals
                .iter()
                .copied()
                .fold((0.0, f64::MIN), |m, e| if e.1 > m.1 { e } else { m });
            // The background's slope shifts the maximiser slightly off `peak`.
            let exact = dense_max(f, lo, hi);
            assert!((exact.0 - peak).abs() < 0.1);
            assert!(
                (best.0 - exact.0).abs() <= SPEED_TOLERANCE_KMH,
                "{best:?} vs {exact:?}"
            );
            // The vertex makes the value exact to well within what the speed's tolerance
            // alone promises (the curvature here, 0.25 per (km/h)^2, times 0.1^2 / 2 ≈ 1e-3).
            assert!(exact.1 - best.1 < 1e-5, "{best:?} vs {exact:?}");
        }
        // The grid's best misses the peak by a visible margin; the refined value does not.
        let grid_best = grid.iter().map(|g| g.1).fold(f64::MIN, f64::max);
        assert!(f(8.5) - grid_best > 0.04, "{grid_best}");
    }

    /// The bound holds and the tolerance is met for peaks anywhere: strictly unimodal bumps
    /// of several widths at 2,000 positions along a line of 2.5 km/h grid speeds and a
    /// condition's cap (12.9 km/h), each bracket found by `brackets` and searched.
    #[test]
    fn every_peak_is_found_within_the_tolerance_and_the_bound() {
        let speeds = [2.5, 5.0, 7.5, 10.0, 12.5, 12.9];
        let bound = max_solves(&speeds);
        assert_eq!(
            bound,
            3 * (2 * 5 + 1),
            "⌈6/2⌉ maxima × (2 × 5 halvings of 2.5 km/h + the vertex)"
        );
        for i in 0..2000 {
            let peak = 1.0 + 13.0 * i as f64 / 2000.0;
            let width = [0.7, 2.0, 6.0][i % 3];
            let f = |v: f64| 1.0 / (1.0 + ((v - peak) / width).powi(2));
            let grid: Vec<(f64, f64)> = speeds.iter().map(|&v| (v, f(v))).collect();
            let mut total = 0;
            let mut best = (0.0, f64::MIN);
            for (lo, hi) in brackets(&grid) {
                let evals = run(f, lo, hi, &speeds);
                total += evals.len();
                for e in evals.iter().chain(grid.iter()) {
                    if e.0 >= lo && e.0 <= hi && e.1 > best.1 {
                        best = *e;
                    }
                }
            }
            assert!(total <= bound, "{peak} {width}: {total} > {bound}");
            let exact = dense_max(f, 2.5, 12.9);
            assert!(
                (best.0 - exact.0).abs() <= SPEED_TOLERANCE_KMH + 1e-9,
                "{peak} {width}: {best:?} vs {exact:?}"
            );
        }
    }

    /// The point of searching on the grid's dyadic points: the search from the top speed of
    /// one assessment (a rising response, its line up to 7.5 km/h) and the search from the same
    /// speed once the next assessment's line reaches 10 km/h and it is an interior maximum ask
    /// for the same speeds below 7.5 km/h, so a cache solves them once.
    #[test]
    fn consecutive_assessments_ask_for_the_same_speeds() {
        let f = |v: f64| 1.0 / (1.0 + ((v - 7.8) / 3.0).powi(2));
        let first = run(f, 5.0, 7.5, &[2.5, 5.0, 7.5]);
        // Rising to the end: one solve per halving, 2.5 km/h to 0.078 km/h.
        assert_eq!(first.len(), halvings(2.5, SPEED_TOLERANCE_KMH));
        assert_eq!(first.len(), 5);
        let second = run(f, 5.0, 10.0, &[2.5, 5.0, 7.5, 10.0]);
        let below: Vec<f64> = second.iter().map(|e| e.0).filter(|&v| v < 7.5).collect();
        assert!(!below.is_empty());
        for v in below {
            assert!(first.iter().any(|e| e.0 == v), "{v} {first:?}");
        }
    }

    /// A risk crossing's line ends at its 4.8 km/h cap, a caution crossing's at 5 km/h on the
    /// same grid (the same scenario at each speed: both on the centre line). Rising to both
    /// ends, the risk search asks for the caution search's speeds but its last one.
    #[test]
    fn a_caps_interval_shares_the_grid_intervals_speeds() {
        let f = |v: f64| 0.1 * v;
        let caution = run(f, 2.5, 5.0, &[2.5, 5.0]);
        let risk = run(f, 2.5, 4.8, &[2.5, 4.8]);
        let speeds = |e: &[(f64, f64)]| e.iter().map(|e| e.0).collect::<Vec<f64>>();
        assert_eq!(speeds(&caution), [3.75, 4.375, 4.6875, 4.84375, 4.921875]);
        assert_eq!(speeds(&risk), [3.75, 4.375, 4.6875, 4.765625]);
        assert!(risk.len() <= max_evaluations([2.5, 4.8], 0.1));
        assert_eq!(
            risk.len(),
            depth(2.5, 4.8, 0.1) - 1,
            "the deepest branch is the left one"
        );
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
        // 2.5 km/h to 0.1 km/h: 2.5 / 2^5 = 0.078 ≤ 0.1 < 2.5 / 2^4 = 0.156.
        assert_eq!(halvings(2.5, 0.1), 5);
        assert_eq!(depth(2.5, 5.0, 0.1), 5);
        assert_eq!(max_evaluations([2.5, 5.0], 0.1), 11);
        assert_eq!(halvings(0.05, 0.1), 0);
        // 7.5–12.5 km/h splits at 10 into two grid intervals: one level more.
        assert_eq!(split(7.5, 12.5), 10.0);
        assert_eq!(depth(7.5, 12.5, 0.1), 6);
        assert_eq!(max_solves(&[2.5, 5.0, 7.5, 12.5]), 2 * (2 * 6 + 1));
        // A cap's interval: 12.5–12.9 km/h splits at 12.8125 (12.5 + 2.5/8), then 12.5–12.8125
        // is a lattice interval (2 halvings) and 12.8125–12.9 is within the tolerance.
        assert_eq!(split(12.5, 12.9), 12.8125);
        assert_eq!(depth(12.5, 12.9, 0.1), 3);
        // From 12.9 km/h on a rising response: one split (12.8125; 12.8125–12.9 is 0.0875 km/h),
        // and on a grid interval the 5 halvings; a search on a rising line makes exactly these.
        assert_eq!(super::rising(12.5, 12.9, 0.1), 1);
        assert_eq!(super::rising(10.0, 12.5, 0.1), 5);
        for (a, b) in [(12.5, 12.9), (10.0, 12.5), (2.5, 4.8)] {
            let up = |v: f64| Ok::<_, ()>(v);
            let evals = search(&[(a, a), (b, b)], 0.1, up).unwrap();
            assert_eq!(evals.len(), super::rising(a, b, 0.1), "{a}–{b}: {evals:?}");
            assert!(super::rising(a, b, 0.1) <= depth(a, b, 0.1));
        }
        // An end a hair off the lattice (7.5 km/h through m/s and back) is not split at.
        assert_eq!(split(5.0, 7.5 / 3.6 * 3.6 + 1e-15), 6.25);
        // A plateau of two speeds (strictly unimodal: the peak is between them) is searched
        // between them first; a non-finite best solves nothing.
        let f = |v: f64| 1.0 - (v - 6.25).abs();
        let known = [(2.5, f(2.5)), (5.0, f(5.0)), (7.5, f(7.5)), (10.0, f(10.0))];
        assert_eq!(known[1].1, known[2].1);
        let evals = search(&known, 0.1, |v| Ok::<_, ()>(f(v))).unwrap();
        assert_eq!(evals[0], (6.25, 1.0));
        assert!(evals.len() <= max_evaluations(known.iter().map(|p| p.0), 0.1));
        let nan_known = [(2.5, 0.1), (5.0, f64::NAN), (7.5, 0.3)];
        let none = search(&nan_known, 0.1, |_| Err::<f64, _>("solved")).unwrap();
        assert!(none.is_empty());
    }
}
