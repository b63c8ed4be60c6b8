//! The node's time base: what a header stamp means.
//!
//! *Node time* is the twin's time made continuous over resets: it starts at
//! 0 and runs on through `ema/reset` (each reset starts the model at its own
//! t = 0, but the node's clock does not go back; see [`crate::node::model`]). It is
//! kept in integer nanoseconds, `k Ts` exactly.
//!
//! * `time_mode: realtime`: no `/clock`; stamp = wall-clock time (UNIX) at
//!   the twin's start + node time. The twin is paced against the wall clock,
//!   so receive time − stamp measures the latency of the whole chain.
//! * `time_mode: fast | scaled`: `/clock` (`rosgraph_msgs/msg/Clock`) is
//!   published with every state snapshot; stamp = node time (sim time from
//!   0), the same value `/clock` carries.

use ema_msgs::std_types::Time;

use crate::config::TimeMode;

/// How node time [ns] maps to header stamps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TimeBase {
    /// Wall time (ns since the UNIX epoch) added to node time; 0 on sim time.
    offset_ns: i64,
    /// Whether `/clock` is published (sim time).
    sim: bool,
}

impl TimeBase {
    /// The time base of `mode`, starting now (call when the twin starts).
    pub fn start(mode: TimeMode) -> TimeBase {
        match mode {
            TimeMode::Realtime => TimeBase {
                offset_ns: ema_ros::wall_clock::wall_ns(),
                sim: false,
            },
            TimeMode::Fast | TimeMode::Scaled => TimeBase {
                offset_ns: 0,
                sim: true,
            },
        }
    }

    /// Whether the node publishes `/clock`.
    pub fn publishes_clock(&self) -> bool {
        self.sim
    }

    /// The stamp of node time `node_ns` [ns].
    pub fn stamp(&self, node_ns: i64) -> Time {
        Time::from_nanos(self.offset_ns.saturating_add(node_ns))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sim_time_starts_at_zero_wall_time_at_now() {
        let sim = TimeBase::start(TimeMode::Fast);
        assert!(sim.publishes_clock());
        assert_eq!(
            sim.stamp(1_500_000_000),
            Time {
                sec: 1,
                nanosec: 500_000_000
            }
        );
        let rt = TimeBase::start(TimeMode::Realtime);
        assert!(!rt.publishes_clock());
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_secs_f64();
        assert!((rt.stamp(0).as_secs_f64() - now).abs() < 5.0);
    }
}
