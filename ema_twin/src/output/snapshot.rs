//! [`Snapshot`]: everything the node publishes about one control sample,
//! taken by the model thread right after the step.

use ema_model::mon::{MonitorId, MonitorStates};
use ema_model::{Sample, Twin};

use super::schedule::TimingStats;

/// Everything published about one sample. Plain data (`Copy`, no heap).
#[derive(Debug, Clone, Copy)]
pub struct Snapshot {
    /// Node time of the sample [ns] (see [`super::clock`]).
    pub node_ns: i64,
    /// The sample.
    pub sample: Sample,
    /// The monitors, in message order.
    pub monitors: MonitorStates,
    /// The monitor that confirmed first.
    pub first: Option<MonitorId>,
    /// Node time of the fault detection `t_FD` [ns].
    pub fault_detected_ns: Option<i64>,
    /// Node time at which the armed hardover acts `t_FI` [ns].
    pub fault_ns: Option<i64>,
    /// Extra output load now [N·m].
    pub load_extra: f64,
    /// How the model thread kept up.
    pub timing: TimingStats,
    /// Resets so far.
    pub resets: u32,
}

impl Snapshot {
    /// The snapshot of `twin`'s last sample, node times from sample
    /// indices by `node_ns` [ns], with the model thread's `timing` and its
    /// count of `resets`.
    pub fn of(twin: &Twin, node_ns: impl Fn(u64) -> i64, timing: TimingStats, resets: u32) -> Self {
        let sample = *twin.sample();
        let reaction = twin.reaction();
        Snapshot {
            node_ns: node_ns(sample.k),
            sample,
            monitors: *twin.monitors().states(),
            first: reaction.first,
            fault_detected_ns: reaction.k_fd.map(&node_ns),
            fault_ns: twin.fault().map(|f| node_ns(f.k_fi)),
            load_extra: twin.load_extra(),
            timing,
            resets,
        }
    }
}
