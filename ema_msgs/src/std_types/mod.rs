//! Standard ROS 2 Jazzy message types the suite uses, as plain serde structs
//! in `.msg` field order (CDR is positional). One submodule per ROS package;
//! every type is also re-exported here.

pub mod builtin_interfaces;
pub mod diagnostic_msgs;
pub mod rosgraph_msgs;
pub mod sensor_msgs;
pub mod std_msgs;
pub mod std_srvs;

pub use builtin_interfaces::Time;
pub use diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
pub use rosgraph_msgs::Clock;
pub use sensor_msgs::{JointState, Temperature};
pub use std_msgs::{Float64, Header};
pub use std_srvs::{Trigger, TriggerRequest, TriggerResponse};
