//! The suite's topics and services: the one table of their names, types and
//! QoS (docs/interface.md), which the nodes, the recorder, the player and
//! the bag-driven identification all use.
//!
//! Names are relative (resolved in the node's namespace) except `/clock`;
//! `~/…` names are the monitor node's private ones. Every topic is
//! reliable, volatile, keep-last [`DEPTH`] on the publishing side, except
//! that `/clock` may be best effort (rosbag2 and other clock sources
//! publish it so).

use crate::msg::{MonitorFlags, MotorCurrents};
use crate::srv::InjectFault;
use crate::std_types::{Clock, DiagnosticArray, Float64, JointState, Temperature, Trigger};
use crate::{RosService, RosType};

/// Keep-last depth of every publisher and subscription of the suite.
pub const DEPTH: usize = 10;

/// One topic of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topic {
    /// Name as the nodes use it (relative unless it starts with `/`).
    pub name: &'static str,
    /// The name in the root namespace (`/ema/flap_cmd`), as a bag recorded
    /// from a suite in `/` holds it.
    pub root_name: &'static str,
    /// ROS 2 type name (`sensor_msgs/msg/JointState`).
    pub type_name: &'static str,
    /// Whether a best-effort publisher is acceptable (only `/clock`).
    pub best_effort_ok: bool,
}

/// A reliable topic of type `$ty` named `$name` (relative).
macro_rules! topic {
    ($ty:ty, $name:literal) => {
        Topic {
            name: $name,
            root_name: concat!("/", $name),
            type_name: <$ty as RosType>::TYPE_NAME,
            best_effort_ok: false,
        }
    };
}

/// One service of the suite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Service {
    /// Name as the nodes use it (relative).
    pub name: &'static str,
    /// ROS 2 service type name.
    pub type_name: &'static str,
}

impl Service {
    const fn of<S: RosService>(name: &'static str) -> Service {
        Service {
            name,
            type_name: S::TYPE_NAME,
        }
    }
}

/// The twin's joint states: motor and output position and speed [rad, rad/s].
pub const JOINT_STATES: Topic = topic!(JointState, "joint_states");
/// The twin's phase, dq and command currents and voltages.
pub const CURRENTS: Topic = topic!(MotorCurrents, "ema/currents");
/// The twin's stator temperature [°C].
pub const STATOR_TEMPERATURE: Topic = topic!(Temperature, "ema/stator_temperature");
/// The twin's MON-lane flags.
pub const MONITOR_FLAGS: Topic = topic!(MonitorFlags, "ema/monitor_flags");
/// Both nodes' diagnostics.
pub const DIAGNOSTICS: Topic = topic!(DiagnosticArray, "diagnostics");
/// The flap command θ_cmd [rad].
pub const FLAP_CMD: Topic = topic!(Float64, "ema/flap_cmd");
/// The external load torque command [N·m].
pub const LOAD_CMD: Topic = topic!(Float64, "ema/load_cmd");
/// Twin time, in the fast and scaled time modes.
pub const CLOCK: Topic = Topic {
    name: "/clock",
    root_name: "/clock",
    type_name: Clock::TYPE_NAME,
    best_effort_ok: true,
};
/// The monitor node's flags, as the node names them (private; its root
/// name is that of a node named `ema_monitor`).
pub const MONITOR_NODE_FLAGS: Topic = Topic {
    name: "~/monitor_flags",
    ..MONITOR_NODE_FLAGS_RECORDED
};
/// [`MONITOR_NODE_FLAGS`] of a monitor node named `ema_monitor`, relative to
/// its namespace: what the recorder records.
pub const MONITOR_NODE_FLAGS_RECORDED: Topic = topic!(MonitorFlags, "ema_monitor/monitor_flags");

/// The commands a player replays by default: [`FLAP_CMD`] and [`LOAD_CMD`].
pub const COMMANDS: [Topic; 2] = [FLAP_CMD, LOAD_CMD];

/// Every topic the recorder records by default, in recording order: the
/// twin's, `/clock`, then the monitor node's.
pub const RECORDED: [Topic; 9] = [
    JOINT_STATES,
    CURRENTS,
    STATOR_TEMPERATURE,
    MONITOR_FLAGS,
    DIAGNOSTICS,
    FLAP_CMD,
    LOAD_CMD,
    CLOCK,
    MONITOR_NODE_FLAGS_RECORDED,
];

/// The twin's fault injection.
pub const INJECT_FAULT: Service = Service::of::<InjectFault>("ema/inject_fault");
/// The twin's reset.
pub const RESET: Service = Service::of::<Trigger>("ema/reset");
/// The monitor node's reset (private).
pub const MONITOR_NODE_RESET: Service = Service::of::<Trigger>("~/reset");

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_only_the_clock_may_be_best_effort() {
        for (i, a) in RECORDED.iter().enumerate() {
            assert!(RECORDED[i + 1..].iter().all(|b| b.name != a.name), "{a:?}");
            assert_eq!(a.best_effort_ok, a.name == "/clock", "{a:?}");
        }
        assert_eq!(FLAP_CMD.root_name, "/ema/flap_cmd");
        assert_eq!(CLOCK.root_name, "/clock");
        assert_eq!(MONITOR_NODE_FLAGS.root_name, "/ema_monitor/monitor_flags");
        assert_eq!(JOINT_STATES.type_name, "sensor_msgs/msg/JointState");
    }
}
