//! `ema_msgs`: the EMA twin's ROS 2 interface types, for Rust.
//!
//! This folder is at once the ament interface package (`package.xml`,
//! `CMakeLists.txt`, `msg/`, `srv/`: what colcon or the project's
//! `scripts/setup.sh` build for rclpy) and this crate, which gives the same
//! types as serde structs in `.msg` field order (CDR is positional):
//!
//! * [`msg`] and [`srv`]: `ema_msgs`' own messages and service;
//! * [`std_types`]: the standard Jazzy types the suite uses;
//! * [`descriptor`]: each type's ROS name and field list ([`RosType`]),
//!   checked against the `.msg` / `.srv` files by `tests/msg_files_match.rs`;
//! * [`registry`]: the definition texts, rosbag2 `ros2msg` schemas and
//!   RIHS01 type hashes;
//! * [`topics`]: the suite's topics and services (names, types, QoS).
//!
//! No middleware dependency: `ema_ros` puts these types on the wire.

#![warn(missing_docs)]

pub mod descriptor;
pub mod msg;
pub mod registry;
pub mod srv;
pub mod std_types;
pub mod topics;

pub use descriptor::{RosField, RosService, RosType};
