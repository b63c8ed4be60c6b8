//! `rosgraph_msgs`: the simulated clock published on `/clock`.

use super::Time;
use crate::descriptor::ros_message;

ros_message! {
    /// `rosgraph_msgs/msg/Clock`: the current simulated time.
    pub struct Clock = "rosgraph_msgs/msg/Clock" {
        /// Current time.
        pub clock: Time,
    }
}
