//! Sensor offsets measured within the campaign itself, applied before the
//! closed-loop fits (tests 4, 5):
//!
//! * phase-current offsets `b_a, b_b, b_c` [A]: with the inverter off (test 3)
//!   no phase current flows (the voltmeter's µA–mA are sinusoidal and
//!   average out over the run), so the mean reading of each phase sensor is
//!   its offset. A turning rotor sees such offsets as a ripple at `nd`
//!   cycles per turn on the measured `iq`, which the cogging fit would
//!   otherwise take for a harmonic. The dq currents are recomputed from the
//!   corrected phase currents with the measured angle:
//!   `(id, iq) = Park(i_abc − b, nd θm)`.

use super::series::Series;
use ema_model::com::foc::park;

/// Fewest inverter-off samples for an offset estimate.
pub const MIN_SAMPLES: usize = 1000;

/// Mean phase-current readings [A] over the samples with the inverter off,
/// `None` with fewer than [`MIN_SAMPLES`] of them.
pub fn current_offsets(runs: &[&Series]) -> Option<[f64; 3]> {
    let mut sum = [0.0; 3];
    let mut n = 0usize;
    for s in runs {
        for (k, i) in s.i_abc.iter().enumerate() {
            if !s.inverter_enabled.get(k).copied().unwrap_or(true)
                && i.iter().all(|v| v.is_finite())
            {
                for p in 0..3 {
                    sum[p] += i[p];
                }
                n += 1;
            }
        }
    }
    (n >= MIN_SAMPLES).then(|| sum.map(|v| v / n as f64))
}

/// `s` with the offsets' contribution removed from its `id`, `iq` [A].
///
/// The offsets are rotated into the series' own dq frame: the rotation
/// `ψ` between the recorded `(id, iq)` and `Park(i_abc, nd θm)` is
/// estimated from the run (`ψ = arg Σ (id + j iq)·conj(Park)`), so a lane
/// whose electrical angle carries a zero offset is corrected in its frame:
/// `(id, iq) −= Rot(ψ) Park(b, nd θm)`. Unchanged without phase currents.
pub fn correct_currents(s: &Series, offsets: [f64; 3], nd: f64) -> Series {
    let mut out = s.clone();
    if s.i_abc.len() != s.len() {
        return out;
    }
    let (mut re, mut im) = (0.0, 0.0);
    for k in 0..s.len() {
        let (sn, cs) = (nd * s.theta_m[k]).sin_cos();
        let (d, q) = park(&s.i_abc[k], cs, sn);
        // (id + j iq) · (d − j q)
        re += s.id[k] * d + s.iq[k] * q;
        im += s.iq[k] * d - s.id[k] * q;
    }
    let (sp, cp) = if re == 0.0 && im == 0.0 {
        (0.0, 1.0)
    } else {
        im.atan2(re).sin_cos()
    };
    for k in 0..s.len() {
        let (sn, cs) = (nd * s.theta_m[k]).sin_cos();
        let (d, q) = park(&offsets, cs, sn);
        out.id[k] -= cp * d - sp * q;
        out.iq[k] -= sp * d + cp * q;
    }
    out
}
