//! The friction law of the model and its separable fit.
//!
//! `Tf(ω) = Tsf · sat(ω/ωsf) + dv ω` [N·m], `sat(x) = max(−1, min(1, x))`:
//! sliding friction `Tsf` [N·m] with the "Coulomb velocity" `ωsf` [rad/s]
//! and viscous friction `dv` [N·m·s/rad]. For a fixed `ωsf` the law is
//! linear in `(Tsf, dv)`; `ωsf` is found by minimising the residual of the
//! whole equation of motion over `ln ωsf` (separable least squares,
//! [`super::lsq::minimize_log`]).

/// `sat(x) = max(−1, min(1, x))`: the model's, as the law fitted is the
/// plant's own [`sliding`].
pub use ema_model::plant::friction::sat;
use ema_model::plant::friction::sliding;

/// Identified friction of one shaft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Sliding friction `Tsf` [N·m].
    pub t_sf: f64,
    /// Coulomb velocity `ωsf` [rad/s].
    pub omega_sf: f64,
    /// Viscous friction `dv` [N·m·s/rad].
    pub d_v: f64,
}

impl Friction {
    /// `Tf(ω)` [N·m].
    pub fn torque(&self, omega: f64) -> f64 {
        sliding(omega, self.t_sf, self.omega_sf) + self.d_v * omega
    }
}

/// The column `sat(ω/ωsf)` for the speeds `omega`.
pub fn sat_column(omega: &[f64], omega_sf: f64) -> Vec<f64> {
    omega.iter().map(|w| sat(w / omega_sf)).collect()
}
