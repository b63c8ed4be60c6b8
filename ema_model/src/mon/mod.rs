//! MON lane (§6): its own sensors (MON motor encoder, MON output channel,
//! MON temperature, the phase currents), its own command shaper, the
//! command the COM lane transmits to the inverter, the monitors (the
//! paper's six, and the added ones of `[A20]`) and the fault reaction.

pub mod current_magnitude;
pub mod d_axis_command;
pub mod monitors;
pub mod over_speed;
pub mod persistence;
pub mod reaction;
pub mod runaway;
pub mod signals;
pub mod sustained_deviation;

use crate::com::{foc, shaping::CommandShaper};
use crate::params::ModelParams;
use crate::sensors::SensorReadings;
use crate::trig::Phasor;
pub use d_axis_command::{DCommand, InverterCommand};
pub use monitors::{
    MonitorBank, MonitorId, MonitorInputs, MonitorState, MonitorStates, MAX_MONITORS,
};
pub use persistence::Persistence;
pub use reaction::Reaction;
pub use signals::MonSignals;

/// The monitoring lane of the twin.
#[derive(Debug, Clone)]
pub struct MonLane {
    shaper: CommandShaper,
    /// The monitors.
    pub bank: MonitorBank,
    inv_tau: f64,
    ts_ns: u64,
}

impl MonLane {
    /// A lane with demand `theta0` [rad].
    pub fn new(p: &ModelParams, theta0: f64) -> Self {
        let c = &p.control;
        Self {
            shaper: CommandShaper::new(c.theta_cmd_max, c.theta_rate_max, p.sim.ts, theta0),
            bank: MonitorBank::new(p),
            inv_tau: 1.0 / p.drivetrain.tau_g,
            ts_ns: (p.sim.ts * 1e9).round() as u64,
        }
    }

    /// The MON lane's monitored quantities from its sensors, the raw
    /// command `cmd` [rad] and the command `v` the COM lane transmits to the
    /// inverter at this sample; `z_e = e^{j nd θm,MON}`.
    #[inline]
    pub fn inputs(
        &mut self,
        cmd: f64,
        s: &SensorReadings,
        z_e: Phasor,
        v: InverterCommand,
    ) -> MonitorInputs {
        let theta_dem = self.shaper.step(cmd);
        let (id, iq) = foc::park(&s.i_abc, z_e.c, z_e.s);
        MonSignals {
            theta_m: Some(s.theta_m_mon),
            omega_m: Some(s.omega_m_mon),
            theta_o: Some(s.theta_o_mon),
            i_abc: Some(s.i_abc),
            iq: Some(iq),
            d_command: Some(DCommand { id, v }),
            temperature: Some(s.temp_mon),
            theta_dem: Some(theta_dem),
        }
        .inputs(self.inv_tau)
    }

    /// One sample: returns the first monitor if this sample confirmed the
    /// first fault.
    #[inline]
    pub fn step(
        &mut self,
        cmd: f64,
        s: &SensorReadings,
        z_e: Phasor,
        v: InverterCommand,
    ) -> Option<MonitorId> {
        let x = self.inputs(cmd, s, z_e, v);
        self.bank.update(&x, self.ts_ns)
    }
}
