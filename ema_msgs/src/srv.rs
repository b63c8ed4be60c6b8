//! The `ema_msgs` services (see `srv/*.srv`).

use crate::descriptor::{ros_message, RosService};
use crate::std_types::Time;

ros_message! {
    /// `ema_msgs/srv/InjectFault_Request`: arm a control hardover.
    pub struct InjectFaultRequest = "ema_msgs/srv/InjectFault_Request" {
        /// [`Self::HARDOVER`] or [`Self::HARDOVER_RANDOM`].
        pub kind: u8,
        /// q-axis voltage [V], finite, `|vq| <= Vmax`.
        pub vq: f64,
        /// d-axis voltage [V], finite, `|vd| <= Vmax`.
        pub vd: f64,
        /// Seed for [`Self::HARDOVER_RANDOM`].
        pub seed: u64,
        /// Delay [s] of twin time from the request, finite, `>= 0`.
        pub delay: f64,
    }
    consts {
        /// `vq`, `vd` as given.
        HARDOVER: u8 = 0,
        /// `vq`, `vd` drawn uniformly in ±Vmax from `seed`.
        HARDOVER_RANDOM: u8 = 1,
    }
}

ros_message! {
    /// `ema_msgs/srv/InjectFault_Response`.
    pub struct InjectFaultResponse = "ema_msgs/srv/InjectFault_Response" {
        /// The fault was armed.
        pub accepted: bool,
        /// Why not, when refused.
        pub message: String,
        /// Twin time at which the fault acts.
        pub fault_stamp: Time,
    }
}

/// `ema_msgs/srv/InjectFault`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct InjectFault;

impl RosService for InjectFault {
    const TYPE_NAME: &'static str = "ema_msgs/srv/InjectFault";
    type Request = InjectFaultRequest;
    type Response = InjectFaultResponse;
}
