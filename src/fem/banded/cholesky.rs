//! The factor of a symmetric positive-definite banded matrix, as stored: L, its pivot-scaled
//! columns and rows, its diagonal blocks' own factors and a long factor's two halves.

use super::storage::Block;

/// Cholesky factor L (A = L Lᵀ) of a symmetric positive-definite banded matrix.
#[derive(Debug, Clone)]
pub struct BandedCholesky {
    pub(super) n: usize,
    pub(super) bw: usize,
    pub(super) l: Vec<f64>,
    /// 1 / L[i][i].
    pub(super) dinv: Vec<f64>,
    /// Column form of the forward pass: `fwd[i*(b+1) + k]` = L[i+k][i] / L[i][i].
    pub(super) fwd: Vec<f64>,
    /// Row form of the backward pass: `bwd[i*(b+1) + k]` = L[i][i−k] / L[i][i].
    pub(super) bwd: Vec<f64>,
    /// When the matrix is block-diagonal ([`diagonal_blocks`]): each block's own factor, at
    /// its own bandwidth (the whole-band fields above are then empty). The factor of a block
    /// diagonal matrix is block diagonal with the same bands, so this skips only products
    /// with exact zeros: the same values, up to the sign of a zero.
    pub(super) parts: Vec<(Block, BandedCholesky)>,
    /// A long factor of half-bandwidth 1 or 3 ([`HALVES_FROM`] rows on): its substitution in
    /// two halves side by side.
    pub(super) halves: Option<Halves>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("matrix is not positive definite (pivot {pivot} at row {row})")]
pub struct NotPositiveDefinite {
    pub row: usize,
    pub pivot: f64,
}

/// The factor's arrays a substitution reads: `fwd`, `bwd` (rows of W) and `dinv`.
pub(super) type Rows<'a, const W: usize> = (&'a [[f64; W]], &'a [[f64; W]], &'a [f64]);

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
pub(super) struct Halves {
    pub(super) m: usize,
    /// Column k (k < b) at `k·(n−m)`: L22⁻¹ e_{m+k}.
    pub(super) g: Vec<f64>,
    /// Column k at `k·m`: L11⁻ᵀ e_{m−1−k}.
    pub(super) h: Vec<f64>,
}

/// Rows from which a factor of half-bandwidth 1 or 3 is substituted in halves.
pub(super) const HALVES_FROM: usize = 96;

impl BandedCholesky {
    pub fn n(&self) -> usize {
        self.n
    }
    /// The diagonal blocks solved apart (empty: one block, the whole band).
    pub fn blocks(&self) -> Vec<Block> {
        self.parts.iter().map(|p| p.0).collect()
    }

    pub(super) fn rows<const W: usize>(&self) -> Rows<'_, W> {
        (
            self.fwd.as_chunks::<W>().0,
            self.bwd.as_chunks::<W>().0,
            &self.dinv,
        )
    }
}
