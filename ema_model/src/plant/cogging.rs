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
