//! `diagnostics` (`diagnostic_msgs/msg/DiagnosticArray`): every
//! `node.diagnostics_period` of node time, and on every change of a level,
//! a latch, the reaction flags or the refusal counters (at most one extra
//! array per [`HOLDOFF_NS`], so a flickering symptom cannot flood the topic).
//!
//! Statuses, all with `hardware_id = node.hardware_id`:
//!
//! * `<node>: <monitor>` for each of the six MON-lane monitors, in message
//!   order, built by [`ema_monitor::monitoring::MonitorDiagnostics`] exactly as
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
//!   `fault_detected_stamp` (stamps in s, 9 decimals), model and node time,
//!   and timing:
//!   * `lateness_p50 / p99 / p999 [ms]` over the publishes since the last
//!     array (`lateness_window_publishes` of them) and `lateness_p99_total
//!     [ms]` since the start: how long after its deadline each sample went
//!     to DDS (upper bounds within 19 %, from [`super::schedule::LatenessHistogram`];
//!     empty in `fast` mode, which has no deadlines); `late_publishes` (more
//!     than one period late), `max_lateness [ms]`, `lag [ms]` (the last);
//!   * `snapshots_sent`, `snapshots_dropped` and `messages_dropped`: samples
//!     of which a message could not be handed to DDS (a reliable reader's
//!     window was full), i.e. publishes actually lost.
//!
//!   Lateness alone never raises the level: a slow machine on which the twin
//!   keeps up (every sample published, maybe late) stays OK, with the
//!   percentiles telling how late. Lost publishes are reported once: the
//!   first array after the loss is WARN with the counts since the previous
//!   array (and the node logs one line); the next one is OK again unless more
//!   were lost.
//!
//! The model thread forwards a snapshot to this (main-thread) builder only
//! when an array may be due ([`Gate`]): every period, and on a change of the
//! model's part of the change signature or after a command, at most one per
//! [`HOLDOFF_NS`].

use std::cell::RefCell;

use ema_ros::cadence::Cadence;

use ema_monitor::monitoring::{
    kv, monitor_levels, MonitorDiagnostics, MonitorLevels, ERROR, OK, WARN,
};
use ema_msgs::std_types::{DiagnosticArray, DiagnosticStatus, Header, Time};

use super::inputs::CommandStats;
use super::schedule::TimingStats;
use super::Snapshot;

/// Least node time between two arrays sent on a change [ns]: the suite's
/// 20 ms, as the monitor node's.
pub use ema_ros::cadence::HOLDOFF_NS;

/// The model's part of what a change is detected on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ModelSignature {
    levels: MonitorLevels,
    first: Option<ema_model::mon::MonitorId>,
    flags: [bool; 6],
    resets: u32,
    dropped: u64,
}

impl ModelSignature {
    fn of(s: &Snapshot) -> ModelSignature {
        let x = &s.sample;
        ModelSignature {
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
            resets: s.resets,
            dropped: s.timing.dropped,
        }
    }
}

/// What a change is detected on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Signature {
    model: ModelSignature,
    refused: [u64; 2],
    last_refused: [bool; 2],
}

/// The model thread's filter: which snapshots go to the main thread's
/// [`Diagnostics`] (a superset of the ones it builds an array for).
#[derive(Debug)]
pub struct Gate {
    cadence: Cadence<ModelSignature>,
}

impl Gate {
    /// For arrays every `period_s` [s of node time].
    pub fn new(period_s: f64) -> Gate {
        Gate {
            cadence: Cadence::new(period_s, HOLDOFF_NS),
        }
    }

    /// Whether to forward `s`; `command` says a command was handled since
    /// the last call (its refusal counters may have changed). Cheap, no heap.
    pub fn forward(&mut self, s: &Snapshot, command: bool) -> bool {
        self.cadence.pass(ModelSignature::of(s), command, s.node_ns)
    }
}

/// Decides when to publish and builds the arrays.
#[derive(Debug)]
pub struct Diagnostics {
    monitors: MonitorDiagnostics,
    mode: &'static str,
    cadence: Cadence<Signature>,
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
            cadence: Cadence::new(period_s, HOLDOFF_NS),
            last_timing: TimingStats::default(),
        }
    }

    /// Whether an array is due with snapshot `s` (call for every snapshot
    /// the [`Gate`] forwards).
    pub fn due(&mut self, s: &Snapshot, inputs: &[RefCell<CommandStats>; 2]) -> bool {
        let sig = Signature {
            model: ModelSignature::of(s),
            refused: [inputs[0].borrow().refused, inputs[1].borrow().refused],
            last_refused: [
                inputs[0].borrow().last_refused,
                inputs[1].borrow().last_refused,
            ],
        };
        self.cadence.observe(sig, false);
        self.cadence.due(s.node_ns)
    }

    /// The array for snapshot `s`, stamped `stamp`; `stamp_of` turns node
    /// time [ns] into a stamp.
    pub fn build(
        &mut self,
        s: &Snapshot,
        inputs: &[RefCell<CommandStats>; 2],
        stamp: Time,
        stamp_of: impl Fn(i64) -> Time,
    ) -> DiagnosticArray {
        self.cadence.sent(s.node_ns);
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

    fn inputs_status(&self, inputs: &[RefCell<CommandStats>; 2]) -> DiagnosticStatus {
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
        let lost = t.dropped.saturating_sub(prev.dropped);
        if lost > 0 {
            level = level.max(WARN);
            message.push_str(&format!(
                "; {lost} publishes lost since the last report ({} messages; {} in total): a \
                 reliable reader's window was full",
                t.failed_messages.saturating_sub(prev.failed_messages),
                t.dropped
            ));
        }
        let window = t.lateness.since(&prev.lateness);
        let ms = |q: Option<f64>| q.map(|v| format!("{:.3}", v * 1e3)).unwrap_or_default();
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
            kv("messages_dropped", t.failed_messages),
            kv("lateness_window_publishes", window.total()),
            kv("lateness_p50 [ms]", ms(window.quantile(0.5))),
            kv("lateness_p99 [ms]", ms(window.quantile(0.99))),
            kv("lateness_p999 [ms]", ms(window.quantile(0.999))),
            kv("lateness_p99_total [ms]", ms(t.lateness.quantile(0.99))),
            kv("late_publishes", t.late),
            kv("max_lateness [ms]", format!("{:.3}", t.max_late_s * 1e3)),
            kv("lag [ms]", format!("{:.3}", t.lag_s * 1e3)),
        ];
        self.monitors.status("twin", level, message, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::inputs::CommandInput;
    use ema_model::{ModelParams, Twin};

    fn snapshot(twin: &Twin, node_ns: i64, timing: TimingStats) -> Snapshot {
        Snapshot::of(twin, |_| node_ns, timing, 0)
    }

    fn twin_of(array: &DiagnosticArray) -> &DiagnosticStatus {
        array
            .status
            .iter()
            .find(|s| s.name.ends_with(": twin"))
            .unwrap()
    }

    fn value<'a>(s: &'a DiagnosticStatus, key: &str) -> &'a str {
        &s.values.iter().find(|kv| kv.key == key).unwrap().value
    }

    #[test]
    fn lateness_alone_is_ok_lost_publishes_warn_once() {
        let mut twin = Twin::new(ModelParams::default()).unwrap();
        twin.step();
        let inputs = [
            RefCell::new(CommandStats::new(CommandInput::Flap, 0.0)),
            RefCell::new(CommandStats::new(CommandInput::Load, 0.0)),
        ];
        let mut d = Diagnostics::new("ema_twin", "ema_twin", "realtime", 1.0, 1e-4);
        let mut t = TimingStats::default();
        let build = |d: &mut Diagnostics, ns: i64, t: TimingStats| {
            let s = snapshot(&twin, ns, t);
            d.build(&s, &inputs, Time::default(), |_| Time::default())
        };
        // Half the publishes more than a period late, none lost: OK, with percentiles.
        for i in 0..1000 {
            t.record_lateness(if i % 2 == 0 { 0.002 } else { 20e-6 }, 0.001);
            t.sent += 1;
        }
        let a = build(&mut d, 0, t);
        let s = twin_of(&a);
        assert_eq!(s.level, OK, "{}", s.message);
        assert_eq!(value(s, "late_publishes"), "500");
        assert_eq!(value(s, "lateness_window_publishes"), "1000");
        let p50: f64 = value(s, "lateness_p50 [ms]").parse().unwrap();
        let p99: f64 = value(s, "lateness_p99 [ms]").parse().unwrap();
        assert!((0.02..0.024).contains(&p50), "{p50}");
        assert!((2.0..2.4).contains(&p99), "{p99}");
        // 3 publishes lost: WARN once, with the counts.
        t.dropped += 3;
        t.failed_messages += 5;
        let a = build(&mut d, 1_000_000_000, t);
        let s = twin_of(&a);
        assert_eq!(s.level, WARN);
        assert!(
            s.message
                .contains("3 publishes lost since the last report (5 messages; 3 in total)"),
            "{}",
            s.message
        );
        assert_eq!(value(s, "lateness_window_publishes"), "0");
        assert_eq!(value(s, "lateness_p99 [ms]"), "");
        // Nothing more lost: OK again.
        let a = build(&mut d, 2_000_000_000, t);
        assert_eq!(twin_of(&a).level, OK);
    }

    #[test]
    fn the_gate_forwards_periods_and_changes_with_holdoff() {
        let mut twin = Twin::new(ModelParams::default()).unwrap();
        twin.step();
        let mut g = Gate::new(1.0);
        let ms = 1_000_000;
        let t = TimingStats::default();
        assert!(g.forward(&snapshot(&twin, 0, t), false), "the first");
        assert!(!g.forward(&snapshot(&twin, ms, t), false));
        // A command: forwarded once the hold-off has passed.
        assert!(!g.forward(&snapshot(&twin, 2 * ms, t), true));
        assert!(!g.forward(&snapshot(&twin, 19 * ms, t), false));
        assert!(g.forward(&snapshot(&twin, 20 * ms, t), false));
        assert!(!g.forward(&snapshot(&twin, 500 * ms, t), false));
        // A loss changes the signature.
        let lost = TimingStats { dropped: 1, ..t };
        assert!(g.forward(&snapshot(&twin, 501 * ms, lost), false));
        assert!(!g.forward(&snapshot(&twin, 502 * ms, lost), false));
        assert!(
            g.forward(&snapshot(&twin, 1501 * ms, lost), false),
            "the period"
        );
    }
}
