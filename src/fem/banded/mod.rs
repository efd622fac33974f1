//! Symmetric banded matrices: storage, products and an in-place Cholesky factorisation with
//! its substitutions, updates and a dense inverse for small blocks.
//!
//! The bridge's matrices are banded because nodes are numbered along the bridge; with
//! three vertical-plane DOFs per node (heave, pitch, roll) the half-bandwidth is 5. A
//! factorisation costs O(n·b²) and a solve O(n·b), so a crossing of thousands of steps is
//! cheap. Storage is row-major lower band: `a[i*(b+1) + k]` holds A[i][i-k].
//!
//! One room per operation, as faer lays out a decomposition (`factor`, `solve`, `update`,
//! `inverse`):
//! - `storage`: `SymBanded` (the lower band), its diagonal blocks (`diagonal_blocks`).
//! - `products`: `FullBand`, the time loop's products by diagonals; `SparseRow`.
//! - `cholesky`: the factor's storage, `BandedCholesky`, and its two halves (`Halves`).
//! - `factor`: factoring a matrix (whole band or block by block), row by row.
//! - `update`: redoing a factor from a changed diagonal on (`update_diagonal`).
//! - `solve`: the forward and backward substitutions, in one chain, two halves or a pair.
//! - `inverse`: `DenseInverse`, rows of A⁻¹ solved when first read.
//! - `simd`: the runtime choice of AVX2 and FMA for the kernels above.
//!
//! No file imports another back (checked by `tests/module_graph.rs`): `storage` is the
//! bottom; `products` and `cholesky` import it; `factor`, `solve` and `inverse` import the
//! factor's storage (`cholesky`); `update` imports `factor` (its rows are factored again).

mod cholesky;
mod factor;
mod inverse;
mod products;
pub(in crate::fem) mod simd;
mod solve;
mod storage;
mod update;

pub use cholesky::{BandedCholesky, NotPositiveDefinite};
pub use inverse::{DENSE_INVERSE_MAX_N, DenseInverse};
pub use products::{FullBand, SparseRow};
pub use storage::{Block, SymBanded, diagonal_blocks};

#[cfg(test)]
pub(super) mod tests;
