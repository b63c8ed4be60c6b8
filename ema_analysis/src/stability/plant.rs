//! The plant linearised about an operating point and discretised exactly
//! over `Ts` with the inverter's voltages held (zero-order hold in the rotor
//! frame, `inverter.voltage_hold: rotor`, `[A19]`).
//!
//! States `x = [id, iq, θm, ωm, θo, ωo]` (the output pair only with the
//! drivetrain in contact), inputs `u = [vd, vq, Text]`:
//!
//! ```text
//! L did/dt = vd − R id + nd ω0 L iq + nd L iq0 ωm
//! L diq/dt = vq − R iq − nd ω0 L id − nd (L id0 + λm) ωm
//! Jm dωm/dt = kt iq − (dvfm + f'm) ωm − k_cog θm − g Ts
//! Jo dωo/dt = Ts − (dvfo + f'o) ωo + Text
//! T_sh = ks(θo0) (θm/τg − θo) + k'θ θo + ds (ωm/τg − ωo)     (in contact)
//! ```
//!
//! `g = 1/(τg η)` when the motor drives (`[A5]`), `k'θ = ks'(θo0) (δ0 ∓ εp/2)`
//! the slope of the stiffness curve times the deformation beyond the
//! freeplay, `k_cog = Σ Thd,i n_i cos(n_i θm0 + φ_i)` the cogging torque's
//! tangent (only at rest: a turning rotor sees cogging as a disturbance at
//! `n_i ωm`, not a stiffness). `f'` is the friction treatment's slope of
//! `Tsf sat(ω/ωsf)` `[A4]`, see [`FrictionTreatment`]. `Φ = e^{Ac Ts}` and
//! `Γ = ∫₀^Ts e^{Ac τ} dτ Bc` come from one exponential of the augmented
//! matrix `[[Ac, Bc], [0, 0]] Ts`.

use ema_model::params::ModelParams;
use ema_model::plant::{drivetrain, thermal};
use nalgebra::DMatrix;

/// How the Coulomb part `Tsf sat(ω/ωsf)` of the friction `[A4]` enters the
/// linearisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FrictionTreatment {
    /// Its tangent at the operating point: `Tsf/ωsf` within the Coulomb
    /// velocity, 0 beyond (a shaft that stays within its stick band).
    Tangent,
    /// A constant torque opposing the motion (slope 0 even at `ω0 = 0`): a
    /// shaft whose oscillation sweeps through the stick band, as the
    /// speed-loop and hold oscillations do. The viscous part is kept.
    Sliding,
}

impl FrictionTreatment {
    /// Both treatments, in the order of the `hold` points.
    pub const ALL: [FrictionTreatment; 2] =
        [FrictionTreatment::Tangent, FrictionTreatment::Sliding];

    /// Name used in the JSON (`tangent` | `sliding`).
    pub fn name(self) -> &'static str {
        match self {
            FrictionTreatment::Tangent => "tangent",
            FrictionTreatment::Sliding => "sliding",
        }
    }

    /// Slope of `Tsf sat(ω/ωsf)` at `ω0` [N·m·s/rad].
    fn slope(self, omega0: f64, t_sf: f64, omega_sf: f64) -> f64 {
        match self {
            FrictionTreatment::Tangent if omega0.abs() < omega_sf => t_sf / omega_sf,
            _ => 0.0,
        }
    }
}

/// Operating point of the linearisation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    /// Motor speed `ω0` [rad/s].
    pub omega_m: f64,
    /// Motor angle `θm0` [rad] (cogging tangent at rest).
    pub theta_m: f64,
    /// Output angle `θo0` [rad].
    pub theta_o: f64,
    /// Quadrature current `iq0` [A].
    pub iq: f64,
    /// Shaft torque `Ts0` [N·m] (sign picks the gear-efficiency branch).
    pub t_shaft: f64,
    /// Output-referred deformation `δ0` [rad].
    pub delta: f64,
    /// Drivetrain in contact (beyond the freeplay): the output is coupled.
    pub contact: bool,
}

/// The discrete plant `x' = Φ x + Γ u`.
#[derive(Debug, Clone)]
pub struct DiscretePlant {
    /// `Φ` (n×n).
    pub phi: DMatrix<f64>,
    /// `Γ` (n×3): columns `vd`, `vq`, `Text`.
    pub gamma: DMatrix<f64>,
    /// Whether the output states (indices 4, 5) exist.
    pub contact: bool,
}

/// State indices.
pub const ID: usize = 0;
/// `iq`.
pub const IQ: usize = 1;
/// `θm`.
pub const THETA_M: usize = 2;
/// `ωm`.
pub const OMEGA_M: usize = 3;
/// `θo`.
pub const THETA_O: usize = 4;
/// `ωo`.
pub const OMEGA_O: usize = 5;

/// Continuous `(Ac, Bc)` at `op`.
pub fn continuous(
    p: &ModelParams,
    op: &OperatingPoint,
    friction: FrictionTreatment,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let m = &p.motor;
    let d = &p.drivetrain;
    let n = if op.contact { 6 } else { 4 };
    let mut a = DMatrix::zeros(n, n);
    let mut b = DMatrix::zeros(n, 3);
    let r = thermal::resistance(m.r, m.r_temp_coeff, p.thermal.t_init);
    let (l, nd, w0) = (m.l, m.pole_pairs as f64, op.omega_m);
    a[(ID, ID)] = -r / l;
    a[(ID, IQ)] = nd * w0;
    a[(ID, OMEGA_M)] = nd * op.iq;
    a[(IQ, IQ)] = -r / l;
    a[(IQ, ID)] = -nd * w0;
    a[(IQ, OMEGA_M)] = -nd * m.lambda_m / l;
    b[(ID, 0)] = 1.0 / l;
    b[(IQ, 1)] = 1.0 / l;
    a[(THETA_M, OMEGA_M)] = 1.0;
    let c_m = m.d_vfm + friction.slope(w0, m.t_sfm, m.omega_sfm);
    let k_cog = if w0 == 0.0 {
        (0..m.cogging_amplitudes.len())
            .map(|i| {
                let n_i = m.cogging_indices[i] as f64;
                m.cogging_amplitudes[i] * n_i * (n_i * op.theta_m + m.cogging_phases[i]).cos()
            })
            .sum()
    } else {
        0.0
    };
    a[(OMEGA_M, IQ)] = p.kt() / m.j_m;
    a[(OMEGA_M, OMEGA_M)] = -c_m / m.j_m;
    a[(OMEGA_M, THETA_M)] = -k_cog / m.j_m;
    if op.contact {
        let tau = d.tau_g;
        // The gear efficiency's branch of the plant (drivetrain::torque_at_motor).
        let g = if d.gear_efficiency == 1.0 || drivetrain::motor_drives(op.t_shaft, op.omega_m) {
            1.0 / (tau * d.gear_efficiency)
        } else {
            d.gear_efficiency / tau
        };
        let k = p.k_s(op.theta_o);
        let x2 = op.theta_o * op.theta_o;
        let k_theta = if x2 >= d.theta_o_max * d.theta_o_max {
            0.0
        } else {
            let beyond = op.delta - 0.5 * d.freeplay * op.delta.signum();
            -2.0 * d.gamma_k * op.theta_o * beyond
        };
        // Shaft torque row over (θm, ωm, θo, ωo).
        let ts_row = [
            (THETA_M, k / tau),
            (OMEGA_M, d.d_s / tau),
            (THETA_O, k_theta - k),
            (OMEGA_O, -d.d_s),
        ];
        for &(j, v) in &ts_row {
            a[(OMEGA_M, j)] -= g * v / m.j_m;
            a[(OMEGA_O, j)] += v / d.j_o;
        }
        let c_o = d.d_vfo + friction.slope(op.omega_m / tau, d.t_sfo, d.omega_sfo);
        a[(OMEGA_O, OMEGA_O)] -= c_o / d.j_o;
        a[(THETA_O, OMEGA_O)] = 1.0;
        b[(OMEGA_O, 2)] = 1.0 / d.j_o;
    }
    (a, b)
}

/// Exact zero-order-hold discretisation of `(Ac, Bc)` over `ts` [s].
pub fn discretise(a: &DMatrix<f64>, b: &DMatrix<f64>, ts: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * ts));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * ts));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// The discrete plant at `op`.
pub fn discrete(
    p: &ModelParams,
    op: &OperatingPoint,
    friction: FrictionTreatment,
) -> DiscretePlant {
    let (a, b) = continuous(p, op, friction);
    let (phi, gamma) = discretise(&a, &b, p.sim.ts);
    DiscretePlant {
        phi,
        gamma,
        contact: op.contact,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoh_of_a_first_order_lag_is_exact() {
        let a = DMatrix::from_element(1, 1, -50.0);
        let b = DMatrix::from_element(1, 1, 2.0);
        let (phi, gamma) = discretise(&a, &b, 1e-3);
        let e = (-0.05f64).exp();
        assert!((phi[(0, 0)] - e).abs() < 1e-14);
        assert!((gamma[(0, 0)] - 2.0 * (1.0 - e) / 50.0).abs() < 1e-14);
    }
}
