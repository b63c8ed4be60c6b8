//! Helpers shared by the integration tests.
#![allow(dead_code)]

use ema_model::mon::MonitorId;
use ema_model::params::{OsmFilter, SensorProfile};
use ema_model::scenarios::SampleHook;
use ema_model::{ModelParams, Twin};
use std::f64::consts::TAU;

/// The model defaults (`ModelParams::default`).
pub fn defaults() -> ModelParams {
    ModelParams::default()
}

/// Defaults with ideal sensors.
pub fn ideal() -> ModelParams {
    let mut p = defaults();
    p.sensors.profile = SensorProfile::Ideal;
    p
}

/// Frequency [rad/s] of an oscillating signal from its mean-removed zero
/// crossings (linear interpolation), over whole half-periods.
pub fn zero_crossing_frequency(t: &[f64], y: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let mut crossings = Vec::new();
    for k in 1..y.len() {
        let (a, b) = (y[k - 1] - mean, y[k] - mean);
        if a == 0.0 || a.signum() != b.signum() {
            let f = a / (a - b);
            crossings.push(t[k - 1] + f * (t[k] - t[k - 1]));
        }
    }
    assert!(
        crossings.len() >= 6,
        "too few crossings: {}",
        crossings.len()
    );
    let n = crossings.len() - 1;
    let half = (crossings[n] - crossings[0]) / n as f64;
    std::f64::consts::PI / half
}

/// A nominal loaded hold: sensor `profile` with errors drawn from `seed`,
/// harmonic phases `phase·(j+1)` [rad], the Table 2 random part on.
pub fn nominal(profile: SensorProfile, seed: u64, phase: f64) -> ModelParams {
    let mut p = defaults();
    p.sim.seed = seed;
    p.sensors.profile = profile;
    p.load.random_enabled = true;
    for (j, ph) in p.load.harmonic_phases.iter_mut().enumerate() {
        *ph = (phase * (j as f64 + 1.0)).rem_euclid(TAU);
    }
    p
}

/// Largest value of one monitor over a run [its unit] (stale samples
/// skipped); a [`SampleHook`] or fed by hand with [`Peak::see`].
pub struct Peak {
    /// The monitor watched.
    pub id: MonitorId,
    /// Largest value so far.
    pub max: f64,
}

impl Peak {
    /// Watches monitor `id`.
    pub fn of(id: MonitorId) -> Self {
        Self { id, max: 0.0 }
    }

    /// Takes the twin's current value of the monitor.
    pub fn see(&mut self, twin: &Twin) {
        let s = twin.monitors().state(self.id).expect("in the default set");
        if !s.stale {
            self.max = self.max.max(s.value);
        }
    }
}

impl SampleHook for Peak {
    fn after_sample(&mut self, twin: &Twin) {
        self.see(twin);
    }
}

/// Monitor `id` (message name `name`) is in the default set with threshold
/// `limit` and count `count`, and absent from the `none` and `lowpass` sets.
pub fn assert_in_default_set_only(id: MonitorId, name: &str, limit: f64, count: u32) {
    let p = defaults();
    let tw = Twin::new(p.clone()).unwrap();
    let s = tw.monitors().state(id).unwrap();
    assert_eq!(s.limit, limit);
    assert_eq!(s.counter_limit, count);
    assert_eq!(MonitorId::from_name(name), Some(id));
    for f in [OsmFilter::None, OsmFilter::Lowpass] {
        let mut q = p.clone();
        q.monitors.osm_filter = f;
        let tw = Twin::new(q).unwrap();
        assert!(tw.monitors().state(id).is_none(), "{name} in {f:?}");
    }
}
