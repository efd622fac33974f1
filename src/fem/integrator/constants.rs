//! The Newmark constants of a time step (average acceleration), shared by the step, the
//! coupling and the wheels.

/// Newmark integration constants (γ = 1/2, β = 1/4: average acceleration, unconditionally
/// stable, no numerical damping).
#[derive(Debug, Clone, Copy)]
pub struct Constants {
    pub h: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
    pub a4: f64,
    pub a5: f64,
    pub a6: f64,
    pub a7: f64,
}

impl Constants {
    /// The effective matrix of a step with Rayleigh damping C = α M + β K:
    /// A0 = K + a0 M + a1 C = (1 + a1 β) K + (a0 + a1 α) M, as the factors of K and M.
    pub fn effective_coefficients(&self, alpha: f64, beta: f64) -> (f64, f64) {
        (1.0 + self.a1 * beta, self.a0 + self.a1 * alpha)
    }
    pub fn average_acceleration(h: f64) -> Self {
        let (gamma, beta) = (0.5, 0.25);
        Self {
            h,
            a0: 1.0 / (beta * h * h),
            a1: gamma / (beta * h),
            a2: 1.0 / (beta * h),
            a3: 1.0 / (2.0 * beta) - 1.0,
            a4: gamma / beta - 1.0,
            a5: h / 2.0 * (gamma / beta - 2.0),
            a6: h * (1.0 - gamma),
            a7: gamma * h,
        }
    }
}
