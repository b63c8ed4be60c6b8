//! Magnet flux linkage `λm` from test 3: the rotor dragged at several
//! speeds with the phases open, the line-to-line voltages measured.
//!
//! With no current the dq equations reduce to the back-EMF: in the true
//! rotor frame `vd = 0`, `vq = nd ωm λm` (line-to-line amplitude
//! `√3 nd λm ωm`). Seen in the measured frame, offset by an unknown angle
//! `φ` (resolver zero, homing), `(vd, vq) = nd ωm λm (−sin φ, cos φ)`, so
//!
//! ```text
//! vd = a · nd ωm,   vq = b · nd ωm,   λm = √(a² + b²)   [V·s/rad = N·m/A]
//! ```
//!
//! two one-column least-squares fits with `ωm` [rad/s] from the 5-point
//! derivative of the measured motor angle. Only samples with the inverter
//! off are used.

use super::lsq::Lsq;
use super::series::{derivative, Series};
use super::IdentifyError;

/// The flux-linkage fit.
#[derive(Debug, Clone, PartialEq)]
pub struct BemfFit {
    /// `λm` [V·s/rad].
    pub lambda_m: f64,
    /// Angle between the measured and the back-EMF frames `φ` [rad, electrical].
    pub phase: f64,
    /// RMS residual of the two fits [V].
    pub rms: f64,
    /// Largest |ωm| seen [rad/s].
    pub omega_max: f64,
}

/// Fits `λm` to test-3 runs; `nd` pole pairs.
pub fn fit(runs: &[&Series], nd: f64) -> Result<BemfFit, IdentifyError> {
    let mut fd = Lsq::new(1);
    let mut fq = Lsq::new(1);
    let mut omega_max: f64 = 0.0;
    for s in runs {
        s.check()?;
        let w = derivative(&s.theta_m, s.dt);
        for (k, &wk) in w.iter().enumerate().take(s.len() - 2).skip(2) {
            if s.inverter_enabled[k] {
                continue;
            }
            let u = nd * wk;
            omega_max = omega_max.max(wk.abs());
            fd.push(&[u], s.vd[k]);
            fq.push(&[u], s.vq[k]);
        }
    }
    let test = runs.first().map(|s| s.test).unwrap_or(3);
    if omega_max < 1.0 {
        return Err(IdentifyError::NotExcited {
            test,
            what: "lambda_m (no sample with the inverter off and the rotor turning faster than 1 rad/s)",
        });
    }
    let (a, b) = match (fd.solve(), fq.solve()) {
        (Some(a), Some(b)) => (a, b),
        _ => {
            return Err(IdentifyError::NotEnoughData {
                test,
                what: "lambda_m",
            })
        }
    };
    Ok(BemfFit {
        lambda_m: a.x[0].hypot(b.x[0]),
        phase: (-a.x[0]).atan2(b.x[0]),
        rms: ((a.rss + b.rss) / (a.rows + b.rows) as f64).sqrt(),
        omega_max,
    })
}
