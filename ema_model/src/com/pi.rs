//! PI regulator in the §4.1 form:
//! `u = Kp e + Ki z`, `y = sat(u, ±Umax)`, `dz/dt = e + Kaw (y − u)`,
//! with `z` integrated by forward Euler at `Ts`.

use crate::params::PiParams;

/// A PI regulator with back-calculation anti-windup.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pi {
    kp: f64,
    ki: f64,
    kaw: f64,
    limit: f64,
    ts: f64,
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

    /// Integrator update with the error `e`, the unsaturated `u` and the
    /// finally applied `y`: `z += Ts (e + Kaw (y − u))`.
    #[inline]
    pub fn integrate(&mut self, e: f64, u: f64, y: f64) {
        self.z += self.ts * (e + self.kaw * (y - u));
    }

    /// One step with the regulator's own saturation: returns `y`.
    #[inline]
    pub fn step(&mut self, e: f64) -> f64 {
        let u = self.raw(e);
        let y = u.clamp(-self.limit, self.limit);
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
}
