//! Identification data in rosbag2 bags: one bag per run of a test, holding
//! `/joint_states` (`sensor_msgs/msg/JointState`, joints `*ema_motor`,
//! `*ema_output`) and `/ema/currents` (`ema_msgs/msg/MotorCurrents`) with
//! equal stamps, as the twin node publishes them. `metadata.yaml`'s
//! `custom_data` names the test (`ema_identify.test: "1"`..`"6"`); a bag
//! recorded elsewhere gives it with `--test N`. For tests 3 and 6 (inverter off)
//! `vd`, `vq` hold the measured open-circuit terminal voltage in the
//! measured dq frame.
//!
//! Messages are the `ema_msgs` types, (de)serialised as CDR by
//! [`crate::bag::suite`], the recorder's and player's own codec.

use crate::offline::OfflineError;
use ema_analysis::identify::Series;
use ema_bag::{BagReader, BagWriter, QosProfile, TopicInfo, WriterOptions};
use ema_msgs::msg::MotorCurrents;
use ema_msgs::registry;
use ema_msgs::std_types::{Header, JointState, Time};
use ema_ros::cdr::{from_cdr, to_cdr, CdrError};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// `custom_data` key naming the test of a bag.
pub const TEST_KEY: &str = "ema_identify.test";
/// `custom_data` key naming the run of a bag.
pub const RUN_KEY: &str = "ema_identify.run";
const JOINTS: &str = ema_msgs::topics::JOINT_STATES.root_name;
const CURRENTS: &str = ema_msgs::topics::CURRENTS.root_name;
const JOINT_TYPE: &str = ema_msgs::topics::JOINT_STATES.type_name;
const CURRENTS_TYPE: &str = ema_msgs::topics::CURRENTS.type_name;

fn bag_err(path: &Path, reason: impl std::fmt::Display) -> OfflineError {
    OfflineError::Option {
        option: "--bag",
        reason: format!("{}: {reason}", path.display()),
    }
}

/// Writes each series as the bag `dir/<label>/`. `dir` must not hold them yet.
pub fn write(dir: &Path, series: &[Series]) -> Result<Vec<PathBuf>, OfflineError> {
    let werr = |path: &Path, e: &dyn std::fmt::Display| OfflineError::Option {
        option: "--write-bag",
        reason: format!("{}: {e}", path.display()),
    };
    std::fs::create_dir_all(dir).map_err(|e| werr(dir, &e))?;
    let mut out = Vec::new();
    for s in series {
        let path = dir.join(&s.label);
        if path.exists() {
            return Err(werr(&path, &"already exists; choose an empty directory"));
        }
        let mut custom = BTreeMap::new();
        custom.insert(TEST_KEY.to_string(), s.test.to_string());
        custom.insert(RUN_KEY.to_string(), s.label.clone());
        let opts = WriterOptions {
            custom_data: custom,
            ..WriterOptions::default()
        };
        let mut w = BagWriter::create(&path, opts).map_err(|e| werr(&path, &e))?;
        let topic = |name: &str, ty: &str| -> Result<TopicInfo, OfflineError> {
            Ok(TopicInfo {
                name: name.into(),
                type_name: ty.into(),
                schema_text: registry::ros2msg_schema(ty).map_err(|e| werr(&path, &e))?,
                type_hash: registry::type_hash(ty).map_err(|e| werr(&path, &e))?,
                qos: QosProfile::reliable(10),
            })
        };
        let tj = w
            .add_topic(topic(JOINTS, JOINT_TYPE)?)
            .map_err(|e| werr(&path, &e))?;
        let tc = w
            .add_topic(topic(CURRENTS, CURRENTS_TYPE)?)
            .map_err(|e| werr(&path, &e))?;
        for k in 0..s.len() {
            let ns = (s.time(k) * 1e9).round() as u64;
            let joints = encode_joints(s, k, ns).map_err(|e| werr(&path, &e))?;
            w.write(tj, ns, ns, &joints).map_err(|e| werr(&path, &e))?;
            let currents = encode_currents(s, k, ns).map_err(|e| werr(&path, &e))?;
            w.write(tc, ns, ns, &currents)
                .map_err(|e| werr(&path, &e))?;
        }
        w.finish().map_err(|e| werr(&path, &e))?;
        out.push(path);
    }
    Ok(out)
}

/// Reads a bag, or every bag directly inside a directory (sorted by name).
/// `test` names the test of bags without [`TEST_KEY`].
pub fn read(path: &Path, test: Option<u8>) -> Result<Vec<Series>, OfflineError> {
    if !path.exists() {
        return Err(bag_err(path, "does not exist"));
    }
    if path.join("metadata.yaml").exists() || path.is_file() {
        return Ok(vec![read_one(path, test)?]);
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(path)
        .map_err(|e| bag_err(path, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("metadata.yaml").exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(bag_err(
            path,
            "is neither a rosbag2 bag nor a directory of bags",
        ));
    }
    dirs.iter().map(|d| read_one(d, test)).collect()
}

/// One bag as a [`Series`]: the test it holds, the joint and current
/// samples matched by stamp, and each channel checked.
///
/// Long because it is one pass of checks, each with its own message naming
/// the bag and what is wrong with it; split, the messages would lose the
/// context they name.
fn read_one(path: &Path, test: Option<u8>) -> Result<Series, OfflineError> {
    let bag = BagReader::open(path).map_err(|e| bag_err(path, e))?;
    for (name, ty) in [(JOINTS, JOINT_TYPE), (CURRENTS, CURRENTS_TYPE)] {
        match bag.topic(name) {
            None => {
                return Err(bag_err(
                    path,
                    format!(
                        "has no {name} ({ty}) topic; identification needs {JOINTS} and {CURRENTS}"
                    ),
                ))
            }
            Some(t) if t.type_name != ty => {
                return Err(bag_err(
                    path,
                    format!("{name} is {}, expected {ty}", t.type_name),
                ))
            }
            _ => {}
        }
    }
    let meta_test = bag
        .metadata()
        .and_then(|m| m.custom_data.get(TEST_KEY))
        .map(|v| {
            v.parse::<u8>()
                .map_err(|_| bag_err(path, format!("{TEST_KEY} = `{v}` is not a test number")))
        })
        .transpose()?;
    let test = match (test, meta_test) {
        (Some(t), _) | (None, Some(t)) => t,
        (None, None) => {
            return Err(bag_err(
                path,
                format!("does not say which identification test it holds (no {TEST_KEY} in metadata.yaml); give --test N"),
            ))
        }
    };
    if !(1..=6).contains(&test) {
        return Err(bag_err(path, format!("test {test} is not one of 1-6")));
    }
    let label = bag
        .metadata()
        .and_then(|m| m.custom_data.get(RUN_KEY).cloned())
        .unwrap_or_else(|| {
            path.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
    let mut joints: BTreeMap<u64, Joints> = BTreeMap::new();
    let mut currents: BTreeMap<u64, Currents> = BTreeMap::new();
    for m in bag
        .messages_on(&[JOINTS, CURRENTS])
        .map_err(|e| bag_err(path, e))?
    {
        let m = m.map_err(|e| bag_err(path, e))?;
        if &*m.topic == JOINTS {
            let j = decode_joints(&m.data).map_err(|e| bag_err(path, format!("{JOINTS}: {e}")))?;
            joints.insert(j.stamp_ns, j);
        } else {
            let c =
                decode_currents(&m.data).map_err(|e| bag_err(path, format!("{CURRENTS}: {e}")))?;
            currents.insert(c.stamp_ns, c);
        }
    }
    // Samples: the stamps present on both topics.
    let stamps: Vec<u64> = joints
        .keys()
        .filter(|k| currents.contains_key(k))
        .copied()
        .collect();
    if stamps.len() < 100 {
        return Err(bag_err(
            path,
            format!(
                "only {} samples have both {JOINTS} and {CURRENTS} at the same stamp",
                stamps.len()
            ),
        ));
    }
    let mut diffs: Vec<u64> = stamps.windows(2).map(|w| w[1] - w[0]).collect();
    diffs.sort_unstable();
    let dt_ns = diffs[diffs.len() / 2];
    if let Some(i) = stamps
        .windows(2)
        .position(|w| (w[1] - w[0]).abs_diff(dt_ns) * 100 > dt_ns)
    {
        return Err(bag_err(
            path,
            format!(
                "samples are not uniform: {} ns between samples {i} and {} (median {dt_ns} ns)",
                stamps[i + 1] - stamps[i],
                i + 1
            ),
        ));
    }
    let mut s = Series {
        test,
        label,
        t0: stamps[0] as f64 * 1e-9,
        dt: dt_ns as f64 * 1e-9,
        ..Series::default()
    };
    let (im, io) = {
        let j = &joints[&stamps[0]];
        let find = |suffix: &str| {
            j.name
                .iter()
                .position(|n| n.ends_with(suffix))
                .ok_or_else(|| {
                    bag_err(
                        path,
                        format!("{JOINTS} has no joint named *{suffix} (has {:?})", j.name),
                    )
                })
        };
        (find("ema_motor")?, find("ema_output")?)
    };
    for st in &stamps {
        let j = &joints[st];
        let c = &currents[st];
        let get = |v: &[f64], i: usize, what: &str| {
            v.get(i)
                .copied()
                .ok_or_else(|| bag_err(path, format!("{JOINTS} at {st} ns lacks {what}[{i}]")))
        };
        s.theta_m.push(get(&j.position, im, "position")?);
        s.theta_o.push(get(&j.position, io, "position")?);
        s.omega_m
            .push(j.velocity.get(im).copied().unwrap_or(f64::NAN));
        s.omega_o
            .push(j.velocity.get(io).copied().unwrap_or(f64::NAN));
        s.t_m.push(j.effort.get(im).copied().unwrap_or(f64::NAN));
        s.t_shaft
            .push(j.effort.get(io).copied().unwrap_or(f64::NAN));
        s.i_abc.push([c.v[0], c.v[1], c.v[2]]);
        s.id.push(c.v[3]);
        s.iq.push(c.v[4]);
        s.id_ref.push(c.v[5]);
        s.iq_ref.push(c.v[6]);
        s.vd.push(c.v[7]);
        s.vq.push(c.v[8]);
        s.inverter_enabled.push(c.inverter_enabled);
    }
    Ok(s)
}

struct Joints {
    stamp_ns: u64,
    name: Vec<String>,
    position: Vec<f64>,
    velocity: Vec<f64>,
    effort: Vec<f64>,
}

struct Currents {
    stamp_ns: u64,
    /// ia ib ic id iq id_ref iq_ref vd vq.
    v: [f64; 9],
    inverter_enabled: bool,
}

fn header(ns: u64) -> Header {
    Header {
        stamp: Time::from_nanos(ns as i64),
        frame_id: String::new(),
    }
}

/// Why a recorded sample cannot be read.
#[derive(Debug, thiserror::Error)]
enum SampleError {
    /// Not a message of the topic's type.
    #[error(transparent)]
    Cdr(#[from] CdrError),
    /// A negative or malformed stamp.
    #[error("stamp {sec} s {nanosec} ns is not a valid time")]
    Stamp {
        /// Seconds.
        sec: i32,
        /// Nanoseconds.
        nanosec: u32,
    },
}

/// The stamp of `h` [ns]; a negative or malformed time is an error.
fn stamp_ns(h: &Header) -> Result<u64, SampleError> {
    let t = &h.stamp;
    if t.sec < 0 || t.nanosec >= 1_000_000_000 {
        return Err(SampleError::Stamp {
            sec: t.sec,
            nanosec: t.nanosec,
        });
    }
    Ok(t.as_nanos() as u64)
}

fn encode_joints(s: &Series, k: usize, ns: u64) -> Result<Vec<u8>, CdrError> {
    let m = JointState {
        header: header(ns),
        name: vec!["ema_motor".into(), "ema_output".into()],
        position: vec![s.theta_m[k], s.theta_o[k]],
        velocity: vec![s.omega_m[k], s.omega_o[k]],
        effort: vec![s.t_m[k], s.t_shaft[k]],
    };
    to_cdr(&m)
}

fn encode_currents(s: &Series, k: usize, ns: u64) -> Result<Vec<u8>, CdrError> {
    let [ia, ib, ic] = s.i_abc[k];
    let m = MotorCurrents {
        header: header(ns),
        ia,
        ib,
        ic,
        id: s.id[k],
        iq: s.iq[k],
        id_ref: s.id_ref[k],
        iq_ref: s.iq_ref[k],
        vd: s.vd[k],
        vq: s.vq[k],
        inverter_enabled: s.inverter_enabled[k],
        // The bench's voltmeter is not a damper.
        damper_active: false,
    };
    to_cdr(&m)
}

fn decode_joints(buf: &[u8]) -> Result<Joints, SampleError> {
    let m: JointState = from_cdr(buf)?;
    Ok(Joints {
        stamp_ns: stamp_ns(&m.header)?,
        name: m.name,
        position: m.position,
        velocity: m.velocity,
        effort: m.effort,
    })
}

fn decode_currents(buf: &[u8]) -> Result<Currents, SampleError> {
    let m: MotorCurrents = from_cdr(buf)?;
    Ok(Currents {
        stamp_ns: stamp_ns(&m.header)?,
        v: [m.ia, m.ib, m.ic, m.id, m.iq, m.id_ref, m.iq_ref, m.vd, m.vq],
        inverter_enabled: m.inverter_enabled,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_round_trip() {
        let s = Series {
            test: 2,
            label: "x".into(),
            dt: 1e-4,
            theta_m: vec![1.5],
            theta_o: vec![-0.01],
            omega_m: vec![3.0],
            omega_o: vec![0.006],
            i_abc: vec![[0.1, 0.2, -0.3]],
            id: vec![0.4],
            iq: vec![-0.5],
            id_ref: vec![0.0],
            iq_ref: vec![1.0],
            vd: vec![2.0],
            vq: vec![-3.0],
            inverter_enabled: vec![true],
            t_m: vec![0.2],
            t_shaft: vec![50.0],
            ..Series::default()
        };
        let ns = 12_000_000_123;
        let j = decode_joints(&encode_joints(&s, 0, ns).unwrap()).unwrap();
        assert_eq!(j.stamp_ns, ns);
        assert_eq!(j.name, ["ema_motor", "ema_output"]);
        assert_eq!(j.position, [1.5, -0.01]);
        assert_eq!(j.effort, [0.2, 50.0]);
        let c = decode_currents(&encode_currents(&s, 0, ns).unwrap()).unwrap();
        assert_eq!(c.v, [0.1, 0.2, -0.3, 0.4, -0.5, 0.0, 1.0, 2.0, -3.0]);
        assert!(c.inverter_enabled);
        assert!(decode_currents(&[0, 1, 0, 0, 1]).is_err());
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("ema_identify_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    /// The bag path end to end: the virtual campaign written as bags, read
    /// back and identified gives the same parameters as the series directly.
    #[test]
    fn bags_of_the_campaign_identify_the_same_parameters() {
        use ema_analysis::identify::{identify, run_campaign, table};
        let mut p = ema_model::ModelParams::default();
        p.sensors.profile = ema_model::params::SensorProfile::Ideal;
        let series = run_campaign(&p, &|_| {}).unwrap();
        let dir = tmp("campaign");
        let written = write(&dir, &series).unwrap();
        assert_eq!(written.len(), series.len());
        let back = read(&dir, None).unwrap();
        assert_eq!(back.len(), series.len());
        let direct = table(&identify(&series, &p).unwrap(), &p);
        let from_bag = table(&identify(&back, &p).unwrap(), &p);
        for (a, b) in direct.iter().zip(&from_bag) {
            assert_eq!(a.name, b.name);
            assert_eq!(b.test, a.test, "{}", a.name);
            assert!(
                (a.identified - b.identified).abs() <= 1e-9 * a.identified.abs(),
                "{}: {} vs {}",
                a.name,
                a.identified,
                b.identified
            );
        }
        // Writing again into the same place is refused, nothing overwritten.
        assert!(write(&dir, &series[..1]).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A bag without the needed topics, or without the test number, is refused with a clear message.
    #[test]
    fn bag_without_the_topics_is_refused() {
        let dir = tmp("notopics");
        let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
        let t = w
            .add_topic(TopicInfo {
                name: "/ema/flap_cmd".into(),
                type_name: "std_msgs/msg/Float64".into(),
                schema_text: registry::ros2msg_schema("std_msgs/msg/Float64").unwrap(),
                type_hash: registry::type_hash("std_msgs/msg/Float64").unwrap(),
                qos: QosProfile::reliable(10),
            })
            .unwrap();
        let mut cdr = vec![0u8, 1, 0, 0];
        cdr.extend_from_slice(&0.1f64.to_le_bytes());
        w.write(t, 1, 1, &cdr).unwrap();
        w.finish().unwrap();
        let e = read(&dir, Some(4)).unwrap_err().to_string();
        assert!(
            e.contains("/joint_states") && e.contains("/ema/currents"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);

        let mut p = ema_model::ModelParams::default();
        p.sensors.profile = ema_model::params::SensorProfile::Ideal;
        let run = ema_analysis::identify::campaign::Run {
            test: 4,
            position: 0,
        };
        let mut s = run.simulate(&p, &|_| {}).unwrap();
        s.label = "anon".into();
        let dir = tmp("nometa");
        write(&dir, &[s]).unwrap();
        // Strip the test number from metadata.yaml: --test is then required.
        let meta = dir.join("anon").join("metadata.yaml");
        let text = std::fs::read_to_string(&meta).unwrap();
        let stripped: String = text
            .lines()
            .filter(|l| !l.contains(TEST_KEY))
            .map(|l| format!("{l}\n"))
            .collect();
        std::fs::write(&meta, stripped).unwrap();
        let e = read(&dir.join("anon"), None).unwrap_err().to_string();
        assert!(e.contains("--test"), "{e}");
        assert_eq!(read(&dir.join("anon"), Some(4)).unwrap()[0].test, 4);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
