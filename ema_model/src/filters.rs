//! Discrete filters shared by the lanes and the load model.

/// A second-order section, transposed direct form II:
/// `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
    s1: f64,
    s2: f64,
}

impl Biquad {
    /// From normalised coefficients (`a0 = 1`).
    pub fn new(b0: f64, b1: f64, b2: f64, a1: f64, a2: f64) -> Self {
        Self {
            b0,
            b1,
            b2,
            a1,
            a2,
            s1: 0.0,
            s2: 0.0,
        }
    }

    /// Tustin discretisation (`s = (2/T)(1 − z⁻¹)/(1 + z⁻¹)`, no prewarp) of
    /// `H(s) = (n2 s² + n1 s + n0) / (s² + d1 s + d0)` at sample time `t`.
    pub fn tustin(n2: f64, n1: f64, n0: f64, d1: f64, d0: f64, t: f64) -> Self {
        let c = 2.0 / t;
        let c2 = c * c;
        let a0 = c2 + d1 * c + d0;
        let b0 = n2 * c2 + n1 * c + n0;
        let b1 = -2.0 * n2 * c2 + 2.0 * n0;
        let b2 = n2 * c2 - n1 * c + n0;
        let a1 = -2.0 * c2 + 2.0 * d0;
        let a2 = c2 - d1 * c + d0;
        Self::new(b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0)
    }

    /// Second-order Butterworth low-pass at `fc` [Hz], Tustin with prewarp.
    pub fn butterworth_lowpass(fc: f64, t: f64) -> Self {
        let k = (std::f64::consts::PI * fc * t).tan();
        let q = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + q * k + k * k);
        let b0 = k * k * norm;
        Self::new(
            b0,
            2.0 * b0,
            b0,
            2.0 * (k * k - 1.0) * norm,
            (1.0 - q * k + k * k) * norm,
        )
    }

    /// Second-order Butterworth high-pass at `fc` [Hz], Tustin with prewarp.
    pub fn butterworth_highpass(fc: f64, t: f64) -> Self {
        let k = (std::f64::consts::PI * fc * t).tan();
        let q = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + q * k + k * k);
        Self::new(
            norm,
            -2.0 * norm,
            norm,
            2.0 * (k * k - 1.0) * norm,
            (1.0 - q * k + k * k) * norm,
        )
    }

    /// One sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.s1;
        self.s1 = self.b1 * x - self.a1 * y + self.s2;
        self.s2 = self.b2 * x - self.a2 * y;
        y
    }

    /// Coefficients `[b0, b1, b2, a1, a2]` (`a0 = 1`), e.g. for a
    /// linearisation of the loop the section sits in.
    pub fn coefficients(&self) -> [f64; 5] {
        [self.b0, self.b1, self.b2, self.a1, self.a2]
    }

    /// DC gain `H(1)`.
    pub fn dc_gain(&self) -> f64 {
        (self.b0 + self.b1 + self.b2) / (1.0 + self.a1 + self.a2)
    }

    /// Sets the state to the steady state for a constant input `x0`.
    pub fn settle(&mut self, x0: f64) {
        let y = self.dc_gain() * x0;
        self.s2 = self.b2 * x0 - self.a2 * y;
        self.s1 = self.b1 * x0 - self.a1 * y + self.s2;
    }

    /// Zero state.
    pub fn clear(&mut self) {
        self.s1 = 0.0;
        self.s2 = 0.0;
    }
}

/// First-order low-pass `y += α (x − y)`, `α = 1 − e^{−2π fc dt}` (exact
/// for an input held over the sample).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lowpass1 {
    fc: f64,
    alpha: f64,
    dt: f64,
    /// Output.
    pub y: f64,
}

impl Lowpass1 {
    /// Cut-off `fc` [Hz], nominal sample time `dt` [s].
    pub fn new(fc: f64, dt: f64) -> Self {
        Self {
            fc,
            alpha: alpha(fc, dt),
            dt,
            y: 0.0,
        }
    }

    /// Smoothing factor `α` at the nominal `dt`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// One sample at the nominal `dt`.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.y += self.alpha * (x - self.y);
        self.y
    }

    /// One sample after `dt` [s] (variable-rate use, e.g. topic input).
    pub fn step_dt(&mut self, x: f64, dt: f64) -> f64 {
        if dt != self.dt {
            self.dt = dt;
            self.alpha = alpha(self.fc, dt);
        }
        self.step(x)
    }
}

fn alpha(fc: f64, dt: f64) -> f64 {
    1.0 - (-2.0 * std::f64::consts::PI * fc * dt).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_lowpass_has_unit_dc_gain_and_3db_at_fc() {
        let t = 1e-4;
        let f = Biquad::butterworth_lowpass(100.0, t);
        assert!((f.dc_gain() - 1.0).abs() < 1e-12);
        let w = 2.0 * std::f64::consts::PI * 100.0 * t;
        let mag = gain_at(&f, w);
        assert!((mag - 0.5f64.sqrt()).abs() < 1e-9, "{mag}");
    }

    fn gain_at(f: &Biquad, w: f64) -> f64 {
        let (c1, s1) = (w.cos(), -w.sin());
        let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
        let nr = f.b0 + f.b1 * c1 + f.b2 * c2;
        let ni = f.b1 * s1 + f.b2 * s2;
        let dr = 1.0 + f.a1 * c1 + f.a2 * c2;
        let di = f.a1 * s1 + f.a2 * s2;
        (nr.hypot(ni)) / (dr.hypot(di))
    }

    #[test]
    fn settle_gives_constant_output() {
        let mut f = Biquad::tustin(0.0, -1e3, 0.0, 1.02e3, 2.37e5, 1e-4);
        f.settle(0.3);
        for _ in 0..10 {
            assert!(f.step(0.3).abs() < 1e-12);
        }
    }
}
