//! Sustained-deviation monitor `[A23]` (beyond the paper, `osm_filter:
//! extended`): the output *staying* off the demand, whatever its speed.
//!
//! With the position error `e = θdem − θo,MON` through a first-order
//! low-pass `LP_fs` of cut-off `f_s` (`sustained_filter_hz`):
//!
//! ```text
//! value   v = |LP_fs(θdem − θo,MON)|        [rad]
//! symptom v > e_s                           (sustained_threshold)
//! ```
//!
//! persisting `sustained_count` samples (the [A14] counter). Defaults
//! `e_s` = 7 mrad, `f_s` = 2 Hz, 2000 counts (0.2 s). The paper's
//! position-deviation monitor tests the raw error against 10 mrad for 1000
//! counts; a hardover that stalls the motor against the load and settles the
//! output 10–20 mrad off can keep that symptom below 50 % duty (the Table 1
//! bias of the MON output channel and the harmonic motion of the output
//! ride on it), so the up/down counter never confirms. `LP_fs` removes the
//! harmonic motion (15 N·m @ 23 Hz and above) and the encoder noise, so the
//! counter counts a steady symptom. The threshold must sit above what
//! nominal operation gives on the MON channel: the offset between the COM
//! and MON output channels (both Table 1; the COM lane holds *its* reading
//! on the demand) plus the compliance transient of a 100 N·m load step,
//! up to 9.1 mrad together for < 0.2 s in the worst Table 1 draws, hence
//! the long persistence (docs/analyses.md). No
//! speed condition: it covers the slow drifts and stalls that `runaway`
//! `[A21]` (a speed test) and `over_speed` (low-passed at 0.3 Hz) let
//! through.

use crate::filters::Lowpass1;

/// The sustained-deviation test: the low-passed position error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SustainedDeviation {
    filter: Lowpass1,
}

impl SustainedDeviation {
    /// Cut-off `f_s` [Hz] at the nominal sample time `ts` [s].
    pub fn new(f_s: f64, ts: f64) -> Self {
        Self {
            filter: Lowpass1::new(f_s, ts),
        }
    }

    /// `|LP_fs(pos_error)|` [rad] after one sample `dt` [s] later;
    /// `pos_error = θdem − θo,MON` [rad].
    #[inline]
    pub fn step(&mut self, pos_error: f64, dt: f64) -> f64 {
        self.filter.step_dt(pos_error, dt).abs()
    }

    /// Clears the filter state.
    pub fn reset(&mut self) {
        self.filter.y = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::SustainedDeviation;

    #[test]
    fn a_constant_error_passes_and_a_fast_oscillation_is_removed() {
        let ts = 1e-4;
        let mut m = SustainedDeviation::new(2.0, ts);
        let mut v = 0.0;
        for _ in 0..20_000 {
            v = m.step(-0.012, ts);
        }
        assert!((v - 0.012).abs() < 1e-9, "{v}");
        // A 5 mrad, 23 Hz oscillation around zero: below 0.5 mrad after LP.
        let mut m = SustainedDeviation::new(2.0, ts);
        let mut peak: f64 = 0.0;
        for k in 0..20_000 {
            let t = k as f64 * ts;
            let e = 0.005 * (std::f64::consts::TAU * 23.0 * t).sin();
            let y = m.step(e, ts);
            if k > 10_000 {
                peak = peak.max(y);
            }
        }
        assert!(peak < 0.0005, "{peak}");
    }
}
