//! One sensor channel: error profile, quantisation and range `[A10]`.

use crate::params::{SensorChannelParams, SensorProfile};
use crate::rng::Rng;
use crate::trig::{clamp_sym, round_fast};
use std::f64::consts::{PI, TAU};

/// What happens at the end of the range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangeMode {
    /// Clip to ±range (currents, output encoder, temperature).
    Clip,
    /// Wrap into [−π, π) (single-turn motor angle sensors).
    Wrap,
}

/// Wraps an angle into [−π, π).
#[inline]
pub fn wrap_pi(x: f64) -> f64 {
    let y = x - TAU * round_fast(x * (1.0 / TAU));
    if y >= PI {
        y - TAU
    } else if y < -PI {
        y + TAU
    } else {
        y
    }
}

/// A sampled sensor channel.
#[derive(Debug, Clone)]
pub struct Channel {
    mode: RangeMode,
    /// Quantise to the resolution (every profile but `ideal`).
    quantise: bool,
    range: f64,
    q: f64,
    inv_q: f64,
    bias: f64,
    noise_sigma: f64,
    /// Once-per-turn nonlinearity amplitude and phase (`table1` profile).
    nl_amp: f64,
    nl_phase: f64,
    /// `nl_amp != 0 || noise_sigma != 0`, decided once at construction: the
    /// common profiles (`ideal`, `quantised` without noise) then skip both
    /// error terms with one test per read.
    perturbed: bool,
    rng: Rng,
}

impl Channel {
    /// A channel with the profile's error draws from `rng` (its own stream).
    /// `turn_nonlinearity` selects the once-per-turn term (angle sensors).
    pub fn new(
        p: &SensorChannelParams,
        profile: SensorProfile,
        mode: RangeMode,
        turn_nonlinearity: bool,
        mut rng: Rng,
    ) -> Self {
        let (mut bias, mut nl_amp, mut nl_phase) = (p.bias, 0.0, 0.0);
        if profile == SensorProfile::Table1 {
            bias += rng.symmetric(p.accuracy);
            if turn_nonlinearity {
                nl_amp = 0.5 * p.accuracy;
                nl_phase = rng.symmetric(PI);
            }
        }
        let ideal = profile == SensorProfile::Ideal;
        if ideal {
            bias = 0.0;
        }
        let noise_sigma = if ideal { 0.0 } else { p.noise_sigma };
        Self {
            mode,
            quantise: !ideal,
            range: p.range,
            q: p.resolution,
            inv_q: 1.0 / p.resolution,
            bias,
            noise_sigma,
            nl_amp,
            nl_phase,
            perturbed: nl_amp != 0.0 || noise_sigma != 0.0,
            rng,
        }
    }

    /// Reads the true value `x`. `turn_angle` is the sensor shaft's
    /// single-turn angle for the once-per-turn nonlinearity.
    #[inline(always)]
    pub fn read(&mut self, x: f64, turn_angle: f64) -> f64 {
        match self.mode {
            RangeMode::Clip => self.read_clip(x, turn_angle),
            RangeMode::Wrap => self.read_wrap(x, turn_angle),
        }
    }

    /// [`Channel::read`] of a channel built with [`RangeMode::Clip`]: the
    /// suite knows each channel's range mode, so a read skips the dispatch.
    #[inline(always)]
    pub(crate) fn read_clip(&mut self, x: f64, turn_angle: f64) -> f64 {
        debug_assert_eq!(self.mode, RangeMode::Clip);
        let y = self.biased(x, turn_angle);
        if self.quantise {
            clamp_sym(round_fast(y * self.inv_q) * self.q, self.range)
        } else {
            clamp_sym(y, self.range)
        }
    }

    /// [`Channel::read`] of a channel built with [`RangeMode::Wrap`] (as
    /// [`Channel::read_clip`]).
    #[inline(always)]
    pub(crate) fn read_wrap(&mut self, x: f64, turn_angle: f64) -> f64 {
        debug_assert_eq!(self.mode, RangeMode::Wrap);
        let y = self.biased(x, turn_angle);
        if self.quantise {
            let y = round_fast(wrap_pi(y) * self.inv_q) * self.q;
            if y >= PI {
                y - TAU
            } else {
                y
            }
        } else {
            wrap_pi(y)
        }
    }

    /// `x` with the bias and, for a perturbed channel, the nonlinearity and
    /// the noise: the value before the output stage.
    #[inline(always)]
    fn biased(&mut self, x: f64, turn_angle: f64) -> f64 {
        let y = x + self.bias;
        if self.perturbed {
            self.perturb(y, turn_angle)
        } else {
            y
        }
    }

    /// Adds the once-per-turn nonlinearity `nl_amp sin(turn_angle + φ)` and
    /// then the noise `σ N(0, 1)` to `y`, in that order (out of line: the
    /// `table1` and noisy profiles only).
    #[inline(never)]
    fn perturb(&mut self, mut y: f64, turn_angle: f64) -> f64 {
        if self.nl_amp != 0.0 {
            y += self.nl_amp * (turn_angle + self.nl_phase).sin();
        }
        if self.noise_sigma != 0.0 {
            y += self.noise_sigma * self.rng.normal();
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::SensorParams;

    #[test]
    fn quantises_and_clips() {
        let sp = SensorParams::default();
        let mut ch = Channel::new(
            &sp.current,
            SensorProfile::Quantised,
            RangeMode::Clip,
            false,
            Rng::new(1, 1),
        );
        let q = sp.current.resolution;
        let y = ch.read(1.2345, 0.0);
        assert!((y - 1.2345).abs() <= 0.5 * q + 1e-15);
        assert!(((y / q) - (y / q).round()).abs() < 1e-9);
        assert_eq!(ch.read(25.0, 0.0), 10.0);
    }

    #[test]
    fn wraps_motor_angle() {
        let sp = SensorParams::default();
        let mut ch = Channel::new(
            &sp.resolver,
            SensorProfile::Ideal,
            RangeMode::Wrap,
            true,
            Rng::new(1, 1),
        );
        let y = ch.read(70.0, 0.0);
        assert!((y - wrap_pi(70.0)).abs() < 1e-15);
        assert!((-PI..PI).contains(&y));
    }
}
