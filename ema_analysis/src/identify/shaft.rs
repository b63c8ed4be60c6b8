//! The shaft torque reconstructed from the measured angles and the
//! drivetrain's design / FEM data (Table 3: `τg`, `ksmin`, `γk`, `θomax`,
//! `ds`, `εp` are not identified by tests 1–5):
//!
//! ```text
//! δ  = θm/τg − θo                                   [rad]
//! T_sh = ks(θo) dz(δ, εp/2) + ds (ωm/τg − ωo)          in contact (|δ| > εp/2), else 0   [N·m]
//! ks(θo) = ksmin + γk (θomax² − θo²)   (ksmin beyond the stroke)
//! ```
//!
//! The laws are the model's own ([`ema_model::plant::drivetrain`]); this
//! module only holds the design data they take.

use ema_model::params::ModelParams;
use ema_model::plant::drivetrain;
use serde::{Deserialize, Serialize};

/// The known (design / FEM / datasheet) constants the estimators use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Design {
    /// Pole pairs `nd`.
    pub pole_pairs: f64,
    /// Gear ratio `τg`.
    pub tau_g: f64,
    /// Stiffness at the stroke end `ksmin` [N·m/rad].
    pub k_s_min: f64,
    /// Stiffness curve `γk` [N·m/rad³].
    pub gamma_k: f64,
    /// End of the working stroke `θomax` [rad].
    pub theta_o_max: f64,
    /// Drivetrain damping `ds` [N·m·s/rad].
    pub d_s: f64,
    /// Freeplay `εp` [rad].
    pub freeplay: f64,
}

impl Design {
    /// From the configured parameters.
    pub fn from_params(p: &ModelParams) -> Self {
        let d = &p.drivetrain;
        Self {
            pole_pairs: p.motor.pole_pairs as f64,
            tau_g: d.tau_g,
            k_s_min: d.k_s_min,
            gamma_k: d.gamma_k,
            theta_o_max: d.theta_o_max,
            d_s: d.d_s,
            freeplay: d.freeplay,
        }
    }

    /// Deformation `δ` [rad].
    pub fn deformation(&self, theta_m: f64, theta_o: f64) -> f64 {
        theta_m / self.tau_g - theta_o
    }

    /// Whether the drivetrain is in contact at deformation `delta`.
    pub fn in_contact(&self, delta: f64) -> bool {
        delta.abs() > 0.5 * self.freeplay
    }

    /// Stiffness `ks(θo)` [N·m/rad] (the model's law,
    /// [`ema_model::plant::drivetrain::stiffness`]).
    pub fn stiffness(&self, theta_o: f64) -> f64 {
        drivetrain::stiffness(theta_o, self.k_s_min, self.gamma_k, self.theta_o_max)
    }

    /// `T_sh` [N·m] from angles [rad] and speeds [rad/s].
    pub fn shaft_torque(&self, theta_m: f64, theta_o: f64, omega_m: f64, omega_o: f64) -> f64 {
        self.shaft_torque_at(
            self.deformation(theta_m, theta_o),
            theta_o,
            omega_m / self.tau_g - omega_o,
        )
    }

    /// `T_sh` [N·m] at deformation `delta` [rad], output angle `theta_o`
    /// [rad] and deformation rate `d_omega = ωm/τg − ωo` [rad/s] (the
    /// model's law, [`ema_model::plant::drivetrain::shaft_torque`]).
    pub fn shaft_torque_at(&self, delta: f64, theta_o: f64, d_omega: f64) -> f64 {
        drivetrain::shaft_torque(
            delta,
            d_omega,
            self.stiffness(theta_o),
            self.d_s,
            0.5 * self.freeplay,
        )
    }
}

/// The zero of the measured deformation `δ = θm/τg − θo` [rad]: what the
/// two encoders' zero errors and the output encoder's nonlinearity over
/// the test's stroke leave in it, `δ0(θo) = offset + slope · θo`. The
/// true deformation is `δ − δ0(θo)`; both terms are 0 with ideal sensors.
/// In `identify --json` as `{"offset", "slope"}`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeltaZero {
    /// `δ0` at `θo = 0` [rad].
    pub offset: f64,
    /// `dδ0/dθo` [rad/rad].
    pub slope: f64,
}

impl DeltaZero {
    /// A constant offset [rad].
    pub fn constant(offset: f64) -> Self {
        Self { offset, slope: 0.0 }
    }

    /// `δ0(θo)` [rad].
    pub fn at(&self, theta_o: f64) -> f64 {
        self.offset + self.slope * theta_o
    }
}
