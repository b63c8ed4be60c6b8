//! Cogging / torque disturbance of the motor `[A3]`:
//!
//! ```text
//! Tcog(θm) = Σ_i Thd_i sin(nhd_i θm + φ_i)      [N·m]
//! ```
//!
//! evaluated from `e^{jθm}` by integer powers (no `sin` per harmonic): the
//! plant rotates one phasor per sub-step instead of calling `sin_cos`.

use crate::params::MotorParams;
use crate::trig::{Phasor, PowerTable};

/// `Tcog(θm)` [N·m] at the motor angle `theta_m` [rad] summed term by term
/// with one `sin` per harmonic: the definition, for one-off evaluations
/// (the static equilibrium); the plant's step uses [`Cogging::torque`].
pub fn torque_direct(m: &MotorParams, theta_m: f64) -> f64 {
    (0..m.cogging_amplitudes.len())
        .map(|i| {
            m.cogging_amplitudes[i]
                * (m.cogging_indices[i] as f64 * theta_m + m.cogging_phases[i]).sin()
        })
        .sum()
}

/// The cogging harmonics of one motor, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Cogging {
    /// (amplitude, index, e^{jφ} or None for φ = 0).
    terms: Vec<(f64, u32, Option<Phasor>)>,
    bits: u32,
}

impl Cogging {
    /// The non-zero harmonics of `m` (`cogging_amplitudes`, `_indices`,
    /// `_phases`).
    pub fn new(m: &MotorParams) -> Self {
        let terms: Vec<(f64, u32, Option<Phasor>)> = (0..m.cogging_amplitudes.len())
            .filter(|&i| m.cogging_amplitudes[i] != 0.0)
            .map(|i| {
                let ph = m.cogging_phases[i];
                let z = (ph != 0.0).then(|| Phasor::new(ph));
                (m.cogging_amplitudes[i], m.cogging_indices[i], z)
            })
            .collect();
        let max = terms.iter().map(|t| t.1).max().unwrap_or(0);
        Self {
            terms,
            bits: PowerTable::bits_for(max),
        }
    }

    /// No harmonic (all amplitudes zero): the torque is 0.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// `Tcog` [N·m] from `z = e^{jθm}`: one table of squares of `z` and a
    /// product per set bit of each index ([`PowerTable`]).
    #[inline]
    pub fn torque(&self, z: Phasor) -> f64 {
        let table = PowerTable::new(z, self.bits);
        let mut sum = 0.0;
        for &(a, n, ph) in &self.terms {
            let zn = table.pow(n);
            sum += a * match ph {
                Some(ph) => (zn * ph).s,
                None => zn.s,
            };
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The phasor evaluation equals the definition, phases and a zero
    /// amplitude included.
    #[test]
    fn phasor_powers_match_the_definition() {
        let mut m = MotorParams {
            cogging_amplitudes: vec![0.02, 0.0, 0.005],
            cogging_indices: vec![24, 12, 48],
            cogging_phases: vec![0.7, 1.0, -2.1],
            ..MotorParams::default()
        };
        let c = Cogging::new(&m);
        assert!(!c.is_empty());
        for k in 0..1000 {
            let th = -60.0 + 0.1237 * k as f64;
            let d = torque_direct(&m, th);
            assert!((c.torque(Phasor::new(th)) - d).abs() < 1e-13, "{th}");
        }
        m.cogging_amplitudes = vec![0.0; 3];
        assert!(Cogging::new(&m).is_empty());
    }
}
