//! Health monitors ([`ema_model::mon`]) as ROS messages: the one place where
//! a [`MonitorState`] becomes an `ema_msgs/MonitorState`, a bank of them an
//! `ema_msgs/MonitorFlags`, and each of them a `diagnostic_msgs/DiagnosticStatus`,
//! so the twin's MON lane and the `ema_monitor` node report alike.
//!
//! Diagnostic levels ([`monitor_level`]): ERROR once confirmed (latched, it
//! stays ERROR even if the input goes stale afterwards), else STALE when the
//! input is missing, late or non-finite, else WARN while the symptom is
//! present, else OK.
//!
//! Each monitor's status is named `<node>: <monitor>` (`ema_twin: over_speed`)
//! and carries `hardware_id` and these values:
//!
//! | key | value |
//! |---|---|
//! | `value`, `limit` | monitored quantity and its symptom threshold, in `unit` (`NaN` while stale) |
//! | `unit` | `rad/s`, `A`, `rad` or `degC` ([`MonitorId::unit`]) |
//! | `symptom`, `confirmed`, `stale`, `first` | flags (`first`: this monitor confirmed the first fault) |
//! | `counter`, `counter_limit` | persistence counter and its confirmation count [samples of Ts] |
//! | `persistence [s]`, `persistence_limit [s]` | the same as symptom time: `counter × Ts` |
//!
//! ```
//! use ema_model::{mon::{MonitorBank, MonitorId}, ModelParams};
//! use ema_msgs::std_types::Header;
//! use ema_monitor::monitoring::{monitor_flags, FaultFlags, MonitorDiagnostics};
//!
//! let p = ModelParams::default();
//! let bank = MonitorBank::new(&p);
//! let flags = monitor_flags(Header::default(), "mon_lane", bank.states(), &FaultFlags::default());
//! // The paper's six and the added monitors of the default set [A20].
//! assert_eq!(flags.monitors.len(), MonitorId::ALL.len() + MonitorId::ADDED.len());
//! let diag = MonitorDiagnostics::new("ema_twin", "ema_twin", p.sim.ts);
//! let statuses = diag.statuses(bank.states(), bank.first_confirmed());
//! assert_eq!(statuses[0].name, "ema_twin: over_speed");
//! ```

use std::fmt::Display;

use ema_model::mon::{MonitorId, MonitorState, MAX_MONITORS};
use ema_msgs::msg;
use ema_msgs::std_types::{DiagnosticStatus, Header, KeyValue, Time};

/// `DiagnosticStatus.level` OK.
pub const OK: u8 = DiagnosticStatus::OK;
/// `DiagnosticStatus.level` WARN.
pub const WARN: u8 = DiagnosticStatus::WARN;
/// `DiagnosticStatus.level` ERROR.
pub const ERROR: u8 = DiagnosticStatus::ERROR;
/// `DiagnosticStatus.level` STALE.
pub const STALE: u8 = DiagnosticStatus::STALE;

/// The `ema_msgs/MonitorState` of one monitor.
pub fn monitor_state_msg(s: &MonitorState) -> msg::MonitorState {
    msg::MonitorState {
        name: s.id.name().to_owned(),
        value: s.value,
        limit: s.limit,
        symptom: s.symptom,
        counter: s.counter,
        counter_limit: s.counter_limit,
        confirmed: s.confirmed,
        stale: s.stale,
    }
}

/// Detection and reaction flags that go with the monitor states in an
/// `ema_msgs/MonitorFlags`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaultFlags {
    /// A fault has been confirmed.
    pub fault_detected: bool,
    /// The monitor that confirmed first (`first_monitor`, `""` if `None`).
    pub first_monitor: Option<MonitorId>,
    /// When the fault was detected (zero if `None`).
    pub fault_detected_stamp: Option<Time>,
    /// Inverter enabled.
    pub inverter_enabled: bool,
    /// BEMF damper active.
    pub damper_active: bool,
    /// Brakes commanded.
    pub brake_commanded: bool,
    /// Brakes engaged.
    pub brake_engaged: bool,
}

/// The `ema_msgs/MonitorFlags` of a bank's `states` (in message order, see
/// [`MonitorId::ALL`] and [`MonitorId::ADDED`]; as many entries as the set
/// has), from lane `source` (`mon_lane`, or the node name).
pub fn monitor_flags(
    header: Header,
    source: &str,
    states: &[MonitorState],
    fault: &FaultFlags,
) -> msg::MonitorFlags {
    msg::MonitorFlags {
        header,
        source: source.to_owned(),
        monitors: states.iter().map(monitor_state_msg).collect(),
        fault_detected: fault.fault_detected,
        first_monitor: fault
            .first_monitor
            .map(MonitorId::name)
            .unwrap_or_default()
            .to_owned(),
        fault_detected_stamp: fault.fault_detected_stamp.clone().unwrap_or_default(),
        inverter_enabled: fault.inverter_enabled,
        damper_active: fault.damper_active,
        brake_commanded: fault.brake_commanded,
        brake_engaged: fault.brake_engaged,
    }
}

/// The diagnostic level of a monitor (see the module doc).
pub fn monitor_level(s: &MonitorState) -> u8 {
    if s.confirmed {
        ERROR
    } else if s.stale {
        STALE
    } else if s.symptom {
        WARN
    } else {
        OK
    }
}

/// The levels of a bank's monitors, in message order, padded with `u8::MAX`
/// after the last monitor (to detect changes; `Copy`).
pub type MonitorLevels = [u8; MAX_MONITORS];

/// The levels of a bank's monitors, in message order (to detect changes).
pub fn monitor_levels(states: &[MonitorState]) -> MonitorLevels {
    let mut levels = [u8::MAX; MAX_MONITORS];
    for (l, s) in levels.iter_mut().zip(states) {
        *l = monitor_level(s);
    }
    levels
}

/// `OK`, `WARN`, `ERROR`, `STALE` (or `level <n>`).
pub fn level_name(level: u8) -> String {
    match level {
        OK => "OK".to_owned(),
        WARN => "WARN".to_owned(),
        ERROR => "ERROR".to_owned(),
        STALE => "STALE".to_owned(),
        other => format!("level {other}"),
    }
}

/// A `diagnostic_msgs/KeyValue`.
pub fn kv(key: &str, value: impl Display) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

/// Builds a node's diagnostic statuses: names `<node>: <what>`, one
/// `hardware_id`, persistence converted with the counters' sample time.
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorDiagnostics {
    prefix: String,
    hardware_id: String,
    ts: f64,
}

impl MonitorDiagnostics {
    /// For node `node_name` (without namespace), `hardware_id`, counters in
    /// samples of `ts` [s] (`sim.ts`, 1e-4 s by default).
    pub fn new(node_name: &str, hardware_id: &str, ts: f64) -> MonitorDiagnostics {
        MonitorDiagnostics {
            prefix: format!("{node_name}: "),
            hardware_id: hardware_id.to_owned(),
            ts,
        }
    }

    /// The `hardware_id` of every status.
    pub fn hardware_id(&self) -> &str {
        &self.hardware_id
    }

    /// A status `<node>: <name>` of this node (for the node's own entries).
    pub fn status(
        &self,
        name: &str,
        level: u8,
        message: String,
        values: Vec<KeyValue>,
    ) -> DiagnosticStatus {
        DiagnosticStatus {
            level,
            name: format!("{}{name}", self.prefix),
            message,
            hardware_id: self.hardware_id.clone(),
            values,
        }
    }

    /// The status of one monitor; `first`: it confirmed the first fault.
    pub fn monitor_status(&self, m: &MonitorState, first: bool) -> DiagnosticStatus {
        let unit = m.id.unit();
        let level = monitor_level(m);
        let message = match level {
            ERROR if first => "confirmed (latched); first monitor: fault detected".to_owned(),
            ERROR => "confirmed (latched)".to_owned(),
            STALE => "input missing, late or non-finite".to_owned(),
            WARN => format!(
                "symptom: {:.6} {unit} > {} {unit}, persistence {}/{}",
                m.value, m.limit, m.counter, m.counter_limit
            ),
            _ => format!("ok: {:.6} {unit} <= {} {unit}", m.value, m.limit),
        };
        let values = vec![
            kv("value", m.value),
            kv("limit", m.limit),
            kv("unit", unit),
            kv("symptom", m.symptom),
            kv("counter", m.counter),
            kv("counter_limit", m.counter_limit),
            kv(
                "persistence [s]",
                format!("{:.6}", f64::from(m.counter) * self.ts),
            ),
            kv(
                "persistence_limit [s]",
                format!("{:.6}", f64::from(m.counter_limit) * self.ts),
            ),
            kv("confirmed", m.confirmed),
            kv("stale", m.stale),
            kv("first", first),
        ];
        self.status(m.id.name(), level, message, values)
    }

    /// The statuses of a bank's monitors, in order; `first` is the monitor
    /// that confirmed first ([`ema_model::mon::MonitorBank::first_confirmed`]).
    pub fn statuses(
        &self,
        states: &[MonitorState],
        first: Option<MonitorId>,
    ) -> Vec<DiagnosticStatus> {
        states
            .iter()
            .map(|m| self.monitor_status(m, first == Some(m.id)))
            .collect()
    }
}

/// [`MonitorDiagnostics::statuses`] in one call.
pub fn monitor_statuses(
    node_name: &str,
    hardware_id: &str,
    ts: f64,
    states: &[MonitorState],
    first: Option<MonitorId>,
) -> Vec<DiagnosticStatus> {
    MonitorDiagnostics::new(node_name, hardware_id, ts).statuses(states, first)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_model::mon::{MonitorBank, MonitorInputs};
    use ema_model::ModelParams;

    fn healthy() -> MonitorInputs {
        MonitorInputs {
            omega_o: Some(0.0),
            iq: Some(1.0),
            i_sum: Some(0.0),
            delta: Some(0.001),
            pos_error: Some(0.0),
            temperature: Some(20.0),
            i_mag: Some(1.0),
            d_command: Some(ema_model::mon::DCommand {
                id: 0.0,
                v: ema_model::mon::InverterCommand {
                    vd: 0.0,
                    vq: 1.5,
                    enabled: true,
                },
            }),
        }
    }

    fn values(s: &DiagnosticStatus) -> std::collections::HashMap<&str, &str> {
        s.values
            .iter()
            .map(|kv| (kv.key.as_str(), kv.value.as_str()))
            .collect()
    }

    #[test]
    fn levels_follow_symptom_confirmation_and_staleness() {
        let p = ModelParams::default();
        let mut bank = MonitorBank::new(&p);
        let d = MonitorDiagnostics::new("ema_monitor", "hw1", p.sim.ts);
        bank.update(&healthy(), 100_000);
        assert!(monitor_levels(bank.states())[..bank.states().len()]
            .iter()
            .all(|&l| l == OK));
        // Over-current symptom: WARN, then ERROR after 50 samples of 1e-4 s.
        let over = MonitorInputs {
            iq: Some(-5.0),
            ..healthy()
        };
        bank.update(&over, 100_000);
        let s = d.monitor_status(bank.state(MonitorId::OverCurrent).unwrap(), false);
        assert_eq!(s.level, WARN);
        assert_eq!(s.name, "ema_monitor: over_current");
        assert_eq!(s.hardware_id, "hw1");
        let v = values(&s);
        assert_eq!(
            (
                v["value"],
                v["limit"],
                v["unit"],
                v["counter"],
                v["counter_limit"]
            ),
            ("5", "4.4", "A", "1", "50")
        );
        assert_eq!(v["persistence [s]"], "0.000100");
        assert_eq!(v["persistence_limit [s]"], "0.005000");
        let first = bank.update(&over, 4_900_000);
        assert_eq!(first, Some(MonitorId::OverCurrent));
        // Stale currents: the latched monitor stays ERROR, the other is STALE.
        let stale = MonitorInputs {
            iq: None,
            i_sum: None,
            ..healthy()
        };
        bank.update(&stale, 100_000);
        let all = d.statuses(bank.states(), bank.first_confirmed());
        // One status per monitor of the default set, whatever its size.
        let expected: Vec<_> = bank
            .states()
            .iter()
            .map(|m| match m.id {
                MonitorId::OverCurrent => ERROR,
                MonitorId::CurrentsConsistency => STALE,
                _ => OK,
            })
            .collect();
        assert_eq!(expected.len(), bank.states().len());
        assert_eq!(all.iter().map(|s| s.level).collect::<Vec<_>>(), expected);
        assert!(all[1].message.contains("first monitor"));
        assert_eq!(values(&all[1])["first"], "true");
        assert_eq!(values(&all[2])["value"], "NaN");
        assert!(all[2].message.contains("missing"));
        assert_eq!(level_name(all[2].level), "STALE");
    }

    #[test]
    fn flags_carry_states_and_fault() {
        let p = ModelParams::default();
        let mut bank = MonitorBank::new(&p);
        bank.update(
            &MonitorInputs {
                temperature: None,
                ..healthy()
            },
            100_000,
        );
        let fault = FaultFlags {
            fault_detected: true,
            first_monitor: Some(MonitorId::OverSpeed),
            fault_detected_stamp: Some(Time::from_nanos(1_500_000_000)),
            inverter_enabled: true,
            ..FaultFlags::default()
        };
        let f = monitor_flags(Header::default(), "ema_monitor", bank.states(), &fault);
        assert_eq!(f.source, "ema_monitor");
        let names: Vec<_> = f.monitors.iter().map(|m| m.name.as_str()).collect();
        // The default set: the paper's six, then the added ones [A20].
        let expected: Vec<_> = MonitorId::ALL
            .iter()
            .chain(&MonitorId::ADDED)
            .map(|m| m.name())
            .collect();
        assert_eq!(names, expected);
        assert!(f.monitors[5].stale && f.monitors[5].value.is_nan());
        assert_eq!(f.monitors[0].counter_limit, 250);
        assert_eq!(f.first_monitor, "over_speed");
        assert_eq!(f.fault_detected_stamp.sec, 1);
        assert!(f.fault_detected && f.inverter_enabled && !f.brake_engaged);
        let none = monitor_flags(
            Header::default(),
            "x",
            bank.states(),
            &FaultFlags::default(),
        );
        assert_eq!(none.first_monitor, "");
        assert_eq!(none.fault_detected_stamp, Time::default());
    }
}
