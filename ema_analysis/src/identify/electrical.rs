//! Phase resistance `R` and inductance `L` from the blocked-rotor tests
//! 1 (chirp on `vd`) and 2 (steps on `vq`).
//!
//! The dq equations (`Ld = Lq = L`), integrated over one sample
//! `[t_k, t_k+1]` with the voltage held (zero-order hold) and the currents
//! by the trapezoid:
//!
//! ```text
//! vd = L (Δid/Δt − nd ω̄ īq) + R īd + c_d
//! vq = L (Δiq/Δt + nd ω̄ īd) + R īq + λm nd ω̄ + c_q
//! ```
//!
//! `Δi = i[k+1] − i[k]`, `ī = (i[k] + i[k+1])/2`, `ω̄ = (θm[k+1] − θm[k])/Δt`
//! [rad/s] (the rotor is held by the brakes but rings when `iq` makes
//! torque, so the back-EMF term stays in the q-axis fit; its `λm` is a
//! by-product here, test 3 identifies it). The offsets `c` [V] absorb a
//! constant current-sensor bias `b` (`c = −R b`). Linear least squares in
//! `(L [H], R [Ω], λm [V·s/rad], c [V])`.

use super::lsq::Lsq;
use super::series::Series;
use super::IdentifyError;

/// Which axis the test excites.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Direct axis (test 1).
    D,
    /// Quadrature axis (test 2).
    Q,
}

/// Resistance and inductance from one run.
#[derive(Debug, Clone, PartialEq)]
pub struct ElectricalFit {
    /// Phase resistance `R` [Ω].
    pub r: f64,
    /// Phase inductance `L` [H].
    pub l: f64,
    /// By-product `λm` of the q-axis fit [V·s/rad] (`None` on the d axis).
    pub lambda_m: Option<f64>,
    /// Voltage offset `c` [V].
    pub offset: f64,
    /// RMS equation residual [V].
    pub rms: f64,
    /// Rows used.
    pub rows: usize,
}

/// Fits `R` and `L` to one blocked-rotor run; `nd` pole pairs.
pub fn fit(s: &Series, axis: Axis, nd: f64) -> Result<ElectricalFit, IdentifyError> {
    s.check()?;
    let cols = if axis == Axis::Q { 4 } else { 3 };
    let mut lsq = Lsq::new(cols);
    let h = s.dt;
    for k in 0..s.len() - 1 {
        if !s.inverter_enabled[k] {
            continue;
        }
        let w = (s.theta_m[k + 1] - s.theta_m[k]) / h;
        let idm = 0.5 * (s.id[k] + s.id[k + 1]);
        let iqm = 0.5 * (s.iq[k] + s.iq[k + 1]);
        match axis {
            Axis::D => {
                let did = (s.id[k + 1] - s.id[k]) / h;
                lsq.push(&[did - nd * w * iqm, idm, 1.0], s.vd[k]);
            }
            Axis::Q => {
                let diq = (s.iq[k + 1] - s.iq[k]) / h;
                lsq.push(&[diq + nd * w * idm, iqm, nd * w, 1.0], s.vq[k]);
            }
        }
    }
    let f = lsq.solve().ok_or(IdentifyError::NotEnoughData {
        test: s.test,
        what: "R and L",
    })?;
    if f.rank < cols.min(3) {
        return Err(IdentifyError::NotExcited {
            test: s.test,
            what: "R and L (the voltage input does not excite the current)",
        });
    }
    Ok(ElectricalFit {
        l: f.x[0],
        r: f.x[1],
        lambda_m: (axis == Axis::Q).then(|| f.x[2]),
        offset: f.x[cols - 1],
        rms: f.rms(),
        rows: f.rows,
    })
}
