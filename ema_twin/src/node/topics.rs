//! The published topics, all relative (a namespace moves them) except
//! `/clock`, all reliable, volatile, keep-last 10 (INTERFACE.md; set
//! explicitly, never the crate defaults):
//!
//! | topic | type | content |
//! |---|---|---|
//! | `joint_states` | `sensor_msgs/JointState` | joints `<prefix>ema_motor`, `<prefix>ema_output`: position [rad] and velocity [rad/s] as the COM lane measures them (resolver θm,COM / ωm,COM; output encoder θo,COM / ωo,COM), effort [N·m] = motor electromagnetic torque `kt iq` and transmitted shaft torque (true model values: no torque sensor) |
//! | `ema/currents` | `ema_msgs/MotorCurrents` | measured ia ib ic; id iq as COM computes them; id_ref iq_ref; vd vq applied; inverter / damper |
//! | `ema/stator_temperature` | `sensor_msgs/Temperature` | COM stator temperature sensor [°C], variance 0 (unknown) |
//! | `ema/monitor_flags` | `ema_msgs/MonitorFlags` | source `mon_lane`, the six monitors in order, detection and reaction flags |
//! | `diagnostics` | `diagnostic_msgs/DiagnosticArray` | see [`super::diagnostics`] |
//! | `/clock` | `rosgraph_msgs/Clock` | node time, with every snapshot, only on sim time (reliable keep-last 10: matches best-effort and reliable readers) |
//!
//! One snapshot of the model thread gives one message on each state topic
//! (and `/clock` first), so they share the stamp; `async_publish` never
//! blocks the model thread.

use std::cell::RefCell;
use std::time::Duration;

use ema_msgs::msg::{MonitorFlags, MotorCurrents};
use ema_msgs::std_types::{Clock, DiagnosticArray, Header, JointState, Temperature};
use ema_ros::monitoring::{self, FaultFlags};
use ema_ros::ros2_client::Publisher;
use ema_ros::{qos, RosError, RosNode};
use smol::channel::Receiver;

use super::clock::TimeBase;
use super::commands::InputStats;
use super::diagnostics::Diagnostics;
use super::model::Snapshot;
use ema_ros::log::{Logger, Throttle};

/// The publishers.
pub struct Topics {
    joints: Publisher<JointState>,
    currents: Publisher<MotorCurrents>,
    temperature: Publisher<Temperature>,
    flags: Publisher<MonitorFlags>,
    diagnostics: Publisher<DiagnosticArray>,
    clock: Option<Publisher<Clock>>,
}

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

impl Topics {
    /// Creates the publishers (`/clock` only if `time.publishes_clock()`).
    pub fn new(ros: &mut RosNode, time: &TimeBase) -> Result<Topics, RosError> {
        let q = qos::reliable(qos::DEFAULT_DEPTH);
        Ok(Topics {
            joints: ros.publisher("joint_states", &q)?,
            currents: ros.publisher("ema/currents", &q)?,
            temperature: ros.publisher("ema/stator_temperature", &q)?,
            flags: ros.publisher("ema/monitor_flags", &q)?,
            diagnostics: ros.publisher("diagnostics", &q)?,
            clock: if time.publishes_clock() {
                Some(ros.publisher("/clock", &q)?)
            } else {
                None
            },
        })
    }

    /// Publishes every snapshot until the model thread stops.
    pub async fn run(
        &self,
        snapshots: Receiver<Snapshot>,
        templates: &Templates,
        time: TimeBase,
        diagnostics: &mut Diagnostics,
        inputs: &[RefCell<InputStats>; 2],
        logger: &Logger,
    ) {
        let mut failures = Throttle::new(Duration::from_secs(10));
        let mut behind = Throttle::new(Duration::from_secs(10));
        let mut reported_dropped = 0;
        while let Ok(s) = snapshots.recv().await {
            let stamp = time.stamp(s.node_ns);
            let mut failed: Option<String> = None;
            let mut note = |r: Result<(), String>| {
                if let Err(e) = r {
                    failed.get_or_insert(e);
                }
            };
            if let Some(clock) = &self.clock {
                note(
                    publish(
                        clock,
                        Clock {
                            clock: stamp.clone(),
                        },
                        "/clock",
                    )
                    .await,
                );
            }
            let header = Header {
                stamp: stamp.clone(),
                frame_id: templates.frame_id.clone(),
            };
            note(
                publish(
                    &self.joints,
                    joint_state(&s, header.clone(), templates),
                    "joint_states",
                )
                .await,
            );
            note(publish(&self.currents, currents(&s, header.clone()), "ema/currents").await);
            note(
                publish(
                    &self.temperature,
                    temperature(&s, header.clone()),
                    "ema/stator_temperature",
                )
                .await,
            );
            note(
                publish(
                    &self.flags,
                    monitor_flags(&s, header, &time),
                    "ema/monitor_flags",
                )
                .await,
            );
            if diagnostics.due(&s, inputs) {
                let array = diagnostics.build(&s, inputs, stamp, |ns| time.stamp(ns));
                note(publish(&self.diagnostics, array, "diagnostics").await);
            }
            if let Some(e) = failed {
                if let Some(n) = failures.allow() {
                    logger.warn(&format!(
                        "publish failed: {e} ({n} more failed publishes not logged)"
                    ));
                }
            }
            if s.timing.dropped > reported_dropped {
                if let Some(n) = behind.allow() {
                    logger.warn(&format!(
                        "publishing is behind the model: {} snapshots dropped so far ({n} warnings \
                         suppressed); the model keeps its pace",
                        s.timing.dropped
                    ));
                    reported_dropped = s.timing.dropped;
                }
            }
        }
    }
}

async fn publish<M: serde::Serialize>(p: &Publisher<M>, m: M, topic: &str) -> Result<(), String> {
    p.async_publish(m)
        .await
        .map_err(|e| format!("{topic}: {e}"))
}

/// `joint_states` of snapshot `s`.
pub fn joint_state(s: &Snapshot, header: Header, t: &Templates) -> JointState {
    let x = &s.sample;
    let m = &x.sensors;
    JointState {
        header,
        name: t.joint_names.clone(),
        position: vec![m.theta_m_com, m.theta_o_com],
        velocity: vec![m.omega_m_com, m.omega_o_com],
        effort: vec![x.t_m, x.t_shaft],
    }
}

/// `ema/currents` of snapshot `s`.
pub fn currents(s: &Snapshot, header: Header) -> MotorCurrents {
    let x = &s.sample;
    let [ia, ib, ic] = x.sensors.i_abc;
    MotorCurrents {
        header,
        ia,
        ib,
        ic,
        id: x.com.id,
        iq: x.com.iq,
        id_ref: x.com.id_ref,
        iq_ref: x.com.iq_ref,
        vd: x.vd,
        vq: x.vq,
        inverter_enabled: x.inverter_enabled,
        damper_active: x.damper_active,
    }
}

/// `ema/stator_temperature` of snapshot `s`.
pub fn temperature(s: &Snapshot, header: Header) -> Temperature {
    Temperature {
        header,
        temperature: s.sample.sensors.temp_com,
        variance: 0.0,
    }
}

/// `ema/monitor_flags` of snapshot `s` (built by
/// [`ema_ros::monitoring::monitor_flags`], as `ema_monitor` builds its own).
pub fn monitor_flags(s: &Snapshot, header: Header, time: &TimeBase) -> MonitorFlags {
    let x = &s.sample;
    let fault = FaultFlags {
        fault_detected: x.fault_detected,
        first_monitor: s.first,
        fault_detected_stamp: s.fault_detected_ns.map(|ns| time.stamp(ns)),
        inverter_enabled: x.inverter_enabled,
        damper_active: x.damper_active,
        brake_commanded: x.brake_commanded,
        brake_engaged: x.brake_engaged,
    };
    monitoring::monitor_flags(header, "mon_lane", &s.monitors, &fault)
}
