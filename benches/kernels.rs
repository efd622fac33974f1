//! The solver's linear-algebra kernels, hand-written (`fem::banded`, `fem::modal`) against faer.
//!
//! Two bridges: R1's `ribbon-84-rigid-steel` at 0.5 m elements, and a 400 m ribbon (50
//! pontoons × 8 m, the same section) at 0.25 m elements. Per bridge:
//! - `factor`: the time loop's effective matrix A0 = K + a0 M + a1 C (h = 0.005 s);
//! - `solve`: one time step's solve with that factor;
//! - `product`: one time step's r = M x1 + β K x2;
//! - `modes12`: the lowest 12 modes of K φ = ω² M φ (K's factor given);
//! - `reduced_eigen`: the p×p (p = 24) generalised eigenproblem inside each subspace sweep.
//!
//! faer runs sequentially (`Par::Seq`, as the solver's workers do) with its scratch allocated
//! once outside the timed loop; its sparse Cholesky orders with AMD (a band needs no
//! reordering, AMD keeps its fill the same). The dense variants are run on the 84 m bridge
//! only: at n ≈ 19 k they cost O(n³) and are no contest.
//! Run: `cargo bench --bench kernels`. Figures and the decision: ARCHITECTURE.md, "Kernels".

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{
    LltRef, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Accum, Conj, Mat, Par, Side};
use nalgebra::DMatrix;
use pontoon::fem::banded::{BandedCholesky, FullBand, SymBanded};
use pontoon::fem::{self, modal};
use std::hint::black_box;
use std::time::Duration;

struct Case {
    name: &'static str,
    m: SymBanded,
    k: SymBanded,
    a0: SymBanded,
    kf: BandedCholesky,
    beta: f64,
    dense: bool,
}

fn case(name: &'static str, request: &str, dense: bool) -> Case {
    let s = pontoon::request::parse_request(request)
        .unwrap()
        .validate()
        .unwrap();
    let p = fem::prepare(&s.bridge, &s.analysis).unwrap();
    let (m, k) = (p.model.vt.m.clone(), p.model.vt.k.clone());
    let c = fem::integrator::constants::Constants::average_acceleration(0.005);
    let (alpha, beta) = (p.damping.alpha_m, p.damping.beta_k);
    let a0 = k.combine(1.0 + c.a1 * beta, &m, c.a0 + c.a1 * alpha);
    Case {
        name,
        kf: p.k_factor.clone(),
        m,
        k,
        a0,
        beta,
        dense,
    }
}

fn cases() -> Vec<Case> {
    vec![
        case("84m/0.5m", include_str!("../docs/examples/r1.json"), true),
        case(
            "400m/0.25m",
            r#"{"bridge": {"name": "ribbon-400", "pontoon_count": 50, "pontoon_length_m": 8.0,
                 "width_m": 8.13, "depth_m": 1.12,
                 "section": {"area_m2": 0.103, "iz_m4": 0.015, "iy_m4": 0.048, "j_m4": 0.063},
                 "material": "steel", "mass_per_length_kg_m": 812.0},
                "vehicles": [{"mass_t": 50, "axle_count": 2, "axle_spacing_m": 6}],
                "speed_kmh": 15, "analysis": {"element_length_m": 0.25}}"#,
            false,
        ),
    ]
}

/// The full symmetric matrix as a faer sparse column matrix (both triangles).
fn sparse(a: &SymBanded) -> SparseColMat<usize, f64> {
    let (n, b) = (a.n(), a.bandwidth());
    let mut t = Vec::new();
    for j in 0..n {
        for i in j.saturating_sub(b)..=(j + b).min(n - 1) {
            let v = a.get(i, j);
            if v != 0.0 {
                t.push(Triplet::new(i, j, v));
            }
        }
    }
    SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
}

fn dense(a: &SymBanded) -> Mat<f64> {
    Mat::from_fn(a.n(), a.n(), |i, j| a.get(i, j))
}

fn symbolic(a: &SparseColMat<usize, f64>) -> SymbolicCholesky<usize> {
    factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        Default::default(),
    )
    .unwrap()
}

fn numeric(sym: &SymbolicCholesky<usize>, a: &SparseColMat<usize, f64>, values: &mut [f64]) {
    let mut buf =
        MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
    sym.factorize_numeric_llt(
        values,
        a.as_ref(),
        Side::Lower,
        Default::default(),
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .unwrap();
}

/// The lowest `q` modes by a dense eigensolve in faer, inverted for accuracy at the low end:
/// K = L Lᵀ, C = L⁻¹ M L⁻ᵀ, μ = 1/ω² (the largest μ are the lowest modes), φ = L⁻ᵀ v.
fn faer_dense_modes(k: &SymBanded, m: &SymBanded, q: usize) -> (Vec<f64>, Mat<f64>) {
    let n = k.n();
    let l = dense(k).llt(Side::Lower).unwrap();
    let lm = l.L();
    let mut x = dense(m);
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(lm, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(lm, c.as_mut(), Par::Seq);
    let e = c.self_adjoint_eigen(Side::Lower).unwrap();
    let mut u = e.U().subcols(n - q, q).to_owned();
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        lm.transpose(),
        u.as_mut(),
        Par::Seq,
    );
    ((0..q).map(|i| (1.0 / e.S()[n - 1 - i]).sqrt()).collect(), u)
}

/// `modal::reduced_eigen` written with faer: ascending eigenpairs of Kr Q = Mr Q Λ, Qᵀ Mr Q = I.
fn reduced_eigen_faer(kr: &Mat<f64>, mr: &Mat<f64>) -> Option<(Vec<f64>, Mat<f64>)> {
    let l = mr.llt(Side::Lower).ok()?;
    let lm = l.L();
    let mut x = kr.clone();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(lm, x.as_mut(), Par::Seq);
    let mut c = x.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(lm, c.as_mut(), Par::Seq);
    let e = c.self_adjoint_eigen(Side::Lower).ok()?;
    let mut q = e.U().to_owned();
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(
        lm.transpose(),
        q.as_mut(),
        Par::Seq,
    );
    Some(((0..kr.nrows()).map(|i| e.S()[i]).collect(), q))
}

/// A p×p SPD pair like a subspace sweep's (Kr, Mr): Mr close to I, Kr spread over decades.
fn reduced_pair(p: usize) -> (DMatrix<f64>, DMatrix<f64>) {
    let kr = DMatrix::from_fn(p, p, |i, j| {
        let d = if i == j {
            10f64.powf(i as f64 / 4.0)
        } else {
            0.0
        };
        d + 0.01 / (1.0 + (i + j) as f64)
    });
    let mr = DMatrix::from_fn(p, p, |i, j| {
        if i == j {
            1.0
        } else {
            0.02 / (1.0 + (i as f64 - j as f64).abs())
        }
    });
    (kr, mr)
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(Par::Seq);
    for cs in cases() {
        let n = cs.m.n();
        eprintln!("{}: n = {n}, half-bandwidth {}", cs.name, cs.m.bandwidth());
        let mut g = c.benchmark_group(format!("kernels {}", cs.name));
        g.sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(2));
        let a0s = sparse(&cs.a0);
        let sym = symbolic(&a0s);
        let mut values = vec![0.0; sym.len_val()];
        // Factorisation.
        g.bench_function("factor/hand banded", |b| {
            b.iter(|| black_box(BandedCholesky::factor(black_box(&cs.a0)).unwrap()))
        });
        g.bench_function("factor/faer sparse numeric", |b| {
            b.iter(|| numeric(&sym, black_box(&a0s), &mut values))
        });
        g.bench_function("factor/faer sparse symbolic+numeric", |b| {
            b.iter(|| {
                let s = symbolic(black_box(&a0s));
                let mut v = vec![0.0; s.len_val()];
                numeric(&s, &a0s, &mut v);
                black_box(v)
            })
        });
        let a0d = dense(&cs.a0);
        if cs.dense {
            g.bench_function("factor/faer dense llt", |b| {
                b.iter(|| black_box(black_box(&a0d).llt(Side::Lower).unwrap()))
            });
        }
        // One time step's solve.
        let hand = BandedCholesky::factor(&cs.a0).unwrap();
        numeric(&sym, &a0s, &mut values);
        let rhs: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = rhs.clone();
        g.bench_function("solve/hand banded", |b| {
            b.iter(|| {
                x.copy_from_slice(&rhs);
                hand.solve_in_place(black_box(&mut x));
            })
        });
        let mut xm = Mat::<f64>::zeros(n, 1);
        let mut buf = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
        let llt = LltRef::new(&sym, &values);
        g.bench_function("solve/faer sparse", |b| {
            b.iter(|| {
                for i in 0..n {
                    xm[(i, 0)] = rhs[i];
                }
                llt.solve_in_place_with_conj(
                    Conj::No,
                    black_box(xm.as_mut()),
                    Par::Seq,
                    MemStack::new(&mut buf),
                );
            })
        });
        if cs.dense {
            let dl = a0d.llt(Side::Lower).unwrap();
            g.bench_function("solve/faer dense", |b| {
                b.iter(|| {
                    for i in 0..n {
                        xm[(i, 0)] = rhs[i];
                    }
                    dl.solve_in_place(black_box(xm.as_mut()));
                })
            });
        }
        // One time step's product r = M x1 + β K x2.
        let (fm, fk) = (FullBand::new(&cs.m), FullBand::new(&cs.k));
        let x2: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut y = vec![0.0; n];
        g.bench_function("product/hand full band", |b| {
            b.iter(|| FullBand::mul2_into(&fm, 1.0, &rhs, &fk, cs.beta, &x2, black_box(&mut y)))
        });
        let (ms, ks) = (sparse(&cs.m), sparse(&cs.k));
        let x1m = Mat::from_fn(n, 1, |i, _| rhs[i]);
        let x2m = Mat::from_fn(n, 1, |i, _| x2[i]);
        let mut ym = Mat::<f64>::zeros(n, 1);
        g.bench_function("product/faer sparse", |b| {
            b.iter(|| {
                faer::sparse::linalg::matmul::sparse_dense_matmul(
                    ym.as_mut(),
                    Accum::Replace,
                    ms.as_ref(),
                    x1m.as_ref(),
                    1.0,
                    Par::Seq,
                );
                faer::sparse::linalg::matmul::sparse_dense_matmul(
                    ym.as_mut(),
                    Accum::Add,
                    ks.as_ref(),
                    x2m.as_ref(),
                    cs.beta,
                    Par::Seq,
                );
                black_box(&ym);
            })
        });
        // The lowest 12 modes.
        g.bench_function("modes12/hand subspace", |b| {
            b.iter(|| black_box(modal::lowest_modes(&cs.kf, black_box(&cs.m), 12).unwrap()))
        });
        if cs.dense {
            g.bench_function("modes12/faer dense inverted", |b| {
                b.iter(|| black_box(faer_dense_modes(&cs.k, black_box(&cs.m), 12)))
            });
        }
        g.finish();
    }
    // The subspace sweep's p×p problem (p = 2q = 24): nalgebra (today) against faer.
    let mut g = c.benchmark_group("kernels reduced eigen");
    g.sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    {
        let p = 24usize;
        let (kr, mr) = reduced_pair(p);
        g.bench_with_input(BenchmarkId::new("nalgebra", p), &p, |b, _| {
            b.iter(|| black_box(modal::reduced_eigen(black_box(&kr), &mr).unwrap()))
        });
        let (kf, mf) = (
            Mat::from_fn(p, p, |i, j| kr[(i, j)]),
            Mat::from_fn(p, p, |i, j| mr[(i, j)]),
        );
        g.bench_with_input(BenchmarkId::new("faer", p), &p, |b, _| {
            b.iter(|| black_box(reduced_eigen_faer(black_box(&kf), &mf).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
