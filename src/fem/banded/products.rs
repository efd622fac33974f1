//! Products for the time loop: the band stored as full rows (`FullBand`, by diagonals, eight
//! rows at a time, block by block), and the sparse rows of shapes and point loads.

use super::simd;
use super::storage::{Block, SymBanded, diagonal_blocks};

/// The same symmetric matrix stored as full rows of the band (2b+1 entries per row, zero
/// padded at the ends), so that y = A x is one contiguous dot product per row: no scatter,
/// and the compiler vectorises it. Used in the time loop.
#[derive(Debug, Clone)]
pub struct FullBand {
    pub(super) n: usize,
    pub(super) bw: usize,
    pub(super) rows: Vec<f64>,
    /// The interior rows' entries by diagonal, eight rows at a time: for the rows
    /// i0 = b + 8j .. i0 + 8, `blocked[(j*(2b+1) + k)*8 + r]` = A[i0+r][i0+r+k−b], so that a
    /// block of consecutive rows multiplies as element-wise products of contiguous arrays
    /// (vectorised across rows; each row still sums its terms in the order k = 0..2b), read in
    /// storage order.
    pub(super) blocked: Vec<f64>,
    /// When the matrix is block-diagonal ([`diagonal_blocks`]): each block on its own, at its
    /// own bandwidth (the product skips only zero terms, so it is the same sums).
    pub(super) parts: Vec<(Block, FullBand)>,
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

    pub(super) fn set_diagonal_entry(&mut self, i: usize, v: f64) {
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
    pub(super) fn with_blocks(m: &SymBanded, blocks: &[Block]) -> Self {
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
    pub(super) fn fill_blocked(&mut self) {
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
    pub(super) fn whole_rows(m: &SymBanded) -> Self {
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
    pub(super) fn mul2_rows(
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
    pub(super) fn mul2_w<const W: usize>(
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
    pub(super) fn mul2_block<const W: usize>(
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
pub(super) fn all_positive_zero(x: &[f64]) -> bool {
    x.iter().all(|v| v.to_bits() == 0)
}

/// Rows per block of [`FullBand`]'s product (two AVX registers).
pub(super) const BLOCK: usize = 8;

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
