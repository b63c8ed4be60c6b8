//! External load on the output (Table 2):
//! `Text(t) = Tstatic + Σ_j A_j sin(2π f_j t + φ_j) + Trand(t)`.
//!
//! The harmonics are evaluated at every plant sub-step midpoint by rotating
//! unit phasors (`e^{j(2π f_j t + φ_j)}`, renormalised once per control
//! period), so no trigonometry runs in the inner step. The random part
//! `[A8]` is a discrete-time process at `Ts`: white noise (uniform, unit
//! variance: one draw per sample; after the band-pass, which averages some
//! fifty samples, the process is Gaussian to the eye) through a 2nd-order
//! Butterworth high-pass (`f_low`) and low-pass (`f_high`), scaled so that
//! its stationary RMS is `random_rms`; it is held over the period.

use crate::filters::Biquad;
use crate::params::ModelParams;
use crate::rng::{stream, Rng};

#[derive(Debug, Clone)]
struct Harmonic {
    amp: f64,
    /// Phasor at the next sub-step midpoint: (cos, sin).
    z: (f64, f64),
    /// Rotation per sub-step.
    rot: (f64, f64),
    /// Phasor at t = h/2 (for reset).
    z0: (f64, f64),
}

/// The load generator.
#[derive(Debug, Clone)]
pub struct Loads {
    static_torque: f64,
    harmonics: Vec<Harmonic>,
    noise: Option<Noise>,
    /// Random part held over the current control period [N·m].
    noise_now: f64,
}

#[derive(Debug, Clone)]
struct Noise {
    rng: Rng,
    hp: Biquad,
    lp: Biquad,
    scale: f64,
    seed: u64,
}

impl Noise {
    fn new(p: &ModelParams) -> Self {
        let ts = p.sim.ts;
        let hp = Biquad::butterworth_highpass(p.load.random_f_low, ts);
        let lp = Biquad::butterworth_lowpass(p.load.random_f_high, ts);
        // Stationary RMS of the filtered unit white noise = sqrt(Σ h[n]²),
        // summed until a block of 1000 samples adds less than 1e-12.
        let (mut h1, mut h2) = (hp, lp);
        let n_max = (40.0 / (p.load.random_f_low * ts)).ceil() as usize;
        let mut energy = 0.0;
        let mut k = 0;
        while k < n_max {
            let mut block = 0.0;
            for _ in 0..1000 {
                let y = h2.step(h1.step(if k == 0 { 1.0 } else { 0.0 }));
                block += y * y;
                k += 1;
            }
            energy += block;
            if k > 10_000 && block < 1e-12 * energy {
                break;
            }
        }
        let scale = if energy > 0.0 {
            p.load.random_rms / energy.sqrt()
        } else {
            0.0
        };
        Self {
            rng: Rng::new(p.sim.seed, stream::LOAD_NOISE),
            hp,
            lp,
            scale,
            seed: p.sim.seed,
        }
    }

    fn next(&mut self) -> f64 {
        // Uniform in [−√3, √3): zero mean, unit variance.
        let w = self.rng.symmetric(3f64.sqrt());
        self.scale * self.lp.step(self.hp.step(w))
    }

    fn reset(&mut self) {
        self.rng = Rng::new(self.seed, stream::LOAD_NOISE);
        self.hp.clear();
        self.lp.clear();
    }
}

impl Loads {
    /// Builds the profile of `p.load` for the plant step `h = p.h()`.
    pub fn new(p: &ModelParams) -> Self {
        let h = p.h();
        let l = &p.load;
        let harmonics = if l.harmonics_enabled {
            (0..l.harmonic_amplitudes.len())
                .map(|j| {
                    let w = 2.0 * std::f64::consts::PI * l.harmonic_frequencies[j];
                    let ph = w * 0.5 * h + l.harmonic_phases[j];
                    let z0 = (ph.cos(), ph.sin());
                    Harmonic {
                        amp: l.harmonic_amplitudes[j],
                        z: z0,
                        rot: ((w * h).cos(), (w * h).sin()),
                        z0,
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        Self {
            static_torque: l.static_torque,
            harmonics,
            noise: l.random_enabled.then(|| Noise::new(p)),
            noise_now: 0.0,
        }
    }

    /// Static torque `Tstatic` [N·m].
    pub fn static_torque(&self) -> f64 {
        self.static_torque
    }

    /// Start of a control period: draws the random part for the period and
    /// renormalises the phasors. Returns `Tstatic + Trand` [N·m].
    #[inline]
    pub fn begin_period(&mut self) -> f64 {
        if let Some(n) = self.noise.as_mut() {
            self.noise_now = n.next();
        }
        for hm in &mut self.harmonics {
            // One Newton step of 1/sqrt(|z|²) from 1: |z| stays 1 ± 1e-16.
            let inv = 1.5 - 0.5 * (hm.z.0 * hm.z.0 + hm.z.1 * hm.z.1);
            hm.z = (hm.z.0 * inv, hm.z.1 * inv);
        }
        self.static_torque + self.noise_now
    }

    /// Sum of the harmonics at the next sub-step midpoint [N·m]; advances
    /// the phasors by one sub-step.
    #[inline]
    pub fn next_harmonics(&mut self) -> f64 {
        let mut sum = 0.0;
        for hm in &mut self.harmonics {
            sum += hm.amp * hm.z.1;
            let (c, s) = hm.z;
            hm.z = (c * hm.rot.0 - s * hm.rot.1, s * hm.rot.0 + c * hm.rot.1);
        }
        sum
    }

    /// Back to t = 0.
    pub fn reset(&mut self) {
        for hm in &mut self.harmonics {
            hm.z = hm.z0;
        }
        if let Some(n) = self.noise.as_mut() {
            n.reset();
        }
        self.noise_now = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn harmonics_match_closed_form() {
        let p = ModelParams::default();
        let mut l = Loads::new(&p);
        let h = p.h();
        let mut max_err: f64 = 0.0;
        for k in 0..(20_000 * p.sim.substeps as usize) {
            if k % p.sim.substeps as usize == 0 {
                l.begin_period();
            }
            let t = (k as f64 + 0.5) * h;
            let exact: f64 = (0..5)
                .map(|j| {
                    p.load.harmonic_amplitudes[j]
                        * (2.0 * std::f64::consts::PI * p.load.harmonic_frequencies[j] * t).sin()
                })
                .sum();
            max_err = max_err.max((l.next_harmonics() - exact).abs());
        }
        assert!(max_err < 1e-9, "{max_err}");
    }

    #[test]
    fn noise_has_configured_rms() {
        let mut p = ModelParams::default();
        p.load.random_enabled = true;
        p.load.harmonics_enabled = false;
        p.load.static_torque = 0.0;
        let mut l = Loads::new(&p);
        let n = 400_000;
        let mut s2 = 0.0;
        for _ in 0..n {
            let x = l.begin_period();
            s2 += x * x;
        }
        let rms = (s2 / n as f64).sqrt();
        assert!((rms - 1.5).abs() < 0.1, "rms {rms}");
    }
}
