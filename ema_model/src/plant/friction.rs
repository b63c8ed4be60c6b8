//! Sliding friction with the table's "Coulomb velocity" `[A4]` and its
//! implicit (trapezoidal) solution.

/// `sat(x) = max(−1, min(1, x))`.
#[inline]
pub fn sat(x: f64) -> f64 {
    x.clamp(-1.0, 1.0)
}

/// Sliding friction `Tf(ω) = Tsf · sat(ω / ωsf)` [N·m] `[A4]`.
#[inline]
pub fn sliding(omega: f64, t_sf: f64, omega_sf: f64) -> f64 {
    t_sf * sat(omega / omega_sf)
}

/// The sliding friction of one shaft `[A4]`, `Tsf` [N·m] and `ωsf` [rad/s],
/// with the stick slope `Tsf/ωsf` [N·m·s/rad] divided once (the plant's
/// sub-step solves with it twice per step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingFriction {
    t_sf: f64,
    omega_sf: f64,
    stick_slope: f64,
}

impl SlidingFriction {
    /// From `Tsf` [N·m] and `ωsf` [rad/s].
    pub fn new(t_sf: f64, omega_sf: f64) -> Self {
        SlidingFriction {
            t_sf,
            omega_sf,
            stick_slope: t_sf / omega_sf,
        }
    }

    /// [`sliding`] at `omega` [rad/s]: `Tf(ω)` [N·m].
    #[inline]
    pub fn torque(&self, omega: f64) -> f64 {
        sliding(omega, self.t_sf, self.omega_sf)
    }

    /// Solves `ω + k (c ω + Tsf sat(ω/ωsf)) = b` for `ω` exactly.
    ///
    /// This is the velocity update of one trapezoidal (or implicit-Euler)
    /// step with the dissipative torque `c ω + Tf(ω)` taken at the new
    /// velocity; `k = h/(2J)` for the trapezoid. The left side is strictly
    /// increasing and piecewise linear in `ω`, so the solution is unique: try
    /// the sticking (linear) branch, else the sliding branch with the sign
    /// of `b`. This is what keeps the 0.12 ms friction time constant of the
    /// output (`Tsfo/ωsfo` on `Jo`) stable at any step.
    #[inline]
    pub fn solve_dissipative(&self, b: f64, k: f64, c: f64) -> f64 {
        let stick = b / (1.0 + k * (c + self.stick_slope));
        if stick.abs() <= self.omega_sf {
            stick
        } else {
            (b - k * self.t_sf * b.signum()) / (1.0 + k * c)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solution_satisfies_equation_on_both_branches() {
        let (k, c, t, w) = (0.8, 0.1, 0.5, 1e-3);
        for b in [-10.0, -1e-3, -1e-6, 0.0, 2e-4, 3e-3, 5.0] {
            let x = SlidingFriction::new(t, w).solve_dissipative(b, k, c);
            let lhs = x + k * (c * x + sliding(x, t, w));
            assert!(
                (lhs - b).abs() < 1e-12 * (1.0 + b.abs()),
                "b={b} x={x} lhs={lhs}"
            );
        }
    }
}
