//! Factoring a symmetric positive-definite banded matrix: the whole band row by row, or
//! block by block when it is block-diagonal; the pivot-scaled columns the substitutions read.

use super::cholesky::{BandedCholesky, HALVES_FROM, NotPositiveDefinite};
use super::simd;
use super::storage::{SymBanded, diagonal_blocks};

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

    /// [`Self::factor_whole`] without `Halves`: every solve is one chain. For a factor used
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
    pub(super) fn build_halves(&mut self) {
        let n = self.n;
        if n < HALVES_FROM || !self.parts.is_empty() || !matches!(self.bw, 1 | 3) {
            self.halves = None;
            return;
        }
        let mut h = self.halves.take().unwrap_or_default();
        // Under the dispatch, like the substitutions the columns come from: outside it every
        // `mul_add` of `fwd_w`/`bwd_w` is a call to the library's `fma` (docs/performance.md,
        // *The halves' columns under the dispatch*). The same operations either way.
        simd::dispatch(
            #[inline(always)]
            || match self.bw {
                1 => h.fill::<2>(self.rows::<2>(), n),
                _ => h.fill::<4>(self.rows::<4>(), n),
            },
        );
        self.halves = Some(h);
    }

    /// `dinv`, and `fwd` and `bwd` from it and L, where L's rows `lo..hi` changed.
    pub(super) fn fill_scaled(&mut self, lo: usize, hi: usize) {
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
    pub(super) fn fill_scaled_w<const W: usize>(&mut self, lo: usize, hi: usize) {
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

    pub(super) fn fill_scaled_generic(&mut self, lo: usize, hi: usize) {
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
}

/// Row i of L (A = L Lᵀ at half-bandwidth b; `l` holds L's rows of b+1 entries, L[i][i−k] at
/// `l[i*(b+1) + k]`) from row i of A (`a[k]` = A[i][i−k], k ≤ min(i, b) read) and L's rows
/// before it, written into `l`. Returns whether any entry written changed, bitwise. Rows with
/// a full band at the bands the bridge produces take fixed-size windows (unrolled, no bounds
/// checks): the same operations in the same order, so the same bits.
#[inline(always)]
pub(super) fn factor_row(
    l: &mut [f64],
    a: &[f64],
    i: usize,
    b: usize,
) -> Result<bool, NotPositiveDefinite> {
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
pub(super) fn factor_row_w<const W: usize>(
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
pub(super) fn factor_row_generic(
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
