//! The hand-written kernels (`fem::banded`, `fem::modal`) agree with faer, the library they are
//! benchmarked against (`benches/kernels.rs`, ARCHITECTURE.md "Kernels"): the time loop's
//! banded solve and product against faer's sparse Cholesky and sparse product, the lowest 12
//! modes against faer's dense self-adjoint eigensolver of L⁻¹ K L⁻ᵀ (M = L Lᵀ). The matrices
//! are the reference bridge's own (`ribbon-84-rigid-steel` and the hinged one, 1 m elements).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{LltRef, SymmetricOrdering, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Accum, Conj, Mat, Par, Side};
use pontoon::fem::banded::{BandedCholesky, FullBand, SymBanded};
use pontoon::fem::{self, modal};

fn prepared(bridge: &str) -> fem::PreparedBridge {
    let req = format!(
        r#"{{"bridge": "{bridge}", "vehicles": [{{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}}],
            "speed_kmh": 15, "analysis": {{"element_length_m": 1.0}}}}"#
    );
    let s = pontoon::request::parse_request(&req)
        .unwrap()
        .validate()
        .unwrap();
    fem::prepare(&s.bridge, &s.analysis).unwrap()
}

fn sparse(a: &SymBanded) -> SparseColMat<usize, f64> {
    let (n, b) = (a.n(), a.bandwidth());
    let mut t = Vec::new();
    for j in 0..n {
        for i in j.saturating_sub(b)..=(j + b).min(n - 1) {
            if a.get(i, j) != 0.0 {
                t.push(Triplet::new(i, j, a.get(i, j)));
            }
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let num = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    num / b.iter().map(|y| y * y).sum::<f64>().sqrt()
}

#[test]
fn banded_solve_and_product_match_faer_sparse() {
    for bridge in ["ribbon-84-rigid-steel", "ribbon-84-hinged-steel"] {
        let p = prepared(bridge);
        let (m, k) = (&p.model.vt.m, &p.model.vt.k);
        let n = m.n();
        // The time loop's effective matrix at h = 0.005 s.
        let c = fem::integrator::constants::Constants::average_acceleration(0.005);
        let (alpha, beta) = (p.damping.alpha_m, p.damping.beta_k);
        let a0 = k.combine(1.0 + c.a1 * beta, m, c.a0 + c.a1 * alpha);
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin() * 1e4).collect();

        let mut x = rhs.clone();
        BandedCholesky::factor(&a0).unwrap().solve_in_place(&mut x);

        let a0s = sparse(&a0);
        let sym = factorize_symbolic_cholesky(
            a0s.symbolic(),
            Side::Lower,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .unwrap();
        let mut values = vec![0.0; sym.len_val()];
        let mut buf =
            MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        sym.factorize_numeric_llt(
            &mut values,
            a0s.as_ref(),
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .unwrap();
        let mut xf = Mat::from_fn(n, 1, |i, _| rhs[i]);
        let mut buf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
        LltRef::new(&sym, &values).solve_in_place_with_conj(
            Conj::No,
            xf.as_mut(),
            Par::Seq,
            MemStack::new(&mut buf),
        );
        let xf: Vec<f64> = (0..n).map(|i| xf[(i, 0)]).collect();
        let d = rel_diff(&x, &xf);
        assert!(d < 1e-9, "{bridge}: banded solve vs faer: {d:e}");

        // r = M x1 + β K x2.
        let x2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut y = vec![0.0; n];
        FullBand::mul2_into(
            &FullBand::new(m),
            1.0,
            &rhs,
            &FullBand::new(k),
            beta,
            &x2,
            &mut y,
        );
        let mut yf = Mat::<f64>::zeros(n, 1);
        let (x1m, x2m) = (
            Mat::from_fn(n, 1, |i, _| rhs[i]),
            Mat::from_fn(n, 1, |i, _| x2[i]),
        );
        faer::sparse::linalg::matmul::sparse_dense_matmul(
            yf.as_mut(),
            Accum::Replace,
            sparse(m).as_ref(),
            x1m.as_ref(),
            1.0,
            Par::Seq,
        );
        faer::sparse::linalg::matmul::sparse_dense_matmul(
            yf.as_mut(),
            Accum::Add,
            sparse(k).as_ref(),
            x2m.as_ref(),
            beta,
            Par::Seq,
        );
        let yf: Vec<f64> = (0..n).map(|i| yf[(i, 0)]).collect();
        let d = rel_diff(&y, &yf);
        assert!(d < 1e-9, "{bridge}: full-band product vs faer: {d:e}");
    }
}

#[test]
fn subspace_iteration_matches_faer_dense_eigensolver() {
    for bridge in ["ribbon-84-rigid-steel", "ribbon-84-hinged-steel"] {
        let p = prepared(bridge);
        let (m, k) = (&p.model.vt.m, &p.model.vt.k);
        let n = m.n();
        let hand = modal::lowest_modes(&p.k_factor, m, 12).unwrap();

        // Inverted (K = L Lᵀ, C = L⁻¹ M L⁻ᵀ, μ = 1/ω²) so that the low modes are the largest
        // eigenvalues and keep full relative accuracy: the direct form L_M⁻¹ K L_M⁻ᵀ spans
        // ω² up to ~1e9 and gives the lowest ones only to ~1e-8.
        let dense = |a: &SymBanded| Mat::from_fn(n, n, |i, j| a.get(i, j));
        let l = dense(k).llt(Side::Lower).unwrap();
        let lm = l.L();
        let mut x = dense(m);
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(lm, x.as_mut(), Par::Seq);
        let mut c = x.transpose().to_owned();
        faer::linalg::triangular_solve::solve_lower_triangular_in_place(lm, c.as_mut(), Par::Seq);
        let mu = c.self_adjoint_eigenvalues(Side::Lower).unwrap();
        for (i, md) in hand.iter().enumerate() {
            let (w2, wf2) = (md.omega * md.omega, 1.0 / mu[n - 1 - i]);
            assert!(
                (w2 - wf2).abs() <= 1e-9 * wf2,
                "{bridge} mode {i}: ω² {w2} vs faer {wf2}"
            );
        }
    }
}
