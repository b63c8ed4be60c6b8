//! `diagnostic_msgs`: the `/diagnostics` array and its entries.

use super::Header;
use crate::descriptor::ros_message;

ros_message! {
    /// `diagnostic_msgs/msg/KeyValue`: one labelled value.
    pub struct KeyValue = "diagnostic_msgs/msg/KeyValue" {
        /// Label.
        pub key: String,
        /// Value, as text.
        pub value: String,
    }
}

ros_message! {
    /// `diagnostic_msgs/msg/DiagnosticStatus`: the status of one component.
    pub struct DiagnosticStatus = "diagnostic_msgs/msg/DiagnosticStatus" {
        /// One of [`Self::OK`], [`Self::WARN`], [`Self::ERROR`], [`Self::STALE`].
        pub level: u8 as "byte",
        /// What is reported on.
        pub name: String,
        /// Human-readable status.
        pub message: String,
        /// Hardware-unique identifier.
        pub hardware_id: String,
        /// Values that go with the status.
        pub values: Vec<KeyValue>,
    }
    consts {
        /// Operating normally.
        OK: u8 as "byte" = 0,
        /// Warning.
        WARN: u8 as "byte" = 1,
        /// Error.
        ERROR: u8 as "byte" = 2,
        /// No recent data.
        STALE: u8 as "byte" = 3,
    }
}

ros_message! {
    /// `diagnostic_msgs/msg/DiagnosticArray`: the statuses published together.
    pub struct DiagnosticArray = "diagnostic_msgs/msg/DiagnosticArray" {
        /// Stamp of the report.
        pub header: Header,
        /// One entry per reported component.
        pub status: Vec<DiagnosticStatus>,
    }
}
