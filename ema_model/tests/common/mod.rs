//! Helpers shared by the integration tests.
#![allow(dead_code)]

use ema_model::params::SensorProfile;
use ema_model::ModelParams;

/// The embedded default parameters.
pub fn defaults() -> ModelParams {
    ModelParams::embedded_default()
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
