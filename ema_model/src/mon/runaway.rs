//! Runaway monitor `[A21]` (beyond the paper, `osm_filter: extended`):
//! the output moving *away from the demand* faster than a quasi-static
//! flap ever does.
//!
//! With the deviation `ε = θo,MON − θdem` and the output speed
//! `ωo,MON = ωm,MON/τg` (the [A11] estimate) through a first-order low-pass
//! `LP_fr` of cut-off `f_r` (`runaway_filter_hz`):
//!
//! ```text
//! value   v = sign(ε) · LP_fr(ωo,MON)   if |ε| > ε_r, else 0      [rad/s]
//! symptom v > ω_r
//! ```
//!
//! persisting `runaway_count` samples (the [A14] counter). The literal OSM
//! trips on any motion faster than 1°/s, also on the vibration the Table 2
//! harmonics drive (the motor rings near the 77 Hz drivetrain mode at up
//! to 0.26 rad/s output-referred, with sub-milliradian displacement:
//! `LP_fr` removes it) and on the position loop's recovery after a load
//! step, which moves the output *back toward* the demand (v < 0). A hardover drives the output away from the demand
//! at tenths of a rad/s within milliseconds. `ε_r` keeps the direction
//! from being the sign of the output encoder's bias.

/// The speed away from the demand [rad/s]: `sign(θo − θdem)·ωo` when
/// `|θo − θdem| > eps_r` [rad], else 0. `pos_error = θdem − θo` [rad],
/// `omega_o` [rad/s].
#[inline]
pub fn speed_away(omega_o: f64, pos_error: f64, eps_r: f64) -> f64 {
    if pos_error.abs() > eps_r {
        -pos_error.signum() * omega_o
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::speed_away;

    #[test]
    fn only_motion_away_from_the_demand_counts() {
        // Output below the demand (error > 0) and falling: away.
        assert_eq!(speed_away(-0.3, 0.01, 0.004), 0.3);
        // Output below the demand and rising: recovering.
        assert_eq!(speed_away(0.3, 0.01, 0.004), -0.3);
        // Output above the demand and rising: away.
        assert_eq!(speed_away(0.3, -0.01, 0.004), 0.3);
        // Within ε_r the direction is not trusted.
        assert_eq!(speed_away(-5.0, 0.003, 0.004), 0.0);
    }
}
