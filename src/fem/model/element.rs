//! The 12-DOF space-frame element (thesis §3.8.1, §3.8.6) and its water terms (§3.8.3, §3.8.7).
//!
//! Local DOFs, node 1 then node 2: `ux uy uz θx θy θz`. The bridge axis is x, y is vertical (up),
//! z lateral. Vertical bending uses Iz with (uy, θz = dv/dx); lateral bending uses Iy with
//! (uz, θy = −dw/dx). A hinge at the element's right end releases θz of node 2 only, by static
//! condensation (reference README items 1–2): lateral bending, torsion and axial force stay
//! continuous through the hinge.

/// Local DOF indices.
pub mod dof {
    pub const UX: usize = 0;
    pub const UY: usize = 1;
    pub const UZ: usize = 2;
    pub const RX: usize = 3;
    pub const RY: usize = 4;
    pub const RZ: usize = 5;
    /// Offset of node 2's DOFs.
    pub const N2: usize = 6;
}

pub type Mat12 = [[f64; 12]; 12];
pub type Vec12 = [f64; 12];

/// Section and material data the element needs (SI).
#[derive(Debug, Clone, Copy)]
pub struct Section {
    pub e: f64,
    pub g: f64,
    pub area: f64,
    pub iz: f64,
    pub iy: f64,
    pub j: f64,
    /// Mass per unit length [kg/m].
    pub mass_per_length: f64,
    /// Polar mass moment of inertia per unit length [kg·m] (ρ·J).
    pub polar_mass_per_length: f64,
}

/// Water terms per unit length.
#[derive(Debug, Clone, Copy, Default)]
pub struct WaterTerms {
    /// Heave buoyancy stiffness ρ_w g b [N/m²].
    pub heave_stiffness: f64,
    /// Roll buoyancy stiffness ρ_w g b³/12 [N·m/m].
    pub roll_stiffness: f64,
    /// Heave added mass c_m π ρ_w (b/2)² [kg/m].
    pub heave_added_mass: f64,
    /// Roll added inertia c_I ρ_w b d (b² + d²)/12 [kg·m²/m].
    pub roll_added_inertia: f64,
}

fn sym_set(m: &mut Mat12, idx: [usize; 4], block: [[f64; 4]; 4], scale: f64) {
    for a in 0..4 {
        for b in 0..4 {
            m[idx[a]][idx[b]] += block[a][b] * scale;
        }
    }
}

fn pair_set(m: &mut Mat12, i: usize, j: usize, diag: f64, off: f64) {
    m[i][i] += diag;
    m[j][j] += diag;
    m[i][j] += off;
    m[j][i] += off;
}

const V_IDX: [usize; 4] = [dof::UY, dof::RZ, dof::N2 + dof::UY, dof::N2 + dof::RZ];
const L_IDX: [usize; 4] = [dof::UZ, dof::RY, dof::N2 + dof::UZ, dof::N2 + dof::RY];

/// Hermite beam stiffness pattern for (v1, θ1, v2, θ2) with θ = dv/dx, times EI/L³.
fn beam_k(l: f64) -> [[f64; 4]; 4] {
    [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
    ]
}

/// Consistent Hermite mass pattern, times m·L/420.
fn beam_m(l: f64) -> [[f64; 4]; 4] {
    [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
    ]
}

/// Flip the sign of rotation rows/columns (θy = −dw/dx in the x–z plane).
fn flip_rot(b: [[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let s = [1.0, -1.0, 1.0, -1.0];
    let mut o = b;
    for i in 0..4 {
        for j in 0..4 {
            o[i][j] = b[i][j] * s[i] * s[j];
        }
    }
    o
}

/// Elastic stiffness of the space-frame element (thesis eq. 3.15).
pub fn stiffness(s: &Section, l: f64) -> Mat12 {
    let mut k = [[0.0; 12]; 12];
    let ea = s.e * s.area / l;
    pair_set(&mut k, dof::UX, dof::N2 + dof::UX, ea, -ea);
    let gj = s.g * s.j / l;
    pair_set(&mut k, dof::RX, dof::N2 + dof::RX, gj, -gj);
    sym_set(&mut k, V_IDX, beam_k(l), s.e * s.iz / (l * l * l));
    sym_set(&mut k, L_IDX, flip_rot(beam_k(l)), s.e * s.iy / (l * l * l));
    k
}

/// Consistent mass of the element (thesis §3.8.6, torsion ρJL/3 and ρJL/6 — README item 3).
pub fn mass(s: &Section, l: f64) -> Mat12 {
    let mut m = [[0.0; 12]; 12];
    let ml = s.mass_per_length * l;
    pair_set(&mut m, dof::UX, dof::N2 + dof::UX, ml / 3.0, ml / 6.0);
    let jl = s.polar_mass_per_length * l;
    pair_set(&mut m, dof::RX, dof::N2 + dof::RX, jl / 3.0, jl / 6.0);
    sym_set(&mut m, V_IDX, beam_m(l), ml / 420.0);
    sym_set(&mut m, L_IDX, flip_rot(beam_m(l)), ml / 420.0);
    m
}

/// Consistent Winkler foundation in heave and roll (thesis §3.8.3).
pub fn foundation(w: &WaterTerms, l: f64) -> Mat12 {
    let mut k = [[0.0; 12]; 12];
    sym_set(&mut k, V_IDX, beam_m(l), w.heave_stiffness * l / 420.0);
    let r = w.roll_stiffness * l;
    pair_set(&mut k, dof::RX, dof::N2 + dof::RX, r / 3.0, r / 6.0);
    k
}

/// Added mass in heave and roll, lumped half to each node (README item 4).
pub fn added_mass(w: &WaterTerms, l: f64) -> Mat12 {
    let mut m = [[0.0; 12]; 12];
    for n in [0, dof::N2] {
        m[n + dof::UY][n + dof::UY] += w.heave_added_mass * l / 2.0;
        m[n + dof::RX][n + dof::RX] += w.roll_added_inertia * l / 2.0;
    }
    m
}

/// Static condensation of θz at node 2 (a hinge at the element's right end): the released
/// rotation follows the others as θz2 = Σ t_c d_c with t_c = −k_(12,c)/k_(12,12) of the elastic
/// stiffness. Every element matrix X becomes Tᵀ X T, which for the stiffness is exactly
/// k'ij = kij − ki,12·k12,j / k12,12 (README item 1), and every load or shape vector N becomes Tᵀ N.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hinge {
    t: Vec12,
}

pub const HINGE_DOF: usize = dof::N2 + dof::RZ;

impl Hinge {
    pub fn from_stiffness(k: &Mat12) -> Self {
        let r = HINGE_DOF;
        let mut t = [0.0; 12];
        for (c, tc) in t.iter_mut().enumerate() {
            if c != r {
                *tc = -k[r][c] / k[r][r];
            }
        }
        Self { t }
    }
    /// Tᵀ X T, with the released row and column zero.
    pub fn condense(&self, x: &Mat12) -> Mat12 {
        let r = HINGE_DOF;
        let mut o = [[0.0; 12]; 12];
        for a in 0..12 {
            for b in 0..12 {
                if a == r || b == r {
                    continue;
                }
                o[a][b] = x[a][b]
                    + self.t[a] * x[r][b]
                    + x[a][r] * self.t[b]
                    + self.t[a] * x[r][r] * self.t[b];
            }
        }
        o
    }
    /// Tᵀ v, with the released entry zero.
    pub fn condense_vec(&self, v: &Vec12) -> Vec12 {
        let r = HINGE_DOF;
        let mut o = *v;
        for c in 0..12 {
            o[c] = if c == r { 0.0 } else { v[c] + self.t[c] * v[r] };
        }
        o
    }
    /// The released rotation recovered from the other DOFs.
    pub fn released_rotation(&self, d: &Vec12) -> f64 {
        (0..12)
            .filter(|&c| c != HINGE_DOF)
            .map(|c| self.t[c] * d[c])
            .sum()
    }
}

/// Vertical displacement of a deck point at ξ = x/L along the element and lateral offset `e`
/// from the axis, as a row over the 12 local DOFs: Hermite cubics in (uy, θz) and a linear
/// roll term, w = v(x) − e·θx(x) (a positive θx lowers the +z side).
pub fn point_shape(l: f64, xi: f64, e: f64) -> Vec12 {
    let mut n = [0.0; 12];
    let (x2, x3) = (xi * xi, xi * xi * xi);
    n[dof::UY] = 1.0 - 3.0 * x2 + 2.0 * x3;
    n[dof::RZ] = l * (xi - 2.0 * x2 + x3);
    n[dof::N2 + dof::UY] = 3.0 * x2 - 2.0 * x3;
    n[dof::N2 + dof::RZ] = l * (x3 - x2);
    n[dof::RX] = -e * (1.0 - xi);
    n[dof::N2 + dof::RX] = -e * xi;
    n
}

/// Consistent nodal load of a uniform vertical load `q` [N/m, upward positive].
pub fn uniform_vertical_load(q: f64, l: f64) -> Vec12 {
    let mut f = [0.0; 12];
    f[dof::UY] = q * l / 2.0;
    f[dof::RZ] = q * l * l / 12.0;
    f[dof::N2 + dof::UY] = q * l / 2.0;
    f[dof::N2 + dof::RZ] = -q * l * l / 12.0;
    f
}

pub fn mat_vec(m: &Mat12, v: &Vec12) -> Vec12 {
    let mut o = [0.0; 12];
    for i in 0..12 {
        o[i] = (0..12).map(|j| m[i][j] * v[j]).sum();
    }
    o
}

/// Heave added-mass coefficient of a rectangular section of aspect ratio `b/d`, heaving normal
/// to the side `b` (DNV-RP-C205, Appendix A, Table A-1, "rectangle"; C_A is referred to
/// π(b/2)² per metre). Linear interpolation between the tabulated ratios; beyond b/d = 10 the
/// value goes linearly in d/b to the flat plate's 1.0. A square gives 1.51; the thesis section
/// (b/d = 8.13/1.12 = 7.26) gives 1.18.
pub fn added_mass_coefficient_for(b_over_d: f64) -> f64 {
    const TABLE: [(f64, f64); 7] = [
        (0.1, 2.23),
        (0.2, 1.98),
        (0.5, 1.70),
        (1.0, 1.51),
        (2.0, 1.36),
        (5.0, 1.21),
        (10.0, 1.14),
    ];
    if !b_over_d.is_finite() || b_over_d <= TABLE[0].0 {
        return TABLE[0].1;
    }
    if b_over_d >= 10.0 {
        // Between b/d = 10 (1.14) and the flat plate (d/b = 0, 1.0), linear in d/b.
        let r = 1.0 / b_over_d;
        return 1.0 + (1.14 - 1.0) * r / 0.1;
    }
    for w in TABLE.windows(2) {
        let ((x0, c0), (x1, c1)) = (w[0], w[1]);
        if b_over_d <= x1 {
            return c0 + (b_over_d - x0) / (x1 - x0) * (c1 - c0);
        }
    }
    TABLE[6].1
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sec() -> Section {
        Section {
            e: 2e11,
            g: 0.8e11,
            area: 0.1,
            iz: 0.015,
            iy: 0.048,
            j: 0.063,
            mass_per_length: 800.0,
            polar_mass_per_length: 500.0,
        }
    }

    #[test]
    fn stiffness_is_symmetric_and_has_six_rigid_body_modes() {
        let l = 0.5;
        let k = stiffness(&sec(), l);
        for i in 0..12 {
            for j in 0..12 {
                assert!((k[i][j] - k[j][i]).abs() < 1e-6 * k[i][i].abs().max(1.0));
            }
        }
        // Rigid translations and rotations produce no force (closed form: a rigid body).
        let modes: Vec<Vec12> = vec![
            [1., 0., 0., 0., 0., 0., 1., 0., 0., 0., 0., 0.],
            [0., 1., 0., 0., 0., 0., 0., 1., 0., 0., 0., 0.],
            [0., 0., 1., 0., 0., 0., 0., 0., 1., 0., 0., 0.],
            [0., 0., 0., 1., 0., 0., 0., 0., 0., 1., 0., 0.],
            // rotation about z by φ: v = φ x, θz = φ
            [0., 0., 0., 0., 0., 1., 0., l, 0., 0., 0., 1.],
            // rotation about y by φ: w = −φ x, θy = φ
            [0., 0., 0., 0., 1., 0., 0., 0., -l, 0., 1., 0.],
        ];
        for m in modes {
            let f = mat_vec(&k, &m);
            for v in f {
                assert!(v.abs() < 1e-3, "rigid-body mode gives force {v}");
            }
        }
    }

    /// A cantilever of one element, tip load P: tip deflection P L³ / (3 E I), tip rotation P L²/(2EI).
    #[test]
    fn cantilever_tip_deflection_matches_closed_form() {
        let (l, p) = (3.0, 1000.0);
        let s = sec();
        let k = stiffness(&s, l);
        // Node 1 fixed: solve the 2x2 vertical system of node 2 (uy2, θz2).
        let (a, b, c) = (k[7][7], k[7][11], k[11][11]);
        let det = a * c - b * b;
        let v = (c * p) / det;
        let th = (-b * p) / det;
        let ei = s.e * s.iz;
        assert!((v - p * l * l * l / (3.0 * ei)).abs() < 1e-12 * v.abs().max(1e-30) + 1e-15);
        assert!((th - p * l * l / (2.0 * ei)).abs() < 1e-9 * th.abs());
    }

    /// The consistent mass reproduces the element's total mass under rigid translation.
    #[test]
    fn mass_sums_to_element_mass() {
        let l = 0.5;
        let m = mass(&sec(), l);
        let t: Vec12 = [0., 1., 0., 0., 0., 0., 0., 1., 0., 0., 0., 0.];
        let total: f64 = mat_vec(&m, &t)
            .iter()
            .zip(t.iter())
            .map(|(a, b)| a * b)
            .sum();
        assert!((total - 800.0 * l).abs() < 1e-9);
    }

    /// Condensed element: a propped cantilever (node 1 clamped, node 2 pinned by the hinge) under a
    /// tip load deflects P L³/(3EI) — the same as a cantilever, since the released moment is zero at
    /// the tip anyway — and the condensed stiffness row of θz2 is zero.
    #[test]
    fn hinge_condensation_releases_only_vertical_rotation() {
        let (l, p) = (2.0, 500.0);
        let s = sec();
        let k = stiffness(&s, l);
        let h = Hinge::from_stiffness(&k);
        let kc = h.condense(&k);
        assert!(kc[HINGE_DOF].iter().all(|v| *v == 0.0));
        let v = p / kc[7][7];
        assert!((v - p * l * l * l / (3.0 * s.e * s.iz)).abs() < 1e-9 * v);
        // Torsion and lateral bending untouched.
        assert_eq!(kc[3][9], k[3][9]);
        assert_eq!(kc[10][10], k[10][10]);
        assert_eq!(kc[8][10], k[8][10]);
    }

    #[test]
    fn point_shape_interpolates_nodes_and_eccentric_roll() {
        let n0 = point_shape(0.5, 0.0, 1.0);
        assert_eq!(n0[dof::UY], 1.0);
        assert_eq!(n0[dof::RX], -1.0);
        let n1 = point_shape(0.5, 1.0, 0.0);
        assert!((n1[dof::N2 + dof::UY] - 1.0).abs() < 1e-15);
        // Partition of unity in heave.
        let nm = point_shape(0.5, 0.37, 0.0);
        assert!((nm[dof::UY] + nm[dof::N2 + dof::UY] - 1.0).abs() < 1e-15);
    }
    /// DNV-RP-C205 Table A-1 points: a square section 1.51; b/d = 10 gives 1.14; the flat-plate
    /// limit 1.0; the thesis section b/d = 8.13/1.12 lies between 5 (1.21) and 10 (1.14).
    #[test]
    fn added_mass_coefficient_follows_dnv_table() {
        assert!((added_mass_coefficient_for(1.0) - 1.51).abs() < 1e-12);
        assert!((added_mass_coefficient_for(10.0) - 1.14).abs() < 1e-12);
        assert!((added_mass_coefficient_for(1e9) - 1.0).abs() < 1e-6);
        let c = added_mass_coefficient_for(8.13 / 1.12);
        assert!(c > 1.14 && c < 1.21, "{c}");
        assert!((c - 1.2).abs() < 0.03, "about 1.2: {c}");
    }
}
