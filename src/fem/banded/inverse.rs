//! The dense inverse of a small factored matrix, for the products with sparse rows the time
//! loop needs.

use super::cholesky::BandedCholesky;
use super::products::SparseRow;
use super::simd;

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
    pub(super) n: usize,
    pub(super) rows: Vec<f64>,
    /// Per row: the columns of its diagonal block (the inverse of a block-diagonal matrix is
    /// zero outside them), `0..n` for an unsplit factor; empty before the row is first filled.
    pub(super) span: Vec<(usize, usize)>,
    /// Per row: filled from the present factor.
    pub(super) ready: Vec<bool>,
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
    pub(super) fn fill(&mut self, f: &BandedCholesky, row: usize) {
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
    pub(super) fn add_span(
        &self,
        v: &SparseRow,
        scale: f64,
        o: &mut [f64],
        lo: usize,
        take: &[usize],
    ) {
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
    pub(super) fn bilinear_n<const A: usize, const B: usize>(
        &self,
        u: &SparseRow,
        v: &SparseRow,
    ) -> f64 {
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
pub(super) fn add_rows<const M: usize>(out: &mut [f64], a: [f64; M], rows: [&[f64]; M]) {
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
