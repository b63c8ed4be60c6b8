//! Pacing of the model thread: which samples are published, when (wall
//! clock) each must be computed, and how late the twin ran.

use std::time::{Duration, Instant};

use crate::config::TimeMode;

/// Which control samples of a run are published: the `n`-th publish is
/// sample `k_n = round(n / (rate Ts))`, so any `publish_rate <= 1/Ts` works
/// (non-integer ratios alternate between the two nearest spacings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    samples_per_publish: f64,
}

impl Schedule {
    /// Publishing at `rate` [Hz] of node time with control period `ts` [s].
    pub fn new(rate: f64, ts: f64) -> Schedule {
        Schedule {
            samples_per_publish: (1.0 / (rate * ts)).max(1.0),
        }
    }

    /// The sample index of publish `n` of a run.
    pub fn sample_of(&self, n: u64) -> u64 {
        (n as f64 * self.samples_per_publish).round() as u64
    }

    /// The publish period [s of node time].
    pub fn period(&self, ts: f64) -> f64 {
        self.samples_per_publish * ts
    }
}

/// Maps node time to the wall-clock instant at which it is due.
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    start: Instant,
    /// Wall seconds per node second; `None`: as fast as possible.
    wall_per_node: Option<f64>,
}

impl Pacer {
    /// The pacer of `mode` (`scale`: node seconds per wall second), starting now.
    pub fn start(mode: TimeMode, scale: f64) -> Pacer {
        let wall_per_node = match mode {
            TimeMode::Realtime => Some(1.0),
            TimeMode::Scaled => Some(1.0 / scale),
            TimeMode::Fast => None,
        };
        Pacer {
            start: Instant::now(),
            wall_per_node,
        }
    }

    /// Whether the twin is paced (not `fast`).
    pub fn paced(&self) -> bool {
        self.wall_per_node.is_some()
    }

    /// The instant node time `node_ns` [ns] is due, if paced.
    pub fn due(&self, node_ns: i64) -> Option<Instant> {
        let f = self.wall_per_node?;
        let wall = Duration::from_secs_f64((node_ns.max(0) as f64 * 1e-9 * f).min(1e12));
        Some(self.start + wall)
    }
}

/// How the model thread kept up; travels with every snapshot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingStats {
    /// Snapshots handed to the publishing task.
    pub sent: u64,
    /// Snapshots dropped because the publishing task was behind (paced modes).
    pub dropped: u64,
    /// Publishes computed more than one publish period after they were due.
    pub late: u64,
    /// Largest lateness seen [s].
    pub max_late_s: f64,
    /// Lateness of the last publish [s] (0 in `fast`).
    pub lag_s: f64,
}

impl TimingStats {
    /// Records that a publish started `late_s` [s] after it was due, with
    /// publish period `period_s` [s of wall time].
    pub fn record_lateness(&mut self, late_s: f64, period_s: f64) {
        self.lag_s = late_s;
        if late_s > self.max_late_s {
            self.max_late_s = late_s;
        }
        if late_s > period_s {
            self.late += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_spaces_samples_evenly() {
        let s = Schedule::new(1000.0, 1e-4);
        assert_eq!(
            (0..4).map(|n| s.sample_of(n)).collect::<Vec<_>>(),
            [0, 10, 20, 30]
        );
        let odd = Schedule::new(3000.0, 1e-4);
        assert_eq!(
            (0..4).map(|n| odd.sample_of(n)).collect::<Vec<_>>(),
            [0, 3, 7, 10]
        );
        let all = Schedule::new(10_000.0, 1e-4);
        assert_eq!(all.sample_of(7), 7);
        assert!((s.period(1e-4) - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn pacer_scales_node_time() {
        let p = Pacer::start(TimeMode::Scaled, 2.0);
        let d = p.due(1_000_000_000).unwrap() - p.due(0).unwrap();
        assert!((d.as_secs_f64() - 0.5).abs() < 1e-9);
        assert!(Pacer::start(TimeMode::Fast, 1.0).due(5).is_none());
    }

    #[test]
    fn lateness_is_counted_beyond_one_period() {
        let mut t = TimingStats::default();
        t.record_lateness(0.0002, 0.001);
        t.record_lateness(0.003, 0.001);
        t.record_lateness(0.0001, 0.001);
        assert_eq!(t.late, 1);
        assert_eq!(t.max_late_s, 0.003);
        assert_eq!(t.lag_s, 0.0001);
    }
}
