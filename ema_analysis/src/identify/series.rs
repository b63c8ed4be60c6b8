//! Plain, uniformly sampled time series: what every estimator takes, from
//! the virtual rig or from a recorded bag alike.
//!
//! Channels are those the twin publishes (`/joint_states`,
//! `/ema/currents`): measured angles and currents, the COM lane's dq
//! currents and references, the dq voltages. Angles in rad, currents in A,
//! voltages in V, torques in N·m, time in s.

use super::IdentifyError;

/// One identification run as sampled time series (all columns the same length).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Which test of the paper's §2.3 (1–5).
    pub test: u8,
    /// Free-form label (e.g. the rotor position of the run).
    pub label: String,
    /// Time of the first sample [s].
    pub t0: f64,
    /// Sample period [s].
    pub dt: f64,
    /// Motor angle, unwrapped (COM resolver) [rad].
    pub theta_m: Vec<f64>,
    /// Output angle (COM output encoder) [rad].
    pub theta_o: Vec<f64>,
    /// Motor speed as the lane estimates it [rad/s] (published, not used by the estimators).
    pub omega_m: Vec<f64>,
    /// Output speed as the lane estimates it [rad/s] (published, not used by the estimators).
    pub omega_o: Vec<f64>,
    /// Measured phase currents `ia, ib, ic` [A].
    pub i_abc: Vec<[f64; 3]>,
    /// dq currents from the measured phase currents and angle [A].
    pub id: Vec<f64>,
    /// Quadrature current [A].
    pub iq: Vec<f64>,
    /// Current references [A].
    pub id_ref: Vec<f64>,
    /// Quadrature current reference [A].
    pub iq_ref: Vec<f64>,
    /// dq voltages [V]: applied over `[t_k, t_k+1)` with the inverter on;
    /// with the inverter off (test 3) the measured terminal voltage at `t_k`.
    pub vd: Vec<f64>,
    /// Quadrature voltage [V].
    pub vq: Vec<f64>,
    /// Inverter enabled.
    pub inverter_enabled: Vec<bool>,
    /// Motor electromagnetic torque as published (true model value) [N·m].
    pub t_m: Vec<f64>,
    /// Shaft torque as published (true model value) [N·m].
    pub t_shaft: Vec<f64>,
}

impl Series {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.theta_m.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.theta_m.is_empty()
    }

    /// Time of sample `k` [s].
    pub fn time(&self, k: usize) -> f64 {
        self.t0 + k as f64 * self.dt
    }

    /// Checks lengths, the sample period and that the estimators' inputs are finite.
    pub fn check(&self) -> Result<(), IdentifyError> {
        let n = self.len();
        let bad = |what: &str| IdentifyError::BadSeries {
            test: self.test,
            reason: what.to_string(),
        };
        if n < 100 {
            return Err(bad(&format!("{n} samples; at least 100 are needed")));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(bad(&format!("sample period {} s is not positive", self.dt)));
        }
        let cols: [(&str, usize); 8] = [
            ("theta_o", self.theta_o.len()),
            ("id", self.id.len()),
            ("iq", self.iq.len()),
            ("iq_ref", self.iq_ref.len()),
            ("id_ref", self.id_ref.len()),
            ("vd", self.vd.len()),
            ("vq", self.vq.len()),
            ("inverter_enabled", self.inverter_enabled.len()),
        ];
        for (name, len) in cols {
            if len != n {
                return Err(bad(&format!(
                    "column {name} has {len} samples, theta_m has {n}"
                )));
            }
        }
        for (name, col) in [
            ("theta_m", &self.theta_m),
            ("theta_o", &self.theta_o),
            ("id", &self.id),
            ("iq", &self.iq),
            ("vd", &self.vd),
            ("vq", &self.vq),
        ] {
            if let Some(k) = col.iter().position(|v| !v.is_finite()) {
                return Err(bad(&format!("{name}[{k}] is not finite")));
            }
        }
        Ok(())
    }
}

/// First derivative by the 5-point central difference,
/// `f'(k) ≈ (f[k−2] − 8 f[k−1] + 8 f[k+1] − f[k+2]) / (12 h)` (error
/// `O(h⁴)`); the two samples at each end use 3-point differences.
pub fn derivative(f: &[f64], h: f64) -> Vec<f64> {
    let n = f.len();
    let mut d = vec![0.0; n];
    if n < 5 {
        return d;
    }
    for k in 2..n - 2 {
        d[k] = (f[k - 2] - 8.0 * f[k - 1] + 8.0 * f[k + 1] - f[k + 2]) / (12.0 * h);
    }
    d[1] = (f[2] - f[0]) / (2.0 * h);
    d[n - 2] = (f[n - 1] - f[n - 3]) / (2.0 * h);
    d[0] = (f[1] - f[0]) / h;
    d[n - 1] = (f[n - 1] - f[n - 2]) / h;
    d
}

/// Second derivative by the 5-point central difference,
/// `f''(k) ≈ (−f[k−2] + 16 f[k−1] − 30 f[k] + 16 f[k+1] − f[k+2]) / (12 h²)`;
/// zero at the two samples of each end (callers skip them).
pub fn second_derivative(f: &[f64], h: f64) -> Vec<f64> {
    let n = f.len();
    let mut d = vec![0.0; n];
    if n < 5 {
        return d;
    }
    for k in 2..n - 2 {
        d[k] = (-f[k - 2] + 16.0 * f[k - 1] - 30.0 * f[k] + 16.0 * f[k + 1] - f[k + 2])
            / (12.0 * h * h);
    }
    d
}

/// Zero-phase triangular smoothing: a centred moving average of
/// `2r + 1` samples applied twice (kernel half-width `2r`, unit gain at
/// DC, linear, so it commutes with differentiation). `r = 0` is the
/// identity. Within `2r` samples of the ends the window is cut short
/// (callers leave those rows out).
pub fn smooth(x: &[f64], r: usize) -> Vec<f64> {
    if r == 0 || x.is_empty() {
        return x.to_vec();
    }
    let box_avg = |v: &[f64]| -> Vec<f64> {
        let n = v.len();
        let mut pre = Vec::with_capacity(n + 1);
        pre.push(0.0);
        for &a in v {
            let last = *pre.last().unwrap_or(&0.0);
            pre.push(last + a);
        }
        (0..n)
            .map(|k| {
                let lo = k.saturating_sub(r);
                let hi = (k + r + 1).min(n);
                (pre[hi] - pre[lo]) / (hi - lo) as f64
            })
            .collect()
    };
    box_avg(&box_avg(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_sine() {
        let h = 1e-4;
        let w = 2.0 * std::f64::consts::PI * 300.0;
        let f: Vec<f64> = (0..1000).map(|k| (w * k as f64 * h).sin()).collect();
        let d = derivative(&f, h);
        let dd = second_derivative(&f, h);
        for k in 2..998 {
            let t = k as f64 * h;
            assert!((d[k] - w * (w * t).cos()).abs() < 1e-4 * w, "{k}");
            assert!((dd[k] + w * w * (w * t).sin()).abs() < 1e-4 * w * w, "{k}");
        }
    }
}
