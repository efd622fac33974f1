//! The lowest natural modes of a block by subspace iteration, and Rayleigh damping.
//!
//! Only a handful of low modes matter (the damping needs the first two vertical ones, the
//! report the first few of each kind), so instead of a dense eigensolve of the whole model we
//! iterate a small subspace with the banded factor of K (Bathe's subspace iteration): each
//! sweep is p banded solves and a p×p generalised eigenproblem.

use nalgebra::{DMatrix, SymmetricEigen};

use super::banded::{BandedCholesky, SymBanded};

#[derive(Debug, Clone)]
pub struct Mode {
    /// Circular frequency [rad/s].
    pub omega: f64,
    /// M-normalised shape over the block's DOFs.
    pub shape: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    #[error("subspace iteration did not converge in {0} sweeps")]
    NoConvergence(usize),
    #[error("reduced mass matrix is singular")]
    Singular,
}

/// The `q` lowest eigenpairs of K φ = ω² M φ, given K's Cholesky factor.
pub fn lowest_modes(kf: &BandedCholesky, m: &SymBanded, q: usize) -> Result<Vec<Mode>, ModalError> {
    let n = m.n();
    let q = q.min(n);
    if q == 0 {
        return Ok(Vec::new());
    }
    let p = (2 * q).max(q + 8).min(n);
    // Deterministic pseudo-random start (an LCG): no structured start can miss a mode family.
    let mut seed: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let mut x: Vec<Vec<f64>> = (0..p).map(|_| (0..n).map(|_| rnd()).collect()).collect();
    let mut prev = vec![f64::INFINITY; q];
    let mut y = vec![vec![0.0; n]; p];
    let mut tmp = vec![0.0; n];
    for sweep in 0..300 {
        // Y = M X; X̄ = K⁻¹ Y.
        for j in 0..p {
            m.mul_into(&x[j], &mut y[j]);
            x[j].copy_from_slice(&y[j]);
            kf.solve_in_place(&mut x[j]);
        }
        // Kr = X̄ᵀ K X̄ = X̄ᵀ Y;  Mr = X̄ᵀ M X̄.
        let mut kr = DMatrix::<f64>::zeros(p, p);
        let mut mr = DMatrix::<f64>::zeros(p, p);
        for j in 0..p {
            m.mul_into(&x[j], &mut tmp);
            for i in 0..=j {
                let kij: f64 = x[i].iter().zip(&y[j]).map(|(a, b)| a * b).sum();
                let mij: f64 = x[i].iter().zip(&tmp).map(|(a, b)| a * b).sum();
                kr[(i, j)] = kij;
                kr[(j, i)] = kij;
                mr[(i, j)] = mij;
                mr[(j, i)] = mij;
            }
        }
        let (vals, vecs) = reduced_eigen(&kr, &mr)?;
        // X = X̄ Q.
        let mut newx = vec![vec![0.0; n]; p];
        for (c, nx) in newx.iter_mut().enumerate() {
            for r in 0..p {
                let w = vecs[(r, c)];
                if w != 0.0 {
                    for (a, b) in nx.iter_mut().zip(&x[r]) {
                        *a += w * b;
                    }
                }
            }
        }
        x = newx;
        let converged = (0..q).all(|i| ((vals[i] - prev[i]) / vals[i]).abs() < 1e-10);
        prev.copy_from_slice(&vals[..q]);
        if converged && sweep > 1 {
            return Ok((0..q)
                .map(|i| Mode {
                    omega: vals[i].max(0.0).sqrt(),
                    shape: x[i].clone(),
                })
                .collect());
        }
    }
    Err(ModalError::NoConvergence(300))
}

/// Ascending eigenpairs of Kr Q = Mr Q Λ with Qᵀ Mr Q = I (public for `benches/kernels.rs`).
pub fn reduced_eigen(
    kr: &DMatrix<f64>,
    mr: &DMatrix<f64>,
) -> Result<(Vec<f64>, DMatrix<f64>), ModalError> {
    let chol = mr.clone().cholesky().ok_or(ModalError::Singular)?;
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or(ModalError::Singular)?;
    let c = &linv * kr * linv.transpose();
    let c = (&c + c.transpose()) * 0.5;
    let eig = SymmetricEigen::new(c);
    let mut idx: Vec<usize> = (0..eig.eigenvalues.len()).collect();
    idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
    let vals: Vec<f64> = idx.iter().map(|&i| eig.eigenvalues[i]).collect();
    let v = DMatrix::from_fn(kr.nrows(), idx.len(), |r, c| eig.eigenvectors[(r, idx[c])]);
    let q = linv.transpose() * v;
    Ok((vals, q))
}

/// Rayleigh coefficients (α_M, β_K) giving damping ratio ξ at ω1 and ω2, in the closed form
/// that stays exact when ω1 ≈ ω2 (reference README item 10).
pub fn rayleigh(xi: f64, w1: f64, w2: f64) -> (f64, f64) {
    let s = w1 + w2;
    (2.0 * xi * w1 * w2 / s, 2.0 * xi / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain of springs and masses (fixed–fixed) has ω_k = 2 sqrt(k/m) sin(kπ/(2(n+1))).
    #[test]
    fn spring_mass_chain_matches_closed_form() {
        let n = 40;
        let (ks, ms) = (1000.0, 2.0);
        let mut k = SymBanded::zeros(n, 1);
        let mut m = SymBanded::zeros(n, 1);
        for i in 0..n {
            k.add(i, i, 2.0 * ks);
            m.add(i, i, ms);
            if i > 0 {
                k.add(i, i - 1, -ks);
            }
        }
        let kf = BandedCholesky::factor(&k).unwrap();
        let modes = lowest_modes(&kf, &m, 5).unwrap();
        for (j, md) in modes.iter().enumerate() {
            let exact = 2.0
                * (ks / ms).sqrt()
                * ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64)).sin();
            assert!(
                (md.omega - exact).abs() < 1e-8 * exact,
                "mode {j}: {} vs {exact}",
                md.omega
            );
        }
    }

    /// Rayleigh damping gives exactly ξ at both anchor frequencies: ξ(ω) = α/(2ω) + βω/2.
    #[test]
    fn rayleigh_hits_both_anchors_even_when_coincident() {
        for (w1, w2) in [(1.0, 3.0), (1.16, 1.1600001)] {
            let (a, b) = rayleigh(0.05, w1, w2);
            for w in [w1, w2] {
                assert!((a / (2.0 * w) + b * w / 2.0 - 0.05).abs() < 1e-9);
            }
        }
    }
}
