//! `ema_twin plot BAG -o FILE.png`: draws a recorded run of the node suite
//! (a bag of `ema_twin record`, or any rosbag2 MCAP bag with the suite's
//! types) into a PNG, and prints each lane's detection.
//!
//! Topics are found by type, so a namespace or a remap needs no option:
//! the `sensor_msgs/msg/JointState` topic (joints `*ema_motor`,
//! `*ema_output`), the `ema_msgs/msg/MotorCurrents` topic, the
//! `std_msgs/msg/Float64` topic named `*flap_cmd`, and every
//! `ema_msgs/msg/MonitorFlags` topic (the twin's MON lane and `ema_monitor`).
//!
//! Panels, time in seconds from the earliest joint state (header stamps, in
//! stamp order; the
//! command, which has no header, at its log time shifted by the first joint
//! state's log-to-stamp offset):
//! 1. θo [rad] and the commanded θ [rad] (held between commands);
//! 2. ωm [rad/s];
//! 3. iq and iq_ref [A];
//! 4. `fault_detected` of each MonitorFlags topic (0 / 1).
//!
//! A vertical marker shows each lane's `fault_detected_stamp` with the
//! monitor that confirmed first. Stdout: one line per lane,
//! `TOPIC: fault confirmed by MONITOR at T s` (or `no fault detected`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ema_bag::BagReader;
use ema_msgs::msg::{MonitorFlags, MotorCurrents};
use ema_msgs::std_types::{Float64, JointState, Time};

use super::BagCmdError;
use crate::plots::{self, Marker, Panel, Series};
use ema_ros::cdr::from_cdr;

/// Options of `plot`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlotArgs {
    /// The bag directory (or its .mcap file).
    #[arg(value_name = "BAG")]
    pub bag: PathBuf,
    /// Output PNG.
    #[arg(short = 'o', long = "output", value_name = "FILE.png")]
    pub output: PathBuf,
    /// Plot title (default: the bag's name).
    #[arg(long, value_name = "TEXT")]
    pub title: Option<String>,
}

const JOINT_TYPE: &str = "sensor_msgs/msg/JointState";
const CURRENTS_TYPE: &str = "ema_msgs/msg/MotorCurrents";
const FLOAT_TYPE: &str = "std_msgs/msg/Float64";
const FLAGS_TYPE: &str = "ema_msgs/msg/MonitorFlags";

fn ns(t: &Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec)
}

/// The detection of one lane.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneDetection {
    /// The MonitorFlags topic.
    pub topic: String,
    /// `first_monitor` of the first message with `fault_detected`.
    pub monitor: String,
    /// Its `fault_detected_stamp` [s] from the run's start.
    pub t: f64,
}

/// The time series of a run, in seconds from the first joint state.
#[derive(Debug, Default)]
pub struct RecordedRun {
    /// Joint-state times [s].
    pub t: Vec<f64>,
    /// θo [rad].
    pub theta_o: Vec<f64>,
    /// ωm [rad/s].
    pub omega_m: Vec<f64>,
    /// Current times [s].
    pub t_i: Vec<f64>,
    /// iq [A].
    pub iq: Vec<f64>,
    /// iq_ref [A].
    pub iq_ref: Vec<f64>,
    /// Command times [s] and values [rad].
    pub cmd: Vec<(f64, f64)>,
    /// Per MonitorFlags topic: (t [s], fault_detected).
    pub flags: BTreeMap<String, Vec<(f64, bool)>>,
    /// Per lane, the first detection.
    pub detections: Vec<LaneDetection>,
}

fn invalid(path: &Path, reason: impl Into<String>) -> BagCmdError {
    BagCmdError::Invalid {
        path: path.to_owned(),
        reason: reason.into(),
    }
}

fn joint_index(names: &[String], suffix: &str) -> Option<usize> {
    names.iter().position(|n| n.ends_with(suffix))
}

/// Reads the run from `path`.
pub fn read_run(path: &Path) -> Result<RecordedRun, BagCmdError> {
    let bag = BagReader::open(path)?;
    let of_type = |ty: &str| -> Vec<String> {
        bag.topics()
            .iter()
            .filter(|t| t.type_name == ty)
            .map(|t| t.name.clone())
            .collect()
    };
    let joints = of_type(JOINT_TYPE);
    let Some(joint_topic) = joints.first().cloned() else {
        return Err(invalid(path, format!("has no {JOINT_TYPE} topic to plot")));
    };
    let currents = of_type(CURRENTS_TYPE).first().cloned();
    let cmd = of_type(FLOAT_TYPE)
        .into_iter()
        .find(|t| t.ends_with("flap_cmd"));
    let flags = of_type(FLAGS_TYPE);
    let mut topics = vec![joint_topic.clone()];
    topics.extend(currents.iter().cloned());
    topics.extend(cmd.iter().cloned());
    topics.extend(flags.iter().cloned());

    // Stamps are kept in ns until the origin is known (the first joint state).
    let mut run = RecordedRun::default();
    let mut t0: Option<i64> = None;
    let mut log_offset = 0i64;
    let mut cmd_log: Vec<(i64, f64)> = Vec::new();
    let mut raw_i: Vec<(i64, f64, f64)> = Vec::new();
    let mut raw_flags: BTreeMap<String, Vec<(i64, bool)>> = BTreeMap::new();
    let mut first: BTreeMap<String, (String, i64)> = BTreeMap::new();
    let mut raw_j: Vec<(i64, f64, f64)> = Vec::new();
    for m in bag.messages_on(&topics)? {
        let m = m?;
        let topic = &*m.topic;
        let bad = |e: ema_ros::cdr::CdrError| invalid(path, format!("{topic}: {e}"));
        if topic == joint_topic {
            let j: JointState = from_cdr(&m.data).map_err(bad)?;
            let (Some(o), Some(mo)) = (
                joint_index(&j.name, "ema_output"),
                joint_index(&j.name, "ema_motor"),
            ) else {
                continue;
            };
            let stamp = ns(&j.header.stamp);
            if t0.is_none() {
                t0 = Some(stamp);
                log_offset = m.log_time_ns as i64 - stamp;
            }
            let theta = j.position.get(o).copied().unwrap_or(f64::NAN);
            let omega = j.velocity.get(mo).copied().unwrap_or(f64::NAN);
            raw_j.push((stamp, theta, omega));
        } else if Some(topic) == currents.as_deref() {
            let c: MotorCurrents = from_cdr(&m.data).map_err(bad)?;
            raw_i.push((ns(&c.header.stamp), c.iq, c.iq_ref));
        } else if Some(topic) == cmd.as_deref() {
            let c: Float64 = from_cdr(&m.data).map_err(bad)?;
            cmd_log.push((m.log_time_ns as i64, c.data));
        } else {
            let f: MonitorFlags = from_cdr(&m.data).map_err(bad)?;
            raw_flags
                .entry(topic.to_owned())
                .or_default()
                .push((ns(&f.header.stamp), f.fault_detected));
            if f.fault_detected && !first.contains_key(topic) {
                let at = ns(&f.fault_detected_stamp);
                first.insert(topic.to_owned(), (f.first_monitor.clone(), at));
            }
        }
    }
    let Some(t0) = t0 else {
        return Err(invalid(
            path,
            format!("{joint_topic} holds no joint state with ema_motor and ema_output"),
        ));
    };
    // The bag is in log-time order; the curves are drawn in stamp order.
    raw_j.sort_by_key(|x| x.0);
    raw_i.sort_by_key(|x| x.0);
    for v in raw_flags.values_mut() {
        v.sort_by_key(|x| x.0);
    }
    let t0 = raw_j.first().map_or(t0, |x| x.0);
    let s = |stamp: i64| (stamp - t0) as f64 * 1e-9;
    for (stamp, theta, omega) in raw_j {
        run.t.push(s(stamp));
        run.theta_o.push(theta);
        run.omega_m.push(omega);
    }
    for (stamp, iq, iq_ref) in raw_i {
        run.t_i.push(s(stamp));
        run.iq.push(iq);
        run.iq_ref.push(iq_ref);
    }
    run.cmd = cmd_log
        .into_iter()
        .filter(|(_, v)| v.is_finite())
        .map(|(log, v)| (s(log - log_offset), v))
        .collect();
    for (topic, v) in raw_flags {
        run.flags
            .insert(topic, v.into_iter().map(|(st, f)| (s(st), f)).collect());
    }
    for topic in &flags {
        if let Some((monitor, at)) = first.get(topic) {
            run.detections.push(LaneDetection {
                topic: topic.clone(),
                monitor: monitor.clone(),
                t: s(*at),
            });
        }
    }
    Ok(run)
}

/// The command as a held (staircase) curve over the joint-state times.
fn held_command(run: &RecordedRun) -> Vec<f64> {
    let mut k = 0;
    let mut current = f64::NAN;
    run.t
        .iter()
        .map(|&t| {
            while k < run.cmd.len() && run.cmd[k].0 <= t {
                current = run.cmd[k].1;
                k += 1;
            }
            current
        })
        .collect()
}

/// Draws `run` into `output`.
pub fn draw(run: &RecordedRun, output: &Path, title: &str) -> Result<(), BagCmdError> {
    let plot_err = |e: plots::PlotError| BagCmdError::Io(e.to_string());
    let flag_t: Vec<(String, Vec<f64>, Vec<f64>)> = run
        .flags
        .iter()
        .map(|(topic, v)| {
            (
                topic.clone(),
                v.iter().map(|(t, _)| *t).collect(),
                v.iter().map(|(_, f)| f64::from(u8::from(*f))).collect(),
            )
        })
        .collect();
    let mut panels = vec![
        Panel {
            ylabel: "θo [rad]".to_owned(),
            series: vec![
                Series {
                    label: "θo".to_owned(),
                    x: &run.t,
                    y: run.theta_o.clone(),
                    color: 0,
                },
                Series {
                    label: "θ commanded".to_owned(),
                    x: &run.t,
                    y: held_command(run),
                    color: 1,
                },
            ],
            log_x: false,
        },
        Panel {
            ylabel: "ωm [rad/s]".to_owned(),
            series: vec![Series {
                label: "ωm".to_owned(),
                x: &run.t,
                y: run.omega_m.clone(),
                color: 0,
            }],
            log_x: false,
        },
    ];
    if !run.t_i.is_empty() {
        panels.push(Panel {
            ylabel: "iq [A]".to_owned(),
            series: vec![
                Series {
                    label: "iq".to_owned(),
                    x: &run.t_i,
                    y: run.iq.clone(),
                    color: 0,
                },
                Series {
                    label: "iq_ref".to_owned(),
                    x: &run.t_i,
                    y: run.iq_ref.clone(),
                    color: 1,
                },
            ],
            log_x: false,
        });
    }
    if !flag_t.is_empty() {
        panels.push(Panel {
            ylabel: "fault detected [-]".to_owned(),
            series: flag_t
                .iter()
                .enumerate()
                .map(|(k, (topic, t, y))| Series {
                    label: topic.clone(),
                    x: t,
                    // Lanes side by side: 0/1 for the first, 0.05/1.05 for the next, ...
                    y: y.iter().map(|v| v + 0.05 * k as f64).collect(),
                    color: 2 + k,
                })
                .collect(),
            log_x: false,
        });
    }
    let markers: Vec<Marker> = run
        .detections
        .iter()
        .map(|d| Marker {
            x: d.t,
            label: format!("{}: {} at {:.4} s", d.topic, d.monitor, d.t),
        })
        .collect();
    plots::stacked(output, title, "t [s]", &panels, &markers).map_err(plot_err)
}

/// Runs `ema_twin plot`.
pub fn run(a: &PlotArgs) -> Result<(), BagCmdError> {
    let run = read_run(&a.bag)?;
    let title = a.title.clone().unwrap_or_else(|| {
        let name = a
            .bag
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        format!("EMA node suite run: {name}")
    });
    for topic in run.flags.keys() {
        match run.detections.iter().find(|d| &d.topic == topic) {
            Some(d) => println!("{topic}: fault confirmed by {} at {:.6} s", d.monitor, d.t),
            None => println!("{topic}: no fault detected"),
        }
    }
    draw(&run, &a.output, &title)?;
    println!(
        "ema_twin plot: {} joint states over {:.3} s -> {}",
        run.t.len(),
        run.t.last().copied().unwrap_or(0.0),
        a.output.display()
    );
    Ok(())
}
