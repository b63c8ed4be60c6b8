//! Voltage limit `[A18]`: per axis `|vd|, |vq| ≤ Vdc` (the paper) or the
//! physical vector limit `|v| ≤ Vdc/√3`.

use crate::params::VoltageLimit;
use crate::trig::clamp_sym;

/// The vector limit `|v| ≤ Vdc/√3` [V] of `VoltageLimit::Vector`.
#[inline]
pub fn vector_max(v_dc: f64) -> f64 {
    v_dc / 3f64.sqrt()
}

/// Limits `(vd, vq)` [V].
#[inline]
pub fn limit(kind: VoltageLimit, v_dc: f64, vd: f64, vq: f64) -> (f64, f64) {
    match kind {
        VoltageLimit::PerAxis => (clamp_sym(vd, v_dc), clamp_sym(vq, v_dc)),
        VoltageLimit::Vector => {
            let vmax = vector_max(v_dc);
            let m = (vd * vd + vq * vq).sqrt();
            if m > vmax {
                let k = vmax / m;
                (vd * k, vq * k)
            } else {
                (vd, vq)
            }
        }
    }
}
