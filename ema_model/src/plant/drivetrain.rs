//! Two-DOF drivetrain with freeplay and position-dependent stiffness:
//!
//! ```text
//! δ   = θm/τg − θo              (output-referred deformation)
//! δfp = dz(δ, εp/2)
//! T_sh = ks(θo) δfp + ds (ωm/τg − ωo)    (damping only in contact, |δ| > εp/2)
//! ks(θo) = ksmin + γk (θomax² − θo²)     (ksmin beyond the working stroke)
//! ```

/// Dead zone `dz(x, a)`: `x − a` above `a`, `x + a` below `−a`, else 0.
#[inline]
pub fn dead_zone(x: f64, a: f64) -> f64 {
    if x > a {
        x - a
    } else if x < -a {
        x + a
    } else {
        0.0
    }
}

/// Drivetrain stiffness `ks(θo) = ksmin + γk (θomax² − θo²)` [N·m/rad] at
/// output angle `theta_o` [rad], `ksmin` [N·m/rad] beyond the working
/// stroke `|θo| > θomax` [rad]; `gamma_k` in N·m/rad³.
#[inline]
pub fn stiffness(theta_o: f64, k_s_min: f64, gamma_k: f64, theta_o_max: f64) -> f64 {
    stiffness_sq(theta_o, k_s_min, gamma_k, theta_o_max * theta_o_max)
}

/// The same law [`stiffness`] with the stroke given squared,
/// `theta_o_max2 = θomax²` [rad²] (the plant precomputes it):
/// `ks(θo) = ksmin + γk (θomax² − θo²)` [N·m/rad] for `θo² < θomax²`,
/// else `ksmin`.
#[inline]
pub fn stiffness_sq(theta_o: f64, k_s_min: f64, gamma_k: f64, theta_o_max2: f64) -> f64 {
    let x2 = theta_o * theta_o;
    if x2 >= theta_o_max2 {
        k_s_min
    } else {
        k_s_min + gamma_k * (theta_o_max2 - x2)
    }
}

/// Shaft torque `T_sh` [N·m] for deformation `delta` [rad], relative speed
/// `d_omega = ωm/τg − ωo` [rad/s] and stiffness `k_s` [N·m/rad].
#[inline]
pub fn shaft_torque(delta: f64, d_omega: f64, k_s: f64, d_s: f64, half_freeplay: f64) -> f64 {
    let dfp = dead_zone(delta, half_freeplay);
    if dfp == 0.0 {
        0.0
    } else {
        k_s * dfp + d_s * d_omega
    }
}

/// Whether the motor drives the load `[A5]`: `T_sh ωm ≥ 0`, the shaft
/// torque [N·m] and the motor speed [rad/s] of one sign (or either zero).
#[inline]
pub fn motor_drives(t_shaft: f64, omega_m: f64) -> bool {
    t_shaft * omega_m >= 0.0
}

/// The shaft torque `T_sh` [N·m] as the motor feels it through the gear of
/// ratio `τg` and efficiency `η` `[A5]`: `T_sh/(τg η)` when the motor drives
/// ([`motor_drives`]), `T_sh η/τg` when the load drives it, `T_sh/τg` for
/// `η = 1`; `inv_tau` is `1/τg`.
#[inline]
pub fn torque_at_motor(t_shaft: f64, omega_m: f64, inv_tau: f64, eta: f64) -> f64 {
    if eta == 1.0 {
        t_shaft * inv_tau
    } else if motor_drives(t_shaft, omega_m) {
        t_shaft * inv_tau / eta
    } else {
        t_shaft * inv_tau * eta
    }
}

/// End-stop penalty torque `Tstop = −kstop (θo ∓ θstop)` [N·m] `[A6]`
/// (spring part only; the damping `dstop` is applied implicitly) and whether
/// the output is beyond a stop.
#[inline]
pub fn end_stop_spring(theta_o: f64, theta_stop: f64, k_stop: f64) -> (f64, bool) {
    if theta_o > theta_stop {
        (-k_stop * (theta_o - theta_stop), true)
    } else if theta_o < -theta_stop {
        (-k_stop * (theta_o + theta_stop), true)
    } else {
        (0.0, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dead_zone_is_continuous_and_odd() {
        let a = 6.5e-4;
        for x in [-1e-2, -a, -1e-4, 0.0, 3e-4, a, 2e-3] {
            assert_eq!(dead_zone(x, a), -dead_zone(-x, a));
        }
        assert_eq!(dead_zone(a, a), 0.0);
        assert!((dead_zone(a + 1e-3, a) - 1e-3).abs() < 1e-15);
    }

    /// The gear loses power whichever side drives `[A5]`: the motor's
    /// power `T_m ωm` exceeds the load's `T_sh ωo` (with `ωo = ωm/τg`) when
    /// it drives (`η T_m ωm = T_sh ωo`), and falls short of it when driven
    /// (`T_m ωm = η T_sh ωo`).
    #[test]
    fn gear_efficiency_loses_power_either_way() {
        let (tau, eta) = (80.0, 0.9);
        let inv_tau = 1.0 / tau;
        for (t_sh, omega_m) in [
            (50.0, 100.0),
            (-50.0, -100.0),
            (50.0, -100.0),
            (-50.0, 100.0),
        ] {
            let t_m = torque_at_motor(t_sh, omega_m, inv_tau, eta);
            let (p_motor, p_load) = (t_m * omega_m, t_sh * omega_m * inv_tau);
            if motor_drives(t_sh, omega_m) {
                assert!((p_motor * eta - p_load).abs() < 1e-9 * p_load.abs());
            } else {
                assert!((p_motor - p_load * eta).abs() < 1e-9 * p_load.abs());
                assert!(p_motor.abs() < p_load.abs());
            }
            assert_eq!(torque_at_motor(t_sh, omega_m, inv_tau, 1.0), t_sh * inv_tau);
        }
        assert!(motor_drives(50.0, 0.0) && motor_drives(0.0, -3.0));
    }
}
