//! Acceptance of the raw flap command (§4.2): the one rule both the twin
//! ([`crate::Twin::set_flap_cmd`]) and the `ema_monitor` node apply, so
//! that a command the twin refuses is refused by the monitor too and both
//! keep the last valid one.
//!
//! A command is accepted when it is finite and within the hard end stops
//! `±drivetrain.theta_stop`; the shaper then saturates it to
//! `±control.theta_cmd_max` and rate-limits it `[A12]`.

use crate::params::ModelParams;
use crate::twin::InputError;

/// The raw flap command `theta` [rad] if it is acceptable, else why not.
pub fn accept_flap_cmd(p: &ModelParams, theta: f64) -> Result<f64, InputError> {
    if !theta.is_finite() {
        return Err(InputError::NonFinite {
            what: "flap_cmd",
            value: theta,
        });
    }
    let lim = p.drivetrain.theta_stop;
    if theta.abs() > lim {
        return Err(InputError::OutOfRange {
            what: "flap_cmd",
            value: theta,
            limit: lim,
            unit: "rad",
        });
    }
    Ok(theta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_the_stroke_refuses_beyond_the_stops_and_non_finite() {
        let p = ModelParams::default();
        let stop = p.drivetrain.theta_stop;
        for ok in [0.0, 0.14, -0.14, stop, -stop] {
            assert_eq!(accept_flap_cmd(&p, ok), Ok(ok));
        }
        for bad in [1e9, -1e9, stop + 1e-9, f64::NAN, f64::INFINITY] {
            assert!(accept_flap_cmd(&p, bad).is_err(), "{bad}");
        }
    }
}
