//! One row of a recorded time history (per control sample).

use crate::mon::MonitorBank;
use crate::twin::Sample;
use serde::Serialize;

/// A time-history row (true plant values, lane signals and monitor flags).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    /// Time [s].
    pub t: f64,
    /// Output angle θo [rad].
    pub theta_o: f64,
    /// Output speed ωo [rad/s].
    pub omega_o: f64,
    /// Motor angle θm [rad].
    pub theta_m: f64,
    /// Motor speed ωm [rad/s].
    pub omega_m: f64,
    /// d current [A].
    pub id: f64,
    /// q current [A].
    pub iq: f64,
    /// |i| = sqrt(id² + iq²) [A].
    pub i_mag: f64,
    /// Applied vd [V].
    pub vd: f64,
    /// Applied vq [V].
    pub vq: f64,
    /// Shaped demand θdem [rad].
    pub theta_dem: f64,
    /// Shaft torque Ts [N·m].
    pub t_shaft: f64,
    /// Stator temperature [°C].
    pub temperature: f64,
    /// Symptom flags, bit i = monitor i (message order).
    pub symptoms: u8,
    /// Confirmed flags, bit i = monitor i.
    pub confirmed: u8,
    /// Inverter enabled.
    pub inverter_enabled: bool,
    /// Damper active.
    pub damper_active: bool,
    /// Brakes engaged.
    pub brake_engaged: bool,
}

impl TraceRow {
    /// From a sample and the MON lane's monitors.
    pub fn from_sample(s: &Sample, bank: &MonitorBank) -> Self {
        let mut symptoms = 0u8;
        let mut confirmed = 0u8;
        for (i, m) in bank.states().iter().enumerate() {
            symptoms |= (m.symptom as u8) << i;
            confirmed |= (m.confirmed as u8) << i;
        }
        Self {
            t: s.t,
            theta_o: s.x.theta_o,
            omega_o: s.x.omega_o,
            theta_m: s.x.theta_m,
            omega_m: s.x.omega_m,
            id: s.x.i.id,
            iq: s.x.i.iq,
            i_mag: s.x.i.magnitude(),
            vd: s.vd,
            vq: s.vq,
            theta_dem: s.com.theta_dem,
            t_shaft: s.t_shaft,
            temperature: s.x.temperature,
            symptoms,
            confirmed,
            inverter_enabled: s.inverter_enabled,
            damper_active: s.damper_active,
            brake_engaged: s.brake_engaged,
        }
    }

    /// CSV header matching [`TraceRow::csv`].
    pub const CSV_HEADER: &'static str = "t,theta_o,omega_o,theta_m,omega_m,id,iq,i_mag,vd,vq,theta_dem,t_shaft,temperature,symptoms,confirmed,inverter_enabled,damper_active,brake_engaged";

    /// One CSV line (full precision).
    pub fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.t,
            self.theta_o,
            self.omega_o,
            self.theta_m,
            self.omega_m,
            self.id,
            self.iq,
            self.i_mag,
            self.vd,
            self.vq,
            self.theta_dem,
            self.t_shaft,
            self.temperature,
            self.symptoms,
            self.confirmed,
            self.inverter_enabled as u8,
            self.damper_active as u8,
            self.brake_engaged as u8
        )
    }
}
