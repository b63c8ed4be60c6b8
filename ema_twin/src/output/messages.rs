//! The messages the node publishes about a [`Snapshot`], as pure
//! functions: `joint_states`, `ema/currents`, `ema/stator_temperature` and
//! `ema/monitor_flags` (contents: [`crate::node::topics`]). The node's
//! model thread updates its reused buffers with the `fill_*` functions;
//! `--record` bags build fresh messages with the others; both give the same
//! message for the same snapshot.

use ema_model::mon::MonitorId;
use ema_monitor::monitoring::{self, FaultFlags};
use ema_msgs::msg::{MonitorFlags, MotorCurrents};
use ema_msgs::std_types::{Header, JointState, Temperature, Time};

use super::clock::TimeBase;
use super::snapshot::Snapshot;

/// Per-message constants, built once.
#[derive(Debug, Clone)]
pub struct Templates {
    /// `header.frame_id` of the state topics.
    pub frame_id: String,
    /// `<prefix>ema_motor`, `<prefix>ema_output`.
    pub joint_names: Vec<String>,
}

impl Templates {
    /// From `node.frame_id` and `node.joint_prefix`.
    pub fn new(frame_id: &str, joint_prefix: &str) -> Templates {
        Templates {
            frame_id: frame_id.to_owned(),
            joint_names: vec![
                format!("{joint_prefix}ema_motor"),
                format!("{joint_prefix}ema_output"),
            ],
        }
    }
}

/// `joint_states` of snapshot `s`.
pub fn joint_state(s: &Snapshot, header: Header, t: &Templates) -> JointState {
    let mut m = JointState {
        header,
        name: t.joint_names.clone(),
        ..Default::default()
    };
    let stamp = m.header.stamp.clone();
    fill_joint_state(&mut m, s, &stamp);
    m
}

/// Sets `v` to `values`, in place when the length matches.
fn set2(v: &mut Vec<f64>, values: [f64; 2]) {
    v.clear();
    v.extend_from_slice(&values);
}

pub(crate) fn fill_joint_state(m: &mut JointState, s: &Snapshot, stamp: &Time) {
    let x = &s.sample;
    let q = &x.sensors;
    m.header.stamp = stamp.clone();
    set2(&mut m.position, [q.theta_m_com, q.theta_o_com]);
    set2(&mut m.velocity, [q.omega_m_com, q.omega_o_com]);
    set2(&mut m.effort, [x.t_m, x.t_shaft]);
}

/// `ema/currents` of snapshot `s`.
pub fn currents(s: &Snapshot, header: Header) -> MotorCurrents {
    let mut m = MotorCurrents {
        header,
        ..Default::default()
    };
    let stamp = m.header.stamp.clone();
    fill_currents(&mut m, s, &stamp);
    m
}

pub(crate) fn fill_currents(m: &mut MotorCurrents, s: &Snapshot, stamp: &Time) {
    let x = &s.sample;
    let [ia, ib, ic] = x.sensors.i_abc;
    m.header.stamp = stamp.clone();
    (m.ia, m.ib, m.ic) = (ia, ib, ic);
    (m.id, m.iq, m.id_ref, m.iq_ref) = (x.com.id, x.com.iq, x.com.id_ref, x.com.iq_ref);
    (m.vd, m.vq) = (x.vd, x.vq);
    m.inverter_enabled = x.inverter_enabled;
    m.damper_active = x.damper_active;
}

/// `ema/stator_temperature` of snapshot `s`.
pub fn temperature(s: &Snapshot, header: Header) -> Temperature {
    Temperature {
        header,
        temperature: s.sample.sensors.temp_com,
        variance: 0.0,
    }
}

pub(crate) fn fill_temperature(m: &mut Temperature, s: &Snapshot, stamp: &Time) {
    m.header.stamp = stamp.clone();
    m.temperature = s.sample.sensors.temp_com;
}

fn fault_flags(s: &Snapshot, time: &TimeBase) -> FaultFlags {
    let x = &s.sample;
    FaultFlags {
        fault_detected: x.fault_detected,
        first_monitor: s.first,
        fault_detected_stamp: s.fault_detected_ns.map(|ns| time.stamp(ns)),
        inverter_enabled: x.inverter_enabled,
        damper_active: x.damper_active,
        brake_commanded: x.brake_commanded,
        brake_engaged: x.brake_engaged,
    }
}

/// `ema/monitor_flags` of snapshot `s` (built by
/// [`ema_monitor::monitoring::monitor_flags`], as `ema_monitor` builds its own).
pub fn monitor_flags(s: &Snapshot, header: Header, time: &TimeBase) -> MonitorFlags {
    monitoring::monitor_flags(header, "mon_lane", &s.monitors, &fault_flags(s, time))
}

/// [`monitor_flags`] in place: the monitors' names and order never change,
/// so only their values are copied; `first_monitor` is rewritten within its
/// capacity.
pub(crate) fn fill_monitor_flags(
    m: &mut MonitorFlags,
    s: &Snapshot,
    stamp: &Time,
    time: &TimeBase,
) {
    if m.monitors.len() != s.monitors.len() {
        *m = monitor_flags(
            s,
            Header {
                stamp: stamp.clone(),
                frame_id: std::mem::take(&mut m.header.frame_id),
            },
            time,
        );
        return;
    }
    let f = fault_flags(s, time);
    m.header.stamp = stamp.clone();
    for (dst, src) in m.monitors.iter_mut().zip(s.monitors.iter()) {
        (dst.value, dst.limit, dst.symptom) = (src.value, src.limit, src.symptom);
        (dst.counter, dst.counter_limit) = (src.counter, src.counter_limit);
        (dst.confirmed, dst.stale) = (src.confirmed, src.stale);
    }
    m.fault_detected = f.fault_detected;
    m.first_monitor.clear();
    m.first_monitor
        .push_str(f.first_monitor.map(MonitorId::name).unwrap_or_default());
    m.fault_detected_stamp = f.fault_detected_stamp.unwrap_or_default();
    m.inverter_enabled = f.inverter_enabled;
    m.damper_active = f.damper_active;
    m.brake_commanded = f.brake_commanded;
    m.brake_engaged = f.brake_engaged;
}
