//! The substitutions of a factor (L y = r, then Lᵀ x = y): the whole band in one chain, a
//! long factor in two halves side by side, two diagonal blocks as a pair, a sparse right-hand
//! side from its first non-zero row.

use super::cholesky::{BandedCholesky, Halves, Rows};
use super::products::all_positive_zero;
use super::simd;
use super::storage::Block;

impl BandedCholesky {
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
    pub(super) fn solve_from_fused(&self, first: usize, x: &mut [f64]) {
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
    pub(super) fn solve_leaf(&self, first: usize, x: &mut [f64]) {
        match self.bw {
            1 => self.solve_w::<2>(first, x),
            2 => self.solve_w::<3>(first, x),
            3 => self.solve_w::<4>(first, x),
            4 => self.solve_w::<5>(first, x),
            5 => self.solve_w::<6>(first, x),
            _ => self.solve_generic(x),
        }
    }

    pub(super) fn solve_generic(&self, x: &mut [f64]) {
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
    pub(super) fn solve_w<const W: usize>(&self, first: usize, x: &mut [f64]) {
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

impl Halves {
    /// The columns of an n-row factor's `rows`, in this value's own storage (a refactor of the
    /// same size, `refactor_rows`, allocates nothing).
    #[inline(always)]
    pub(super) fn fill<const W: usize>(&mut self, rows: Rows<'_, W>, n: usize) {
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
    pub(super) fn solve<const W: usize>(&self, rows: Rows<'_, W>, first: usize, x: &mut [f64]) {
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
pub(super) fn fwd_w<const W: usize>(
    fwd: &[[f64; W]],
    dinv: &[f64],
    x: &mut [f64],
    first: usize,
) -> [f64; W] {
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
pub(super) fn bwd_w<const W: usize>(
    bwd: &[[f64; W]],
    dinv: &[f64],
    x: &mut [f64],
) -> (f64, [f64; W]) {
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
pub(super) fn solve_pair<const WA: usize, const WB: usize>(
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
pub(super) fn fwd_pair<const WA: usize, const WB: usize>(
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
pub(super) fn bwd_pair<const WA: usize, const WB: usize>(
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

/// One row of the forward pass of `BandedCholesky::solve_w`: `col` is its pivot-scaled column,
/// `d` 1 / L[i][i], `next` row i+b's right-hand side. Returns y[i].
#[inline(always)]
pub(super) fn fwd_row<const W: usize>(
    col: &[f64; W],
    d: f64,
    next: f64,
    pend: &mut [f64; W],
) -> f64 {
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
pub(super) fn bwd_row<const W: usize>(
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
