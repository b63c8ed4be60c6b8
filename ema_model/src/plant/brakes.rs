//! Power-off brakes on the motor shaft: engaged at `t_b`, they anchor
//! `θlock = θm(t_b)`; then `Tbrake = kb (θm − θlock) + db ωm`.

/// Brake state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Brakes {
    /// Mechanically engaged.
    pub engaged: bool,
    /// Anchor angle `θlock` [rad] (motor side).
    pub theta_lock: f64,
}

impl Brakes {
    /// Engages at the current motor angle `theta_m` [rad] (no-op when engaged).
    pub fn engage(&mut self, theta_m: f64) {
        if !self.engaged {
            self.engaged = true;
            self.theta_lock = theta_m;
        }
    }

    /// Spring part `kb (θm − θlock)` [N·m] (the damping `db ωm` is applied
    /// implicitly by the integrator).
    #[inline]
    pub fn spring_torque(&self, theta_m: f64, k_b: f64) -> f64 {
        if self.engaged {
            k_b * (theta_m - self.theta_lock)
        } else {
            0.0
        }
    }
}
