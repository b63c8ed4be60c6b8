//! Command shaping (§4.2 `[A12]`): saturation to `±θcmd_max`, then a rate
//! limit `±θ̇cmd_max` per sample.

use crate::trig::clamp_sym;

/// Position-demand shaper.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CommandShaper {
    max: f64,
    step_max: f64,
    /// Current shaped demand `θdem` [rad].
    pub theta_dem: f64,
}

impl CommandShaper {
    /// Saturation `max` [rad], rate limit `rate` [rad/s], sample time `ts`,
    /// starting at `theta0` [rad].
    pub fn new(max: f64, rate: f64, ts: f64, theta0: f64) -> Self {
        Self {
            max,
            step_max: rate * ts,
            theta_dem: theta0.clamp(-max, max),
        }
    }

    /// One sample toward the raw command `cmd` [rad] → `θdem` [rad].
    #[inline]
    pub fn step(&mut self, cmd: f64) -> f64 {
        let target = clamp_sym(cmd, self.max);
        let d = clamp_sym(target - self.theta_dem, self.step_max);
        self.theta_dem += d;
        self.theta_dem
    }
}
