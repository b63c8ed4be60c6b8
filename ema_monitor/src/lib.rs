//! `ema_monitor`: re-runs the twin's MON-lane health monitors
//! ([`ema_model::mon::MonitorBank`], docs/model-spec.md §6) on live ROS 2 topics —
//! from the twin, from a bag, or from a real actuator's driver — and
//! reports them as `ema_msgs/MonitorFlags` and `diagnostics`, with the
//! same conversion ([`monitoring`]) as the twin.
//!
//! * [`checks`]: topic samples → monitored quantities → the monitor bank,
//!   persistence in the inputs' time, staleness;
//! * [`params`]: the node's parameters (the model's `monitors.*` groups and
//!   `node.*`);
//! * [`monitoring`]: a monitor bank's states as `MonitorFlags` and
//!   `DiagnosticStatus`, shared with the twin's MON lane;
//! * [`output`]: what the node publishes, `MonitorFlags` and its
//!   diagnostics, computed without DDS;
//! * [`node`]: the ROS 2 node.

#![warn(missing_docs)]

pub mod checks;
pub mod monitoring;

pub mod node;
pub mod output;
pub mod params;
