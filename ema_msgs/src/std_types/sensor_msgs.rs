//! `sensor_msgs`: joint states and temperature.

use super::Header;
use crate::descriptor::ros_message;

ros_message! {
    /// `sensor_msgs/msg/JointState`: per joint name, position [rad],
    /// velocity [rad/s] and effort [N·m]; arrays of equal length or empty.
    pub struct JointState = "sensor_msgs/msg/JointState" {
        /// Stamp at which the states were recorded.
        pub header: Header,
        /// Joint names.
        pub name: Vec<String>,
        /// Positions [rad or m].
        pub position: Vec<f64>,
        /// Velocities [rad/s or m/s].
        pub velocity: Vec<f64>,
        /// Efforts [N·m or N].
        pub effort: Vec<f64>,
    }
}

ros_message! {
    /// `sensor_msgs/msg/Temperature`: one temperature reading.
    pub struct Temperature = "sensor_msgs/msg/Temperature" {
        /// Measurement time; `frame_id` is where it was measured.
        pub header: Header,
        /// Temperature [°C].
        pub temperature: f64,
        /// Variance [°C²]; 0 means unknown.
        pub variance: f64,
    }
}
