//! Brake stiffness `kb` and damping `db` from test 4 (current-loop square
//! waves on `iq` with the brakes engaged).
//!
//! The rotor rings on the brake spring (`√(kb/Jm)` ≈ 1.9e3 rad/s) after
//! every current step and settles at `θlock + kt iq / kb`. Newton's law on
//! the motor shaft with the motor-side friction and cogging of test 5
//! moved to the left:
//!
//! ```text
//! kt iq − Ts/τg − Tcog(θm) − Tsfm sat(ωm/ωsfm) − dvfm ωm = Jm αm + db ωm + kb θm − kb θlock
//! ```
//!
//! linear least squares in `(Jm [kg·m²], db [N·m·s/rad], kb [N·m/rad],
//! kb θlock [N·m])`; `Jm` here is a cross-check of test 5's.

use super::cogging::{self, Harmonic};
use super::friction::Friction;
use super::inertia::Kinematics;
use super::lsq::Lsq;
use super::series::Series;
use super::shaft::{DeltaZero, Design};
use super::IdentifyError;

/// Smoothing half-width of the brake fit (±0.4 ms, see
/// [`super::inertia::SMOOTHING`]): the rotor's ring on the brake (308 Hz)
/// carries `db`, and the motor side's ±1.6 ms kernel would flatten it.
pub const BRAKE_SMOOTHING: usize = 2;

/// The brake fit.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeFit {
    /// Brake stiffness `kb` [N·m/rad].
    pub k_b: f64,
    /// Brake damping `db` [N·m·s/rad].
    pub d_b: f64,
    /// Rotor inertia seen on the brake `Jm` [kg·m²].
    pub j_m: f64,
    /// Lock angle `θlock` [rad].
    pub theta_lock: f64,
    /// RMS torque residual [N·m].
    pub rms: f64,
}

/// Fits `kb`, `db`; `kt` [N·m/A], the motor friction and cogging and the
/// deformation's zero known.
pub fn fit(
    runs: &[&Series],
    d: &Design,
    kt: f64,
    friction: &Friction,
    cog: &[Harmonic],
    zero: &DeltaZero,
) -> Result<BrakeFit, IdentifyError> {
    let test = runs.first().map(|s| s.test).unwrap_or(4);
    let mut lsq = Lsq::new(4);
    for s in runs {
        s.check()?;
        let k = Kinematics::smoothed(s, d, zero, BRAKE_SMOOTHING);
        let lhs: Vec<f64> = (0..s.len())
            .map(|i| {
                kt * s.iq[i] - cogging::torque(cog, s.theta_m[i]) - friction.torque(k.omega_m[i])
            })
            .collect();
        let lhs = k.filter(&lhs);
        for (i, &l) in lhs.iter().enumerate() {
            if !k.valid[i] {
                continue;
            }
            let y = l - k.t_shaft[i] / d.tau_g;
            lsq.push(&[k.alpha_m[i], k.omega_m[i], k.theta_m[i], -1.0], y);
        }
    }
    let f = lsq.solve().ok_or(IdentifyError::NotEnoughData {
        test,
        what: "k_b and d_b",
    })?;
    if f.rank < 4 || f.x[2] <= 0.0 {
        return Err(IdentifyError::NotExcited {
            test,
            what: "k_b and d_b (the rotor does not deflect on the brake)",
        });
    }
    Ok(BrakeFit {
        j_m: f.x[0],
        d_b: f.x[1],
        k_b: f.x[2],
        theta_lock: f.x[3] / f.x[2],
        rms: f.rms(),
    })
}
