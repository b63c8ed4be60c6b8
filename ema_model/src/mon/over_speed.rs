//! The over-speed monitor (OSM, the paper's first monitor): the output
//! turning faster than any flap command asks for.
//!
//! One monitor, one set of names: [`MonitorId::OverSpeed`] in code,
//! `over_speed` on the wire (`ema_msgs/MonitorFlags`, diagnostics, JSON),
//! and the `monitors.osm_*` parameters (`osm_threshold`, `osm_count`,
//! `osm_filter`, `osm_filter_hz`), "OSM" in the docs.
//!
//! With `ωo,MON = ωm,MON/τg` (the [A11] estimate, [`super::signals`]) and,
//! unless `osm_filter: none`, a first-order low-pass `LP_osm` of cut-off
//! `f_osm` (`osm_filter_hz`, [A17]):
//!
//! ```text
//! value   v = |LP_osm(ωo,MON)|      (|ωo,MON| with osm_filter: none)   [rad/s]
//! symptom v > ωth                   (osm_threshold, 1°/s in the paper)
//! ```
//!
//! persisting `osm_count` samples (the [A14] counter).
//!
//! [`MonitorId::OverSpeed`]: super::MonitorId::OverSpeed

use crate::filters::Lowpass1;
use crate::params::MonitorParams;

/// The OSM's speed filter `[A17]`, if any (the threshold and the
/// persistence are the bank's, as for every monitor).
#[derive(Debug, Clone)]
pub struct OverSpeedFilter {
    filter: Option<Lowpass1>,
}

impl OverSpeedFilter {
    /// From `monitors.osm_filter` / `osm_filter_hz`, at sample period `ts` [s].
    pub fn new(m: &MonitorParams, ts: f64) -> Self {
        OverSpeedFilter {
            filter: m
                .osm_filter
                .lowpass()
                .then(|| Lowpass1::new(m.osm_filter_hz, ts)),
        }
    }

    /// The monitored speed `LP_osm(ωo,MON)` [rad/s] (signed; the bank
    /// compares its magnitude) after `dt` [s], from `omega_o` [rad/s].
    #[inline]
    pub fn step(&mut self, omega_o: f64, dt: f64) -> f64 {
        match &mut self.filter {
            Some(f) => f.step_dt(omega_o, dt),
            None => omega_o,
        }
    }

    /// Back to rest (the filter's output to 0).
    pub fn reset(&mut self) {
        if let Some(f) = &mut self.filter {
            f.y = 0.0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::OsmFilter;

    #[test]
    fn literal_passes_the_speed_and_the_filter_settles_to_it() {
        let mut m = MonitorParams {
            osm_filter: OsmFilter::None,
            ..MonitorParams::default()
        };
        assert_eq!(OverSpeedFilter::new(&m, 1e-4).step(0.5, 1e-4), 0.5);
        m.osm_filter = OsmFilter::Lowpass;
        m.osm_filter_hz = 1.0;
        let mut s = OverSpeedFilter::new(&m, 1e-4);
        let first = s.step(0.5, 1e-4);
        assert!(first > 0.0 && first < 0.5 * 1e-3, "{first}");
        // 5 time constants (τ = 1/(2π) s) later: within 1 % of the input.
        let mut y = first;
        for _ in 0..8000 {
            y = s.step(0.5, 1e-4);
        }
        assert!((y - 0.5).abs() < 0.005, "{y}");
        s.reset();
        assert_eq!(s.step(0.0, 1e-4), 0.0);
    }
}
