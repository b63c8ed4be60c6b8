//! Poles and stability margins of the discrete loops.
//!
//! * Poles: eigenvalues `z` of `A`, reported as the continuous equivalent
//!   `s = ln(z)/Ts` [rad/s] (the translation mode of a rotation-invariant
//!   model is deflated first: it is `z = 1` by construction).
//! * Margins of a loop broken at one signal, `L(e^{jωTs}) = −(C (zI − A)⁻¹ B + D)`
//!   on a log grid from 0.1 Hz to the Nyquist frequency, each crossover
//!   refined by bisection: the gain margin `−20 log10 |L|` at the phase
//!   crossover (`∠L = −180°`) with the smallest |margin|, the phase margin
//!   `180° + ∠L` at the gain crossover (`|L| = 1`) with the smallest |margin|.

use super::closed_loop::StateSpace;
use nalgebra::{Complex, DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Continuous-equivalent poles `[re, im]` [rad/s] of `ss`, sorted by
/// decreasing real part, then decreasing imaginary part.
pub fn poles(ss: &StateSpace, ts: f64) -> Vec<[f64; 2]> {
    let a = match &ss.rigid_mode {
        Some(v) => deflate(&ss.a, v),
        None => ss.a.clone(),
    };
    let mut out: Vec<[f64; 2]> = a
        .complex_eigenvalues()
        .iter()
        .map(|z| [z.norm().ln() / ts, z.im.atan2(z.re) / ts])
        .collect();
    out.sort_by(|x, y| y[0].total_cmp(&x[0]).then(y[1].total_cmp(&x[1])));
    out
}

/// Removes the eigenvalue of the eigenvector `v`: change of basis with `v`
/// in place of the unit vector of its largest entry, then drop that row and
/// column.
fn deflate(a: &DMatrix<f64>, v: &DVector<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let j = v.iamax();
    let mut t = DMatrix::identity(n, n);
    t.set_column(j, v);
    let t_inv = t
        .clone()
        .try_inverse()
        .expect("v has a non-zero entry at j");
    let ap = &t_inv * a * &t;
    ap.remove_row(j).remove_column(j)
}

/// Frequency response `L(e^{jωTs})` of the broken loop at `f` [Hz].
pub fn loop_gain(ss: &StateSpace, ts: f64, f: f64) -> Complex<f64> {
    let n = ss.a.nrows();
    let w = 2.0 * std::f64::consts::PI * f * ts;
    let z = Complex::new(w.cos(), w.sin());
    let m = DMatrix::from_fn(n, n, |i, j| {
        let d = if i == j { z } else { Complex::new(0.0, 0.0) };
        d - Complex::new(ss.a[(i, j)], 0.0)
    });
    let b = DVector::from_fn(n, |i, _| Complex::new(ss.b[i], 0.0));
    let x = m.lu().solve(&b).unwrap_or_else(|| DVector::zeros(n));
    let y: Complex<f64> = (0..n).map(|i| x[i] * ss.c[i]).sum();
    -(y + ss.d)
}

/// Gain and phase margins of one loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Margins {
    /// Loop name (`position`, `speed`, `ses`, `current_q`).
    #[serde(rename = "loop", deserialize_with = "super::names::loop_name")]
    pub loop_name: super::names::LoopName,
    /// Gain margin [dB] (None: no phase crossover below Nyquist).
    pub gain_margin_db: Option<f64>,
    /// Phase-crossover frequency [Hz].
    pub phase_crossover_hz: Option<f64>,
    /// Phase margin [deg] (None: no gain crossover).
    pub phase_margin_deg: Option<f64>,
    /// Gain-crossover frequency [Hz].
    pub gain_crossover_hz: Option<f64>,
}

/// Margins of the loop `ss` (broken at `name`).
pub fn margins(ss: &StateSpace, ts: f64, name: &'static str) -> Margins {
    let f_max = 0.5 / ts * 0.9999;
    let f_min = 0.1;
    let n = 3000;
    let grid: Vec<f64> = (0..=n)
        .map(|k| f_min * (f_max / f_min).powf(k as f64 / n as f64))
        .collect();
    let l: Vec<Complex<f64>> = grid.iter().map(|&f| loop_gain(ss, ts, f)).collect();
    let gain = |c: Complex<f64>| c.norm() - 1.0;
    // Phase crossover: Im L changes sign with Re L < 0.
    let phase = |c: Complex<f64>| c.im;
    let mut gm: Option<(f64, f64)> = None;
    let mut pm: Option<(f64, f64)> = None;
    for k in 0..n {
        let (a, b) = (l[k], l[k + 1]);
        if gain(a).signum() != gain(b).signum() {
            let f = bisect(ss, ts, grid[k], grid[k + 1], &gain);
            let c = loop_gain(ss, ts, f);
            let m = 180.0 + c.im.atan2(c.re).to_degrees();
            let m = if m > 180.0 { m - 360.0 } else { m };
            if pm.is_none_or(|(x, _)| m.abs() < x.abs()) {
                pm = Some((m, f));
            }
        }
        if phase(a).signum() != phase(b).signum() && (a.re + b.re) < 0.0 {
            let f = bisect(ss, ts, grid[k], grid[k + 1], &phase);
            let c = loop_gain(ss, ts, f);
            if c.re < 0.0 {
                let m = -20.0 * c.norm().log10();
                if gm.is_none_or(|(x, _)| m.abs() < x.abs()) {
                    gm = Some((m, f));
                }
            }
        }
    }
    Margins {
        loop_name: name,
        gain_margin_db: gm.map(|x| x.0),
        phase_crossover_hz: gm.map(|x| x.1),
        phase_margin_deg: pm.map(|x| x.0),
        gain_crossover_hz: pm.map(|x| x.1),
    }
}

/// Root of `g(L(f))` between `lo` and `hi` [Hz] (a sign change), by bisection.
fn bisect(
    ss: &StateSpace,
    ts: f64,
    mut lo: f64,
    mut hi: f64,
    g: &dyn Fn(Complex<f64>) -> f64,
) -> f64 {
    let s_lo = g(loop_gain(ss, ts, lo)).signum();
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if g(loop_gain(ss, ts, mid)).signum() == s_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
