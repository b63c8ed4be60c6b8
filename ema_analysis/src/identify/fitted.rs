//! Measured against fitted, per test: each estimator's equation evaluated
//! with the identified parameters on a run's data (for plots); tests 4
//! and 5 show the smoothed signals their fits use.

use super::brake::BRAKE_SMOOTHING;
use super::cogging;
use super::friction::Friction;
use super::inertia::{Kinematics, SMOOTHING};
use super::series::{derivative, Series};
use super::shaft::Design;
use super::Identified;
use ema_model::plant::pmsm::torque_constant;

/// One run's measured and fitted signal.
#[derive(Debug, Clone, PartialEq)]
pub struct Fitted {
    /// Test number.
    pub test: u8,
    /// Run label.
    pub label: String,
    /// What is compared, with unit.
    pub quantity: &'static str,
    /// Time [s].
    pub t: Vec<f64>,
    /// Measured.
    pub measured: Vec<f64>,
    /// The fitted model's value.
    pub fitted: Vec<f64>,
}

/// The comparison for run `s` with the identified parameters `id`.
pub fn fitted(s: &Series, id: &Identified, d: &Design) -> Fitted {
    let n = s.len();
    let nd = d.pole_pairs;
    let (l, r, lam) = (id.l.value, id.r.value, id.lambda_m.value);
    let kt = torque_constant(nd, lam);
    let h = s.dt;
    let mut t = Vec::new();
    let mut meas = Vec::new();
    let mut fit = Vec::new();
    let quantity;
    match s.test {
        1 | 2 => {
            quantity = if s.test == 1 { "vd [V]" } else { "vq [V]" };
            for k in 0..n.saturating_sub(1) {
                let w = (s.theta_m[k + 1] - s.theta_m[k]) / h;
                let (idm, iqm) = (0.5 * (s.id[k] + s.id[k + 1]), 0.5 * (s.iq[k] + s.iq[k + 1]));
                let (did, diq) = ((s.id[k + 1] - s.id[k]) / h, (s.iq[k + 1] - s.iq[k]) / h);
                t.push(s.time(k));
                if s.test == 1 {
                    meas.push(s.vd[k]);
                    fit.push(l * (did - nd * w * iqm) + r * idm);
                } else {
                    meas.push(s.vq[k]);
                    fit.push(l * (diq + nd * w * idm) + r * iqm + lam * nd * w);
                }
            }
        }
        3 => {
            quantity = "|v| sign(omega) [V]";
            let w = derivative(&s.theta_m, h);
            for (k, &wk) in w.iter().enumerate().take(n.saturating_sub(2)).skip(2) {
                t.push(s.time(k));
                meas.push(s.vd[k].hypot(s.vq[k]) * wk.signum());
                fit.push(nd * lam * wk);
            }
        }
        _ => {
            quantity = if s.test == 4 {
                "kt iq [N m]"
            } else {
                "kt iq - Ts/tau_g [N m]"
            };
            // The fits' smoothing applied to both sides, as in the estimators.
            let r = if s.test == 4 {
                BRAKE_SMOOTHING
            } else {
                SMOOTHING
            };
            let kin = Kinematics::smoothed(s, d, &id.delta_zero, r);
            let fm = Friction {
                t_sf: id.t_sfm.value,
                omega_sf: id.omega_sfm.value,
                d_v: id.d_vfm.value,
            };
            let y = kin.filter(&s.iq.iter().map(|i| kt * i).collect::<Vec<_>>());
            let other: Vec<f64> = (0..n)
                .map(|k| fm.torque(kin.omega_m[k]) + cogging::torque(&id.cogging, s.theta_m[k]))
                .collect();
            let other = kin.filter(&other);
            for k in 0..n {
                if !kin.valid[k] {
                    continue;
                }
                let w = kin.omega_m[k];
                let mut model = id.j_m.value * kin.alpha_m[k] + other[k];
                let mut yk = y[k];
                if s.test == 4 {
                    model += id.d_b.value * w + id.k_b.value * kin.theta_m[k];
                } else {
                    yk -= kin.t_shaft[k] / d.tau_g;
                }
                t.push(s.time(k));
                meas.push(yk);
                fit.push(model);
            }
            if s.test == 4 && !fit.is_empty() {
                // The lock angle: the constant that best matches the two.
                let c = meas.iter().zip(&fit).map(|(a, b)| a - b).sum::<f64>() / fit.len() as f64;
                fit.iter_mut().for_each(|v| *v += c);
            }
        }
    }
    Fitted {
        test: s.test,
        label: s.label.clone(),
        quantity,
        t,
        measured: meas,
        fitted: fit,
    }
}
