//! `std_msgs`: header and the plain `Float64`.

use super::Time;
use crate::descriptor::ros_message;

ros_message! {
    /// `std_msgs/msg/Header`: stamp and coordinate frame of stamped data.
    pub struct Header = "std_msgs/msg/Header" {
        /// Time of the data.
        pub stamp: Time,
        /// Frame the data is expressed in.
        pub frame_id: String,
    }
}

ros_message! {
    /// `std_msgs/msg/Float64`: one `f64` (the flap and load commands).
    pub struct Float64 = "std_msgs/msg/Float64" {
        /// The value.
        pub data: f64,
    }
}
