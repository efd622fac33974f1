use super::cholesky::*;
use super::factor::*;
use super::inverse::*;
use super::products::*;
use super::storage::*;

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
    use crate::fem::model::element::dof;
    for (name, p) in crate::fem::each_preset_prepared(|name| {
        format!(
            r#"{{"bridge": "{name}", "vehicles": [{{"mass_t": 50, "axle_count": 2,
            "axle_spacing_m": 6}}], "speed_kmh": 15,
            "analysis": {{"element_length_m": 0.5, "time_step_s": 0.005}}}}"#
        )
    }) {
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
        let c = crate::fem::integrator::constants::Constants::average_acceleration(0.005);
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
/// mass (fem/water/wetted.rs: stretches of hull going dry, more of it, another stretch, all of
/// it, none): A0 = K + a0 M + a1 (α M + β K) updated on its diagonal, its factor updated by
/// [`BandedCholesky::update_diagonal`] and M's product bands by [`FullBand::set_diagonal`]
/// are bitwise what combining, factoring and pairing afresh give after every change; K's
/// bands stay what pairing with the new M gives.
#[test]
fn mass_changes_on_every_preset_equal_fresh_factors() {
    for (name, p) in crate::fem::each_preset_prepared(|name| {
        format!(
            r#"{{"bridge": "{name}", "vehicles": [{{"mass_t": 50, "axle_count": 2,
            "axle_spacing_m": 6}}], "speed_kmh": 15}}"#
        )
    }) {
        let vt = &p.model.vt;
        let c = crate::fem::integrator::constants::Constants::average_acceleration(0.01);
        let (alpha, beta) = (p.damping.alpha_m, p.damping.beta_k);
        let (ck, cm) = (1.0 + c.a1 * beta, c.a0 + c.a1 * alpha);
        let mut wm = crate::fem::water::wetted::WettedMass::new(&p.model);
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
