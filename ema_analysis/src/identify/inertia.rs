//! Motor inertia, friction and cogging from test 5 (speed-loop square
//! waves, brakes released): Newton's law on the motor shaft, with the
//! shaft torque reconstructed from the measured deformation
//! ([`super::shaft`], its zero from [`super::output`], which fits the
//! output shaft):
//!
//! ```text
//! motor:  kt iq − Ts/τg = Jm αm + dvfm ωm + Tsfm sat(ωm/ωsfm) + Σ_n (s_n sin nθm + c_n cos nθm)
//! ```
//!
//! `kt = 1.5 nd λm` [N·m/A] from test 3, `iq` the measured quadrature
//! current [A], speeds and accelerations the 5-point derivatives of the
//! measured angles. Linear least squares for each trial `ωsf`, the best
//! `ωsf` by [`super::lsq::minimize_log`]; the cogging harmonics are
//! selected ([`super::cogging::select`]) and the motor fit repeated with
//! them only. Samples whose derivative stencil spans a change of contact
//! (freeplay edge, where the shaft torque jumps) are left out.

use super::cogging::{self, Harmonic};
use super::friction::{sat_column, Friction};
use super::lsq::{minimize_log, Lsq, LsqFit};
use super::series::{derivative, second_derivative, smooth, Series};
use super::shaft::{DeltaZero, Design};
use super::IdentifyError;

/// Search range of the motor's Coulomb velocity [rad/s].
pub const OMEGA_SFM_RANGE: (f64, f64) = (1e-3, 10.0);

/// Motor-side result.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorSide {
    /// Rotor inertia `Jm` [kg·m²].
    pub j_m: f64,
    /// Motor friction.
    pub friction: Friction,
    /// Cogging harmonics kept.
    pub cogging: Vec<Harmonic>,
    /// RMS torque residual [N·m].
    pub rms: f64,
    /// Rows used.
    pub rows: usize,
}

/// Half-width `r` of the zero-phase smoothing applied to every term of the
/// test-4 and test-5 equations ([`super::series::smooth`]: a `2r + 1`-sample
/// moving average twice, here ±1.6 ms). The smoothing is linear and
/// applied to both sides, so the equations still hold for the smoothed
/// signals; it takes the quantisation noise of the twice-differentiated
/// angles down by about two orders of magnitude.
pub const SMOOTHING: usize = 8;

/// Derived (smoothed) signals of one run.
pub(crate) struct Kinematics {
    pub omega_m: Vec<f64>,
    pub alpha_m: Vec<f64>,
    /// Smoothed motor angle [rad].
    pub theta_m: Vec<f64>,
    /// Smoothed shaft torque [N·m].
    pub t_shaft: Vec<f64>,
    /// Rows whose stencil is inside the run, inverter on, no contact change.
    pub valid: Vec<bool>,
    r: usize,
}

impl Kinematics {
    /// Derivatives and shaft torque of `s`; `zero` is the zero of the
    /// measured deformation (see [`super::output`]).
    pub fn new(s: &Series, d: &Design, zero: &DeltaZero) -> Self {
        Self::smoothed(s, d, zero, SMOOTHING)
    }

    /// As [`Kinematics::new`] with smoothing half-width `r`.
    pub fn smoothed(s: &Series, d: &Design, zero: &DeltaZero, r: usize) -> Self {
        let n = s.len();
        let thm = smooth(&s.theta_m, r);
        let tho = smooth(&s.theta_o, r);
        let omega_m = derivative(&thm, s.dt);
        let alpha_m = second_derivative(&thm, s.dt);
        let omega_o = derivative(&tho, s.dt);
        let delta: Vec<f64> = (0..n)
            .map(|k| d.deformation(s.theta_m[k], s.theta_o[k]) - zero.at(s.theta_o[k]))
            .collect();
        let t_raw: Vec<f64> = (0..n)
            .map(|k| d.shaft_torque_at(delta[k], s.theta_o[k], omega_m[k] / d.tau_g - omega_o[k]))
            .collect();
        let contact: Vec<bool> = delta.iter().map(|&x| d.in_contact(x)).collect();
        let w = 2 + 2 * r;
        let valid = (0..n)
            .map(|k| {
                k >= w
                    && k + w < n
                    && s.inverter_enabled[k]
                    && contact[k - w..=k + w].iter().all(|&c| c == contact[k])
            })
            .collect();
        Self {
            omega_m,
            alpha_m,
            theta_m: thm,
            t_shaft: smooth(&t_raw, r),
            valid,
            r,
        }
    }

    /// The same smoothing applied to another term.
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        smooth(x, self.r)
    }

    /// `F[x]` at the valid rows.
    pub fn rows_of(&self, x: &[f64]) -> Vec<f64> {
        self.filter(x)
            .into_iter()
            .zip(&self.valid)
            .filter(|(_, &v)| v)
            .map(|(a, _)| a)
            .collect()
    }
}

/// `F[sat(ω/ωsf)]` at the valid rows of every run, in row order.
fn sat_rows(kin: &[Kinematics], omega: impl Fn(&Kinematics) -> &[f64] + Sync, w: f64) -> Vec<f64> {
    kin.iter()
        .flat_map(|k| k.rows_of(&sat_column(omega(k), w)))
        .collect()
}

pub(crate) fn separable_fit(
    lsq: &Lsq,
    make: impl Fn(f64) -> Vec<f64> + Sync,
    range: (f64, f64),
) -> Option<(f64, LsqFit)> {
    let solve = lsq.separable();
    let cost = |w: f64| {
        let col = make(w);
        solve(&[&col]).map(|f| f.rss).unwrap_or(f64::INFINITY)
    };
    let (w, _) = minimize_log(range.0, range.1, 31, cost);
    let col = make(w);
    solve(&[&col]).map(|f| (w, f))
}

/// Fits the motor side; `kt` [N·m/A], `zero` the deformation's zero
/// found by [`super::output::fit_output_side`].
pub fn fit_motor_side(
    runs: &[&Series],
    d: &Design,
    kt: f64,
    zero: &DeltaZero,
) -> Result<MotorSide, IdentifyError> {
    let kin: Vec<Kinematics> = runs.iter().map(|s| Kinematics::new(s, d, zero)).collect();
    let all: Vec<u32> = (1..=cogging::N_MAX).collect();
    let first = motor_pass(runs, &kin, d, kt, &all)?;
    let keep = cogging::select(&first.cogging);
    motor_pass(runs, &kin, d, kt, &keep)
}

fn motor_pass(
    runs: &[&Series],
    kin: &[Kinematics],
    d: &Design,
    kt: f64,
    idx: &[u32],
) -> Result<MotorSide, IdentifyError> {
    let test = runs.first().map(|s| s.test).unwrap_or(5);
    let cols = 2 + 2 * idx.len();
    let mut lsq = Lsq::new(cols);
    let mut speed_max: f64 = 0.0;
    for (s, k) in runs.iter().zip(kin) {
        let y: Vec<f64> = k
            .filter(&s.iq.iter().map(|i| kt * i).collect::<Vec<_>>())
            .iter()
            .zip(&k.t_shaft)
            .map(|(a, t)| a - t / d.tau_g)
            .collect();
        let harm: Vec<Vec<f64>> = idx
            .iter()
            .flat_map(|&n| {
                let (sn, cs): (Vec<f64>, Vec<f64>) = s
                    .theta_m
                    .iter()
                    .map(|&th| (n as f64 * th).sin_cos())
                    .unzip();
                [k.filter(&sn), k.filter(&cs)]
            })
            .collect();
        let mut row = Vec::with_capacity(cols);
        for i in 0..s.len() {
            if !k.valid[i] {
                continue;
            }
            row.clear();
            row.push(k.alpha_m[i]);
            row.push(k.omega_m[i]);
            row.extend(harm.iter().map(|h| h[i]));
            // Rows are all finite here (checked series): keep the mask aligned.
            lsq.push(&row, y[i]);
            speed_max = speed_max.max(k.omega_m[i].abs());
        }
    }
    if speed_max < 1.0 {
        return Err(IdentifyError::NotExcited {
            test,
            what: "motor friction and inertia (the motor never turns faster than 1 rad/s)",
        });
    }
    let make = |w: f64| sat_rows(kin, |k: &Kinematics| &k.omega_m, w);
    let (w, f) =
        separable_fit(&lsq, make, OMEGA_SFM_RANGE).ok_or(IdentifyError::NotEnoughData {
            test,
            what: "motor inertia, friction and cogging",
        })?;
    Ok(MotorSide {
        j_m: f.x[0],
        friction: Friction {
            t_sf: f.x[cols],
            omega_sf: w,
            d_v: f.x[1],
        },
        cogging: cogging::from_coefficients(idx, &f.x[2..cols], &f.std_err[2..cols]),
        rms: f.rms(),
        rows: f.rows,
    })
}
