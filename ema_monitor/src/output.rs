//! What the node publishes: `~/monitor_flags` (`ema_msgs/MonitorFlags`)
//! and its `diagnostics` entries, both built by [`crate::monitoring`]
//! exactly as the twin builds its own.
//!
//! `MonitorFlags`: `source` = `node.source` (default: the node name); the
//! six monitors; `fault_detected`, `first_monitor` and
//! `fault_detected_stamp` (the newest input stamp at the confirming update);
//! `inverter_enabled` / `damper_active` as the last fresh `ema/currents`
//! reported them (false when stale); `brake_commanded` / `brake_engaged`
//! false: the monitor watches, it has no brake output and no brake input.
//! The header stamp is the stamp of the last update (the source's time),
//! or the wall clock before any input arrived.
//!
//! `diagnostics`, every `node.diagnostics_period` (wall clock) and on every
//! change of a level or of an input's freshness (at most one extra array
//! per [`HOLDOFF`]):
//!
//! * `<node>: <monitor>` for the six monitors (OK / WARN / ERROR / STALE,
//!   see [`crate::monitoring`]);
//! * `<node>: inputs`: per input topic, received / bad counts, age of the
//!   last sample; OK when all are fresh, WARN when the last sample of one
//!   had a missing or non-finite value, STALE when one is stale;
//! * `<node>: detection`: ERROR once a fault is confirmed, naming the first
//!   monitor and `fault_detected_stamp [s]`; OK otherwise.

use std::time::Instant;

use ema_ros::cadence::Cadence;

use crate::monitoring::{
    self, kv, monitor_levels, FaultFlags, MonitorDiagnostics, MonitorLevels, ERROR, OK, STALE, WARN,
};
use ema_msgs::msg::MonitorFlags;
use ema_msgs::std_types::{DiagnosticArray, DiagnosticStatus, Header, Time};

use crate::checks::{Checks, Input};

/// Least wall time between two arrays sent on a change: the suite's.
pub use ema_ros::cadence::HOLDOFF;
use ema_ros::cadence::HOLDOFF_NS;

fn wall_now() -> Time {
    Time::from_nanos(ema_ros::wall_clock::wall_ns())
}

/// The header stamp of the node's messages (see the module doc).
pub fn stamp(checks: &Checks) -> Time {
    checks
        .updated_stamp_ns()
        .or(checks.newest_stamp_ns())
        .map(Time::from_nanos)
        .unwrap_or_else(wall_now)
}

fn stamp_text(t: &Time) -> String {
    format!("{}.{:09}", t.sec, t.nanosec)
}

/// `~/monitor_flags` now.
pub fn monitor_flags(checks: &Checks, source: &str, now: Instant) -> MonitorFlags {
    let detection = checks.detection();
    let (inverter_enabled, damper_active) = checks.drive_state(now).unwrap_or((false, false));
    let fault = FaultFlags {
        fault_detected: detection.is_some(),
        first_monitor: detection.map(|d| d.first),
        fault_detected_stamp: detection.map(|d| Time::from_nanos(d.stamp_ns)),
        inverter_enabled,
        damper_active,
        brake_commanded: false,
        brake_engaged: false,
    };
    let header = Header {
        stamp: stamp(checks),
        frame_id: String::new(),
    };
    monitoring::monitor_flags(header, source, checks.states(), &fault)
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Signature {
    levels: MonitorLevels,
    fresh: [bool; 4],
    last_bad: [bool; 4],
    detected: bool,
}

/// Decides when to publish `diagnostics` and builds the arrays.
#[derive(Debug)]
pub struct MonitorNodeDiagnostics {
    monitors: MonitorDiagnostics,
    cadence: Cadence<Signature>,
    /// The origin of the cadence's wall-clock times.
    epoch: Instant,
}

impl MonitorNodeDiagnostics {
    /// For node `node_name`, `hardware_id`, counters in samples of `ts` [s],
    /// period `period_s` [s].
    pub fn new(
        node_name: &str,
        hardware_id: &str,
        ts: f64,
        period_s: f64,
    ) -> MonitorNodeDiagnostics {
        MonitorNodeDiagnostics {
            monitors: MonitorDiagnostics::new(node_name, hardware_id, ts),
            cadence: Cadence::new(period_s, HOLDOFF_NS),
            epoch: Instant::now(),
        }
    }

    /// `now` as the cadence's time [ns].
    fn ns(&self, now: Instant) -> i64 {
        i64::try_from(now.saturating_duration_since(self.epoch).as_nanos()).unwrap_or(i64::MAX)
    }

    /// Whether an array is due now.
    pub fn due(&mut self, checks: &Checks, now: Instant) -> bool {
        let sig = Signature {
            levels: monitor_levels(checks.states()),
            fresh: Input::ALL.map(|i| checks.fresh(i, now)),
            last_bad: Input::ALL.map(|i| checks.stats(i).last_bad),
            detected: checks.detection().is_some(),
        };
        self.cadence.observe(sig, false);
        self.cadence.due(self.ns(now))
    }

    /// The array now.
    pub fn build(&mut self, checks: &Checks, now: Instant) -> DiagnosticArray {
        self.cadence.sent(self.ns(now));
        let first = checks.detection().map(|d| d.first);
        let mut status = self.monitors.statuses(checks.states(), first);
        status.push(self.inputs_status(checks, now));
        status.push(self.detection_status(checks));
        DiagnosticArray {
            header: Header {
                stamp: stamp(checks),
                frame_id: String::new(),
            },
            status,
        }
    }

    fn inputs_status(&self, checks: &Checks, now: Instant) -> DiagnosticStatus {
        let mut values = Vec::with_capacity(16);
        let mut stale = Vec::new();
        let mut bad = Vec::new();
        for input in Input::ALL {
            let s = checks.stats(input);
            let topic = input.topic();
            let fresh = checks.fresh(input, now);
            let age = s
                .last_received
                .map(|t| format!("{:.3}", now.saturating_duration_since(t).as_secs_f64()))
                .unwrap_or_else(|| "never".to_owned());
            values.push(kv(&format!("{topic} received"), s.received));
            values.push(kv(&format!("{topic} bad"), s.bad));
            values.push(kv(&format!("{topic} age [s]"), age));
            values.push(kv(&format!("{topic} fresh"), fresh));
            if !fresh {
                stale.push(if s.received == 0 {
                    format!("{topic} never received")
                } else {
                    format!("{topic} stale")
                });
            } else if s.last_bad {
                bad.push(format!("{topic}: last sample missing or non-finite"));
            }
        }
        if let Some(cmd) = checks.flap_cmd() {
            values.push(kv("flap_cmd [rad]", cmd));
        }
        let (level, message) = if !stale.is_empty() {
            (
                STALE,
                stale.into_iter().chain(bad).collect::<Vec<_>>().join("; "),
            )
        } else if !bad.is_empty() {
            (WARN, bad.join("; "))
        } else {
            (OK, "all inputs fresh".to_owned())
        };
        self.monitors.status("inputs", level, message, values)
    }

    fn detection_status(&self, checks: &Checks) -> DiagnosticStatus {
        let d = checks.detection();
        let stamp = d
            .map(|d| stamp_text(&Time::from_nanos(d.stamp_ns)))
            .unwrap_or_default();
        let values = vec![
            kv("fault_detected", d.is_some()),
            kv("first_monitor", d.map(|d| d.first.name()).unwrap_or("")),
            kv("fault_detected_stamp [s]", &stamp),
            kv("updates", checks.updates()),
        ];
        match d {
            Some(d) => self.monitors.status(
                "detection",
                ERROR,
                format!("fault confirmed by {} at {stamp} s", d.first.name()),
                values,
            ),
            None => self
                .monitors
                .status("detection", OK, "no fault confirmed".to_owned(), values),
        }
    }
}
