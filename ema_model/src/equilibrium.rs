//! Static equilibrium of the loaded actuator at a commanded output angle,
//! used to start runs "from the equilibrium there" (§7.3).

use crate::params::ModelParams;
use crate::plant::{cogging, drivetrain, thermal, Currents, PlantState};

/// The equilibrium and the loop values that hold it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// Plant state at rest.
    pub state: PlantState,
    /// Output-referred deformation `δ = θm/τg − θo` [rad].
    pub delta: f64,
    /// Shaft torque `Ts = −Text` [N·m].
    pub t_shaft: f64,
    /// Holding current `iq0` [A].
    pub iq: f64,
    /// Holding voltages (at rest: `vq = R iq`, `vd = 0`) [V].
    pub vq: f64,
    /// Direct voltage [V].
    pub vd: f64,
}

/// At rest at `theta_o` [rad] under the static load `t_static` [N·m]:
/// `Ts = −Tstatic`, `δ = Ts/ks(θo) ± εp/2`, `θm = τg (θo + δ)`,
/// `iq = (Ts/τg + Tcog(θm)) / kt`, `vq = R iq`.
pub fn static_equilibrium(p: &ModelParams, theta_o: f64, t_static: f64) -> Equilibrium {
    let d = &p.drivetrain;
    let t_shaft = -t_static;
    let k_s = p.k_s(theta_o);
    let half = 0.5 * d.freeplay;
    let delta = if t_shaft == 0.0 {
        0.0
    } else {
        t_shaft / k_s + half * t_shaft.signum()
    };
    debug_assert!(drivetrain::dead_zone(delta, half) * k_s - t_shaft < 1e-9);
    let theta_m = d.tau_g * (theta_o + delta);
    let m = &p.motor;
    let t_cog = cogging::torque_direct(m, theta_m);
    let iq = (t_shaft / d.tau_g + t_cog) / p.kt();
    let r = thermal::resistance(m.r, m.r_temp_coeff, p.thermal.t_init);
    Equilibrium {
        state: PlantState {
            i: Currents { id: 0.0, iq },
            theta_m,
            omega_m: 0.0,
            theta_o,
            omega_o: 0.0,
            temperature: p.thermal.t_init,
        },
        delta,
        t_shaft,
        iq,
        vq: r * iq,
        vd: 0.0,
    }
}
