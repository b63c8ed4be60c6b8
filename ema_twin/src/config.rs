//! The configuration of the twin, node and offline commands alike: the
//! model's parameters and the node's own `node` group.
//!
//! One pipeline: the defaults ([`ModelParams::default`] and
//! [`NodeParams::default`], which `config/default.yaml` documents and a test
//! keeps equal), then every parameter file's sections that match the node's
//! fully qualified name with the `rcl` rules (`/**`, `/*/ema_twin`,
//! `/**/ema_twin`, `/left/ema_twin`; [`ema_ros::params_file`]), then the
//! `-p` overrides, all as flat `(dotted name, value)` pairs applied in order
//! by [`from_flat`], which names the failing parameter and where it came
//! from. The node gathers its sources from `--ros-args`
//! ([`crate::node::params`]); the offline commands from `--params FILE`,
//! `-p key=value` and the same `--ros-args` ([`ParamSources`]).

use ema_model::params::{apply_flat, parse_scalar, ModelParams, ParamError};
use ema_ros::params_file::{ParamsFile, ParamsFileError};
use ema_ros::RosArgs;
use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Node name whose `ros__parameters` the files hold.
pub const NODE_NAME: &str = "ema_twin";

/// A configuration problem (start-up is refused).
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The parameter file cannot be read, or is not in the ROS 2 layout.
    #[error(transparent)]
    File(#[from] ParamsFileError),
    /// No section of the parameter file applies to the node.
    #[error(
        "parameter file {path} has no section for the node {node_fqn} \
         (its sections: {sections}); name the node with \
         `--ros-args -r __ns:=/NS -r __node:=NAME`, or add a `{node_fqn}:` or `/**:` section"
    )]
    NoSection {
        /// The file.
        path: String,
        /// The node's fully qualified name.
        node_fqn: String,
        /// The file's node patterns, comma-separated (or "none").
        sections: String,
    },
    /// A parameter problem.
    #[error("{source_name}: {err}")]
    Param {
        /// Where from: a file, `-p`, or "parameters" for a combination.
        source_name: String,
        /// What.
        err: ParamError,
    },
    /// A malformed `-p` override.
    #[error("bad override `{0}`: expected key=value (or key:=value)")]
    BadOverride(String),
    /// A malformed `--ros-args` section.
    #[error("--ros-args: {0}")]
    RosArgs(String),
    /// A value of `--ros-args -p` that has no YAML form.
    #[error("--ros-args -p {name}: {reason}")]
    RosValue {
        /// Dotted name.
        name: String,
        /// Why.
        reason: ema_ros::params::ValueError,
    },
}

/// How the node steps time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeMode {
    /// Twin time follows the wall clock.
    Realtime,
    /// As fast as possible, with `/clock`.
    Fast,
    /// `time_scale` twin seconds per wall second, with `/clock`.
    Scaled,
}

/// The node's own parameters (`node:` group).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NodeParams {
    /// Rate of the state topics [Hz] of twin time. Default 1000.
    pub publish_rate: f64,
    /// Time mode. Default `realtime`.
    pub time_mode: TimeMode,
    /// Twin seconds per wall second with `scaled`. Default 1.
    pub time_scale: f64,
    /// Prefix of the joint names `ema_motor`, `ema_output`. Default "".
    pub joint_prefix: String,
    /// `header.frame_id` of the state topics. Default "".
    pub frame_id: String,
    /// `hardware_id` of the diagnostics. Default `ema_twin`.
    pub hardware_id: String,
    /// Period of the diagnostics [s]. Default 1.
    pub diagnostics_period: f64,
    /// The final stretch before each publish deadline that the model thread
    /// spins instead of sleeping [s of wall time], in [0, 0.005]. Default
    /// 0.0002 (see `node::timing`).
    pub spin_before_deadline: f64,
    /// SCHED_FIFO priority of the model/publish thread and the DDS event
    /// loop, 1..=99; 0 = normal scheduling. Default 0 (see `node::sched`).
    pub sched_priority: i64,
    /// CPU the model/publish thread is pinned to; -1 = any. Default -1.
    pub cpu_affinity: i64,
}

impl Default for NodeParams {
    fn default() -> Self {
        Self {
            publish_rate: 1000.0,
            time_mode: TimeMode::Realtime,
            time_scale: 1.0,
            joint_prefix: String::new(),
            frame_id: String::new(),
            hardware_id: "ema_twin".into(),
            diagnostics_period: 1.0,
            spin_before_deadline: 0.0002,
            sched_priority: 0,
            cpu_affinity: -1,
        }
    }
}

impl NodeParams {
    fn validate(&self, ts: f64) -> Result<(), ParamError> {
        let bad = |key: &str, v: f64, e: &str| ParamError::OutOfRange {
            key: key.into(),
            value: v.to_string(),
            expected: e.into(),
        };
        if !(self.publish_rate.is_finite()
            && self.publish_rate > 0.0
            && self.publish_rate <= 1.0 / ts)
        {
            return Err(bad(
                "node.publish_rate",
                self.publish_rate,
                "must be in (0, 1/Ts] Hz",
            ));
        }
        if !(self.time_scale.is_finite() && self.time_scale > 0.0 && self.time_scale <= 1e4) {
            return Err(bad(
                "node.time_scale",
                self.time_scale,
                "must be in (0, 1e4]",
            ));
        }
        if !(self.diagnostics_period.is_finite() && self.diagnostics_period >= 0.01) {
            return Err(bad(
                "node.diagnostics_period",
                self.diagnostics_period,
                "must be >= 0.01 s",
            ));
        }
        if !(self.spin_before_deadline.is_finite()
            && (0.0..=0.005).contains(&self.spin_before_deadline))
        {
            return Err(bad(
                "node.spin_before_deadline",
                self.spin_before_deadline,
                "must be in [0, 0.005] s",
            ));
        }
        if !(0..=99).contains(&self.sched_priority) {
            return Err(bad(
                "node.sched_priority",
                self.sched_priority as f64,
                "must be 0 (normal scheduling) or a SCHED_FIFO priority 1..=99",
            ));
        }
        if !(-1..1024).contains(&self.cpu_affinity) {
            return Err(bad(
                "node.cpu_affinity",
                self.cpu_affinity as f64,
                "must be -1 (any CPU) or a CPU index 0..1023",
            ));
        }
        Ok(())
    }
}

/// The whole configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Model parameters.
    pub model: ModelParams,
    /// Node parameters.
    pub node: NodeParams,
    /// The merged `ros__parameters` mapping (for parameter services).
    pub mapping: Mapping,
}

/// Splits `key=value` or `key:=value`.
pub fn split_override(s: &str) -> Result<(String, Value), ConfigError> {
    let (k, v) = s
        .split_once(":=")
        .or_else(|| s.split_once('='))
        .ok_or_else(|| ConfigError::BadOverride(s.to_string()))?;
    let k = k.trim();
    if k.is_empty() {
        return Err(ConfigError::BadOverride(s.to_string()));
    }
    Ok((k.to_string(), parse_scalar(v.trim())))
}

/// Every parameter with its default: the model's groups and `node`.
pub fn defaults_mapping() -> Mapping {
    let mut map = ModelParams::default().to_mapping();
    if let Ok(node @ Value::Mapping(_)) = serde_yaml::to_value(NodeParams::default()) {
        map.insert(Value::String("node".into()), node);
    }
    map
}

/// The configuration of the defaults with the flat `(dotted name, value)`
/// pairs applied in order, every range checked. The error names the
/// parameter at fault.
pub fn from_flat(pairs: &[(String, Value)]) -> Result<Config, ParamError> {
    let mut map = defaults_mapping();
    apply_flat(&mut map, pairs)?;
    from_mapping(map)
}

/// Where an offline command's parameters come from, in the order they are
/// applied over the defaults (later wins): the files, then the overrides.
#[derive(Debug, Clone)]
pub struct ParamSources {
    /// Fully qualified name of the node whose sections the files give
    /// (`/ema_twin`, or as `-r __ns:=` / `-r __node:=` make it).
    pub node_fqn: String,
    /// Parameter files: `--params`, then every `--ros-args --params-file`.
    pub files: Vec<PathBuf>,
    /// `-p key=value`, then every `--ros-args -p name:=value`, each with
    /// where it came from.
    pub overrides: Vec<(String, Value, &'static str)>,
}

impl ParamSources {
    /// The sources of the common options `--params FILE` and `-p
    /// key=value`, and of the command line's `--ros-args` section (`-r
    /// __ns:=`, `-r __node:=`, `--params-file`, `-p`), in that order.
    pub fn new(
        params: Option<&Path>,
        set: &[String],
        ros_args: &RosArgs,
    ) -> Result<ParamSources, ConfigError> {
        let name = ros_args.node_name(NODE_NAME);
        let ns = ros_args.namespace(NODE_NAME, "/");
        let node_fqn = format!("{}/{name}", ns.trim_end_matches('/'));
        let mut files: Vec<PathBuf> = params.map(Path::to_path_buf).into_iter().collect();
        files.extend(ros_args.params_files.iter().cloned());
        let mut overrides = Vec::new();
        for s in set {
            let (k, v) = split_override(s)?;
            overrides.push((k, v, "-p"));
        }
        for p in ros_args.params_for(&name) {
            let value =
                ema_ros::params::to_yaml(&p.value).map_err(|reason| ConfigError::RosValue {
                    name: p.name.clone(),
                    reason,
                })?;
            overrides.push((p.name.clone(), value, "--ros-args -p"));
        }
        Ok(ParamSources {
            node_fqn,
            files,
            overrides,
        })
    }
}

/// Loads the configuration of `sources` (none: the defaults). A parameter
/// file with no section for the node is refused, with its sections listed.
pub fn load(sources: &ParamSources) -> Result<Config, ConfigError> {
    let mut pairs: Vec<(String, Value)> = Vec::new();
    let mut origin: Vec<String> = Vec::new();
    for path in &sources.files {
        let file = ParamsFile::read(path)?;
        if !file.has_section_for(&sources.node_fqn) {
            let sections: Vec<&str> = file.patterns().collect();
            return Err(ConfigError::NoSection {
                path: path.display().to_string(),
                node_fqn: sources.node_fqn.clone(),
                sections: if sections.is_empty() {
                    "none".into()
                } else {
                    sections.join(", ")
                },
            });
        }
        let given =
            file.yaml_params_for(&sources.node_fqn)
                .map_err(|source| ParamsFileError::Layout {
                    path: path.clone(),
                    source,
                })?;
        origin.extend(std::iter::repeat_n(path.display().to_string(), given.len()));
        pairs.extend(given);
    }
    for (k, v, from) in &sources.overrides {
        pairs.push((k.clone(), v.clone()));
        origin.push((*from).to_owned());
    }
    from_flat(&pairs).map_err(|err| {
        let source_name = err
            .key()
            .and_then(|k| pairs.iter().rposition(|(n, _)| n == k))
            .map_or_else(|| "parameters".to_owned(), |i| origin[i].clone());
        ConfigError::Param { source_name, err }
    })
}

/// The configuration of a merged `ros__parameters` mapping (model groups
/// and `node`), every range checked.
pub fn from_mapping(map: Mapping) -> Result<Config, ParamError> {
    let model = ModelParams::from_mapping(&map, &["node"])?;
    let node_val = map
        .get("node")
        .cloned()
        .unwrap_or(Value::Mapping(Mapping::new()));
    let node: NodeParams =
        serde_path_to_error::deserialize(node_val).map_err(|e| ParamError::Invalid {
            key: format!("node.{}", e.path()),
            reason: e.inner().to_string(),
        })?;
    node.validate(model.sim.ts)?;
    Ok(Config {
        model,
        node,
        mapping: map,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The parameter file shipped with the twin (`config/default.yaml`):
    /// every parameter with its default and a comment, in the ROS 2 layout.
    const DEFAULT_PARAMS_YAML: &str = include_str!("../config/default.yaml");

    fn none() -> RosArgs {
        RosArgs::default()
    }

    fn sources(params: Option<&Path>, set: &[&str], ros: &[&str]) -> ParamSources {
        let set: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let (ros, rest) = RosArgs::parse(ros.iter().copied()).unwrap();
        assert!(rest.is_empty(), "{rest:?}");
        ParamSources::new(params, &set, &ros).unwrap()
    }

    fn load_set(set: &[&str]) -> Result<Config, ConfigError> {
        load(&sources(None, set, &[]))
    }

    fn file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ema_twin_config_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn the_shipped_file_holds_exactly_the_defaults() {
        let f = ParamsFile::parse(DEFAULT_PARAMS_YAML).unwrap();
        let pairs = f.yaml_params_for("/ema_twin").unwrap();
        let c = from_flat(&pairs).unwrap();
        assert_eq!(c.model, ModelParams::default());
        assert_eq!(c.node, NodeParams::default());
        // Every parameter is in the file, none twice.
        let mut names: Vec<&str> = pairs.iter().map(|(n, _)| n.as_str()).collect();
        let mut declared = Vec::new();
        ema_ros::params::flatten("", &defaults_mapping(), &mut declared);
        assert_eq!(names.len(), declared.len(), "{names:?}");
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), declared.len());
        assert_eq!(
            load(&ParamSources::new(None, &[], &none()).unwrap()).unwrap(),
            c
        );
    }

    #[test]
    fn override_and_errors_name_the_key() {
        assert_eq!(load_set(&["motor.r=1.6"]).unwrap().model.motor.r, 1.6);
        let e = load_set(&["motor.rr=1"]).unwrap_err().to_string();
        assert!(e.contains("`motor.rr` is not a parameter"), "{e}");
        let e = load_set(&["node.publish_rate=-1"]).unwrap_err();
        assert!(e.to_string().contains("node.publish_rate"), "{e}");
        let e = load_set(&["node.bogus=1"]).unwrap_err();
        assert!(e.to_string().contains("node.bogus"), "{e}");
        let e = load_set(&["node.time_mode=sideways"]).unwrap_err();
        assert!(e.to_string().contains("node.time_mode"), "{e}");
    }

    #[test]
    fn sections_match_with_the_rcl_rules() {
        let suite = file(
            "suite.yaml",
            "/**:\n  ros__parameters:\n    motor:\n      r: 1.6\n\
             /**/ema_twin:\n  ros__parameters:\n    motor:\n      l: 0.02\n\
             left:\n  ema_twin:\n    ros__parameters:\n      sim:\n        seed: 7\n\
             /left/ema_monitor:\n  ros__parameters:\n    node:\n      input_timeout: 1.0\n",
        );
        let c = load(&sources(Some(&suite), &[], &[])).unwrap();
        assert_eq!((c.model.motor.r, c.model.motor.l), (1.6, 0.02));
        assert_eq!(c.model.sim.seed, ModelParams::default().sim.seed);
        let left = load(&sources(
            Some(&suite),
            &[],
            &["--ros-args", "-r", "__ns:=/left"],
        ))
        .unwrap();
        assert_eq!(left.model.sim.seed, 7);
        assert_eq!(left.model.motor.l, 0.02);
        // The same file through --ros-args --params-file, and a renamed node.
        let ros = ["--ros-args", "--params-file", suite.to_str().unwrap()];
        assert_eq!(load(&sources(None, &[], &ros)).unwrap().model.motor.l, 0.02);
        let renamed = [
            "--ros-args",
            "-r",
            "__node:=twin2",
            "--params-file",
            suite.to_str().unwrap(),
        ];
        let c = load(&sources(None, &[], &renamed)).unwrap();
        assert_eq!((c.model.motor.r, c.model.motor.l), (1.6, 0.015));
    }

    #[test]
    fn a_file_for_other_nodes_only_is_refused_with_its_sections() {
        let other = file(
            "other.yaml",
            "/left/ema_twin:\n  ros__parameters:\n    motor:\n      r: 1.6\n\
             ema_monitor:\n  ros__parameters: {}\n",
        );
        let e = load(&sources(Some(&other), &[], &[]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no section for the node /ema_twin"), "{e}");
        assert!(e.contains("/left/ema_twin, /ema_monitor"), "{e}");
        assert!(e.contains("__ns"), "{e}");
    }

    #[test]
    fn the_failing_parameter_is_named_with_its_source() {
        let f = file(
            "bad.yaml",
            "ema_twin:\n  ros__parameters:\n    motor:\n      r: -1.0\n",
        );
        let e = load(&sources(Some(&f), &[], &[])).unwrap_err().to_string();
        assert!(e.starts_with(&f.display().to_string()), "{e}");
        assert!(e.contains("motor.r"), "{e}");
        // A later source that fixes it wins; one that breaks it is named.
        load(&sources(Some(&f), &["motor.r=1.6"], &[])).unwrap();
        let e = load(&sources(None, &[], &["--ros-args", "-p", "motor.l:=0.0"]))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("--ros-args -p: "), "{e}");
        let e = load(&sources(Some(Path::new("/nonexistent/p.yaml")), &[], &[]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("/nonexistent/p.yaml"), "{e}");
    }

    #[test]
    fn scheduling_parameters_are_validated() {
        let ok = [
            "node.spin_before_deadline=0",
            "node.spin_before_deadline=0.005",
            "node.sched_priority=99",
            "node.cpu_affinity=0",
        ];
        for o in ok {
            load_set(&[o]).unwrap();
        }
        for (o, key) in [
            (
                "node.spin_before_deadline=0.01",
                "node.spin_before_deadline",
            ),
            (
                "node.spin_before_deadline=-0.001",
                "node.spin_before_deadline",
            ),
            ("node.sched_priority=100", "node.sched_priority"),
            ("node.sched_priority=-1", "node.sched_priority"),
            ("node.cpu_affinity=-2", "node.cpu_affinity"),
        ] {
            let e = load_set(&[o]).unwrap_err();
            assert!(e.to_string().contains(key), "{o}: {e}");
        }
    }
}
