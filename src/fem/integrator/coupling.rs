//! The vehicles' coupling to the structure: each vehicle's body block eliminated exactly
//! ([`Bodies`]), and the Woodbury solve of what is left ([`Woodbury::correct`]).
//!
//! Per step the coupled system (thesis eqs. 3.42/3.46/3.48, generalised to N axles and M
//! vehicles) is
//!
//! ```text
//! [A0 + Σ (μ a0 + α_j) N_j N_jᵀ] d − Σ α_j N_j g_jᵀ y = r_b      A0 = K + a0 M + a1 C
//! [a0 M_v + Σ α_j g_j g_jᵀ]     y − Σ α_j g_j N_jᵀ d = r_v      α_j = k_j + a1 c_j
//! ```
//!
//! The body block is constant and tiny, so it is eliminated exactly (with each vehicle's
//! separated or tyre-borne wheels eliminated into it); what is left is the constant banded A0
//! plus a low-rank update U S Uᵀ over the axles on the deck, solved with the Woodbury identity:
//! one banded solve for the load and one per contact (or the rows of A0⁻¹ when it is held
//! explicitly), then an m×m system ([`solve_dense_in_place`]).
//!
//! Simplification (as in the thesis' assembled equations): the contact point's convective
//! terms (v·N'·u, v²·N''·u) are neglected; for these bridges they change the contact force by
//! well under 1 %.

use super::constants::Constants;
use super::wheels::{Contact, Wheel};
use crate::fem::banded::{BandedCholesky, DenseInverse};
use crate::fem::model::vehicle::{AxleRt, Column};

/// Per vehicle: its body block a0 M_v + Σ α g gᵀ over all its axles (row-major 2×2; 1×1 uses
/// [0]) and the inverse in use (separated wheels eliminated into it).
#[derive(Clone)]
pub(super) struct Bodies {
    avv: Vec<[f64; 4]>,
    avv_inv: Vec<[f64; 4]>,
}

impl Bodies {
    /// The body blocks of `column` (their inverses are set by [`Self::refresh`]).
    pub(super) fn new(c: &Constants, column: &Column) -> Self {
        let mut avv = Vec::with_capacity(column.vehicle_dofs.len());
        for &(d0, ndof) in &column.vehicle_dofs {
            let mut a = [0.0; 4];
            for i in 0..ndof {
                a[i * 2 + i] += c.a0 * column.body_mass[d0 + i];
            }
            for ax in column
                .axles
                .iter()
                .filter(|x| x.dof0 == d0 && x.ndof == ndof && ndof > 0)
            {
                let al = ax.k + c.a1 * ax.c;
                for i in 0..ndof {
                    for j in 0..ndof {
                        a[i * 2 + j] += al * ax.g[i] * ax.g[j];
                    }
                }
            }
            avv.push(a);
        }
        let avv_inv = vec![[0.0; 4]; avv.len()];
        Self { avv, avv_inv }
    }

    /// Recompute each vehicle's body block inverse with its wheels eliminated into it: a free
    /// wheel (mass μ, suspension α = k + a1 c to the body) adds α g gᵀ − α² g gᵀ / (a0 μ + α)
    /// instead of α g gᵀ; a wheel on a compliant tyre (α_t = k_t + a1 c_t to the deck point)
    /// α g gᵀ − α² g gᵀ / (a0 μ + α + α_t); a wheel on a rigid tyre in contact rides the deck
    /// point and adds α g gᵀ.
    pub(super) fn refresh(&mut self, c: &Constants, column: &Column, wheels: &[Wheel]) {
        for (vi, &(d0, ndof)) in column.vehicle_dofs.iter().enumerate() {
            let mut a = self.avv[vi];
            for (ax, wh) in column.axles.iter().zip(wheels) {
                if ax.dof0 != d0 || ax.ndof != ndof || ndof == 0 {
                    continue;
                }
                let al = ax.k + c.a1 * ax.c;
                let b = if wh.separated {
                    c.a0 * ax.mu + al
                } else if ax.compliant() {
                    c.a0 * ax.mu + al + ax.kt + c.a1 * ax.ct
                } else {
                    continue;
                };
                let s = al * al / b;
                for i in 0..ndof {
                    for j in 0..ndof {
                        a[i * 2 + j] -= s * ax.g[i] * ax.g[j];
                    }
                }
            }
            self.avv_inv[vi] = invert_body_block(a, ndof);
        }
    }

    /// out = A_vv⁻¹ r, vehicle by vehicle.
    pub(super) fn apply_inv(&self, column: &Column, r: &[f64], out: &mut [f64]) {
        for (vi, &(d0, nd)) in column.vehicle_dofs.iter().enumerate() {
            let inv = &self.avv_inv[vi];
            match nd {
                0 => {}
                1 => out[d0] = inv[0] * r[d0],
                _ => {
                    let (r0, r1) = (r[d0], r[d0 + 1]);
                    out[d0] = inv[0] * r0 + inv[1] * r1;
                    out[d0 + 1] = inv[2] * r0 + inv[3] * r1;
                }
            }
        }
    }

    /// g_jᵀ A_vv⁻¹ g_k for two axles (zero unless on the same vehicle).
    pub(super) fn q(&self, column: &Column, j: usize, k: usize) -> f64 {
        let (aj, ak) = (&column.axles[j], &column.axles[k]);
        if aj.vehicle != ak.vehicle || aj.ndof == 0 {
            return 0.0;
        }
        let inv = &self.avv_inv[aj.vehicle];
        match aj.ndof {
            1 => aj.g[0] * inv[0] * ak.g[0],
            _ => {
                let t0 = inv[0] * ak.g[0] + inv[1] * ak.g[1];
                let t1 = inv[2] * ak.g[0] + inv[3] * ak.g[1];
                aj.g[0] * t0 + aj.g[1] * t1
            }
        }
    }
}

/// An axle in contact's coefficients in the deck's equations once its wheel and body are
/// eliminated: `(e, κ)`, the deck point's own stiffness e N Nᵀ and the coupling −κ N gᵀ to
/// its body. A rigid tyre: e = a0 μ + α, κ = α (the unsprung mass moves with the deck
/// point); a compliant one: e = α_t (a0 μ + α) / b, κ = α_t α / b, b = a0 μ + α + α_t (its
/// limit for α_t → ∞ is the rigid tyre's).
pub(super) fn coefficients(c: &Constants, ax: &AxleRt) -> (f64, f64) {
    let al = ax.k + c.a1 * ax.c;
    if ax.compliant() {
        let at = ax.kt + c.a1 * ax.ct;
        let b = c.a0 * ax.mu + al + at;
        (at * (c.a0 * ax.mu + al) / b, at * al / b)
    } else {
        (ax.mu * c.a0 + al, al)
    }
}

/// Inverse of a vehicle's body block (row-major 2×2; 1×1 uses [0]).
fn invert_body_block(a: [f64; 4], ndof: usize) -> [f64; 4] {
    match ndof {
        0 => [0.0; 4],
        1 => [1.0 / a[0], 0.0, 0.0, 0.0],
        _ => {
            let det = a[0] * a[3] - a[1] * a[2];
            [a[3] / det, -a[1] / det, -a[2] / det, a[0] / det]
        }
    }
}

/// The Woodbury correction's scratch, sized for the whole column when the stepper is built.
#[derive(Clone)]
pub(super) struct Woodbury {
    z: Vec<Vec<f64>>,
    small: Vec<f64>,
    rhs: Vec<f64>,
    s_mat: Vec<f64>,
    uy0: Vec<f64>,
    /// Uᵀ A0⁻¹ U over this pass's contacts (m × m).
    utz: Vec<f64>,
}

impl Woodbury {
    /// For `na` axles on a structure of `n` DOFs.
    pub(super) fn new(n: usize, na: usize) -> Self {
        Self {
            z: vec![vec![0.0; n]; na],
            small: vec![0.0; na * na],
            rhs: vec![0.0; na],
            s_mat: vec![0.0; na * na],
            uy0: vec![0.0; na],
            utz: vec![0.0; na * na],
        }
    }

    /// y0 = A0⁻¹ r in, the solution of the coupled deck equations out: the low-rank update
    /// over the `active` contacts, each with its `coefficients` (e, κ) by axle and `q`, g_jᵀ
    /// A_vv⁻¹ g_k, between two axles.
    pub(super) fn correct(
        &mut self,
        eff: &BandedCholesky,
        eff_inv: &mut Option<DenseInverse>,
        active: &[Contact],
        coefficients: impl Fn(usize) -> (f64, f64),
        q: impl Fn(usize, usize) -> f64,
        y0: &mut [f64],
    ) {
        // Point forces alone (no unsprung mass, no suspension: `"model": "force"`) make S zero,
        // so the correction below is exactly zero: skip it (and the inverse's rows).
        let coupled = active.iter().any(|ct| {
            let (e, kappa) = coefficients(ct.axle);
            e != 0.0 || kappa != 0.0
        });
        let m = if coupled { active.len() } else { 0 };
        if let Some(inv) = eff_inv.as_mut().filter(|_| coupled) {
            for ct in active {
                for &i in &ct.row.idx[..ct.row.len] {
                    inv.ensure(eff, i);
                }
            }
        }
        let eff_inv = &*eff_inv;
        if m > 0 {
            // Z_j = A0⁻¹ N_j (formed only without the explicit inverse, which gives Uᵀ Z and
            // the correction directly).
            if eff_inv.is_none() {
                for (jj, ct) in active.iter().enumerate() {
                    let z = &mut self.z[jj];
                    z.fill(0.0);
                    ct.row.axpy(1.0, z);
                    eff.solve_in_place(z);
                }
            }
            // S over contacts.
            for (jj, cj) in active.iter().enumerate() {
                let (ej, kj) = coefficients(cj.axle);
                for (kk, ck) in active.iter().enumerate() {
                    let (_, kk_) = coefficients(ck.axle);
                    let mut s = -kj * kk_ * q(cj.axle, ck.axle);
                    if jj == kk {
                        s += ej;
                    }
                    self.s_mat[jj * m + kk] = s;
                }
                self.uy0[jj] = cj.row.dot(y0);
            }
            // small = I + S Uᵀ Z ; rhs = S Uᵀ y0.
            // (Each sum in index order, over slices cut to m once, so the loops run without
            // bounds checks.)
            let s_mat = &self.s_mat[..m * m];
            let uy0 = &self.uy0[..m];
            for (rh, srow) in self.rhs[..m].iter_mut().zip(s_mat.chunks_exact(m)) {
                let mut acc = 0.0;
                for (a, b) in srow.iter().zip(uy0) {
                    acc += a * b;
                }
                *rh = acc;
            }
            // P = Uᵀ Z: P_{l,k} = N_l · Z_k = N_l · A0⁻¹ N_k, symmetric because A0⁻¹ is, so
            // each pair is formed once (l ≤ k) and mirrored: half the products, and P exactly
            // symmetric (the two orders differ at round-off only).
            let p = &mut self.utz[..m * m];
            for k in 0..m {
                for l in 0..=k {
                    let v = match eff_inv {
                        Some(inv) => inv.bilinear(&active[l].row, &active[k].row),
                        None => active[l].row.dot(&self.z[k]),
                    };
                    p[l * m + k] = v;
                    p[k * m + l] = v;
                }
            }
            let small = &mut self.small[..m * m];
            // Column kk of P is its row kk.
            for (kk, pcol) in self.utz[..m * m].chunks_exact(m).enumerate() {
                for (jj, srow) in s_mat.chunks_exact(m).enumerate() {
                    let mut s = if jj == kk { 1.0 } else { 0.0 };
                    for (a, b) in srow.iter().zip(pcol) {
                        s += a * b;
                    }
                    small[jj * m + kk] = s;
                }
            }
            solve_dense_in_place(&mut self.small[..m * m], &mut self.rhs[..m], m);
            for jj in 0..m {
                let x = self.rhs[jj];
                if x != 0.0 {
                    match eff_inv {
                        Some(inv) => inv.apply_add(&active[jj].row, -x, y0),
                        None => {
                            for (a, b) in y0.iter_mut().zip(&self.z[jj]) {
                                *a -= x * b;
                            }
                        }
                    }
                }
            }
        }
    }
}

/// Solve the small dense system A x = b (row-major, m×m) in place by Gaussian elimination with
/// partial pivoting; `b` receives x.
pub fn solve_dense_in_place(a: &mut [f64], b: &mut [f64], m: usize) {
    // Row slices cut once (the same operations in the same order as indexing `a[r * m + k]`).
    let a = &mut a[..m * m];
    let b = &mut b[..m];
    for col in 0..m {
        let mut p = col;
        for r in col + 1..m {
            if a[r * m + col].abs() > a[p * m + col].abs() {
                p = r;
            }
        }
        if p != col {
            let (top, bottom) = a.split_at_mut(p * m);
            top[col * m..(col + 1) * m].swap_with_slice(&mut bottom[..m]);
            b.swap(col, p);
        }
        let (upper, lower) = a.split_at_mut((col + 1) * m);
        let prow = &upper[col * m + col..(col + 1) * m];
        let piv = prow[0];
        let (b_upper, b_lower) = b.split_at_mut(col + 1);
        let bc = b_upper[col];
        for (row, br) in lower.chunks_exact_mut(m).zip(b_lower.iter_mut()) {
            let f = row[col] / piv;
            if f != 0.0 {
                for (x, &y) in row[col..].iter_mut().zip(prow) {
                    *x -= f * y;
                }
                *br -= f * bc;
            }
        }
    }
    for col in (0..m).rev() {
        let row = &a[col * m..(col + 1) * m];
        let mut s = b[col];
        for (x, y) in row[col + 1..].iter().zip(&b[col + 1..]) {
            s -= x * y;
        }
        b[col] = s / row[col];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_solver_pivots() {
        let mut a = vec![0.0, 2.0, 1.0, 1.0];
        let mut b = vec![4.0, 3.0];
        solve_dense_in_place(&mut a, &mut b, 2);
        assert!((b[0] - 1.0).abs() < 1e-14 && (b[1] - 2.0).abs() < 1e-14);
    }

    /// Partial-pivot elimination written with `a[r * m + k]` indexing, as the solver was
    /// before its loops took row slices: the reference the slices must match bit for bit.
    fn dense_reference(a: &mut [f64], b: &mut [f64], m: usize) {
        for col in 0..m {
            let mut p = col;
            for r in col + 1..m {
                if a[r * m + col].abs() > a[p * m + col].abs() {
                    p = r;
                }
            }
            if p != col {
                for k in 0..m {
                    a.swap(col * m + k, p * m + k);
                }
                b.swap(col, p);
            }
            let piv = a[col * m + col];
            for r in col + 1..m {
                let f = a[r * m + col] / piv;
                if f != 0.0 {
                    for k in col..m {
                        a[r * m + k] -= f * a[col * m + k];
                    }
                    b[r] -= f * b[col];
                }
            }
        }
        for col in (0..m).rev() {
            let mut s = b[col];
            for k in col + 1..m {
                s -= a[col * m + k] * b[k];
            }
            b[col] = s / a[col * m + col];
        }
    }

    /// The slice-based solver is bitwise the indexed reference on systems that pivot (a zero
    /// and small leading entries) and skip zero multipliers, and its answer satisfies A x = b.
    #[test]
    fn dense_solver_is_the_indexed_reference() {
        for m in 1..=9 {
            let a0: Vec<f64> = (0..m * m)
                .map(|i| {
                    let (r, c) = (i / m, i % m);
                    if (r == c && r % 3 == 0) || (r + 2 * c) % 5 == 0 {
                        0.0
                    } else {
                        ((i as f64) * 0.37).sin() + if r == c { 0.5 } else { 0.0 }
                    }
                })
                .collect();
            let b0: Vec<f64> = (0..m).map(|i| (i as f64 * 1.1).cos()).collect();
            let (mut a1, mut b1) = (a0.clone(), b0.clone());
            let (mut a2, mut b2) = (a0.clone(), b0.clone());
            solve_dense_in_place(&mut a1, &mut b1, m);
            dense_reference(&mut a2, &mut b2, m);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&b1), bits(&b2), "m = {m}");
            assert_eq!(bits(&a1), bits(&a2), "m = {m}");
            if b1.iter().all(|x| x.is_finite()) {
                for r in 0..m {
                    let s: f64 = (0..m).map(|c| a0[r * m + c] * b1[c]).sum();
                    assert!(
                        (s - b0[r]).abs() < 1e-9,
                        "m = {m}, row {r}: {s} vs {}",
                        b0[r]
                    );
                }
            }
        }
    }
}
