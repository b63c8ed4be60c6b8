//! PI regulator in the §4.1 form:
//! `u = Kp e + Ki z`, `y = sat(u, ±Umax)`, `dz/dt = e + Kaw (y − u)`.
//!
//! # Discretisation
//! Unsaturated, `dz/dt = e` and `z` advances by forward Euler, `z += Ts e`.
//! Saturated at `y = Y`, the back-calculation makes `z` a first-order lag
//! `dz/dt = −a z + e + Kaw (Y − Kp e)` with `a = Kaw Ki`, whose time constant
//! is far below `Ts` with the Table 4 gains (`a Ts` = 7.6 for the position
//! PI and 61.5 for the current PIs): forward Euler would be unstable there
//! (the growth factor `1 − a Ts` is below −1, a Nyquist-rate limit cycle
//! that diverges). So that branch is integrated exactly over `Ts` with `e`
//! and `Y` held: `z₁ = z∞ + (z₀ − z∞) e^{−a Ts}`, `z∞ = (e + Kaw (Y − Kp e))/a`,
//! i.e. `u` relaxes to `Y + e/Kaw`, the back-calculation equilibrium.

use crate::params::PiParams;
use crate::trig::clamp_sym;

/// A PI regulator with back-calculation anti-windup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    kp: f64,
    ki: f64,
    kaw: f64,
    limit: f64,
    ts: f64,
    /// `e^{−Kaw Ki Ts}`.
    aw_decay: f64,
    /// `1/(Kaw Ki)` (0 when the product is negligible).
    inv_a: f64,
    /// Integrator state `z` [in·s].
    pub z: f64,
}

impl Pi {
    /// From Table 4 gains at sample time `ts` [s].
    pub fn new(p: &PiParams, ts: f64) -> Self {
        Self {
            kp: p.kp,
            ki: p.ki,
            kaw: p.kaw,
            limit: p.limit,
            ts,
            aw_decay: (-p.kaw * p.ki * ts).exp(),
            inv_a: if p.kaw * p.ki * ts < 1e-9 {
                0.0
            } else {
                1.0 / (p.kaw * p.ki)
            },
            z: 0.0,
        }
    }

    /// Unsaturated output `u = Kp e + Ki z`.
    #[inline]
    pub fn raw(&self, e: f64) -> f64 {
        self.kp * e + self.ki * self.z
    }

    /// Output limit `Umax`.
    pub fn limit(&self) -> f64 {
        self.limit
    }

    /// Integrator update over one sample with the error `e`, the
    /// unsaturated `u` and the finally applied `y` (see the module doc).
    #[inline]
    pub fn integrate(&mut self, e: f64, u: f64, y: f64) {
        if y == u || self.inv_a == 0.0 {
            self.z += self.ts * (e + self.kaw * (y - u));
        } else {
            let z_inf = (e + self.kaw * (y - self.kp * e)) * self.inv_a;
            self.z = z_inf + (self.z - z_inf) * self.aw_decay;
        }
    }

    /// One step with the regulator's own saturation: returns `y`.
    #[inline]
    pub fn step(&mut self, e: f64) -> f64 {
        let u = self.raw(e);
        let y = clamp_sym(u, self.limit);
        self.integrate(e, u, y);
        y
    }

    /// Sets `z` so that the output is `y` at zero error (steady state).
    pub fn preset_output(&mut self, y: f64) {
        self.z = if self.ki != 0.0 { y / self.ki } else { 0.0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anti_windup_bounds_the_integrator() {
        let p = PiParams {
            kp: 1.0,
            ki: 100.0,
            kaw: 1.0,
            limit: 1.0,
        };
        let mut pi = Pi::new(&p, 1e-3);
        for _ in 0..100_000 {
            assert!(pi.step(10.0) <= 1.0);
        }
        // At equilibrium of the windup: e + Kaw (y − u) = 0 → u = y + e/Kaw.
        let u = pi.raw(10.0);
        assert!((u - (1.0 + 10.0)).abs() < 1e-6, "{u}");
    }

    #[test]
    fn table4_current_pi_stays_stable_in_saturation() {
        // Ki Kaw Ts = 61.5: forward Euler would diverge; the exact branch
        // settles at u = Y + e/Kaw and recovers as soon as e reverses.
        let p = crate::params::ControlParams::default().current;
        let mut pi = Pi::new(&p, 1e-4);
        for k in 0..10_000 {
            let e = if k % 2 == 0 { 20.0 } else { 15.0 };
            let y = pi.step(e);
            assert!(y.is_finite() && y.abs() <= 28.0);
            assert!(pi.raw(e).abs() < 28.0 + 20.0 / 150.0 + 30.0, "bounded");
        }
        let y = pi.step(-1.0);
        assert!(y < 28.0, "leaves saturation when the error reverses");
    }
}
