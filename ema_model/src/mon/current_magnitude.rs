//! Current-magnitude monitor `[A22]` (beyond the paper, `osm_filter:
//! extended`): the over-current test on the whole current vector.
//!
//! ```text
//! value   |i_αβ| = √(iα² + iβ²),  iα = ⅔(ia − ½ib − ½ic),  iβ = (ib − ic)/√3   [A]
//! symptom |i_αβ| > I_mag
//! ```
//!
//! persisting `current_magnitude_count` samples. `|i_αβ|` equals the dq
//! magnitude `√(id² + iq²)` of the amplitude-invariant Park transform at any
//! rotor angle (the zero-sequence part drops out), so it needs the phase
//! currents only. The paper's over-current monitor watches `iq` alone; a
//! hardover with a large `vd_f` drives a large `id` (docs/model-spec.md §7.3: `|id|`
//! peaks above `|iq|`) and, at a standstill, no torque: the motor stalls
//! against the load with `|iq|` below the threshold. The COM lane demands
//! `id = 0` and limits its `iq` demand to `Iqmax` = 4 A; the current loop's
//! overshoot on a 100 N·m load step still reaches `|i|` = 5.9 A, hence the
//! 7 A default.

use crate::com::foc::park;

/// `|i_αβ|` of the phase currents `[ia, ib, ic]` [A]: the magnitude of the
/// Clarke vector, i.e. of [`park`] at `θ = 0` (`(iα, −iβ)`), which no
/// angle error changes.
#[inline]
pub fn current_magnitude(i_abc: &[f64; 3]) -> f64 {
    let (i_alpha, i_beta) = park(i_abc, 1.0, 0.0);
    // √(α² + β²), not `hypot`: currents are far from overflow, and libm's
    // hypot costs more than the rest of the monitor.
    (i_alpha * i_alpha + i_beta * i_beta).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::inverse_park;

    #[test]
    fn current_magnitude_is_the_dq_magnitude_at_any_angle() {
        for k in 0..40 {
            let th = -3.1 + 0.157 * k as f64;
            let (c, s) = (th.cos(), th.sin());
            let mut abc = inverse_park(-2.5, 1.75, c, s);
            // A zero-sequence offset changes neither.
            abc.iter_mut().for_each(|x| *x += 0.3);
            let (d, q) = park(&abc, c, s);
            let m = current_magnitude(&abc);
            assert!((m - d.hypot(q)).abs() < 1e-12, "{m} vs {}", d.hypot(q));
            assert!((m - 2.5f64.hypot(1.75)).abs() < 1e-12);
        }
    }
}
