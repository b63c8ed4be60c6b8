//! `std_srvs`: the `Trigger` service (used for `/ema/reset`).

use crate::descriptor::{ros_message, RosService};

ros_message! {
    /// `std_srvs/srv/Trigger_Request`. The `.srv` request is empty; rosidl
    /// sends an empty structure as this one placeholder byte, so it is here.
    pub struct TriggerRequest = "std_srvs/srv/Trigger_Request" {
        /// Placeholder rosidl adds to empty structures; always 0.
        pub structure_needs_at_least_one_member: u8,
    }
}

ros_message! {
    /// `std_srvs/srv/Trigger_Response`.
    pub struct TriggerResponse = "std_srvs/srv/Trigger_Response" {
        /// Whether the triggered action succeeded.
        pub success: bool,
        /// Informational, e.g. an error message.
        pub message: String,
    }
}

/// `std_srvs/srv/Trigger`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Trigger;

impl RosService for Trigger {
    const TYPE_NAME: &'static str = "std_srvs/srv/Trigger";
    type Request = TriggerRequest;
    type Response = TriggerResponse;
}
