//! `diagnostics` (`diagnostic_msgs/msg/DiagnosticArray`): every
//! `node.diagnostics_period` of node time, and on every change of a level,
//! a latch, the reaction flags or the refusal counters (at most one extra
//! array per [`HOLDOFF_NS`], so a flickering symptom cannot flood the topic).
//!
//! Statuses, all with `hardware_id = node.hardware_id`:
//!
//! * `<node>: <monitor>` for each of the six MON-lane monitors, in message
//!   order, built by [`ema_ros::monitoring::MonitorDiagnostics`] exactly as
//!   the `ema_monitor` node builds its own: OK; WARN while the symptom is
//!   present; ERROR once confirmed (latched); STALE for a missing input
//!   (never in the twin). Values: `value`, `limit`, `unit`, `symptom`,
//!   `counter`, `counter_limit`, `persistence [s]`, `persistence_limit [s]`,
//!   `confirmed`, `stale`, `first`.
//! * `<node>: command inputs`: the refused-input counters of `ema/flap_cmd`
//!   and `ema/load_cmd`, the values in force and the last refusal's reason;
//!   WARN while the last value received on an input was refused.
//! * `<node>: twin`: reaction state (ERROR once a fault is detected, WARN
//!   while a hardover is armed or acting undetected), `fault_stamp` and
//!   `fault_detected_stamp` (stamps in s, 9 decimals), timing (snapshots
//!   dropped, late publishes, lateness; WARN on any drop, or when more than
//!   1 % of the publishes since the last array were late), model and node time.

use std::cell::RefCell;

use ema_msgs::std_types::{DiagnosticArray, DiagnosticStatus, Header, Time};
use ema_ros::monitoring::{kv, monitor_levels, MonitorDiagnostics, MonitorLevels, ERROR, OK, WARN};

use super::commands::InputStats;
use super::model::Snapshot;
use super::timing::TimingStats;

/// Least node time between two arrays sent on a change [ns] (20 ms).
pub const HOLDOFF_NS: i64 = 20_000_000;

/// What a change is detected on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Signature {
    levels: MonitorLevels,
    first: Option<ema_model::mon::MonitorId>,
    flags: [bool; 6],
    refused: [u64; 2],
    last_refused: [bool; 2],
    resets: u32,
}

/// Decides when to publish and builds the arrays.
#[derive(Debug)]
pub struct Diagnostics {
    monitors: MonitorDiagnostics,
    mode: &'static str,
    period_ns: i64,
    last_sent_ns: Option<i64>,
    last: Option<Signature>,
    pending: bool,
    last_timing: TimingStats,
}

impl Diagnostics {
    /// For node `node_name`, `hardware_id`, time mode name `mode`, period
    /// `period_s` [s of node time]; the monitors' counters are in samples of
    /// `ts` [s] (`sim.ts`).
    pub fn new(
        node_name: &str,
        hardware_id: &str,
        mode: &'static str,
        period_s: f64,
        ts: f64,
    ) -> Diagnostics {
        Diagnostics {
            monitors: MonitorDiagnostics::new(node_name, hardware_id, ts),
            mode,
            period_ns: (period_s * 1e9).round() as i64,
            last_sent_ns: None,
            last: None,
            pending: false,
            last_timing: TimingStats::default(),
        }
    }

    /// Whether an array is due with snapshot `s` (call once per snapshot).
    pub fn due(&mut self, s: &Snapshot, inputs: &[RefCell<InputStats>; 2]) -> bool {
        let x = &s.sample;
        let sig = Signature {
            levels: monitor_levels(&s.monitors),
            first: s.first,
            flags: [
                x.fault_detected,
                x.inverter_enabled,
                x.damper_active,
                x.brake_commanded,
                x.brake_engaged,
                x.hardover_active || s.fault_ns.is_some(),
            ],
            refused: [inputs[0].borrow().refused, inputs[1].borrow().refused],
            last_refused: [
                inputs[0].borrow().last_refused,
                inputs[1].borrow().last_refused,
            ],
            resets: s.resets,
        };
        if self.last != Some(sig) {
            self.last = Some(sig);
            self.pending = true;
        }
        match self.last_sent_ns {
            None => true,
            Some(t) => {
                let since = s.node_ns.saturating_sub(t);
                // A reset of the node clock cannot happen (it runs on), but be safe.
                since < 0 || since >= self.period_ns || (self.pending && since >= HOLDOFF_NS)
            }
        }
    }

    /// The array for snapshot `s`, stamped `stamp`; `stamp_of` turns node
    /// time [ns] into a stamp.
    pub fn build(
        &mut self,
        s: &Snapshot,
        inputs: &[RefCell<InputStats>; 2],
        stamp: Time,
        stamp_of: impl Fn(i64) -> Time,
    ) -> DiagnosticArray {
        self.last_sent_ns = Some(s.node_ns);
        self.pending = false;
        let mut status = self.monitors.statuses(&s.monitors, s.first);
        status.reserve(2);
        status.push(self.inputs_status(inputs));
        status.push(self.twin_status(s, &stamp_of));
        self.last_timing = s.timing;
        DiagnosticArray {
            header: Header {
                stamp,
                frame_id: String::new(),
            },
            status,
        }
    }

    fn inputs_status(&self, inputs: &[RefCell<InputStats>; 2]) -> DiagnosticStatus {
        let mut values = Vec::with_capacity(10);
        let mut warnings = Vec::new();
        let mut refused_total = 0;
        for cell in inputs {
            let i = cell.borrow();
            let key = i.input.key();
            values.push(kv(&format!("{key} [{}]", i.input.unit()), i.value));
            values.push(kv(&format!("{key}_accepted"), i.accepted));
            values.push(kv(&format!("{key}_refused"), i.refused));
            values.push(kv(
                &format!("{key}_last_refusal"),
                i.last_refusal.as_deref().unwrap_or(""),
            ));
            refused_total += i.refused;
            if i.last_refused {
                warnings.push(format!(
                    "{key}: last value refused ({}); keeping {} {}",
                    i.last_refusal.as_deref().unwrap_or("?"),
                    i.value,
                    i.input.unit()
                ));
            }
        }
        let (level, message) = if warnings.is_empty() {
            (
                OK,
                format!("inputs in force; {refused_total} refused so far"),
            )
        } else {
            (WARN, warnings.join("; "))
        };
        self.monitors
            .status("command inputs", level, message, values)
    }

    fn twin_status(&self, s: &Snapshot, stamp_of: &impl Fn(i64) -> Time) -> DiagnosticStatus {
        let x = &s.sample;
        let t = &s.timing;
        let stamp_text = |ns: Option<i64>| {
            ns.map(|ns| {
                let t = stamp_of(ns);
                format!("{}.{:09}", t.sec, t.nanosec)
            })
            .unwrap_or_default()
        };
        let (mut level, mut message) = if x.fault_detected {
            (
                ERROR,
                format!(
                    "fault detected by {}: inverter off, damper {}, brakes {}",
                    s.first.map(|m| m.name()).unwrap_or("?"),
                    if x.damper_active { "on" } else { "off" },
                    if x.brake_engaged {
                        "engaged"
                    } else {
                        "commanded"
                    }
                ),
            )
        } else if x.hardover_active {
            (WARN, "hardover acting, not yet detected".to_owned())
        } else if s.fault_ns.is_some() {
            (WARN, "hardover armed".to_owned())
        } else {
            (OK, "running".to_owned())
        };
        let prev = &self.last_timing;
        // A few late wake-ups on a loaded machine are normal; more than 1 %
        // of the publishes since the last report, or any drop, is not.
        let sent = t.sent.saturating_sub(prev.sent).max(1);
        if t.dropped > prev.dropped || (t.late - prev.late) * 100 > sent {
            level = level.max(WARN);
            message.push_str(&format!(
                "; behind: {} snapshots dropped, {} late publishes since the last report",
                t.dropped - prev.dropped,
                t.late - prev.late
            ));
        }
        let values = vec![
            kv("time_mode", self.mode),
            kv("node_time [s]", format!("{:.4}", s.node_ns as f64 * 1e-9)),
            kv("model_time [s]", format!("{:.4}", x.t)),
            kv("theta_o [rad]", x.x.theta_o),
            kv("flap_cmd [rad]", x.cmd),
            kv("load_extra [N·m]", s.load_extra),
            kv("inverter_enabled", x.inverter_enabled),
            kv("damper_active", x.damper_active),
            kv("brake_commanded", x.brake_commanded),
            kv("brake_engaged", x.brake_engaged),
            kv("hardover_active", x.hardover_active),
            kv("fault_stamp [s]", stamp_text(s.fault_ns)),
            kv("fault_detected_stamp [s]", stamp_text(s.fault_detected_ns)),
            kv("resets", s.resets),
            kv("snapshots_sent", t.sent),
            kv("snapshots_dropped", t.dropped),
            kv("late_publishes", t.late),
            kv("max_lateness [ms]", format!("{:.3}", t.max_late_s * 1e3)),
            kv("lag [ms]", format!("{:.3}", t.lag_s * 1e3)),
        ];
        self.monitors.status("twin", level, message, values)
    }
}
