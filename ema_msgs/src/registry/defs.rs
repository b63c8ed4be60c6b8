//! The embedded interface texts: `ema_msgs`' own files from `msg/` and
//! `srv/`, and the standard Jazzy ones (byte-exact copies of the files the
//! `ros-jazzy-*` packages install under `share/<pkg>/`, kept in `defs/`).

/// One interface definition.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Definition {
    /// `pkg/msg/Type` or `pkg/srv/Type`.
    pub type_name: &'static str,
    /// The `.msg` / `.srv` text.
    pub text: &'static str,
}

macro_rules! defs {
    ($($name:literal => $path:literal),* $(,)?) => {
        &[$(Definition { type_name: $name, text: include_str!($path) }),*]
    };
}

/// Every definition the suite uses.
pub(crate) const DEFINITIONS: &[Definition] = defs! {
    "builtin_interfaces/msg/Time" => "defs/builtin_interfaces/msg/Time.msg",
    "diagnostic_msgs/msg/DiagnosticArray" => "defs/diagnostic_msgs/msg/DiagnosticArray.msg",
    "diagnostic_msgs/msg/DiagnosticStatus" => "defs/diagnostic_msgs/msg/DiagnosticStatus.msg",
    "diagnostic_msgs/msg/KeyValue" => "defs/diagnostic_msgs/msg/KeyValue.msg",
    "rosgraph_msgs/msg/Clock" => "defs/rosgraph_msgs/msg/Clock.msg",
    "sensor_msgs/msg/JointState" => "defs/sensor_msgs/msg/JointState.msg",
    "sensor_msgs/msg/Temperature" => "defs/sensor_msgs/msg/Temperature.msg",
    "service_msgs/msg/ServiceEventInfo" => "defs/service_msgs/msg/ServiceEventInfo.msg",
    "std_msgs/msg/Float64" => "defs/std_msgs/msg/Float64.msg",
    "std_msgs/msg/Header" => "defs/std_msgs/msg/Header.msg",
    "std_srvs/srv/Trigger" => "defs/std_srvs/srv/Trigger.srv",
    "ema_msgs/msg/MonitorFlags" => "../../msg/MonitorFlags.msg",
    "ema_msgs/msg/MonitorState" => "../../msg/MonitorState.msg",
    "ema_msgs/msg/MotorCurrents" => "../../msg/MotorCurrents.msg",
    "ema_msgs/srv/InjectFault" => "../../srv/InjectFault.srv",
};
