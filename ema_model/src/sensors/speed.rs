//! Speed estimate from an unwrapped angle: backward difference over `Ts`
//! followed by a first-order low-pass of cut-off `fc` `[A11]`.

use crate::filters::Lowpass1;

/// Backward difference + low-pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedEstimator {
    prev: f64,
    inv_ts: f64,
    lp: Lowpass1,
}

impl SpeedEstimator {
    /// At rest at angle `theta0` [rad]; `fc` [Hz], `ts` [s].
    pub fn new(theta0: f64, fc: f64, ts: f64) -> Self {
        Self {
            prev: theta0,
            inv_ts: 1.0 / ts,
            lp: Lowpass1::new(fc, ts),
        }
    }

    /// Next unwrapped angle [rad] → filtered speed [rad/s].
    #[inline]
    pub fn update(&mut self, theta: f64) -> f64 {
        let raw = (theta - self.prev) * self.inv_ts;
        self.prev = theta;
        self.lp.step(raw)
    }

    /// Last estimate [rad/s].
    pub fn value(&self) -> f64 {
        self.lp.y
    }
}
