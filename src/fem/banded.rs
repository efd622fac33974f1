//! Symmetric banded matrices: storage, product and an in-place Cholesky factorisation.
//!
//! The bridge's matrices are banded because nodes are numbered along the bridge; with
//! three vertical-plane DOFs per node (heave, pitch, roll) the half-bandwidth is 5. A
//! factorisation costs O(n·b²) and a solve O(n·b), so a crossing of thousands of steps is
//! cheap. Storage is row-major lower band: `a[i*(b+1) + k]` holds A[i][i-k].

/// One entry of α X + β Y ([`SymBanded::combine`], [`SymBanded::recombine_diagonal`]).
#[inline(always)]
fn combined(alpha: f64, x: f64, beta: f64, y: f64) -> f64 {
    alpha * x + beta * y
}

/// A symmetric matrix stored by its lower band.
#[derive(Debug, Clone, PartialEq)]
pub struct SymBanded {
    n: usize,
    bw: usize,
    a: Vec<f64>,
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
/// half-bandwidth 3 and roll at 1 (`fem/mesh.rs` numbers the roll DOFs after all heave and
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

/// The same symmetric matrix stored as full rows of the band (2b+1 entries per row, zero
/// padded at the ends), so that y = A x is one contiguous dot product per row: no scatter,
/// and the compiler vectorises it. Used in the time loop.
#[derive(Debug, Clone)]
pub struct FullBand {
    n: usize,
    bw: usize,
    rows: Vec<f64>,
    /// The interior rows' entries by diagonal, eight rows at a time: for the rows
    /// i0 = b + 8j .. i0 + 8, `blocked[(j*(2b+1) + k)*8 + r]` = A[i0+r][i0+r+k−b], so that a
    /// block of consecutive rows multiplies as element-wise products of contiguous arrays
    /// (vectorised across rows; each row still sums its terms in the order k = 0..2b), read in
    /// storage order.
    blocked: Vec<f64>,
    /// When the matrix is block-diagonal ([`diagonal_blocks`]): each block on its own, at its
    /// own bandwidth (the product skips only zero terms, so it is the same sums).
    parts: Vec<(Block, FullBand)>,
}

impl FullBand {
    /// The matrix alone, split into its own diagonal blocks.
    pub fn new(m: &SymBanded) -> Self {
        Self::with_blocks(m, &diagonal_blocks(&[m]))
    }

    /// Two matrices for [`Self::mul2_into`], split into the diagonal blocks they share.
    pub fn pair(a: &SymBanded, b: &SymBanded) -> (Self, Self) {
        let blocks = diagonal_blocks(&[a, b]);
        (Self::with_blocks(a, &blocks), Self::with_blocks(b, &blocks))
    }

    /// M for a product with `k` (made by [`Self::pair`] with the old M): `k` is kept when the
    /// new pair has its blocks, else rebuilt (a change of mass rebuilds only M).
    pub fn repair(m: &SymBanded, k_sym: &SymBanded, k: &mut FullBand) -> Self {
        let blocks = diagonal_blocks(&[m, k_sym]);
        let same = if blocks.len() > 1 {
            k.parts.len() == blocks.len() && k.parts.iter().zip(&blocks).all(|(p, b)| p.0 == *b)
        } else {
            k.parts.is_empty()
        };
        if !same {
            *k = Self::with_blocks(k_sym, &blocks);
        }
        Self::with_blocks(m, &blocks)
    }

    /// Write `m`'s diagonal entries at `rows` into the stored bands, where `self` holds a
    /// matrix of `m`'s shape that differs from `m` at most there (a change of mass). The
    /// diagonal blocks follow the off-diagonal entries only, so they stay; the storage is
    /// then what [`Self::pair`] or [`Self::repair`] would build from `m` afresh.
    pub fn set_diagonal(&mut self, m: &SymBanded, rows: &[usize]) {
        assert_eq!((self.n, self.bw), (m.n, m.bw));
        for &i in rows {
            self.set_diagonal_entry(i, m.a[i * (m.bw + 1)]);
        }
    }

    fn set_diagonal_entry(&mut self, i: usize, v: f64) {
        let (b, w) = (self.bw, 2 * self.bw + 1);
        self.rows[i * w + b] = v;
        let nblk = self.blocked.len() / (w * BLOCK);
        if i >= b && (i - b) / BLOCK < nblk {
            let (j, r) = ((i - b) / BLOCK, (i - b) % BLOCK);
            self.blocked[(j * w + b) * BLOCK + r] = v;
        }
        let p = self.parts.partition_point(|p| p.0.start <= i);
        if p > 0 {
            let (bl, part) = &mut self.parts[p - 1];
            debug_assert!(i < bl.start + bl.n);
            part.set_diagonal_entry(i - bl.start, v);
        }
    }

    /// `blocks` must be diagonal blocks of `m` (from [`diagonal_blocks`]); one block, or
    /// none, keeps the whole band.
    fn with_blocks(m: &SymBanded, blocks: &[Block]) -> Self {
        let mut f = Self::whole_rows(m);
        if blocks.len() > 1 {
            f.parts = blocks
                .iter()
                .map(|&bl| (bl, Self::whole(&m.sub(bl.start, bl.n, bl.bw))))
                .collect();
        } else {
            f.fill_blocked();
        }
        f
    }

    /// The whole band, unsplit.
    pub fn whole(m: &SymBanded) -> Self {
        let mut f = Self::whole_rows(m);
        f.fill_blocked();
        f
    }

    /// The interior rows eight at a time by diagonal, from `rows`.
    fn fill_blocked(&mut self) {
        let (n, b) = (self.n, self.bw);
        let w = 2 * b + 1;
        let nblk = if n >= w { (n - 2 * b) / BLOCK } else { 0 };
        let mut blocked = vec![0.0; nblk * w * BLOCK];
        for j in 0..nblk {
            for k in 0..w {
                for r in 0..BLOCK {
                    blocked[(j * w + k) * BLOCK + r] = self.rows[(b + j * BLOCK + r) * w + k];
                }
            }
        }
        self.blocked = blocked;
    }

    /// The full rows only (`blocked` empty: a split matrix multiplies by its parts, or, paired
    /// with one split differently, row by row).
    fn whole_rows(m: &SymBanded) -> Self {
        let (n, b) = (m.n, m.bw);
        let w = 2 * b + 1;
        let mut rows = vec![0.0; n * w];
        for i in 0..n {
            // Row i, columns i−b..=i+b: A[i][i−d] from row i's band, A[i][i+d] = A[i+d][i]
            // from row i+d's.
            for d in 0..=b.min(i) {
                rows[i * w + b - d] = m.a[i * (b + 1) + d];
            }
            for d in 1..=b.min(n - 1 - i) {
                rows[i * w + b + d] = m.a[(i + d) * (b + 1) + d];
            }
        }
        Self {
            n,
            bw: b,
            rows,
            blocked: Vec::new(),
            parts: Vec::new(),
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
        // Block by block when both are split alike ([`Self::pair`]); otherwise the whole
        // bands, which every `FullBand` keeps.
        if !a1.parts.is_empty()
            && a1.parts.len() == a2.parts.len()
            && a1.parts.iter().zip(&a2.parts).all(|(p, q)| p.0 == q.0)
        {
            for ((bl, p1), (_, p2)) in a1.parts.iter().zip(&a2.parts) {
                let r = bl.start..bl.start + bl.n;
                // Both vectors +0.0 over the block: every row's sums are +0.0 (a product of a
                // finite entry and +0.0 is ±0, and +0.0 + ±0 is +0.0), so the row is s1·0 + s2·0
                // (a non-finite entry there would have given NaN: the matrices are finite).
                if all_positive_zero(&x1[r.clone()]) && all_positive_zero(&x2[r.clone()]) {
                    y[r].fill(s1 * 0.0 + s2 * 0.0);
                    continue;
                }
                Self::mul2_into(p1, s1, &x1[r.clone()], p2, s2, &x2[r.clone()], &mut y[r]);
            }
            return;
        }
        if !a1.parts.is_empty() || !a2.parts.is_empty() {
            // Split differently: row by row over the full rows (the same sums as by blocks).
            return Self::mul2_rows(a1, s1, x1, a2, s2, x2, y, 0..a1.n);
        }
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
        // Under the dispatch so that `mul_add` is one instruction here as in the blocks.
        simd::dispatch(
            #[inline(always)]
            || {
                for i in rows.clone() {
                    let lo = i.saturating_sub(b);
                    let hi = (i + b).min(n - 1);
                    let k0 = lo + b - i;
                    let (mut acc1, mut acc2) = (0.0f64, 0.0f64);
                    for j in lo..=hi {
                        acc1 = a1.rows[i * w + k0 + j - lo].mul_add(x1[j], acc1);
                        acc2 = a2.rows[i * w + k0 + j - lo].mul_add(x2[j], acc2);
                    }
                    y[i] = s1 * acc1 + s2 * acc2;
                }
            },
        );
    }

    /// Interior rows with fixed-size windows (W = 2b+1), eight rows at a time by diagonals.
    /// Every row's sum is formed in the same order as [`mul2_rows`](Self::mul2_rows) does
    /// (k = 0..W, each term one fused multiply–add, then s1·acc1 + s2·acc2), so the result is
    /// bitwise the same whichever path or instruction set runs it.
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
                let d1 = a1.blocked.as_chunks::<BLOCK>().0.chunks_exact(W);
                let d2 = a2.blocked.as_chunks::<BLOCK>().0.chunks_exact(W);
                let outs = y[b..end].as_chunks_mut::<BLOCK>().0;
                for (j, ((out, d1), d2)) in outs.iter_mut().zip(d1).zip(d2).enumerate() {
                    let i0 = b + j * BLOCK;
                    Self::mul2_block::<W>(
                        d1,
                        s1,
                        &x1[i0 - b..i0 + b + BLOCK],
                        d2,
                        s2,
                        &x2[i0 - b..i0 + b + BLOCK],
                        out,
                    );
                }
            },
        );
        Self::mul2_rows(a1, s1, x1, a2, s2, x2, y, end..n);
    }

    /// Eight rows: `d1`, `d2` their W diagonals' entries, `x1`, `x2` the windows of the
    /// vectors they reach (8 + W − 1 entries from the first row's first column).
    #[inline(always)]
    fn mul2_block<const W: usize>(
        d1: &[[f64; BLOCK]],
        s1: f64,
        x1: &[f64],
        d2: &[[f64; BLOCK]],
        s2: f64,
        x2: &[f64],
        out: &mut [f64; BLOCK],
    ) {
        let (mut acc1, mut acc2) = ([0.0; BLOCK], [0.0; BLOCK]);
        let (d1, d2): (&[[f64; BLOCK]; W], &[[f64; BLOCK]; W]) = (
            d1.try_into().expect("diagonals"),
            d2.try_into().expect("diagonals"),
        );
        let (x1, x2) = (&x1[..BLOCK + W - 1], &x2[..BLOCK + W - 1]);
        for k in 0..W {
            let v1: &[f64; BLOCK] = x1[k..k + BLOCK].try_into().expect("window");
            let v2: &[f64; BLOCK] = x2[k..k + BLOCK].try_into().expect("window");
            for r in 0..BLOCK {
                acc1[r] = d1[k][r].mul_add(v1[r], acc1[r]);
                acc2[r] = d2[k][r].mul_add(v2[r], acc2[r]);
            }
        }
        for r in 0..BLOCK {
            out[r] = s1 * acc1[r] + s2 * acc2[r];
        }
    }
}

/// Every entry is +0.0 (bitwise: not −0.0, not NaN).
fn all_positive_zero(x: &[f64]) -> bool {
    x.iter().all(|v| v.to_bits() == 0)
}

/// Rows per block of [`FullBand`]'s product (two AVX registers).
const BLOCK: usize = 8;

/// Runtime choice of instruction set for the kernels whose loops vectorise across independent
/// lanes: AVX2 and FMA where the CPU has them, the baseline otherwise. No reassociation, and a
/// fused multiply–add only where the code asks for one (`f64::mul_add`, one correctly rounded
/// operation on every path: without FMA the library's exact `fma`), so results are bitwise the
/// same on every path.
pub(super) mod simd {
    #[inline(always)]
    pub fn dispatch<F: FnMut()>(mut f: F) {
        #[cfg(target_arch = "x86_64")]
        if has_fma() {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            unsafe { avx2(&mut f) };
            return;
        }
        f()
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn avx2<F: FnMut()>(f: &mut F) {
        f()
    }

    /// Whether the CPU has AVX2 and FMA (for the kernels compiled with `mul_add` as one
    /// instruction).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn has_fma() -> bool {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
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
    /// When the matrix is block-diagonal ([`diagonal_blocks`]): each block's own factor, at
    /// its own bandwidth (the whole-band fields above are then empty). The factor of a block
    /// diagonal matrix is block diagonal with the same bands, so this skips only products
    /// with exact zeros: the same values, up to the sign of a zero.
    parts: Vec<(Block, BandedCholesky)>,
    /// A long factor of half-bandwidth 1 or 3 ([`HALVES_FROM`] rows on): its substitution in
    /// two halves side by side.
    halves: Option<Halves>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("matrix is not positive definite (pivot {pivot} at row {row})")]
pub struct NotPositiveDefinite {
    pub row: usize,
    pub pivot: f64,
}

impl BandedCholesky {
    /// Factor A, block by block when it is block-diagonal ([`diagonal_blocks`]).
    pub fn factor(m: &SymBanded) -> Result<Self, NotPositiveDefinite> {
        let blocks = diagonal_blocks(&[m]);
        if blocks.len() <= 1 {
            return Self::factor_whole(m);
        }
        let parts = blocks
            .iter()
            .map(|&bl| {
                Self::factor_whole(&m.sub(bl.start, bl.n, bl.bw))
                    .map(|f| (bl, f))
                    .map_err(|e| NotPositiveDefinite {
                        row: e.row + bl.start,
                        pivot: e.pivot,
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            n: m.n,
            bw: m.bw,
            l: Vec::new(),
            dinv: Vec::new(),
            fwd: Vec::new(),
            bwd: Vec::new(),
            parts,
            halves: None,
        })
    }

    /// Factor A over its whole band, unsplit (the general path; the reference for the split).
    pub fn factor_whole(m: &SymBanded) -> Result<Self, NotPositiveDefinite> {
        let mut f = Self::factor_one_chain(m)?;
        f.build_halves();
        Ok(f)
    }

    /// [`Self::factor_whole`] without [`Halves`]: every solve is one chain. For a factor used
    /// for a few solves only (the quasi-static twin's active sets), where building the halves'
    /// columns costs more than they save.
    pub fn factor_one_chain(m: &SymBanded) -> Result<Self, NotPositiveDefinite> {
        let mut f = Self {
            n: 0,
            bw: 0,
            l: Vec::new(),
            dinv: Vec::new(),
            fwd: Vec::new(),
            bwd: Vec::new(),
            parts: Vec::new(),
            halves: None,
        };
        f.refill_one_chain(m)?;
        Ok(f)
    }

    /// [`Self::factor_one_chain`] of `m` in this factor's storage, which allocates nothing when
    /// the factor is unsplit and of m's size already (the quasi-static twin refills the factor
    /// its cache evicts). The same values: the entries of `fwd` and `bwd` that no row fills
    /// (k = 0, and the columns past the end) keep the zeros they were allocated with, as in a
    /// fresh factor. On an error the factor is garbage (to be dropped or refilled).
    pub fn refill_one_chain(&mut self, m: &SymBanded) -> Result<(), NotPositiveDefinite> {
        let (n, b) = (m.n, m.bw);
        let w = b + 1;
        if (self.n, self.bw) != (n, b) || !self.parts.is_empty() || self.l.len() != n * w {
            *self = Self {
                n,
                bw: b,
                l: vec![0.0; n * w],
                dinv: vec![0.0; n],
                fwd: vec![0.0; n * w],
                bwd: vec![0.0; n * w],
                parts: Vec::new(),
                halves: None,
            };
        }
        self.halves = None;
        self.l.copy_from_slice(&m.a);
        for (i, a) in m.a.chunks_exact(w).enumerate() {
            factor_row(&mut self.l, a, i, b)?;
        }
        self.fill_scaled(0, n);
        Ok(())
    }

    /// [`Halves`] of an unsplit factor long enough, from its present rows (none otherwise).
    /// A factor that had halves refills their storage.
    fn build_halves(&mut self) {
        let n = self.n;
        if n < HALVES_FROM || !self.parts.is_empty() || !matches!(self.bw, 1 | 3) {
            self.halves = None;
            return;
        }
        let mut h = self.halves.take().unwrap_or_default();
        // Under the dispatch, like the substitutions the columns come from: outside it every
        // `mul_add` of `fwd_w`/`bwd_w` was a call to the library's `fma` (2.4 % of a card-like
        // crossing's time, in its changes of mass). The same operations either way.
        simd::dispatch(
            #[inline(always)]
            || match self.bw {
                1 => h.fill::<2>(self.rows::<2>(), n),
                _ => h.fill::<4>(self.rows::<4>(), n),
            },
        );
        self.halves = Some(h);
    }

    fn rows<const W: usize>(&self) -> Rows<'_, W> {
        (
            self.fwd.as_chunks::<W>().0,
            self.bwd.as_chunks::<W>().0,
            &self.dinv,
        )
    }

    /// `dinv`, and `fwd` and `bwd` from it and L, where L's rows `lo..hi` changed.
    fn fill_scaled(&mut self, lo: usize, hi: usize) {
        match self.bw {
            1 => self.fill_scaled_w::<2>(lo, hi),
            2 => self.fill_scaled_w::<3>(lo, hi),
            3 => self.fill_scaled_w::<4>(lo, hi),
            4 => self.fill_scaled_w::<5>(lo, hi),
            5 => self.fill_scaled_w::<6>(lo, hi),
            _ => self.fill_scaled_generic(lo, hi),
        }
    }

    /// [`Self::fill_scaled`] with rows of W = b + 1 entries (the same products).
    fn fill_scaled_w<const W: usize>(&mut self, lo: usize, hi: usize) {
        let n = self.n;
        let l = self.l.as_chunks::<W>().0;
        let (fwd, bwd) = (
            self.fwd.as_chunks_mut::<W>().0,
            self.bwd.as_chunks_mut::<W>().0,
        );
        for ((li, bi), d) in l[lo..hi]
            .iter()
            .zip(&mut bwd[lo..hi])
            .zip(&mut self.dinv[lo..hi])
        {
            *d = 1.0 / li[0];
            for k in 1..W {
                bi[k] = li[k] * *d;
            }
        }
        // fwd's row j holds column j of L, from rows j..=j+b (cut short in the last b rows).
        let from = lo.saturating_sub(W - 1);
        let full = hi.min(n.saturating_sub(W - 1)).max(from);
        for j in from..full {
            let (d, rows) = (self.dinv[j], &l[j..j + W]);
            for k in 1..W {
                fwd[j][k] = rows[k][k] * d;
            }
        }
        for j in full..hi {
            for k in 1..W.min(n - j) {
                fwd[j][k] = l[j + k][k] * self.dinv[j];
            }
        }
    }

    fn fill_scaled_generic(&mut self, lo: usize, hi: usize) {
        let (n, w) = (self.n, self.bw + 1);
        for i in lo..hi {
            self.dinv[i] = 1.0 / self.l[i * w];
        }
        for i in lo.saturating_sub(w - 1)..hi {
            for k in 1..w {
                if i + k < n {
                    self.fwd[i * w + k] = self.l[(i + k) * w + k] * self.dinv[i];
                }
            }
        }
        for i in lo..hi {
            for k in 1..w {
                self.bwd[i * w + k] = self.l[i * w + k] * self.dinv[i];
            }
        }
    }

    /// Refactor after a change of A's diagonal entries at `rows` (ascending; `a` is the new
    /// matrix, `self` the factor of one that differs from it only there), bitwise what
    /// [`Self::factor`] of `a` gives, doing only the rows that can change. Row i of L depends
    /// only on row i of A and on rows i−b..i of L, so in each diagonal block (which a change on
    /// the diagonal leaves as it is) the rows before the block's first changed row stay; from
    /// there the rows are computed again until b consecutive rows come out bitwise unchanged
    /// with no changed row of A ahead, after which nothing can change any more (the
    /// computation has the same inputs); a later changed row of A resumes it there.
    ///
    /// On an error (the same as [`Self::factor`] of `a` reports) the factor is left partly
    /// updated: [`Self::revert_diagonal`] with the old matrix restores it.
    pub fn update_diagonal(
        &mut self,
        a: &SymBanded,
        rows: &[usize],
    ) -> Result<(), NotPositiveDefinite> {
        self.refactor(a, rows, true)
    }

    /// Undo a failed [`Self::update_diagonal`]: `a` is the matrix factored before it, `rows`
    /// the same. Every row of each block from its first listed row on is computed again
    /// (no early stop), which gives the old factor bitwise (that matrix factored before).
    pub fn revert_diagonal(&mut self, a: &SymBanded, rows: &[usize]) {
        self.refactor(a, rows, false)
            .expect("the matrix factored before the failed update");
    }

    fn refactor(
        &mut self,
        a: &SymBanded,
        rows: &[usize],
        stop_early: bool,
    ) -> Result<(), NotPositiveDefinite> {
        assert_eq!((a.n, a.bw), (self.n, self.bw));
        debug_assert!(rows.windows(2).all(|r| r[0] < r[1]) && rows.iter().all(|&r| r < a.n));
        let stride = a.bw + 1;
        if self.parts.is_empty() {
            return self.refactor_rows(&a.a, stride, 0, rows, stop_early);
        }
        let mut rest = rows;
        for (bl, f) in &mut self.parts {
            let k = rest.partition_point(|&r| r < bl.start + bl.n);
            let (mine, more) = rest.split_at(k);
            rest = more;
            if !mine.is_empty() {
                f.refactor_rows(&a.a, stride, bl.start, mine, stop_early)
                    .map_err(|e| NotPositiveDefinite {
                        row: e.row + bl.start,
                        pivot: e.pivot,
                    })?;
            }
        }
        Ok(())
    }

    /// [`Self::refactor`] of an unsplit factor: its row i is row `offset + i` of `a` (rows of
    /// `stride` entries; a block's first entries, as [`SymBanded::sub`] takes them), `rows`
    /// the changed rows of `a`, all in this block.
    fn refactor_rows(
        &mut self,
        a: &[f64],
        stride: usize,
        offset: usize,
        rows: &[usize],
        stop_early: bool,
    ) -> Result<(), NotPositiveDefinite> {
        let (n, b) = (self.n, self.bw);
        let Some(&first) = rows.first() else {
            return Ok(());
        };
        let first = first - offset;
        let (mut next, mut last) = (0, first);
        // Rows just computed (or passed over) in a row whose L came out bitwise unchanged.
        let mut same = 0;
        let mut i = first;
        while i < n {
            while next < rows.len() && rows[next] - offset <= i {
                next += 1;
            }
            let row = &a[(offset + i) * stride..(offset + i) * stride + b + 1];
            if factor_row(&mut self.l, row, i, b)? {
                (same, last) = (0, i);
            } else {
                same += 1;
            }
            i += 1;
            if stop_early && same >= b {
                // L's rows i−b..i are unchanged and so is A up to the next changed row.
                match rows.get(next) {
                    Some(&r) => i = r - offset,
                    None => break,
                }
            }
        }
        self.fill_scaled(first, last + 1);
        self.build_halves();
        Ok(())
    }

    pub fn n(&self) -> usize {
        self.n
    }
    /// The diagonal blocks solved apart (empty: one block, the whole band).
    pub fn blocks(&self) -> Vec<Block> {
        self.parts.iter().map(|p| p.0).collect()
    }
    /// Solve A x = b in place.
    pub fn solve_in_place(&self, x: &mut [f64]) {
        self.solve_from(0, x)
    }

    /// Solve A x = b in place for a b whose entries before `first` are zero: the forward pass
    /// starts at row `first` (the rows before it would only produce those zeros again).
    pub fn solve_from(&self, first: usize, x: &mut [f64]) {
        // The closure must be `#[inline(always)]`: without it, it was not inlined into the
        // dispatch and every `mul_add` became a library call.
        simd::dispatch(
            #[inline(always)]
            || self.solve_from_fused(first, x),
        );
    }

    /// `solve_from`'s body: each row's multiply–subtract is one fused operation
    /// (`f64::mul_add`: one correctly rounded operation on every CPU — without FMA it is the
    /// library's exact `fma`, only slower — so the results are the same everywhere).
    #[inline(always)]
    fn solve_from_fused(&self, first: usize, x: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        debug_assert!(x[..first.min(self.n)].iter().all(|&v| v == 0.0));
        if !self.parts.is_empty() {
            // A block wholly before `first` has a zero right-hand side and so a zero solution.
            // One whose right-hand side is all +0.0 (the roll block of a crossing without
            // eccentricity or torque) keeps it: that is exactly what its substitution gives
            // (the factor's entries are finite, so every product is ±0 and every sum +0.0).
            // `xs`: the block's own entries.
            let needs = |bl: &Block, xs: &[f64]| bl.start + bl.n > first && !all_positive_zero(xs);
            // The bridge's two blocks (heave–pitch at half-bandwidth 3, roll at 1): when both
            // are to be solved, their substitutions run side by side ([`solve_pair`]).
            if let [(ba, fa), (bb, fb)] = &self.parts[..]
                && (fa.bw, fb.bw) == (3, 1)
                && fa.parts.is_empty()
                && fb.parts.is_empty()
                && ba.start + ba.n <= bb.start
            {
                let (left, right) = x.split_at_mut(bb.start);
                let xa = &mut left[ba.start..ba.start + ba.n];
                let xb = &mut right[..bb.n];
                let (first_a, first_b) = (
                    first.saturating_sub(ba.start),
                    first.saturating_sub(bb.start),
                );
                match (needs(ba, xa), needs(bb, xb)) {
                    (true, true) => solve_pair::<4, 2>((fa, xa, first_a), (fb, xb, first_b)),
                    (true, false) => fa.solve_leaf(first_a, xa),
                    (false, true) => fb.solve_leaf(first_b, xb),
                    (false, false) => {}
                }
                return;
            }
            for (bl, f) in &self.parts {
                let xs = &mut x[bl.start..bl.start + bl.n];
                if needs(bl, xs) {
                    f.solve_from(first.saturating_sub(bl.start), xs);
                }
            }
            return;
        }
        self.solve_leaf(first, x);
    }

    /// The substitution of a factor without blocks (`parts` empty).
    #[inline(always)]
    fn solve_leaf(&self, first: usize, x: &mut [f64]) {
        match self.bw {
            1 => self.solve_w::<2>(first, x),
            2 => self.solve_w::<3>(first, x),
            3 => self.solve_w::<4>(first, x),
            4 => self.solve_w::<5>(first, x),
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
    /// pivot, `fwd`/`bwd`), instead of a W−1-term dot product followed by the division. A long
    /// factor ([`Halves`]) is substituted as its two halves side by side.
    #[inline(always)]
    fn solve_w<const W: usize>(&self, first: usize, x: &mut [f64]) {
        let n = self.n;
        if n == 0 {
            return;
        }
        let first = first.min(n - 1);
        let (fwd, bwd) = (self.fwd.as_chunks::<W>().0, self.bwd.as_chunks::<W>().0);
        if let Some(h) = &self.halves {
            return h.solve::<W>((fwd, bwd, &self.dinv), first, x);
        }
        fwd_w(fwd, &self.dinv, x, first);
        bwd_w(bwd, &self.dinv, x);
    }
}

/// The factor's arrays a substitution reads: `fwd`, `bwd` (rows of W) and `dinv`.
type Rows<'a, const W: usize> = (&'a [[f64; W]], &'a [[f64; W]], &'a [f64]);

/// A long factor's substitutions as two chains of half the length, side by side.
///
/// A substitution is a chain (each row waits on the one before), so a solve runs at its
/// length. Split L at row m, L = [L11 0; L21 L22] with L21 non-zero only in its first b rows
/// and last b columns. Forward, L y = r: y1 = L11⁻¹ r1 (the rows above m, alone) and
/// y2 = L22⁻¹ r2 + L22⁻¹ d, where d = −L21 y1 is what the first chain leaves pending for rows
/// m..m+b (it starts them at zero): so the chain L22⁻¹ r2 runs beside the first, and
/// `g` = L22⁻¹ [e_m … e_{m+b−1}] adds the rest. Backward, Lᵀ x = y: x2 = L22⁻ᵀ y2 alone, and
/// x1 = L11⁻ᵀ y1 + L11⁻ᵀ e, where e = −L21ᵀ x2 is what the second chain leaves pending for
/// rows m−1 down to m−b; `h` = L11⁻ᵀ [e_{m−1} … e_{m−b}]. The same equations as one chain,
/// rounded differently (round-off only); rebuilt whenever the factor changes.
#[derive(Debug, Clone, Default)]
struct Halves {
    m: usize,
    /// Column k (k < b) at `k·(n−m)`: L22⁻¹ e_{m+k}.
    g: Vec<f64>,
    /// Column k at `k·m`: L11⁻ᵀ e_{m−1−k}.
    h: Vec<f64>,
}

/// Rows from which a factor of half-bandwidth 1 or 3 is substituted in halves.
const HALVES_FROM: usize = 96;

impl Halves {
    /// The columns of an n-row factor's `rows`, in this value's own storage (a refactor of the
    /// same size, `refactor_rows`, allocates nothing).
    #[inline(always)]
    fn fill<const W: usize>(&mut self, rows: Rows<'_, W>, n: usize) {
        let b = W - 1;
        let m = n / 2;
        let (fwd, bwd, dinv) = rows;
        self.m = m;
        self.g.clear();
        self.g.resize(b * (n - m), 0.0);
        for (k, col) in self.g.chunks_exact_mut(n - m).enumerate() {
            col[k] = 1.0;
            fwd_w(&fwd[m..], &dinv[m..], col, k);
        }
        self.h.clear();
        self.h.resize(b * m, 0.0);
        for (k, col) in self.h.chunks_exact_mut(m).enumerate() {
            col[m - 1 - k] = 1.0;
            bwd_w(&bwd[..m], &dinv[..m], col);
        }
    }

    #[inline(always)]
    fn solve<const W: usize>(&self, rows: Rows<'_, W>, first: usize, x: &mut [f64]) {
        let b = W - 1;
        let m = self.m;
        let (fwd, bwd, dinv) = rows;
        let (x1, x2) = x.split_at_mut(m);
        let (d1, d2) = dinv.split_at(m);
        let nb = x2.len();
        let (cur, pend) = if first < m {
            let (d, _) = fwd_pair(
                (&fwd[..m], d1, &mut *x1, first),
                (&fwd[m..], d2, &mut *x2, 0),
            );
            for (k, col) in self.g.chunks_exact(nb).enumerate().take(b) {
                let c = d[k];
                for (y, g) in x2.iter_mut().zip(col) {
                    *y = c.mul_add(*g, *y);
                }
            }
            bwd_pair((&bwd[..m], d1, &mut *x1), (&bwd[m..], d2, &mut *x2)).1
        } else {
            // The rows above m are zero and stay so until x2's terms reach them: x1 is then
            // h's columns alone.
            fwd_w(&fwd[m..], d2, x2, first - m);
            bwd_w(&bwd[m..], d2, x2)
        };
        for (k, col) in self.h.chunks_exact(m).enumerate().take(b) {
            let c = if k == 0 { cur } else { pend[k - 1] };
            for (y, h) in x1.iter_mut().zip(col) {
                *y = c.mul_add(*h, *y);
            }
        }
    }
}

/// Forward substitution (L y = r, y over r in `x`) of the factor rows `fwd`/`dinv`, from row
/// `first` (the rows before it are zero); rows past the end read 0. Returns what is left
/// pending for the b rows past the end (`pend[k]`: row len + k).
#[inline(always)]
fn fwd_w<const W: usize>(fwd: &[[f64; W]], dinv: &[f64], x: &mut [f64], first: usize) -> [f64; W] {
    let b = W - 1;
    let n = x.len();
    // pend[k] is row i+k's right-hand side less the terms of the rows solved so far;
    // y[i] = pend[0] / L[i][i].
    let mut pend = [0.0; W];
    for k in 0..b {
        pend[k] = if first + k < n { x[first + k] } else { 0.0 };
    }
    // The rows whose window reaches past the end read zeros; they run in a second loop so
    // the main one has no branch.
    let head = n.saturating_sub(b);
    if first < head {
        // Row i writes x[i] and reads x[i + b]: cells let both run as iterators (no bounds
        // checks).
        let cells = std::cell::Cell::from_mut(&mut x[first..]).as_slice_of_cells();
        for (((out, next), col), &d) in cells
            .iter()
            .zip(&cells[b..])
            .zip(&fwd[first..head])
            .zip(&dinv[first..head])
        {
            out.set(fwd_row(col, d, next.get(), &mut pend));
        }
    }
    for i in head.max(first)..n {
        x[i] = fwd_row(&fwd[i], dinv[i], 0.0, &mut pend);
    }
    pend
}

/// Backward substitution (Lᵀ x = y, in place) of the factor rows `bwd`/`dinv`; rows before
/// the start read 0. Returns what is left pending for the rows before the start: `cur` for
/// row −1, `pend[k]` for row −2−k.
#[inline(always)]
fn bwd_w<const W: usize>(bwd: &[[f64; W]], dinv: &[f64], x: &mut [f64]) -> (f64, [f64; W]) {
    let b = W - 1;
    let n = x.len();
    // pend[k − 1] is the running value of L[i−k][i−k]·x[i−k]'s right-hand side (k = 1..=b)
    // and `cur` that of row i.
    let mut pend = [0.0; W];
    for k in 1..=b {
        pend[k - 1] = if n > k { x[n - 1 - k] } else { 0.0 };
    }
    let mut cur = x[n - 1];
    let tail = n.min(b + 1);
    if tail < n {
        // Row i writes x[i] and reads x[i − 1 − b] (tail = b + 1 here).
        let cells = std::cell::Cell::from_mut(&mut x[..]).as_slice_of_cells();
        for (((out, next), row), &d) in cells[tail..]
            .iter()
            .zip(cells)
            .zip(&bwd[tail..n])
            .zip(&dinv[tail..n])
            .rev()
        {
            let x_i;
            (x_i, cur) = bwd_row(row, d, cur, next.get(), &mut pend);
            out.set(x_i);
        }
    }
    for i in (0..tail).rev() {
        (x[i], cur) = bwd_row(&bwd[i], dinv[i], cur, 0.0, &mut pend);
    }
    (cur, pend)
}

/// Two blocks' solves at once, a row of one and a row of the other in turn: each block's rows
/// are the same operations in the same order as its own `solve_w` (bitwise the same answer),
/// but the two dependency chains — every row of a substitution waits on the one before —
/// overlap instead of following each other. Each `(factor, x, first)` as `solve_from`, with
/// `x` non-empty. (The pending sums are locals, so they stay in registers.)
#[inline(always)]
fn solve_pair<const WA: usize, const WB: usize>(
    a: (&BandedCholesky, &mut [f64], usize),
    b: (&BandedCholesky, &mut [f64], usize),
) {
    let ((fa, xa, first_a), (fb, xb, first_b)) = (a, b);
    let (na, nb) = (fa.n, fb.n);
    assert!(fa.bw + 1 == WA && fb.bw + 1 == WB);
    assert!(xa.len() == na && xb.len() == nb && na > 0 && nb > 0);
    let (fwd_a, bwd_a) = (fa.fwd.as_chunks::<WA>().0, fa.bwd.as_chunks::<WA>().0);
    let (fwd_b, bwd_b) = (fb.fwd.as_chunks::<WB>().0, fb.bwd.as_chunks::<WB>().0);
    let (da, db) = (&fa.dinv[..na], &fb.dinv[..nb]);
    let (first_a, first_b) = (first_a.min(na - 1), first_b.min(nb - 1));
    fwd_pair(
        (fwd_a, da, &mut *xa, first_a),
        (fwd_b, db, &mut *xb, first_b),
    );
    bwd_pair((bwd_a, da, xa), (bwd_b, db, xb));
}

/// [`fwd_w`] of two factors' rows at once, a row of each in turn (each exactly as alone).
/// Each `(fwd, dinv, x, first)`, `x` non-empty and `first` < its length.
#[inline(always)]
fn fwd_pair<const WA: usize, const WB: usize>(
    a: (&[[f64; WA]], &[f64], &mut [f64], usize),
    b: (&[[f64; WB]], &[f64], &mut [f64], usize),
) -> ([f64; WA], [f64; WB]) {
    let ((fwd_a, da, xa, first_a), (fwd_b, db, xb, first_b)) = (a, b);
    let (na, nb) = (xa.len(), xb.len());
    let (ba, bb) = (WA - 1, WB - 1);
    let mut pa = [0.0; WA];
    for k in 0..ba {
        pa[k] = if first_a + k < na {
            xa[first_a + k]
        } else {
            0.0
        };
    }
    let mut pb = [0.0; WB];
    for k in 0..bb {
        pb[k] = if first_b + k < nb {
            xb[first_b + k]
        } else {
            0.0
        };
    }
    let (mut ia, mut ib) = (first_a, first_b);
    // Rows whose window lies inside both blocks, side by side as iterators (no bounds checks;
    // row i writes x[i] and reads x[i + b], so both are cells).
    let main = na
        .saturating_sub(ba)
        .saturating_sub(first_a)
        .min(nb.saturating_sub(bb).saturating_sub(first_b));
    if main > 0 {
        let ca = std::cell::Cell::from_mut(&mut xa[first_a..]).as_slice_of_cells();
        let cb = std::cell::Cell::from_mut(&mut xb[first_b..]).as_slice_of_cells();
        let rows_a = ca
            .iter()
            .zip(&ca[ba..])
            .zip(&fwd_a[first_a..])
            .zip(&da[first_a..]);
        let rows_b = cb
            .iter()
            .zip(&cb[bb..])
            .zip(&fwd_b[first_b..])
            .zip(&db[first_b..]);
        for ((((oa, na_), ca_), &da_), (((ob, nb_), cb_), &db_)) in rows_a.zip(rows_b).take(main) {
            oa.set(fwd_row(ca_, da_, na_.get(), &mut pa));
            ob.set(fwd_row(cb_, db_, nb_.get(), &mut pb));
        }
        (ia, ib) = (first_a + main, first_b + main);
    }
    while ia < na || ib < nb {
        if ia < na {
            let next = if ia + ba < na { xa[ia + ba] } else { 0.0 };
            xa[ia] = fwd_row(&fwd_a[ia], da[ia], next, &mut pa);
            ia += 1;
        }
        if ib < nb {
            let next = if ib + bb < nb { xb[ib + bb] } else { 0.0 };
            xb[ib] = fwd_row(&fwd_b[ib], db[ib], next, &mut pb);
            ib += 1;
        }
    }
    (pa, pb)
}

/// [`bwd_w`] of two factors' rows at once, a row of each in turn (each exactly as alone).
/// Each `(bwd, dinv, x)`, `x` non-empty.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn bwd_pair<const WA: usize, const WB: usize>(
    a: (&[[f64; WA]], &[f64], &mut [f64]),
    b: (&[[f64; WB]], &[f64], &mut [f64]),
) -> ((f64, [f64; WA]), (f64, [f64; WB])) {
    let ((bwd_a, da, xa), (bwd_b, db, xb)) = (a, b);
    let (na, nb) = (xa.len(), xb.len());
    let (ba, bb) = (WA - 1, WB - 1);
    let (mut pa, mut pb) = ([0.0; WA], [0.0; WB]);
    // From each block's last row (rows before the start read 0).
    for k in 1..=ba {
        pa[k - 1] = if na > k { xa[na - 1 - k] } else { 0.0 };
    }
    for k in 1..=bb {
        pb[k - 1] = if nb > k { xb[nb - 1 - k] } else { 0.0 };
    }
    let (mut cur_a, mut cur_b) = (xa[na - 1], xb[nb - 1]);
    let (mut ia, mut ib) = (na, nb);
    // Rows i > b of both blocks, side by side as iterators from the last row down (row i
    // writes x[i] and reads x[i − 1 − b]).
    let main = na.saturating_sub(ba + 1).min(nb.saturating_sub(bb + 1));
    if main > 0 {
        let ca = std::cell::Cell::from_mut(&mut xa[..]).as_slice_of_cells();
        let cb = std::cell::Cell::from_mut(&mut xb[..]).as_slice_of_cells();
        let (ta, tb) = (na - main, nb - main);
        let rows_a = ca[ta..]
            .iter()
            .zip(&ca[ta - ba - 1..])
            .zip(&bwd_a[ta..na])
            .zip(&da[ta..]);
        let rows_b = cb[tb..]
            .iter()
            .zip(&cb[tb - bb - 1..])
            .zip(&bwd_b[tb..nb])
            .zip(&db[tb..]);
        for ((((oa, na_), ra), &da_), (((ob, nb_), rb), &db_)) in rows_a.rev().zip(rows_b.rev()) {
            let x_i;
            (x_i, cur_a) = bwd_row(ra, da_, cur_a, na_.get(), &mut pa);
            oa.set(x_i);
            let x_i;
            (x_i, cur_b) = bwd_row(rb, db_, cur_b, nb_.get(), &mut pb);
            ob.set(x_i);
        }
        (ia, ib) = (ta, tb);
    }
    while ia > 0 || ib > 0 {
        if ia > 0 {
            ia -= 1;
            let next = if ia > ba { xa[ia - 1 - ba] } else { 0.0 };
            let x_i;
            (x_i, cur_a) = bwd_row(&bwd_a[ia], da[ia], cur_a, next, &mut pa);
            xa[ia] = x_i;
        }
        if ib > 0 {
            ib -= 1;
            let next = if ib > bb { xb[ib - 1 - bb] } else { 0.0 };
            let x_i;
            (x_i, cur_b) = bwd_row(&bwd_b[ib], db[ib], cur_b, next, &mut pb);
            xb[ib] = x_i;
        }
    }
    ((cur_a, pa), (cur_b, pb))
}

/// Row i of L (A = L Lᵀ at half-bandwidth b; `l` holds L's rows of b+1 entries, L[i][i−k] at
/// `l[i*(b+1) + k]`) from row i of A (`a[k]` = A[i][i−k], k ≤ min(i, b) read) and L's rows
/// before it, written into `l`. Returns whether any entry written changed, bitwise. Rows with
/// a full band at the bands the bridge produces take fixed-size windows (unrolled, no bounds
/// checks): the same operations in the same order, so the same bits.
#[inline(always)]
fn factor_row(l: &mut [f64], a: &[f64], i: usize, b: usize) -> Result<bool, NotPositiveDefinite> {
    match b {
        1 if i >= 1 => factor_row_w::<2>(l, a, i),
        2 if i >= 2 => factor_row_w::<3>(l, a, i),
        3 if i >= 3 => factor_row_w::<4>(l, a, i),
        4 if i >= 4 => factor_row_w::<5>(l, a, i),
        5 if i >= 5 => factor_row_w::<6>(l, a, i),
        _ => factor_row_generic(l, a, i, b),
    }
}

/// [`factor_row`] for half-bandwidth W − 1 and i ≥ W − 1: the window holds L's rows
/// i−b..=i, row r of it being matrix row i − b + r.
#[inline(always)]
fn factor_row_w<const W: usize>(
    l: &mut [f64],
    a: &[f64],
    i: usize,
) -> Result<bool, NotPositiveDefinite> {
    let b = W - 1;
    let win: &mut [[f64; W]; W] = l[(i - b) * W..(i + 1) * W]
        .as_chunks_mut::<W>()
        .0
        .try_into()
        .expect("window");
    let a: &[f64; W] = a[..W].try_into().expect("band row");
    let mut changed = false;
    // j = i − b + jj, k = i − b + kk: L[i][k] = win[b][b − kk], L[j][k] = win[jj][jj − kk].
    for jj in 0..W {
        let mut s = a[b - jj];
        for kk in 0..jj {
            s -= win[b][b - kk] * win[jj][jj - kk];
        }
        let v = if jj == b {
            if s.is_nan() || s <= 0.0 || !s.is_finite() {
                return Err(NotPositiveDefinite { row: i, pivot: s });
            }
            s.sqrt()
        } else {
            s / win[jj][0]
        };
        let slot = &mut win[b][b - jj];
        changed |= slot.to_bits() != v.to_bits();
        *slot = v;
    }
    Ok(changed)
}

/// [`factor_row`] for any band and row.
#[inline(always)]
fn factor_row_generic(
    l: &mut [f64],
    a: &[f64],
    i: usize,
    b: usize,
) -> Result<bool, NotPositiveDefinite> {
    let w = b + 1;
    let kmin = i.saturating_sub(b);
    let mut changed = false;
    for j in kmin..=i {
        // L[i][j] = (A[i][j] - sum_k L[i][k] L[j][k]) / L[j][j], k in [max(i,j)-b .. j)
        let mut s = a[i - j];
        for k in kmin..j {
            s -= l[i * w + (i - k)] * l[j * w + (j - k)];
        }
        let v = if i == j {
            if s.is_nan() || s <= 0.0 || !s.is_finite() {
                return Err(NotPositiveDefinite { row: i, pivot: s });
            }
            s.sqrt()
        } else {
            s / l[j * w]
        };
        let slot = &mut l[i * w + (i - j)];
        changed |= slot.to_bits() != v.to_bits();
        *slot = v;
    }
    Ok(changed)
}

/// One row of the forward pass of `BandedCholesky::solve_w`: `col` is its pivot-scaled column,
/// `d` 1 / L[i][i], `next` row i+b's right-hand side. Returns y[i].
#[inline(always)]
fn fwd_row<const W: usize>(col: &[f64; W], d: f64, next: f64, pend: &mut [f64; W]) -> f64 {
    let b = W - 1;
    let c = pend[0];
    for k in 1..b {
        pend[k - 1] = (-col[k]).mul_add(c, pend[k]);
    }
    pend[b - 1] = (-col[b]).mul_add(c, next);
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
    // pend[k − 1] −= row[k]·cur for every k, then a shift down by one, formed directly in the
    // shifted places (as `fwd_row` does): the same operations, and `pend` stays in registers
    // (shifting it in place after the update made the compiler keep it on the stack, where a
    // wide load of two narrow stores stalls every row).
    let up = (-row[1]).mul_add(cur, pend[0]);
    for k in 0..b - 1 {
        pend[k] = (-row[k + 2]).mul_add(cur, pend[k + 1]);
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
///
/// Its rows can be filled on demand ([`Self::lazy`], [`Self::ensure`]): a row is one solve
/// with a unit right-hand side, the same solve whether it is done up front ([`Self::new`]) or
/// when a row is first read, so a row is bitwise the same either way. After the matrix
/// changes, [`Self::forget`] marks every row stale and the rows are filled again from the new
/// factor as they are read.
#[derive(Debug, Clone)]
pub struct DenseInverse {
    n: usize,
    rows: Vec<f64>,
    /// Per row: the columns of its diagonal block (the inverse of a block-diagonal matrix is
    /// zero outside them), `0..n` for an unsplit factor; empty before the row is first filled.
    span: Vec<(usize, usize)>,
    /// Per row: filled from the present factor.
    ready: Vec<bool>,
}

/// Largest block for which an explicit inverse is kept (n² doubles: 1500 → 18 MB).
pub const DENSE_INVERSE_MAX_N: usize = 1500;

impl DenseInverse {
    /// Every row filled up front. `None` when the block is too large to keep an n×n inverse.
    pub fn new(f: &BandedCholesky) -> Option<Self> {
        let mut inv = Self::lazy(f)?;
        for row in 0..inv.n {
            inv.ensure(f, row);
        }
        Some(inv)
    }
    /// No row filled yet: each is solved when first [`ensure`](Self::ensure)d. `None` when the
    /// block is too large to keep an n×n inverse.
    pub fn lazy(f: &BandedCholesky) -> Option<Self> {
        let n = f.n;
        if n > DENSE_INVERSE_MAX_N {
            return None;
        }
        Some(Self {
            n,
            rows: vec![0.0; n * n],
            // Nothing written yet.
            span: vec![(0, 0); n],
            ready: vec![false; n],
        })
    }
    /// The factor changed: every row is stale until it is filled again.
    pub fn forget(&mut self) {
        self.ready.fill(false);
    }
    /// Fill row `row` from `f` (the factor of the matrix this is the inverse of) unless it is
    /// already filled from it. Row k is the solution for the unit vector e_k: zero outside
    /// k's diagonal block, and within it the block's own solve from row k (the entries before
    /// k of e_k are zero).
    #[inline]
    pub fn ensure(&mut self, f: &BandedCholesky, row: usize) {
        if !self.ready[row] {
            self.fill(f, row);
        }
    }
    #[inline(never)]
    fn fill(&mut self, f: &BandedCholesky, row: usize) {
        assert_eq!(f.n, self.n, "the inverse of another matrix");
        let n = self.n;
        let r = &mut self.rows[row * n..(row + 1) * n];
        // Every entry written so far lies in the row's last span: clearing it clears the row.
        let (lo, hi) = self.span[row];
        r[lo..hi].fill(0.0);
        if f.parts.is_empty() {
            r[row] = 1.0;
            f.solve_from(row, r);
            self.span[row] = (0, n);
        } else if let Some((bl, pf)) = f
            .parts
            .iter()
            .find(|(bl, _)| (bl.start..bl.start + bl.n).contains(&row))
        {
            let col = &mut r[bl.start..bl.start + bl.n];
            col[row - bl.start] = 1.0;
            pf.solve_from(row - bl.start, col);
            self.span[row] = (bl.start, bl.start + bl.n);
        } else {
            // In no block: a zero row over the whole width, as an unsplit factor's would be.
            self.span[row] = (0, n);
        }
        self.ready[row] = true;
    }
    /// out += scale · A⁻¹ v (A⁻¹ is symmetric: row k is column k).
    pub fn apply_add(&self, v: &SparseRow, scale: f64, out: &mut [f64]) {
        simd::dispatch(
            #[inline(always)]
            || {
                // The entries whose rows share a span (the DOFs of one block: spans are the
                // same or disjoint), in their order, up to four at a time in one pass over
                // `out`. An entry of `out` is added to only by the entries whose span holds
                // it, so taking each span's entries together (a contact row interleaves
                // heave–pitch and roll: uy, rx, rz at each node) leaves every entry of `out`
                // the same additions in the same order as one pass per entry: bitwise the
                // same, with a fraction of the loads and stores of `out`.
                let spans = |j: usize| self.span[v.idx[j]];
                if v.len > 0 && (1..v.len).all(|j| spans(j) == spans(0)) {
                    // One span (a row without roll, or an unsplit inverse): every entry, in
                    // order, without the grouping's bookkeeping.
                    const ALL: [usize; 12] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11];
                    let (lo, hi) = spans(0);
                    self.add_span(v, scale, &mut out[lo..hi], lo, &ALL[..v.len]);
                    return;
                }
                let mut done = 0u16;
                let mut k = 0;
                while k < v.len {
                    let span = spans(k);
                    let mut take = [0usize; 12];
                    let mut m = 0;
                    for j in k..v.len {
                        if done & (1 << j) == 0 && spans(j) == span {
                            take[m] = j;
                            m += 1;
                            done |= 1 << j;
                        }
                    }
                    let (lo, hi) = span;
                    self.add_span(v, scale, &mut out[lo..hi], lo, &take[..m]);
                    // The next entry not yet taken.
                    while k < v.len && done & (1 << k) != 0 {
                        k += 1;
                    }
                }
            },
        )
    }
    /// `o += scale · Σ A⁻¹[v.idx[j]] v.val[j]` over the entries `take` of `v` (all of one span,
    /// starting at column `lo`; `o` is that span of the output), four at a time, in order.
    /// Inlined into [`Self::apply_add`]'s dispatch, so it runs under its target features.
    #[inline(always)]
    fn add_span(&self, v: &SparseRow, scale: f64, o: &mut [f64], lo: usize, take: &[usize]) {
        let len = o.len();
        let row = |j: usize| {
            debug_assert!(self.ready[v.idx[j]], "row {} not filled", v.idx[j]);
            &self.rows[v.idx[j] * self.n + lo..][..len]
        };
        let a = |j: usize| scale * v.val[j];
        for t in take.chunks(4) {
            match *t {
                [p] => add_rows(o, [a(p)], [row(p)]),
                [p, q] => add_rows(o, [a(p), a(q)], [row(p), row(q)]),
                [p, q, r] => add_rows(o, [a(p), a(q), a(r)], [row(p), row(q), row(r)]),
                [p, q, r, s] => add_rows(
                    o,
                    [a(p), a(q), a(r), a(s)],
                    [row(p), row(q), row(r), row(s)],
                ),
                _ => unreachable!("chunks of one to four"),
            }
        }
    }
    /// uᵀ A⁻¹ v for two sparse vectors.
    ///
    /// The same operations in the same order as `Σ_a u_a (v · row_a)` with `v.dot` (whose
    /// sum starts from −0.0, as `f64`'s `Sum` does); the common shapes — four or six entries
    /// on each side (a contact's heave–pitch, or heave–pitch–roll, row) — run with fixed
    /// lengths, so the loops unroll and the entries stay in registers across the rows.
    pub fn bilinear(&self, u: &SparseRow, v: &SparseRow) -> f64 {
        match (u.len, v.len) {
            (4, 4) => self.bilinear_n::<4, 4>(u, v),
            (6, 6) => self.bilinear_n::<6, 6>(u, v),
            _ => {
                let mut s = 0.0;
                for a in 0..u.len {
                    debug_assert!(self.ready[u.idx[a]], "row {} not filled", u.idx[a]);
                    let row = &self.rows[u.idx[a] * self.n..(u.idx[a] + 1) * self.n];
                    s += u.val[a] * v.dot(row);
                }
                s
            }
        }
    }

    #[inline(always)]
    fn bilinear_n<const A: usize, const B: usize>(&self, u: &SparseRow, v: &SparseRow) -> f64 {
        let n = self.n;
        let vi: [usize; B] = std::array::from_fn(|k| v.idx[k]);
        let vv: [f64; B] = std::array::from_fn(|k| v.val[k]);
        // Every column read is checked once here, not once per row.
        assert!(
            vi.iter().all(|&i| i < n),
            "a sparse index beyond the inverse"
        );
        let mut s = 0.0;
        for a in 0..A {
            debug_assert!(self.ready[u.idx[a]], "row {} not filled", u.idx[a]);
            let row = &self.rows[u.idx[a] * n..][..n];
            let mut d = -0.0;
            for k in 0..B {
                // SAFETY: vi[k] < n = row.len(), asserted above.
                d += vv[k] * row[vi[k]];
            }
            s += u.val[a] * d;
        }
        s
    }
}

/// `out[i] += a[0]·rows[0][i]`, then `+= a[1]·rows[1][i]`, … for every i, in one pass: each
/// entry gets the same additions in the same order as one pass per row.
#[inline(always)]
fn add_rows<const M: usize>(out: &mut [f64], a: [f64; M], rows: [&[f64]; M]) {
    let n = out.len();
    let rows = rows.map(|r| &r[..n]);
    for (i, o) in out.iter_mut().enumerate() {
        let mut x = *o;
        for j in 0..M {
            x = a[j].mul_add(rows[j][i], x);
        }
        *o = x;
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    /// Every number a factor stores, bitwise, with its shape and blocks (to compare two).
    pub(in crate::fem) fn factor_bits(f: &BandedCholesky) -> Vec<u64> {
        let mut v = vec![f.n as u64, f.bw as u64];
        let all = f.l.iter().chain(&f.dinv).chain(&f.fwd).chain(&f.bwd);
        v.extend(all.map(|x| x.to_bits()));
        if let Some(h) = &f.halves {
            v.push(h.m as u64);
            v.extend(h.g.iter().chain(&h.h).map(|x| x.to_bits()));
        }
        for (bl, p) in &f.parts {
            v.extend([u64::MAX, bl.start as u64, bl.n as u64, bl.bw as u64]);
            v.extend(factor_bits(p));
        }
        v
    }

    /// Where `f`'s buffers live (L, the pivots, the scaled copies, the halves' columns, and
    /// the same for each part): a change made in place leaves them all where they were.
    pub(in crate::fem) fn storage(f: &BandedCholesky) -> Vec<*const f64> {
        let mut v = vec![
            f.l.as_ptr(),
            f.dinv.as_ptr(),
            f.fwd.as_ptr(),
            f.bwd.as_ptr(),
        ];
        if let Some(h) = &f.halves {
            v.extend([h.g.as_ptr(), h.h.as_ptr()]);
        }
        for (_, p) in &f.parts {
            v.extend(storage(p));
        }
        v
    }

    /// `f` with every factor in it substituted as one chain (no [`Halves`]).
    pub(in crate::fem) fn one_chain(f: &BandedCholesky) -> BandedCholesky {
        let mut g = f.clone();
        g.halves = None;
        for (_, p) in &mut g.parts {
            *p = one_chain(p);
        }
        g
    }

    /// The same for a [`FullBand`].
    pub(in crate::fem) fn band_bits(f: &FullBand) -> Vec<u64> {
        let mut v = vec![f.n as u64, f.bw as u64];
        v.extend(f.rows.iter().chain(&f.blocked).map(|x| x.to_bits()));
        for (bl, p) in &f.parts {
            v.extend([u64::MAX, bl.start as u64, bl.n as u64, bl.bw as u64]);
            v.extend(band_bits(p));
        }
        v
    }

    pub(in crate::fem) fn sym_bits(m: &SymBanded) -> Vec<u64> {
        let mut v = vec![m.n as u64, m.bw as u64];
        v.extend(m.a.iter().map(|x| x.to_bits()));
        v
    }

    /// A refilled factor is a fresh factor, bitwise, and stays in its storage when the sizes
    /// agree: refilled from another matrix of the same size, after a refill that failed (a
    /// matrix that is not positive definite leaves garbage behind), and from a factor of
    /// another size (new storage). Each also solves its matrix: the residual of A x = r is
    /// at round-off (diagonally dominant matrices, so well conditioned).
    #[test]
    fn a_refilled_factor_is_a_fresh_one() {
        let spd = |n: usize, shift: f64| {
            let mut a = SymBanded::zeros(n, 3);
            for i in 0..n {
                a.add(i, i, 4.0 + shift + (i % 5) as f64);
                for d in 1..=3.min(i) {
                    a.add(i, i - d, -0.5 / d as f64 + 0.01 * shift);
                }
            }
            a
        };
        let solves = |f: &BandedCholesky, a: &SymBanded| {
            let r: Vec<f64> = (0..a.n).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut x = r.clone();
            f.solve_in_place(&mut x);
            let mut res = r.clone();
            a.mul_add(-1.0, &x, &mut res);
            res.iter().all(|e| e.abs() < 1e-12)
        };
        let fresh = |a: &SymBanded| factor_bits(&BandedCholesky::factor_one_chain(a).unwrap());
        let (a, b, c) = (spd(40, 0.0), spd(40, 1.5), spd(25, 0.7));
        let mut f = BandedCholesky::factor_one_chain(&a).unwrap();
        let at = storage(&f);
        f.refill_one_chain(&b).unwrap();
        assert_eq!(factor_bits(&f), fresh(&b));
        assert_eq!(storage(&f), at);
        assert!(solves(&f, &b));
        let mut bad = spd(40, 0.0);
        bad.add(20, 20, -1000.0);
        assert!(f.refill_one_chain(&bad).is_err());
        f.refill_one_chain(&a).unwrap();
        assert_eq!(factor_bits(&f), fresh(&a));
        assert_eq!(storage(&f), at);
        assert!(solves(&f, &a));
        f.refill_one_chain(&c).unwrap();
        assert_eq!(factor_bits(&f), fresh(&c));
        assert!(solves(&f, &c));
    }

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

    /// A symmetric matrix of two uncoupled blocks: rows 0..n1 at half-bandwidth b, then n2
    /// rows at half-bandwidth 1 (n2 = 0: one block), stored at band max(b, 1); A[i][i] is
    /// `diag(i)` and A[i][i−k] `off(i, k)`.
    fn two_blocks(
        (n1, b, n2): (usize, usize, usize),
        diag: impl Fn(usize) -> f64,
        off: impl Fn(usize, usize) -> f64,
    ) -> SymBanded {
        let n = n1 + n2;
        let mut a = SymBanded::zeros(n, b.max(1));
        for i in 0..n {
            a.add(i, i, diag(i));
            let bw = if i < n1 { b } else { 1 };
            for k in 1..=bw {
                if i >= k && (i < n1 || i - k >= n1) {
                    a.add(i, i - k, off(i, k));
                }
            }
        }
        a
    }

    /// A right-hand side of n entries: `f(i)` from row `first` on, zero before it.
    fn from_row(n: usize, first: usize, f: impl Fn(usize) -> f64) -> Vec<f64> {
        (0..n).map(|i| if i < first { 0.0 } else { f(i) }).collect()
    }

    /// A matrix of the bridge's two blocks (half-bandwidths 3 and 1, uncoupled) solves both
    /// side by side (`solve_pair`): bitwise what each block's own factor gives alone, for
    /// every start row `first` (in the first block, in the second, at the end) and for blocks
    /// long and short against their bands; and A x = b holds.
    #[test]
    fn paired_blocks_solve_as_each_alone() {
        for (n1, n2) in [(17, 9), (5, 12), (4, 2), (6, 3), (30, 30)] {
            let n = n1 + n2;
            let a = two_blocks(
                (n1, 3, n2),
                |i| 7.0 + (i as f64 * 0.9).sin(),
                |i, k| -1.1 / k as f64 + 0.02 * i as f64,
            );
            let f = BandedCholesky::factor(&a).unwrap();
            assert_eq!(
                f.blocks()
                    .iter()
                    .map(|b| (b.start, b.n, b.bw))
                    .collect::<Vec<_>>(),
                vec![(0, n1, 3), (n1, n2, 1)]
            );
            let (f1, f2) = (
                BandedCholesky::factor_whole(&a.sub(0, n1, 3)).unwrap(),
                BandedCholesky::factor_whole(&a.sub(n1, n2, 1)).unwrap(),
            );
            for first in [0, 1, n1 / 2, n1.saturating_sub(1)] {
                let b = from_row(n, first, |i| (i as f64 * 1.3).cos() + 0.1);
                let mut x = b.clone();
                f.solve_from(first, &mut x);
                let (mut x1, mut x2) = (b[..n1].to_vec(), b[n1..].to_vec());
                f1.solve_from(first.min(n1), &mut x1);
                f2.solve_from(0, &mut x2);
                x1.extend(x2);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&x), bits(&x1), "{n1} + {n2}, first {first}");
                let d = a.to_dense();
                for i in 0..n {
                    let s: f64 = (0..n).map(|j| d[i][j] * x[j]).sum();
                    assert!((s - b[i]).abs() < 1e-12, "{n1} + {n2}, row {i}");
                }
            }
        }
    }

    /// The substitution's fused multiply–adds give the same bits whether they run as FMA
    /// instructions (`solve_from`'s dispatch, on a CPU that has them) or as the library's
    /// exact `fma` (the same body called without the target feature): every `mul_add` is one
    /// correctly rounded operation on both paths. On the bridge's two blocks side by side, on
    /// one block of each fixed band and on a wide band (the generic loop), from every start row.
    /// Each also against the unfused generic substitution (the same equations, rounded
    /// differently: equal to round-off) and against A x = b.
    #[test]
    fn fused_solve_is_the_same_on_every_instruction_set() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        // (rows, half-bandwidth, rows of a second block at half-bandwidth 1)
        for (n1, b, n2) in [
            (40, 3, 25),
            (23, 1, 0),
            (19, 2, 0),
            (31, 3, 0),
            (17, 5, 0),
            (12, 7, 0),
        ] {
            let n = n1 + n2;
            let a = two_blocks(
                (n1, b, n2),
                |i| 9.0 + (i as f64 * 0.7).sin(),
                |i, k| -1.3 / k as f64 + 0.03 * (i % 5) as f64,
            );
            let f = BandedCholesky::factor(&a).unwrap();
            assert_eq!(f.blocks().len(), if n2 > 0 { 2 } else { 0 }, "{n1} + {n2}");
            let d = a.to_dense();
            for first in 0..n {
                let rhs = from_row(n, first, |i| (i as f64 * 1.7).cos() - 0.3);
                let (mut x, mut y) = (rhs.clone(), rhs.clone());
                f.solve_from(first, &mut x);
                f.solve_from_fused(first, &mut y);
                assert_eq!(bits(&x), bits(&y), "{n1} + {n2} at band {b}, first {first}");
                for i in 0..n {
                    let s: f64 = (0..n).map(|j| d[i][j] * x[j]).sum();
                    assert!((s - rhs[i]).abs() < 1e-12, "{n1} + {n2}: residual {i}");
                }
            }
            if n2 == 0 {
                let mut x = from_row(n, 0, |i| (i as f64 * 0.4).sin());
                let mut y = x.clone();
                f.solve_in_place(&mut x);
                f.solve_generic(&mut y);
                for i in 0..n {
                    assert!((x[i] - y[i]).abs() < 1e-14, "band {b}, row {i}");
                }
            }
        }
    }

    /// A long factor substituted in two halves side by side ([`Halves`]) solves the same
    /// equations as one chain: equal to round-off, and A x = b, from every kind of start row
    /// (above the middle, at it, below it); at half-bandwidths 3 and 1, alone and as the two
    /// blocks of the bridge; and after a change of diagonal entries above and below the
    /// middle, bitwise what a fresh factor gives (its halves included).
    #[test]
    fn halves_solve_as_one_chain() {
        for (n1, b, n2) in [
            (96, 3, 0),
            (97, 3, 0),
            (150, 1, 0),
            (336, 3, 0),
            (200, 3, 150),
        ] {
            let a = two_blocks(
                (n1, b, n2),
                |i| 6.0 + 0.1 * (i % 7) as f64 + (i as f64 * 0.3).sin(),
                |i, k| -0.9 / k as f64 + 0.05 * (i % 4) as f64,
            );
            let n = a.n;
            let f = BandedCholesky::factor(&a).unwrap();
            let leaves: Vec<&BandedCholesky> = if f.parts.is_empty() {
                vec![&f]
            } else {
                f.parts.iter().map(|p| &p.1).collect()
            };
            assert!(leaves.iter().all(|l| l.halves.is_some()), "{n1} + {n2}");
            let plain = one_chain(&f);
            let d = a.to_dense();
            let m = n1 / 2;
            for first in [0, 1, m - 1, m, m + 1, n1 - 1, n - 1] {
                let rhs = from_row(n, first, |i| (i as f64 * 0.61).cos() + 0.2);
                let (mut x, mut y) = (rhs.clone(), rhs.clone());
                f.solve_from(first, &mut x);
                plain.solve_from(first, &mut y);
                let scale = y.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
                for i in 0..n {
                    assert!(
                        (x[i] - y[i]).abs() <= 1e-13 * scale,
                        "{n1} + {n2} at band {b}, first {first}, row {i}: {} vs {}",
                        x[i],
                        y[i]
                    );
                    let lo = i.saturating_sub(b.max(1));
                    let hi = (i + b.max(1) + 1).min(n);
                    let s: f64 = (lo..hi).map(|j| d[i][j] * x[j]).sum();
                    assert!((s - rhs[i]).abs() < 1e-12, "{n1} + {n2}: residual {i}");
                }
            }
            // A change of diagonal entries above and below the middle: the updated factor
            // (its halves rebuilt) is bitwise a fresh one.
            let rows = [m / 2, m + 3];
            let mut a2 = a.clone();
            for &r in &rows {
                a2.add(r, r, 0.75);
            }
            let mut g = f.clone();
            g.update_diagonal(&a2, &rows).unwrap();
            assert_eq!(
                factor_bits(&g),
                factor_bits(&BandedCholesky::factor(&a2).unwrap()),
                "{n1} + {n2}: updated halves"
            );
        }
    }

    /// `bilinear`'s fixed-length paths (4×4 and 6×6 entries) give bitwise what the general
    /// form Σ_a u_a (v · row_a) gives with `SparseRow::dot`, and every path agrees with uᵀ x
    /// for x = A⁻¹ v solved independently by the factor (a check of the value, not only of the
    /// order).
    #[test]
    fn bilinear_fixed_lengths_are_the_general_form() {
        let n = 13;
        let mut a = SymBanded::zeros(n, 2);
        for i in 0..n {
            a.add(i, i, 6.0 + (i as f64 * 0.7).cos());
            for k in 1..=2.min(i) {
                a.add(i, i - k, -0.9 / k as f64 + 0.05 * i as f64);
            }
        }
        let f = BandedCholesky::factor(&a).unwrap();
        let inv = DenseInverse::new(&f).unwrap();
        let sparse = |idx: &[usize], seed: f64| {
            let mut r = SparseRow::default();
            for (k, &i) in idx.iter().enumerate() {
                r.push(i, (seed + 1.3 * k as f64).sin() * 1e3);
            }
            r
        };
        let general = |u: &SparseRow, v: &SparseRow| {
            let mut s = 0.0;
            for a in 0..u.len {
                s += u.val[a] * v.dot(&inv.rows[u.idx[a] * n..(u.idx[a] + 1) * n]);
            }
            s
        };
        let cases = [
            (sparse(&[0, 1, 4, 5], 0.1), sparse(&[4, 5, 6, 7], 0.9)),
            (sparse(&[9, 10, 11, 12], 0.3), sparse(&[0, 1, 2, 3], 1.7)),
            (
                sparse(&[2, 3, 4, 5, 6, 7], 0.5),
                sparse(&[6, 7, 8, 9, 10, 11], 2.2),
            ),
            (sparse(&[3, 4, 5], 0.2), sparse(&[1, 2, 3, 4, 5, 6], 0.4)),
        ];
        for (u, v) in &cases {
            let got = inv.bilinear(u, v);
            assert_eq!(got.to_bits(), general(u, v).to_bits(), "{u:?} {v:?}");
            let mut x = vec![0.0; n];
            v.axpy(1.0, &mut x);
            f.solve_in_place(&mut x);
            let want = u.dot(&x);
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "{got} vs {want}"
            );
        }
    }

    /// Rows filled on demand are bitwise the rows filled up front, for an unsplit and a split
    /// (block-diagonal) factor, and after the matrix changes ([`DenseInverse::forget`]) they are
    /// the new matrix's rows, not the old ones'. Each is also checked against the residual
    /// A x = e_k of the matrix it belongs to (independent of the factor's storage).
    #[test]
    fn lazy_rows_are_the_eager_rows_and_follow_a_new_factor() {
        let n = 11;
        // Bandwidth 2; `coupled` false leaves rows 0..5 (bandwidth 2) and 5..11 (tridiagonal)
        // uncoupled: two blocks.
        let matrix = |shift: f64, coupled: bool| {
            let mut a = SymBanded::zeros(n, 2);
            for i in 0..n {
                a.add(
                    i,
                    i,
                    5.0 + (i as f64 * 0.3).sin() + if i == 7 { shift } else { 0.0 },
                );
                for k in 1..=2.min(i) {
                    if coupled || (i < 5 && i - k < 5) || (i - k >= 5 && k == 1) {
                        a.add(i, i - k, -0.7 / k as f64);
                    }
                }
            }
            a
        };
        let row = |inv: &DenseInverse, k: usize| {
            (0..n)
                .map(|j| {
                    let (mut u, mut v) = (SparseRow::default(), SparseRow::default());
                    u.push(k, 1.0);
                    v.push(j, 1.0);
                    inv.bilinear(&u, &v).to_bits()
                })
                .collect::<Vec<u64>>()
        };
        for coupled in [true, false] {
            let (a, b) = (matrix(0.0, coupled), matrix(3.5, coupled));
            let (fa, fb) = (
                BandedCholesky::factor(&a).unwrap(),
                BandedCholesky::factor(&b).unwrap(),
            );
            assert_eq!(fa.blocks().len(), if coupled { 0 } else { 2 });
            let (ea, eb) = (
                DenseInverse::new(&fa).unwrap(),
                DenseInverse::new(&fb).unwrap(),
            );
            let mut lazy = DenseInverse::lazy(&fa).unwrap();
            for k in [6, 2, 9] {
                lazy.ensure(&fa, k);
                assert_eq!(
                    row(&lazy, k),
                    row(&ea, k),
                    "coupled {coupled}: row {k} of A"
                );
            }
            lazy.forget();
            for k in [9, 0, 6, 10] {
                lazy.ensure(&fb, k);
                assert_eq!(
                    row(&lazy, k),
                    row(&eb, k),
                    "coupled {coupled}: row {k} of B"
                );
                // B differs from A at row 7: every row of its block changes.
                if coupled || k >= 5 {
                    assert_ne!(row(&lazy, k), row(&ea, k), "row {k} still A's");
                }
                // B x = e_k.
                let x: Vec<f64> = row(&lazy, k).into_iter().map(f64::from_bits).collect();
                let mut r = vec![0.0; n];
                b.mul_into(&x, &mut r);
                for (i, ri) in r.iter().enumerate() {
                    let e = if i == k { 1.0 } else { 0.0 };
                    assert!(
                        (ri - e).abs() < 1e-13,
                        "coupled {coupled}: (B x)[{i}] = {ri}"
                    );
                }
            }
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
        for (n, b) in [(20, 5), (4, 5), (1, 5), (17, 3), (9, 1), (15, 2), (13, 4)] {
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

    /// A matrix built of three blocks (full band 3, diagonal, tridiagonal) comes apart into
    /// exactly those; one coupling entry (or a shared pattern that couples) joins them; two
    /// neighbouring blocks of the same band stay one.
    #[test]
    fn diagonal_blocks_follow_the_non_zero_pattern() {
        let mut a = SymBanded::zeros(10, 3);
        for i in 0..10 {
            a.add(i, i, 5.0);
        }
        for i in 1..4 {
            for j in 0..i {
                a.add(i, j, 0.5);
            }
        }
        for i in 7..10 {
            a.add(i, i - 1, -1.0);
        }
        let bl = |start, n, bw| Block { start, n, bw };
        assert_eq!(
            diagonal_blocks(&[&a]),
            [bl(0, 4, 3), bl(4, 2, 0), bl(6, 4, 1)]
        );
        let mut c = SymBanded::zeros(10, 3);
        c.add(6, 5, 1e-30);
        assert_eq!(
            diagonal_blocks(&[&a, &c]),
            [bl(0, 4, 3), bl(4, 1, 0), bl(5, 5, 1)]
        );
        c.add(4, 3, 1e-30);
        assert_eq!(diagonal_blocks(&[&a, &c]), [bl(0, 5, 3), bl(5, 5, 1)]);
        c.add(7, 4, 1e-30);
        assert_eq!(diagonal_blocks(&[&a, &c]), [bl(0, 10, 3)]);
        // Two tridiagonal runs that touch without coupling: one block of band 1.
        let mut t = SymBanded::zeros(6, 3);
        for i in 0..6 {
            t.add(i, i, 2.0);
            if i % 3 != 0 {
                t.add(i, i - 1, -1.0);
            }
        }
        assert_eq!(diagonal_blocks(&[&t]), [bl(0, 6, 1)]);
        // The factor solves it block by block, the same as the whole band.
        let f = BandedCholesky::factor(&a).unwrap();
        assert_eq!(f.blocks().len(), 3);
        let w = BandedCholesky::factor_whole(&a).unwrap();
        let rhs: Vec<f64> = (0..10).map(|i| (i as f64 * 1.3).sin()).collect();
        let (mut x, mut y) = (rhs.clone(), rhs.clone());
        f.solve_in_place(&mut x);
        w.solve_in_place(&mut y);
        assert_eq!(x, y);
        let mut r = vec![0.0; 10];
        a.mul_into(&x, &mut r);
        for i in 0..10 {
            assert!((r[i] - rhs[i]).abs() < 1e-14, "residual {i}");
        }
        // Products: two matrices split alike (block by block), and split differently (each
        // alone: the whole bands), against the symmetric product.
        let full = a.combine(1.0, &c, 1.0);
        let (fa, fc) = (FullBand::new(&a), FullBand::new(&full));
        assert_eq!((fa.parts.len(), fc.parts.len()), (3, 0));
        let (pa, pa2) = FullBand::pair(&a, &a);
        assert_eq!(pa.parts.len(), 3);
        for (f1, f2, second) in [(&fa, &fc, &full), (&pa, &pa2, &a)] {
            let (mut y1, mut y2, mut y) = (vec![0.0; 10], vec![0.0; 10], vec![0.0; 10]);
            a.mul_into(&rhs, &mut y1);
            second.mul_into(&x, &mut y2);
            FullBand::mul2_into(f1, 2.0, &rhs, f2, -0.5, &x, &mut y);
            for i in 0..10 {
                assert!(
                    (y[i] - (2.0 * y1[i] - 0.5 * y2[i])).abs() < 1e-13,
                    "row {i}"
                );
            }
        }
    }

    fn bits(x: &[f64]) -> Vec<u64> {
        x.iter().map(|v| v.to_bits()).collect()
    }

    /// Every preset bridge (rigid and hinged, steel and aluminium; 0.5 m elements and R1's
    /// 0.005 s step): the vertical–torsional M and K never couple a roll DOF to a heave or pitch
    /// DOF, and roll DOFs reach only their neighbours (read off the DOF labels, entry by
    /// entry), so the stepped A0 = K + a0 M + a1 (α M + β K) comes apart into the heave–pitch
    /// block at half-bandwidth 3 and the roll block at 1. The split solve, product and explicit
    /// inverse give bitwise what the whole band gives (the skipped products are with exact
    /// zeros; a zero roll block stays +0.0 either way), the solve also against the residual of
    /// A0 itself.
    #[test]
    fn split_solve_equals_whole_band_solve_on_every_preset() {
        use crate::fem::element::dof;
        for name in crate::presets::names() {
            let req = format!(
                r#"{{"bridge": "{name}", "vehicles": [{{"mass_t": 50, "axle_count": 2,
                "axle_spacing_m": 6}}], "speed_kmh": 15,
                "analysis": {{"element_length_m": 0.5, "time_step_s": 0.005}}}}"#
            );
            let p = crate::fem::prepared_from_request(&req);
            let vt = &p.model.vt;
            let n = vt.n();
            let roll: Vec<bool> = vt.dofs.iter().map(|d| d.local == dof::RX).collect();
            let n_hp = roll.iter().filter(|&&r| !r).count();
            assert!(roll[..n_hp].iter().all(|&r| !r), "{name}: roll DOFs last");
            for i in 0..n {
                for j in i.saturating_sub(vt.k.bandwidth())..i {
                    let zero = roll[i] != roll[j] || (roll[i] && i - j > 1);
                    if zero {
                        assert_eq!(vt.k.get(i, j), 0.0, "{name}: K[{i}][{j}]");
                        assert_eq!(vt.m.get(i, j), 0.0, "{name}: M[{i}][{j}]");
                    }
                }
            }
            let c = crate::fem::newmark::Constants::average_acceleration(0.005);
            let (alpha, beta) = (p.damping.alpha_m, p.damping.beta_k);
            let (ck, cm) = c.effective_coefficients(alpha, beta);
            let a0 = vt.k.combine(ck, &vt.m, cm);
            let expect = [
                Block {
                    start: 0,
                    n: n_hp,
                    bw: 3,
                },
                Block {
                    start: n_hp,
                    n: n - n_hp,
                    bw: 1,
                },
            ];
            assert_eq!(diagonal_blocks(&[&vt.m, &vt.k]), expect, "{name}");
            let split = BandedCholesky::factor(&a0).unwrap();
            assert_eq!(split.blocks(), expect, "{name}");
            let whole = BandedCholesky::factor_whole(&a0).unwrap();
            assert!(whole.blocks().is_empty());
            // A dense right-hand side, and one with a zero roll block (no eccentricity).
            let dense: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 1e5).collect();
            let no_roll: Vec<f64> = (0..n)
                .map(|i| if roll[i] { 0.0 } else { dense[i] })
                .collect();
            for rhs in [&dense, &no_roll] {
                // Bitwise with every factor substituted as one chain; in halves (each block's
                // own, the whole band's at its own middle) equal to round-off.
                let (mut x, mut y) = (rhs.clone(), rhs.clone());
                one_chain(&split).solve_in_place(&mut x);
                one_chain(&whole).solve_in_place(&mut y);
                assert_eq!(bits(&x), bits(&y), "{name}: split and whole-band solve");
                let (mut xh, mut yh) = (rhs.clone(), rhs.clone());
                split.solve_in_place(&mut xh);
                whole.solve_in_place(&mut yh);
                let xs = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                for i in 0..n {
                    assert!(
                        (xh[i] - x[i]).abs() <= 1e-13 * xs,
                        "{name}: split in halves {i}"
                    );
                    assert!(
                        (yh[i] - x[i]).abs() <= 1e-13 * xs,
                        "{name}: whole in halves {i}"
                    );
                }
                let x = xh;
                let mut r = vec![0.0; n];
                a0.mul_into(&x, &mut r);
                let scale = rhs.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                for i in 0..n {
                    assert!((r[i] - rhs[i]).abs() < 1e-9 * scale, "{name}: residual {i}");
                }
            }
            // r = M x1 + β K x2, as the time loop forms it.
            let (fm, fk) = FullBand::pair(&vt.m, &vt.k);
            let (wm, wk) = (FullBand::whole(&vt.m), FullBand::whole(&vt.k));
            let x2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
            let x2_no_roll: Vec<f64> = (0..n).map(|i| if roll[i] { 0.0 } else { x2[i] }).collect();
            // The last pair has a zero roll block in both vectors: skipped.
            for (x1, x2) in [(&dense, &x2), (&no_roll, &x2), (&no_roll, &x2_no_roll)] {
                let (mut y1, mut y2) = (vec![0.0; n], vec![0.0; n]);
                FullBand::mul2_into(&fm, 1.0, x1, &fk, beta, x2, &mut y1);
                FullBand::mul2_into(&wm, 1.0, x1, &wk, beta, x2, &mut y2);
                assert_eq!(bits(&y1), bits(&y2), "{name}: split and whole-band product");
            }
            // The explicit inverse on an eccentric axle's row (heave, pitch and roll entries).
            let (si, wi) = (
                DenseInverse::new(&one_chain(&split)).unwrap(),
                DenseInverse::new(&one_chain(&whole)).unwrap(),
            );
            let node = p.model.midspan_node();
            let mut row = SparseRow::default();
            for (local, v) in [(dof::UY, 0.7), (dof::RZ, -0.2), (dof::RX, 0.9)] {
                row.push(p.model.node_dofs[node][local].unwrap(), v);
            }
            let (mut x, mut y) = (dense.clone(), dense.clone());
            si.apply_add(&row, -2.5, &mut x);
            wi.apply_add(&row, -2.5, &mut y);
            assert_eq!(bits(&x), bits(&y), "{name}: split and whole-band inverse");
            assert_eq!(si.bilinear(&row, &row), wi.bilinear(&row, &row), "{name}");
            // The rows of one span applied together (up to four) against one pass per entry,
            // in two orders of the same six entries (two nodes' heave, pitch and roll): bitwise.
            let d = &p.model.node_dofs;
            for order in [
                [
                    (node, dof::UY),
                    (node, dof::RZ),
                    (node + 1, dof::UY),
                    (node + 1, dof::RZ),
                ],
                [
                    (node, dof::UY),
                    (node, dof::RZ),
                    (node, dof::RX),
                    (node + 1, dof::UY),
                ],
            ] {
                let mut row = SparseRow::default();
                for (k, (nd, local)) in order.into_iter().chain([(node + 1, dof::RX)]).enumerate() {
                    row.push(d[nd][local].unwrap(), 0.3 + k as f64);
                }
                for inv in [&si, &wi] {
                    let mut x = dense.clone();
                    inv.apply_add(&row, -2.5, &mut x);
                    let mut y = dense.clone();
                    for k in 0..row.len {
                        let a = -2.5 * row.val[k];
                        let (lo, hi) = inv.span[row.idx[k]];
                        let r = &inv.rows[row.idx[k] * n + lo..row.idx[k] * n + hi];
                        for (o, r) in y[lo..hi].iter_mut().zip(r) {
                            *o = a.mul_add(*r, *o);
                        }
                    }
                    assert_eq!(bits(&x), bits(&y), "{name}: apply_add one pass per entry");
                }
            }
            // A contact row's own order (heave, roll, pitch at each node: the spans
            // interleaved) over three nodes: five heave–pitch entries (a pass of four and one
            // of one) and three roll entries, each span's taken together.
            let mut row = SparseRow::default();
            for (k, (nd, local)) in (node..node + 3)
                .flat_map(|nd| [(nd, dof::UY), (nd, dof::RX), (nd, dof::RZ)])
                .take(8)
                .enumerate()
            {
                row.push(d[nd][local].unwrap(), 0.45 - 0.1 * k as f64);
            }
            assert_eq!(row.len, 8);
            for inv in [&si, &wi] {
                let mut x = dense.clone();
                inv.apply_add(&row, 1.5, &mut x);
                let mut y = dense.clone();
                for k in 0..row.len {
                    let a = 1.5 * row.val[k];
                    let (lo, hi) = inv.span[row.idx[k]];
                    let r = &inv.rows[row.idx[k] * n + lo..row.idx[k] * n + hi];
                    for (o, r) in y[lo..hi].iter_mut().zip(r) {
                        *o = a.mul_add(*r, *o);
                    }
                }
                assert_eq!(
                    bits(&x),
                    bits(&y),
                    "{name}: interleaved spans, one pass per entry"
                );
            }
        }
    }

    /// The fixed-window Cholesky rows and pivot-scaled copies (bands 1–5) against the plain
    /// loops, bitwise, also for matrices shorter than their band and for partial row ranges.
    #[test]
    fn windowed_factor_rows_equal_the_generic_loops() {
        for (n, b) in [
            (30, 1),
            (30, 2),
            (31, 3),
            (29, 4),
            (33, 5),
            (4, 5),
            (2, 3),
            (1, 1),
        ] {
            let mut a = SymBanded::zeros(n, b);
            for i in 0..n {
                a.add(i, i, 7.0 + (i % 4) as f64 * 0.37);
                for k in 1..=b.min(i) {
                    a.add(i, i - k, (0.3 + (i * k % 5) as f64 * 0.11) / k as f64);
                }
            }
            let f = BandedCholesky::factor_whole(&a).unwrap();
            let mut l = a.a.clone();
            for (i, row) in a.a.chunks_exact(b + 1).enumerate() {
                factor_row_generic(&mut l, row, i, b).unwrap();
            }
            assert_eq!(bits(&f.l), bits(&l), "n {n} b {b}: L");
            for (lo, hi) in [(0, n), (n / 2, n), (n / 3, n / 2 + 1), (0, 1)] {
                let mut g = f.clone();
                g.dinv.fill(0.0);
                g.fwd.fill(0.0);
                g.bwd.fill(0.0);
                let mut h = g.clone();
                g.fill_scaled(lo, hi);
                h.fill_scaled_generic(lo, hi);
                assert_eq!(
                    factor_bits(&g),
                    factor_bits(&h),
                    "n {n} b {b} rows {lo}..{hi}"
                );
            }
            assert_eq!(factor_bits(&f), {
                let mut g = f.clone();
                g.fill_scaled_generic(0, n);
                factor_bits(&g)
            });
        }
    }

    /// Set A[i][i] for each (i, value).
    fn set_diag(a: &mut SymBanded, changes: &[(usize, f64)]) {
        for &(i, v) in changes {
            let w = a.bw + 1;
            a.a[i * w] = v;
        }
    }

    /// A change of diagonal entries refactors only the rows it can change, and writes only the
    /// changed entries into a product's bands: after each of a series of changes (one row; the
    /// first and the last; rows in every block; a change by one ulp; many rows), the updated
    /// factor and bands are bitwise what `factor` and `pair` build afresh, for a matrix that is
    /// one block and for one of three blocks (bands 3, 0 and 1). A change that makes the matrix
    /// indefinite reports what `factor` reports, and `revert_diagonal` restores the factor
    /// bitwise, also when an earlier block was already updated.
    #[test]
    fn diagonal_update_equals_a_fresh_factor() {
        let n = 60;
        let mut one = SymBanded::zeros(n, 3);
        let mut three = SymBanded::zeros(n, 3);
        for i in 0..n {
            one.add(i, i, 6.0 + (i % 5) as f64 * 0.3);
            for k in 1..=3.min(i) {
                one.add(i, i - k, 1.0 / (1.0 + k as f64 + (i % 3) as f64));
            }
            three.add(i, i, 4.0 + (i % 7) as f64 * 0.2);
            if i < 30 {
                for k in 1..=3.min(i) {
                    three.add(i, i - k, -0.4 / (k as f64 + (i % 2) as f64));
                }
            } else if i > 40 {
                three.add(i, i - 1, 0.7);
            }
        }
        assert_eq!(diagonal_blocks(&[&one]).len(), 1);
        assert_eq!(
            diagonal_blocks(&[&three]),
            [
                Block {
                    start: 0,
                    n: 30,
                    bw: 3
                },
                Block {
                    start: 30,
                    n: 10,
                    bw: 0
                },
                Block {
                    start: 40,
                    n: 20,
                    bw: 1
                }
            ]
        );
        let d = |a: &SymBanded, i: usize| a.get(i, i);
        for m0 in [one, three] {
            // The product's partner (as K is M's): the same pattern.
            let k = m0.combine(0.5, &m0, 0.0);
            let mut m = m0.clone();
            let mut f = BandedCholesky::factor(&m).unwrap();
            let (mut fm, _) = FullBand::pair(&m, &k);
            let ulp = f64::from_bits(d(&m, 12).to_bits() + 1);
            let series: Vec<Vec<(usize, f64)>> = vec![
                vec![(10, d(&m, 10) + 0.5)],
                vec![(0, 2.0 * d(&m, 0)), (n - 1, d(&m, n - 1) + 1.0)],
                vec![(5, 3.0), (33, 7.5), (50, 2.5)],
                vec![(20, 4.1), (21, 4.2), (22, 4.3), (45, 9.0)],
                vec![(12, ulp)],
                (0..n).step_by(7).map(|i| (i, d(&m, i) * 1.5)).collect(),
            ];
            let mut rows = Vec::new();
            for changes in &series {
                let old = m.clone();
                set_diag(&mut m, changes);
                assert!(old.diagonal_changes(&m, &mut rows));
                assert_eq!(rows, changes.iter().map(|c| c.0).collect::<Vec<_>>());
                let before = factor_bits(&f);
                f.update_diagonal(&m, &rows).unwrap();
                let fresh = BandedCholesky::factor(&m).unwrap();
                assert_eq!(factor_bits(&f), factor_bits(&fresh), "{changes:?}");
                if changes.len() > 1 {
                    assert_ne!(factor_bits(&f), before, "the factor changed");
                }
                fm.set_diagonal(&m, &rows);
                assert_eq!(band_bits(&fm), band_bits(&FullBand::pair(&m, &k).0));
            }
            // Indefinite in the last block, with a valid change in the first: the same error.
            let good = m.clone();
            let before = factor_bits(&f);
            let mut bad = m.clone();
            set_diag(&mut bad, &[(5, 5.0), (45, -1.0)]);
            assert!(good.diagonal_changes(&bad, &mut rows));
            let err = f.update_diagonal(&bad, &rows).unwrap_err();
            let expect = BandedCholesky::factor(&bad).unwrap_err();
            assert_eq!(
                (err.row, err.pivot.to_bits()),
                (expect.row, expect.pivot.to_bits())
            );
            assert_eq!(err.row, 45);
            f.revert_diagonal(&good, &rows);
            assert_eq!(factor_bits(&f), before);
            // A change off the diagonal is no diagonal change.
            let mut off = m.clone();
            off.add(40, 38, 1e-3);
            assert!(!m.diagonal_changes(&off, &mut rows));
        }
    }

    /// The preset bridges' real matrices through a series of changes of the dry hull's added
    /// mass (fem/wetted.rs: stretches of hull going dry, more of it, another stretch, all of
    /// it, none): A0 = K + a0 M + a1 (α M + β K) updated on its diagonal, its factor updated by
    /// [`BandedCholesky::update_diagonal`] and M's product bands by [`FullBand::set_diagonal`]
    /// are bitwise what combining, factoring and pairing afresh give after every change; K's
    /// bands stay what pairing with the new M gives.
    #[test]
    fn mass_changes_on_every_preset_equal_fresh_factors() {
        for name in crate::presets::names() {
            let req = format!(
                r#"{{"bridge": "{name}", "vehicles": [{{"mass_t": 50, "axle_count": 2,
                "axle_spacing_m": 6}}], "speed_kmh": 15}}"#
            );
            let p = crate::fem::prepared_from_request(&req);
            let vt = &p.model.vt;
            let c = crate::fem::newmark::Constants::average_acceleration(0.01);
            let (alpha, beta) = (p.damping.alpha_m, p.damping.beta_k);
            let (ck, cm) = (1.0 + c.a1 * beta, c.a0 + c.a1 * alpha);
            let mut wm = crate::fem::wetted::WettedMass::new(&p.model);
            let mut m = vt.m.clone();
            let mut a0 = vt.k.combine(ck, &m, cm);
            let mut f = BandedCholesky::factor(&a0).unwrap();
            assert_eq!(f.blocks().len(), 2, "{name}");
            let (mut fm, fk) = FullBand::pair(&m, &vt.k);
            let ne = p.model.elements.len();
            // Elements from..to of each pair dry.
            let dry = |r: &[(usize, usize)]| -> Vec<bool> {
                (0..ne)
                    .map(|e| r.iter().any(|&(from, to)| (from..to).contains(&e)))
                    .collect()
            };
            let (q, h) = (ne / 3, ne / 2);
            let series = [
                dry(&[(q, q + 4)]),
                dry(&[(q + 2, q + 8)]),
                dry(&[(0, 2), (h, h + 3)]),
                dry(&[(0, ne)]),
                dry(&[]),
                dry(&[(ne - 3, ne)]),
            ];
            let mut rows = Vec::new();
            for lifted in &series {
                assert!(wm.follow(lifted));
                assert!(m.diagonal_changes(&wm.m, &mut rows), "{name}");
                assert!(!rows.is_empty());
                a0.recombine_diagonal(&vt.k, ck, &wm.m, cm, &rows);
                assert_eq!(
                    sym_bits(&a0),
                    sym_bits(&vt.k.combine(ck, &wm.m, cm)),
                    "{name}"
                );
                f.update_diagonal(&a0, &rows).unwrap();
                let fresh = BandedCholesky::factor(&a0).unwrap();
                assert_eq!(factor_bits(&f), factor_bits(&fresh), "{name}: factor");
                fm.set_diagonal(&wm.m, &rows);
                let (pm, pk) = FullBand::pair(&wm.m, &vt.k);
                assert_eq!(band_bits(&fm), band_bits(&pm), "{name}: M's bands");
                assert_eq!(band_bits(&fk), band_bits(&pk), "{name}: K's bands");
                m.copy_diagonal(&wm.m, &rows);
                assert_eq!(sym_bits(&m), sym_bits(&wm.m));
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
