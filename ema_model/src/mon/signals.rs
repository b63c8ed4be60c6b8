//! The MON lane's signals and the monitored quantities derived from them
//! (§6): one derivation for the twin's MON lane and the `ema_monitor` node,
//! so that both judge the same numbers.
//!
//! | quantity | equation | unit |
//! |---|---|---|
//! | output speed | `ωo,MON = ωm,MON / τg` | rad/s |
//! | deformation | `δ = θm,MON / τg − θo,MON` | rad |
//! | position error | `θdem − θo,MON` | rad |
//! | phase-current sum | `ia + ib + ic` | A |
//! | current magnitude | `|i_αβ|` ([`current_magnitude`]) | A |
//! | d-axis command | the transmitted `vd_c` with `id,MON` (Park with the MON angle) ([`DAxisReplica`](super::d_axis_command::DAxisReplica)) | V, A |

use super::current_magnitude::current_magnitude;
use super::d_axis_command::DCommand;
#[cfg(test)]
use super::d_axis_command::InverterCommand;
use super::monitors::MonitorInputs;

/// What a MON lane reads at one sample. `None` = missing, late or
/// non-finite (the monitors that need it are then stale).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MonSignals {
    /// Motor angle `θm,MON` (MON encoder, unwrapped) [rad].
    pub theta_m: Option<f64>,
    /// Motor speed `ωm,MON` [rad/s].
    pub omega_m: Option<f64>,
    /// Output angle `θo,MON` [rad].
    pub theta_o: Option<f64>,
    /// Phase currents `ia, ib, ic` [A].
    pub i_abc: Option<[f64; 3]>,
    /// Quadrature current `iq,MON` [A].
    pub iq: Option<f64>,
    /// The d-axis command the COM lane transmitted at this sample and the
    /// `id,MON` it answered (`[A24]`).
    pub d_command: Option<DCommand>,
    /// Stator temperature `T_MON` [°C].
    pub temperature: Option<f64>,
    /// Shaped position demand `θdem` [rad] (the MON lane's own shaper).
    pub theta_dem: Option<f64>,
}

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|x| x.is_finite())
}

impl MonSignals {
    /// The monitored quantities, with `inv_tau = 1/τg`.
    #[inline]
    pub fn inputs(&self, inv_tau: f64) -> MonitorInputs {
        let theta_o = finite(self.theta_o);
        let i_abc = self.i_abc.filter(|i| i.iter().all(|x| x.is_finite()));
        MonitorInputs {
            omega_o: finite(self.omega_m).map(|w| w * inv_tau),
            iq: finite(self.iq),
            d_command: self
                .d_command
                .filter(|c| c.id.is_finite() && c.v.vd.is_finite() && c.v.vq.is_finite()),
            i_sum: i_abc.map(|i| i[0] + i[1] + i[2]),
            delta: finite(self.theta_m)
                .zip(theta_o)
                .map(|(m, o)| m * inv_tau - o),
            pos_error: finite(self.theta_dem).zip(theta_o).map(|(d, o)| d - o),
            temperature: finite(self.temperature),
            i_mag: i_abc.as_ref().map(current_magnitude),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_signal_makes_only_its_quantities_missing() {
        let s = MonSignals {
            theta_m: Some(1.0),
            omega_m: Some(50.0),
            theta_o: None,
            i_abc: Some([1.0, f64::NAN, 0.0]),
            iq: Some(0.5),
            d_command: Some(DCommand {
                id: f64::INFINITY,
                v: InverterCommand {
                    vd: 0.0,
                    vq: 0.0,
                    enabled: true,
                },
            }),
            temperature: Some(30.0),
            theta_dem: Some(0.1),
        };
        let x = s.inputs(0.002);
        assert_eq!(x.omega_o, Some(0.1));
        assert_eq!(x.delta, None);
        assert_eq!(x.pos_error, None);
        assert_eq!(x.i_sum, None);
        assert_eq!(x.i_mag, None);
        assert_eq!(x.iq, Some(0.5));
        assert_eq!(x.d_command, None);
        assert_eq!(x.temperature, Some(30.0));
    }
}
