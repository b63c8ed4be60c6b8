//! Sensors sampled at `Ts` (Table 1): phase currents, the COM resolver,
//! the MON magnetic encoder, the duplex output encoder and the two stator
//! temperature sensors; motor-angle unwrapping with homing, and the speed
//! estimates `[A11]`.

pub mod channel;
pub mod speed;
pub mod unwrap;

use crate::params::{Homing, ModelParams};
use crate::plant::PlantState;
use crate::rng::{stream, Rng};
use channel::{Channel, RangeMode};
use speed::SpeedEstimator;
use unwrap::Unwrapper;

/// `cos(2π/3)` and `sin(2π/3)`.
const C120: f64 = -0.5;
const S120: f64 = 0.866_025_403_784_438_6;

/// Phase currents from the dq currents by the amplitude-invariant inverse
/// Park transform at the electrical angle with `(cos θe, sin θe) = (c, s)`:
/// `ia = id cos θe − iq sin θe`, `ib`, `ic` at `θe ∓ 2π/3`.
#[inline]
pub fn inverse_park(id: f64, iq: f64, c: f64, s: f64) -> [f64; 3] {
    // cos(θ − 2π/3), sin(θ − 2π/3), cos(θ + 2π/3), sin(θ + 2π/3)
    let cm = c * C120 + s * S120;
    let sm = s * C120 - c * S120;
    let cp = c * C120 - s * S120;
    let sp = s * C120 + c * S120;
    [id * c - iq * s, id * cm - iq * sm, id * cp - iq * sp]
}

/// One sample of every sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SensorReadings {
    /// Measured phase currents `ia, ib, ic` [A].
    pub i_abc: [f64; 3],
    /// COM motor angle (resolver), unwrapped [rad].
    pub theta_m_com: f64,
    /// COM motor speed estimate [rad/s].
    pub omega_m_com: f64,
    /// MON motor angle (magnetic encoder), unwrapped [rad].
    pub theta_m_mon: f64,
    /// MON motor speed estimate [rad/s].
    pub omega_m_mon: f64,
    /// Output angle, COM channel [rad].
    pub theta_o_com: f64,
    /// Output speed estimate from the COM channel [rad/s].
    pub omega_o_com: f64,
    /// Output angle, MON channel [rad].
    pub theta_o_mon: f64,
    /// Stator temperature, COM [°C].
    pub temp_com: f64,
    /// Stator temperature, MON [°C].
    pub temp_mon: f64,
}

/// All sensor channels and their signal processing.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    i_abc: [Channel; 3],
    resolver: Channel,
    mon_encoder: Channel,
    out_com: Channel,
    out_mon: Channel,
    temp_com: Channel,
    temp_mon: Channel,
    unwrap_com: Unwrapper,
    unwrap_mon: Unwrapper,
    speed_com: SpeedEstimator,
    speed_mon: SpeedEstimator,
    speed_out: SpeedEstimator,
    nd: f64,
    last: SensorReadings,
}

impl SensorSuite {
    /// Channels with their error draws, homed at the plant state `x`.
    /// `delta_expected` [rad] is the deformation the homing assumes (from
    /// the static load) when `sensors.homing = expected_deformation`.
    pub fn new(p: &ModelParams, x: &PlantState, delta_expected: f64) -> Self {
        let sp = &p.sensors;
        let prof = sp.profile;
        let seed = p.sim.seed;
        let rng = |k: u64| Rng::new(seed, stream::SENSOR_BASE + k);
        let mk = |c, mode, nl, k| Channel::new(c, prof, mode, nl, rng(k));
        let mut s = Self {
            i_abc: [
                mk(&sp.current, RangeMode::Clip, false, 0),
                mk(&sp.current, RangeMode::Clip, false, 1),
                mk(&sp.current, RangeMode::Clip, false, 2),
            ],
            resolver: mk(&sp.resolver, RangeMode::Wrap, true, 3),
            mon_encoder: mk(&sp.mon_encoder, RangeMode::Wrap, true, 4),
            out_com: mk(&sp.output_encoder, RangeMode::Clip, true, 5),
            out_mon: mk(&sp.output_encoder, RangeMode::Clip, true, 6),
            temp_com: mk(&sp.temperature, RangeMode::Clip, false, 7),
            temp_mon: mk(&sp.temperature, RangeMode::Clip, false, 8),
            unwrap_com: Unwrapper::default(),
            unwrap_mon: Unwrapper::default(),
            speed_com: SpeedEstimator::new(0.0, sp.speed_filter_fc, p.sim.ts),
            speed_mon: SpeedEstimator::new(0.0, sp.speed_filter_fc, p.sim.ts),
            speed_out: SpeedEstimator::new(0.0, sp.speed_filter_fc, p.sim.ts),
            nd: p.motor.pole_pairs as f64,
            last: SensorReadings::default(),
        };
        // Homing: one reading of each lane, turn nearest the expected angle.
        let tau_g = p.drivetrain.tau_g;
        let d_exp = match sp.homing {
            Homing::ExpectedDeformation => delta_expected,
            Homing::Unloaded => 0.0,
        };
        let th_o_com = s.out_com.read(x.theta_o, x.theta_o);
        let th_o_mon = s.out_mon.read(x.theta_o, x.theta_o);
        let wr_com = s.resolver.read(x.theta_m, x.theta_m);
        let wr_mon = s.mon_encoder.read(x.theta_m, x.theta_m);
        s.unwrap_com = Unwrapper::home(wr_com, tau_g * (th_o_com + d_exp));
        s.unwrap_mon = Unwrapper::home(wr_mon, tau_g * (th_o_mon + d_exp));
        let fc = sp.speed_filter_fc;
        s.speed_com = SpeedEstimator::new(s.unwrap_com.value(), fc, p.sim.ts);
        s.speed_mon = SpeedEstimator::new(s.unwrap_mon.value(), fc, p.sim.ts);
        s.speed_out = SpeedEstimator::new(th_o_com, fc, p.sim.ts);
        s.last = SensorReadings {
            theta_m_com: s.unwrap_com.value(),
            theta_m_mon: s.unwrap_mon.value(),
            theta_o_com: th_o_com,
            theta_o_mon: th_o_mon,
            temp_com: x.temperature,
            temp_mon: x.temperature,
            ..SensorReadings::default()
        };
        s
    }

    /// Samples every sensor at the plant state `x`. `(ce, se)` are
    /// `cos, sin` of the true electrical angle `nd θm`. Each channel is
    /// read by the reader of the range mode `new` gave it.
    #[inline]
    pub fn sample(&mut self, x: &PlantState, ce: f64, se: f64) -> SensorReadings {
        let i_true = inverse_park(x.i.id, x.i.iq, ce, se);
        let te = self.nd * x.theta_m;
        let i_abc = [
            self.i_abc[0].read_clip(i_true[0], te),
            self.i_abc[1].read_clip(i_true[1], te),
            self.i_abc[2].read_clip(i_true[2], te),
        ];
        let theta_m_com = self
            .unwrap_com
            .update(self.resolver.read_wrap(x.theta_m, x.theta_m));
        let theta_m_mon = self
            .unwrap_mon
            .update(self.mon_encoder.read_wrap(x.theta_m, x.theta_m));
        let theta_o_com = self.out_com.read_clip(x.theta_o, x.theta_o);
        let theta_o_mon = self.out_mon.read_clip(x.theta_o, x.theta_o);
        self.last = SensorReadings {
            i_abc,
            theta_m_com,
            omega_m_com: self.speed_com.update(theta_m_com),
            theta_m_mon,
            omega_m_mon: self.speed_mon.update(theta_m_mon),
            theta_o_com,
            omega_o_com: self.speed_out.update(theta_o_com),
            theta_o_mon,
            temp_com: self.temp_com.read_clip(x.temperature, 0.0),
            temp_mon: self.temp_mon.read_clip(x.temperature, 0.0),
        };
        self.last
    }

    /// The last sample (at start: the homing reading).
    pub fn last(&self) -> &SensorReadings {
        &self.last
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_park_sums_to_zero() {
        for k in 0..100 {
            let th = 0.37 * k as f64;
            let i = inverse_park(0.3, -1.7, th.cos(), th.sin());
            assert!((i[0] + i[1] + i[2]).abs() < 1e-14);
            let b = 0.3 * (th - 2.0 * std::f64::consts::PI / 3.0).cos()
                + 1.7 * (th - 2.0 * std::f64::consts::PI / 3.0).sin();
            assert!((i[1] - b).abs() < 1e-14);
        }
    }
}
