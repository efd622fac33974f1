//! Symmetric banded storage: the lower band of a symmetric matrix, its products and
//! combinations, and the diagonal blocks no non-zero entry couples.

/// One entry of α X + β Y ([`SymBanded::combine`], [`SymBanded::recombine_diagonal`]).
#[inline(always)]
pub(super) fn combined(alpha: f64, x: f64, beta: f64, y: f64) -> f64 {
    alpha * x + beta * y
}

/// A symmetric matrix stored by its lower band.
#[derive(Debug, Clone, PartialEq)]
pub struct SymBanded {
    pub(super) n: usize,
    pub(super) bw: usize,
    pub(super) a: Vec<f64>,
}

impl SymBanded {
    /// Become a copy of `other`, in this matrix's storage when it is large enough.
    pub fn copy_from(&mut self, other: &SymBanded) {
        (self.n, self.bw) = (other.n, other.bw);
        self.a.clone_from(&other.a);
    }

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
                .map(|(&x, &y)| combined(alpha, x, beta, y))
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

    pub(super) fn mul_add_generic(&self, s: f64, x: &[f64], y: &mut [f64], from: usize) {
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

    pub(super) fn mul_add_w<const W: usize>(&self, s: f64, x: &[f64], y: &mut [f64]) {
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

    /// The rows i..i+n with half-bandwidth `bw` (entries of the band beyond `bw` dropped:
    /// callers pass a block of [`diagonal_blocks`], where those are zero).
    pub fn sub(&self, i0: usize, n: usize, bw: usize) -> SymBanded {
        assert!(bw <= self.bw && i0 + n <= self.n);
        let mut s = SymBanded::zeros(n, bw);
        for (i, row) in s.a.chunks_exact_mut(bw + 1).enumerate() {
            // Row i's stored entries A[i][i−k], k = 0..=bw, are the first of row i0 + i's.
            let len = bw.min(i) + 1;
            let from = (i0 + i) * (self.bw + 1);
            row[..len].copy_from_slice(&self.a[from..from + len]);
        }
        s
    }

    /// Whether `new` (same shape) differs from `self` only on the diagonal, bitwise; if so,
    /// `rows` is set to the rows whose diagonal entry differs (ascending). `false` (and `rows`
    /// unspecified) when the shapes or any off-diagonal entry differ.
    pub fn diagonal_changes(&self, new: &SymBanded, rows: &mut Vec<usize>) -> bool {
        rows.clear();
        if (self.n, self.bw) != (new.n, new.bw) {
            return false;
        }
        let w = self.bw + 1;
        // Sixteen rows at a time: most are bitwise the same (an OR of XORs, vectorised).
        const ROWS: usize = 16;
        let chunks = self.a.chunks(ROWS * w).zip(new.a.chunks(ROWS * w));
        for (c, (ca, cb)) in chunks.enumerate() {
            let diff = ca
                .iter()
                .zip(cb)
                .fold(0, |acc, (x, y)| acc | (x.to_bits() ^ y.to_bits()));
            if diff == 0 {
                continue;
            }
            for (r, (a, b)) in ca.chunks_exact(w).zip(cb.chunks_exact(w)).enumerate() {
                if a[1..]
                    .iter()
                    .zip(&b[1..])
                    .any(|(x, y)| x.to_bits() != y.to_bits())
                {
                    return false;
                }
                if a[0].to_bits() != b[0].to_bits() {
                    rows.push(c * ROWS + r);
                }
            }
        }
        true
    }

    /// Copy `src`'s diagonal entries at `rows` (same shape).
    pub fn copy_diagonal(&mut self, src: &SymBanded, rows: &[usize]) {
        assert_eq!((self.n, self.bw), (src.n, src.bw));
        let w = self.bw + 1;
        for &i in rows {
            self.a[i * w] = src.a[i * w];
        }
    }

    /// The diagonal entries at `rows` of `x.combine(alpha, y, beta)` (all three the same
    /// shape), written into `self`: the same function of the same entries, so the same bits.
    pub fn recombine_diagonal(
        &mut self,
        x: &SymBanded,
        alpha: f64,
        y: &SymBanded,
        beta: f64,
        rows: &[usize],
    ) {
        assert!((self.n, self.bw) == (x.n, x.bw) && (x.n, x.bw) == (y.n, y.bw));
        let w = self.bw + 1;
        for &i in rows {
            self.a[i * w] = combined(alpha, x.a[i * w], beta, y.a[i * w]);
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

/// A diagonal block of a symmetric banded matrix: rows `start..start + n`, which no non-zero
/// entry couples to a row outside, at its own half-bandwidth `bw` (the widest reach of a
/// non-zero entry inside it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    pub start: usize,
    pub n: usize,
    pub bw: usize,
}

/// The diagonal blocks the matrices share (their union's pattern): every split between rows
/// that no non-zero entry of any of them crosses, adjacent blocks of the same half-bandwidth
/// merged. The bridge's vertical–torsional matrices come out as two blocks, heave–pitch at
/// half-bandwidth 3 and roll at 1 (`fem/model/mesh.rs` numbers the roll DOFs after all heave and
/// pitch DOFs, and the element matrices never couple them); a matrix that couples them is
/// one block. Exact zeros only: the test is on the stored values, not on the model.
pub fn diagonal_blocks(ms: &[&SymBanded]) -> Vec<Block> {
    let Some(first) = ms.first() else {
        return Vec::new();
    };
    let (n, bw) = (first.n, first.bw);
    assert!(ms.iter().all(|m| m.n == n && m.bw == bw), "same shape");
    // reach[i]: how far left row i's non-zero entries go.
    let mut reach = vec![0usize; n];
    for m in ms {
        for (i, (row, r)) in m.a.chunks_exact(bw + 1).zip(reach.iter_mut()).enumerate() {
            for (k, &v) in row.iter().enumerate().take(bw.min(i) + 1).skip(1) {
                if v != 0.0 {
                    *r = (*r).max(k);
                }
            }
        }
    }
    // A block may start at row s when no row from s on reaches left of s.
    let mut lowest = usize::MAX;
    let mut starts = Vec::new();
    for s in (0..n).rev() {
        lowest = lowest.min(s - reach[s]);
        if lowest >= s {
            starts.push(s);
        }
    }
    starts.reverse();
    let mut blocks: Vec<Block> = Vec::new();
    for (b, &s) in starts.iter().enumerate() {
        let e = starts.get(b + 1).copied().unwrap_or(n);
        let w = reach[s..e].iter().copied().max().unwrap_or(0);
        match blocks.last_mut() {
            Some(last) if last.bw == w => last.n += e - s,
            _ => blocks.push(Block {
                start: s,
                n: e - s,
                bw: w,
            }),
        }
    }
    blocks
}
