//! Symmetric banded matrices: storage, product and an in-place Cholesky factorisation.
//!
//! The bridge's matrices are banded because nodes are numbered along the bridge; with
//! three vertical-plane DOFs per node (heave, pitch, roll) the half-bandwidth is 5. A
//! factorisation costs O(n·b²) and a solve O(n·b), so a crossing of thousands of steps is
//! cheap. Storage is row-major lower band: `a[i*(b+1) + k]` holds A[i][i-k].

/// A symmetric matrix stored by its lower band.
#[derive(Debug, Clone, PartialEq)]
pub struct SymBanded {
    n: usize,
    bw: usize,
    a: Vec<f64>,
}

impl SymBanded {
    pub fn zeros(n: usize, bw: usize) -> Self {
        Self {
            n,
            bw,
            a: vec![0.0; n * (bw + 1)],
        }
    }
    pub fn n(&self) -> usize {
        self.n
    }
    pub fn bandwidth(&self) -> usize {
        self.bw
    }
    /// A[i][j] (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i - j > self.bw {
            0.0
        } else {
            self.a[i * (self.bw + 1) + (i - j)]
        }
    }
    /// Add `v` to A[i][j] (and so to A[j][i]). Panics outside the band: that is a numbering bug.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        assert!(
            i - j <= self.bw,
            "entry ({i},{j}) outside half-bandwidth {}",
            self.bw
        );
        self.a[i * (self.bw + 1) + (i - j)] += v;
    }
    /// `self * alpha + other * beta`, same shape.
    pub fn combine(&self, alpha: f64, other: &SymBanded, beta: f64) -> SymBanded {
        assert_eq!((self.n, self.bw), (other.n, other.bw));
        SymBanded {
            n: self.n,
            bw: self.bw,
            a: self
                .a
                .iter()
                .zip(&other.a)
                .map(|(x, y)| alpha * x + beta * y)
                .collect(),
        }
    }
    /// y = A x.
    pub fn mul_into(&self, x: &[f64], y: &mut [f64]) {
        assert!(x.len() == self.n && y.len() == self.n);
        y.fill(0.0);
        self.mul_add(1.0, x, y);
    }

    /// y += s · A x (fixed-bandwidth fast paths for the bands the bridge produces).
    pub fn mul_add(&self, s: f64, x: &[f64], y: &mut [f64]) {
        match self.bw {
            0 => self.mul_add_w::<1>(s, x, y),
            1 => self.mul_add_w::<2>(s, x, y),
            3 => self.mul_add_w::<4>(s, x, y),
            5 => self.mul_add_w::<6>(s, x, y),
            _ => self.mul_add_generic(s, x, y, 0),
        }
    }

    fn mul_add_generic(&self, s: f64, x: &[f64], y: &mut [f64], from: usize) {
        let b = self.bw;
        for i in from..self.n {
            let row = &self.a[i * (b + 1)..(i + 1) * (b + 1)];
            let kmax = b.min(i);
            let xi = s * x[i];
            let mut acc = row[0] * xi;
            for k in 1..=kmax {
                acc += row[k] * s * x[i - k];
                y[i - k] += row[k] * xi;
            }
            y[i] += acc;
        }
    }

    fn mul_add_w<const W: usize>(&self, s: f64, x: &[f64], y: &mut [f64]) {
        let b = W - 1;
        let n = self.n;
        let head = b.min(n);
        // Rows with a full band use fixed-size windows (no bounds checks, unrolled).
        for i in head..n {
            let row: &[f64; W] = self.a[i * W..(i + 1) * W].try_into().expect("band row");
            let xw: &[f64; W] = x[i - b..=i].try_into().expect("window");
            let yw: &mut [f64; W] = (&mut y[i - b..=i]).try_into().expect("window");
            let xi = s * xw[b];
            let mut acc = row[0] * xi;
            for k in 1..W {
                acc += row[k] * s * xw[b - k];
                yw[b - k] += row[k] * xi;
            }
            yw[b] += acc;
        }
        // The first rows (shorter band).
        for i in 0..head {
            let row = &self.a[i * W..(i + 1) * W];
            let xi = s * x[i];
            let mut acc = row[0] * xi;
            for k in 1..=i {
                acc += row[k] * s * x[i - k];
                y[i - k] += row[k] * xi;
            }
            y[i] += acc;
        }
    }

    /// Diagonal entries.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.a[i * (self.bw + 1)]).collect()
    }
    /// Dense copy (tests and small problems only).
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        (0..self.n)
            .map(|i| (0..self.n).map(|j| self.get(i, j)).collect())
            .collect()
    }
}

/// The same symmetric matrix stored as full rows of the band (2b+1 entries per row, zero
/// padded at the ends), so that y = A x is one contiguous dot product per row: no scatter,
/// and the compiler vectorises it. Used in the time loop.
#[derive(Debug, Clone)]
pub struct FullBand {
    n: usize,
    bw: usize,
    rows: Vec<f64>,
    /// The same entries by diagonal: `diags[k*n + i]` = A[i][i+k-b] (zero outside), so that
    /// a block of consecutive rows multiplies as element-wise products of contiguous slices
    /// (vectorised across rows; each row still sums its terms in the order k = 0..2b).
    diags: Vec<f64>,
}

impl FullBand {
    pub fn new(m: &SymBanded) -> Self {
        let (n, b) = (m.n, m.bw);
        let w = 2 * b + 1;
        let mut rows = vec![0.0; n * w];
        for i in 0..n {
            for k in 0..w {
                let j = i as isize + k as isize - b as isize;
                if j >= 0 && (j as usize) < n {
                    rows[i * w + k] = m.get(i, j as usize);
                }
            }
        }
        let mut diags = vec![0.0; n * w];
        for i in 0..n {
            for k in 0..w {
                diags[k * n + i] = rows[i * w + k];
            }
        }
        Self {
            n,
            bw: b,
            rows,
            diags,
        }
    }

    /// y = s1·A1 x1 + s2·A2 x2 for two matrices of the same shape, in one pass.
    pub fn mul2_into(
        a1: &FullBand,
        s1: f64,
        x1: &[f64],
        a2: &FullBand,
        s2: f64,
        x2: &[f64],
        y: &mut [f64],
    ) {
        assert!(
            a1.n == a2.n
                && a1.bw == a2.bw
                && x1.len() == a1.n
                && x2.len() == a1.n
                && y.len() == a1.n
        );
        match a1.bw {
            1 => Self::mul2_w::<3>(a1, s1, x1, a2, s2, x2, y),
            3 => Self::mul2_w::<7>(a1, s1, x1, a2, s2, x2, y),
            5 => Self::mul2_w::<11>(a1, s1, x1, a2, s2, x2, y),
            _ => Self::mul2_rows(a1, s1, x1, a2, s2, x2, y, 0..a1.n),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn mul2_rows(
        a1: &FullBand,
        s1: f64,
        x1: &[f64],
        a2: &FullBand,
        s2: f64,
        x2: &[f64],
        y: &mut [f64],
        rows: std::ops::Range<usize>,
    ) {
        let (n, b) = (a1.n, a1.bw);
        let w = 2 * b + 1;
        for i in rows {
            let lo = i.saturating_sub(b);
            let hi = (i + b).min(n - 1);
            let k0 = lo + b - i;
            let (mut acc1, mut acc2) = (0.0, 0.0);
            for j in lo..=hi {
                acc1 += a1.rows[i * w + k0 + j - lo] * x1[j];
                acc2 += a2.rows[i * w + k0 + j - lo] * x2[j];
            }
            y[i] = s1 * acc1 + s2 * acc2;
        }
    }

    /// Interior rows with fixed-size windows (W = 2b+1), eight rows at a time by diagonals.
    /// Every row's sum is formed in the same order as [`mul2_rows`](Self::mul2_rows) does
    /// (k = 0..W, then s1·acc1 + s2·acc2), so the result is bitwise the same whichever path or
    /// instruction set runs it.
    fn mul2_w<const W: usize>(
        a1: &FullBand,
        s1: f64,
        x1: &[f64],
        a2: &FullBand,
        s2: f64,
        x2: &[f64],
        y: &mut [f64],
    ) {
        let n = a1.n;
        let b = W / 2;
        if n < W {
            return Self::mul2_rows(a1, s1, x1, a2, s2, x2, y, 0..n);
        }
        Self::mul2_rows(a1, s1, x1, a2, s2, x2, y, 0..b);
        let end = b + (n - 2 * b) / BLOCK * BLOCK;
        simd::dispatch(
            #[inline(always)]
            || {
                for i0 in (b..end).step_by(BLOCK) {
                    Self::mul2_block::<W>(a1, s1, x1, a2, s2, x2, y, i0);
                }
            },
        );
        Self::mul2_rows(a1, s1, x1, a2, s2, x2, y, end..n);
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn mul2_block<const W: usize>(
        a1: &FullBand,
        s1: f64,
        x1: &[f64],
        a2: &FullBand,
        s2: f64,
        x2: &[f64],
        y: &mut [f64],
        i0: usize,
    ) {
        let (n, b) = (a1.n, W / 2);
        let (mut acc1, mut acc2) = ([0.0; BLOCK], [0.0; BLOCK]);
        for k in 0..W {
            let d1: &[f64; BLOCK] = a1.diags[k * n + i0..k * n + i0 + BLOCK]
                .try_into()
                .expect("diagonal");
            let d2: &[f64; BLOCK] = a2.diags[k * n + i0..k * n + i0 + BLOCK]
                .try_into()
                .expect("diagonal");
            let v1: &[f64; BLOCK] = x1[i0 + k - b..i0 + k - b + BLOCK]
                .try_into()
                .expect("window");
            let v2: &[f64; BLOCK] = x2[i0 + k - b..i0 + k - b + BLOCK]
                .try_into()
                .expect("window");
            for r in 0..BLOCK {
                acc1[r] += d1[r] * v1[r];
                acc2[r] += d2[r] * v2[r];
            }
        }
        let out: &mut [f64; BLOCK] = (&mut y[i0..i0 + BLOCK]).try_into().expect("block");
        for r in 0..BLOCK {
            out[r] = s1 * acc1[r] + s2 * acc2[r];
        }
    }
}

/// Rows per block of [`FullBand`]'s product (two AVX registers).
const BLOCK: usize = 8;

/// Runtime choice of instruction set for the kernels whose loops vectorise across independent
/// lanes (no reassociation, so results are bitwise the same on every path): AVX2 where the CPU
/// has it, the baseline otherwise.
pub(super) mod simd {
    #[inline(always)]
    pub fn dispatch<F: FnMut()>(mut f: F) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { avx2(&mut f) };
            return;
        }
        f()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn avx2<F: FnMut()>(f: &mut F) {
        f()
    }
}

/// Cholesky factor L (A = L Lᵀ) of a symmetric positive-definite banded matrix.
#[derive(Debug, Clone)]
pub struct BandedCholesky {
    n: usize,
    bw: usize,
    l: Vec<f64>,
    /// 1 / L[i][i].
    dinv: Vec<f64>,
    /// Column form of the forward pass: `fwd[i*(b+1) + k]` = L[i+k][i] / L[i][i].
    fwd: Vec<f64>,
    /// Row form of the backward pass: `bwd[i*(b+1) + k]` = L[i][i−k] / L[i][i].
    bwd: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("matrix is not positive definite (pivot {pivot} at row {row})")]
pub struct NotPositiveDefinite {
    pub row: usize,
    pub pivot: f64,
}

impl BandedCholesky {
    pub fn factor(m: &SymBanded) -> Result<Self, NotPositiveDefinite> {
        let (n, b) = (m.n, m.bw);
        let w = b + 1;
        let mut l = m.a.clone();
        for i in 0..n {
            let jmin = i.saturating_sub(b);
            for j in jmin..=i {
                // L[i][j] = (A[i][j] - sum_k L[i][k] L[j][k]) / L[j][j], k in [max(i,j)-b .. j)
                let kmin = i.saturating_sub(b);
                let mut s = l[i * w + (i - j)];
                for k in kmin..j {
                    s -= l[i * w + (i - k)] * l[j * w + (j - k)];
                }
                if i == j {
                    if s.is_nan() || s <= 0.0 || !s.is_finite() {
                        return Err(NotPositiveDefinite { row: i, pivot: s });
                    }
                    l[i * w] = s.sqrt();
                } else {
                    l[i * w + (i - j)] = s / l[j * w];
                }
            }
        }
        let dinv: Vec<f64> = (0..n).map(|i| 1.0 / l[i * w]).collect();
        let mut fwd = vec![0.0; n * w];
        let mut bwd = vec![0.0; n * w];
        for i in 0..n {
            for k in 1..w {
                if i + k < n {
                    fwd[i * w + k] = l[(i + k) * w + k] * dinv[i];
                }
                bwd[i * w + k] = l[i * w + k] * dinv[i];
            }
        }
        Ok(Self {
            n,
            bw: b,
            l,
            dinv,
            fwd,
            bwd,
        })
    }
    pub fn n(&self) -> usize {
        self.n
    }
    /// Solve A x = b in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        match self.bw {
            1 => self.solve_w::<2>(0, x),
            3 => self.solve_w::<4>(0, x),
            5 => self.solve_w::<6>(0, x),
            _ => self.solve_generic(x),
        }
    }

    /// Solve A x = b in place for a b whose entries before `first` are zero: the forward pass
    /// starts at row `first` (the rows before it would only produce those zeros again).
    pub fn solve_from(&self, first: usize, x: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        debug_assert!(x[..first.min(self.n)].iter().all(|&v| v == 0.0));
        match self.bw {
            1 => self.solve_w::<2>(first, x),
            3 => self.solve_w::<4>(first, x),
            5 => self.solve_w::<6>(first, x),
            _ => self.solve_generic(x),
        }
    }

    fn solve_generic(&self, x: &mut [f64]) {
        let (n, b) = (self.n, self.bw);
        let w = b + 1;
        for i in 0..n {
            let row = &self.l[i * w..(i + 1) * w];
            let kmax = b.min(i);
            let s: f64 = (1..=kmax).map(|k| row[k] * x[i - k]).sum();
            x[i] = (x[i] - s) * self.dinv[i];
        }
        for i in (0..n).rev() {
            let row = &self.l[i * w..(i + 1) * w];
            let xi = x[i] * self.dinv[i];
            x[i] = xi;
            for k in 1..=b.min(i) {
                x[i - k] -= row[k] * xi;
            }
        }
    }

    /// Forward and backward substitution for half-bandwidth W−1, both in "axpy" form with the
    /// pending right-hand sides of the next W−1 rows carried in registers: each row costs one
    /// multiply–subtract on the critical path (the factor's columns are pre-divided by their
    /// pivot, `fwd`/`bwd`), instead of a W−1-term dot product followed by the division.
    #[inline(always)]
    fn solve_w<const W: usize>(&self, first: usize, x: &mut [f64]) {
        let b = W - 1;
        let n = self.n;
        if n == 0 {
            return;
        }
        let first = first.min(n - 1);
        // Forward: L y = r. pend[k] is row i+k's right-hand side less the terms of the rows
        // solved so far; y[i] = pend[0] / L[i][i].
        let mut pend = [0.0; W];
        for k in 0..b {
            pend[k] = if first + k < n { x[first + k] } else { 0.0 };
        }
        // The rows whose window reaches past the end read zeros; they run in a second loop so
        // the main one has no branch.
        let head = n.saturating_sub(b);
        if first < head {
            let cols = self.fwd[first * W..head * W].chunks_exact(W);
            for ((i, col), &d) in (first..head).zip(cols).zip(&self.dinv[first..head]) {
                x[i] = fwd_row(col.try_into().expect("column"), d, x[i + b], &mut pend);
            }
        }
        for i in head.max(first)..n {
            let col = self.fwd[i * W..(i + 1) * W].try_into().expect("column");
            x[i] = fwd_row(col, self.dinv[i], 0.0, &mut pend);
        }
        // Backward: Lᵀ x = y. pend[k − 1] is the running value of L[i−k][i−k]·x[i−k]'s
        // right-hand side (k = 1..=b) and `cur` that of row i.
        for k in 1..=b {
            pend[k - 1] = if n > k { x[n - 1 - k] } else { 0.0 };
        }
        let mut cur = x[n - 1];
        let tail = n.min(b + 1);
        if tail < n {
            let rows = self.bwd[tail * W..n * W].chunks_exact(W);
            for ((i, row), &d) in (tail..n).zip(rows).zip(&self.dinv[tail..n]).rev() {
                let next = x[i - 1 - b];
                (x[i], cur) = bwd_row(row.try_into().expect("band row"), d, cur, next, &mut pend);
            }
        }
        for i in (0..tail).rev() {
            let row = self.bwd[i * W..(i + 1) * W].try_into().expect("band row");
            (x[i], cur) = bwd_row(row, self.dinv[i], cur, 0.0, &mut pend);
        }
    }
}

/// One row of the forward pass of `BandedCholesky::solve_w`: `col` is its pivot-scaled column,
/// `d` 1 / L[i][i], `next` row i+b's right-hand side. Returns y[i].
#[inline(always)]
fn fwd_row<const W: usize>(col: &[f64; W], d: f64, next: f64, pend: &mut [f64; W]) -> f64 {
    let b = W - 1;
    let c = pend[0];
    for k in 1..b {
        pend[k - 1] = pend[k] - col[k] * c;
    }
    pend[b - 1] = next - col[b] * c;
    c * d
}

/// One row of the backward pass: `row` its pivot-scaled band row, `cur` its running
/// right-hand side, `next` row i−1−b's. Returns x[i] and the running value of row i−1.
#[inline(always)]
fn bwd_row<const W: usize>(
    row: &[f64; W],
    d: f64,
    cur: f64,
    next: f64,
    pend: &mut [f64; W],
) -> (f64, f64) {
    let b = W - 1;
    for k in 1..W {
        pend[k - 1] -= row[k] * cur;
    }
    let up = pend[0];
    for k in 0..b - 1 {
        pend[k] = pend[k + 1];
    }
    pend[b - 1] = next;
    (cur * d, up)
}

/// A sparse vector of at most 12 entries (one element's DOFs): shape rows and point loads.
#[derive(Debug, Clone, Copy, Default)]
pub struct SparseRow {
    pub len: usize,
    pub idx: [usize; 12],
    pub val: [f64; 12],
}

impl SparseRow {
    pub fn push(&mut self, i: usize, v: f64) {
        if v != 0.0 {
            self.idx[self.len] = i;
            self.val[self.len] = v;
            self.len += 1;
        }
    }
    #[inline]
    pub fn dot(&self, x: &[f64]) -> f64 {
        (0..self.len).map(|k| self.val[k] * x[self.idx[k]]).sum()
    }
    #[inline]
    pub fn axpy(&self, a: f64, y: &mut [f64]) {
        for k in 0..self.len {
            y[self.idx[k]] += a * self.val[k];
        }
    }
}

/// The explicit inverse of a factored SPD matrix, for small blocks: applying it to a sparse
/// vector costs a few contiguous axpys instead of a banded solve. Worth it when many solves
/// with sparse right-hand sides follow (an axle's shape row every step).
#[derive(Debug, Clone)]
pub struct DenseInverse {
    n: usize,
    rows: Vec<f64>,
}

/// Largest block for which an explicit inverse is kept (n² doubles: 1500 → 18 MB).
pub const DENSE_INVERSE_MAX_N: usize = 1500;

impl DenseInverse {
    /// `None` when the block is too large to keep an n×n inverse.
    pub fn new(f: &BandedCholesky) -> Option<Self> {
        let n = f.n;
        if n > DENSE_INVERSE_MAX_N {
            return None;
        }
        let mut rows = vec![0.0; n * n];
        for (k, col) in rows.chunks_exact_mut(n).enumerate() {
            col[k] = 1.0;
            f.solve_from(k, col);
        }
        Some(Self { n, rows })
    }
    /// out += scale · A⁻¹ v (A⁻¹ is symmetric: row k is column k).
    pub fn apply_add(&self, v: &SparseRow, scale: f64, out: &mut [f64]) {
        simd::dispatch(
            #[inline(always)]
            || {
                for k in 0..v.len {
                    let a = scale * v.val[k];
                    let row = &self.rows[v.idx[k] * self.n..(v.idx[k] + 1) * self.n];
                    for (o, r) in out.iter_mut().zip(row) {
                        *o += a * r;
                    }
                }
            },
        )
    }
    /// uᵀ A⁻¹ v for two sparse vectors.
    pub fn bilinear(&self, u: &SparseRow, v: &SparseRow) -> f64 {
        let mut s = 0.0;
        for a in 0..u.len {
            let row = &self.rows[u.idx[a] * self.n..(u.idx[a] + 1) * self.n];
            s += u.val[a] * v.dot(row);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tridiagonal SPD matrix (the 1-D Laplacian plus identity) against a dense solve.
    #[test]
    fn cholesky_solves_against_dense_gauss() {
        let n = 9;
        let mut a = SymBanded::zeros(n, 2);
        for i in 0..n {
            a.add(i, i, 4.0 + i as f64 * 0.1);
            if i >= 1 {
                a.add(i, i - 1, -1.0);
            }
            if i >= 2 {
                a.add(i, i - 2, 0.3);
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin() + 1.0).collect();
        let f = BandedCholesky::factor(&a).unwrap();
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        // Residual through the independent product.
        let mut r = vec![0.0; n];
        a.mul_into(&x, &mut r);
        for i in 0..n {
            assert!((r[i] - b[i]).abs() < 1e-12, "row {i}: {} vs {}", r[i], b[i]);
        }
        // And the product against the dense copy.
        let d = a.to_dense();
        for i in 0..n {
            let s: f64 = (0..n).map(|j| d[i][j] * x[j]).sum();
            assert!((s - b[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn dense_inverse_applies_like_a_solve() {
        let n = 7;
        let mut a = SymBanded::zeros(n, 1);
        for i in 0..n {
            a.add(i, i, 3.0);
            if i > 0 {
                a.add(i, i - 1, -1.0);
            }
        }
        let f = BandedCholesky::factor(&a).unwrap();
        let inv = DenseInverse::new(&f).unwrap();
        let mut v = SparseRow::default();
        v.push(2, 0.5);
        v.push(3, -2.0);
        let mut x = vec![0.0; n];
        inv.apply_add(&v, 2.0, &mut x);
        let mut b = vec![0.0; n];
        v.axpy(2.0, &mut b);
        f.solve_in_place(&mut b);
        for i in 0..n {
            assert!((x[i] - b[i]).abs() < 1e-14);
        }
    }

    #[test]
    fn full_band_product_matches_symmetric_product() {
        // n = 12 stays on the row path; 40 and 37 take the 8-row diagonal blocks too.
        for (n, bw) in [(12, 3), (40, 5), (37, 3)] {
            let mut a = SymBanded::zeros(n, bw);
            let mut b = SymBanded::zeros(n, bw);
            for i in 0..n {
                for k in 0..=bw.min(i) {
                    a.add(i, i - k, 1.0 + (i * 7 + k) as f64 * 0.1);
                    b.add(i, i - k, 2.0 - (i + 3 * k) as f64 * 0.05);
                }
            }
            let x1: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
            let x2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.3).sin()).collect();
            let (mut y1, mut y2, mut y) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            a.mul_into(&x1, &mut y1);
            b.mul_into(&x2, &mut y2);
            FullBand::mul2_into(
                &FullBand::new(&a),
                0.5,
                &x1,
                &FullBand::new(&b),
                -2.0,
                &x2,
                &mut y,
            );
            for i in 0..n {
                assert!(
                    (y[i] - (0.5 * y1[i] - 2.0 * y2[i])).abs() < 1e-12,
                    "n {n} row {i}"
                );
            }
        }
    }

    /// The register-window substitution (bands 1, 3, 5) against the plain loops and the
    /// residual, also for matrices shorter than their band.
    #[test]
    fn windowed_solve_matches_plain_substitution() {
        for (n, b) in [(20, 5), (4, 5), (1, 5), (17, 3), (9, 1)] {
            let mut a = SymBanded::zeros(n, b);
            for i in 0..n {
                a.add(i, i, 10.0 + (i % 3) as f64);
                for k in 1..=b.min(i) {
                    a.add(i, i - k, 1.0 / (1.0 + k as f64 + (i % 4) as f64));
                }
            }
            let f = BandedCholesky::factor(&a).unwrap();
            let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.9).cos() - 0.2).collect();
            let (mut x, mut y) = (rhs.clone(), rhs.clone());
            f.solve_in_place(&mut x);
            f.solve_generic(&mut y);
            let mut r = vec![0.0; n];
            a.mul_into(&x, &mut r);
            for i in 0..n {
                assert!((x[i] - y[i]).abs() < 1e-14, "n {n} b {b} row {i}");
                assert!((r[i] - rhs[i]).abs() < 1e-12, "n {n} b {b} residual {i}");
            }
            // Starting the forward pass at the first non-zero entry changes nothing, bitwise.
            for first in 0..n {
                let sparse: Vec<f64> = (0..n)
                    .map(|i| if i < first { 0.0 } else { rhs[i] })
                    .collect();
                let (mut x, mut y) = (sparse.clone(), sparse);
                f.solve_in_place(&mut x);
                f.solve_from(first, &mut y);
                assert_eq!(x, y, "n {n} b {b} first {first}");
            }
        }
    }

    #[test]
    fn indefinite_matrix_is_refused() {
        let mut a = SymBanded::zeros(2, 1);
        a.add(0, 0, 1.0);
        a.add(1, 1, 1.0);
        a.add(1, 0, 2.0);
        assert!(BandedCholesky::factor(&a).is_err());
    }
}
