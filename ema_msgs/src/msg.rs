//! The `ema_msgs` messages (see `msg/*.msg`, the contract in docs/interface.md).

use crate::descriptor::ros_message;
use crate::std_types::{Header, Time};

ros_message! {
    /// `ema_msgs/msg/MotorCurrents`: phase and dq currents, their references
    /// and the dq voltage demands of the PMSM, as the COM lane sees them.
    pub struct MotorCurrents = "ema_msgs/msg/MotorCurrents" {
        /// Stamp: twin time.
        pub header: Header,
        /// Measured phase current a [A].
        pub ia: f64,
        /// Measured phase current b [A].
        pub ib: f64,
        /// Measured phase current c [A].
        pub ic: f64,
        /// d-axis current as the COM lane computes it [A].
        pub id: f64,
        /// q-axis current as the COM lane computes it [A].
        pub iq: f64,
        /// d-axis current-loop reference [A].
        pub id_ref: f64,
        /// q-axis current-loop reference [A].
        pub iq_ref: f64,
        /// d-axis voltage applied to the motor [V].
        pub vd: f64,
        /// q-axis voltage applied to the motor [V].
        pub vq: f64,
        /// Inverter enabled.
        pub inverter_enabled: bool,
        /// Damper active.
        pub damper_active: bool,
    }
}

ros_message! {
    /// `ema_msgs/msg/MonitorState`: one health monitor.
    pub struct MonitorState = "ema_msgs/msg/MonitorState" {
        /// `over_speed`, `over_current`, `currents_consistency`,
        /// `mechanical_consistency`, `position_deviation` or `over_temperature`.
        pub name: String,
        /// The monitored quantity, in its own unit.
        pub value: f64,
        /// Its symptom threshold.
        pub limit: f64,
        /// Symptom present now.
        pub symptom: bool,
        /// Persistence counter now.
        pub counter: u32,
        /// Count at which the fault is confirmed.
        pub counter_limit: u32,
        /// Fault confirmed (latched).
        pub confirmed: bool,
        /// Input missing, late or non-finite (monitor node).
        pub stale: bool,
    }
}

ros_message! {
    /// `ema_msgs/msg/MonitorFlags`: all monitors of one lane, the detected
    /// fault and the reaction to it.
    pub struct MonitorFlags = "ema_msgs/msg/MonitorFlags" {
        /// Stamp: twin time.
        pub header: Header,
        /// `mon_lane` in the twin; the node name in `ema_monitor`.
        pub source: String,
        /// One entry per monitor.
        pub monitors: Vec<MonitorState>,
        /// A fault has been confirmed.
        pub fault_detected: bool,
        /// Name of the monitor that confirmed first; empty if none.
        pub first_monitor: String,
        /// Time at which the fault was detected.
        pub fault_detected_stamp: Time,
        /// Inverter enabled.
        pub inverter_enabled: bool,
        /// Damper active.
        pub damper_active: bool,
        /// Brake commanded.
        pub brake_commanded: bool,
        /// Brake engaged.
        pub brake_engaged: bool,
    }
}
