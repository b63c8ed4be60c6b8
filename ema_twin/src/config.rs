//! Loading the parameter file (embedded default or `--params FILE`) with
//! `-p key=value` overrides into the model's parameters and the node's own
//! `node` group.

use ema_model::params::{
    apply_override, merge, parse_scalar, ros_parameters, ModelParams, ParamError,
    DEFAULT_PARAMS_YAML,
};
use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};
use std::path::Path;
use thiserror::Error;

/// Node name whose `ros__parameters` the files hold.
pub const NODE_NAME: &str = "ema_twin";

/// A configuration problem (start-up is refused).
#[derive(Debug, Error)]
pub enum ConfigError {
    /// The parameter file cannot be read.
    #[error("cannot read parameter file {path}: {source}")]
    Read {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// A parameter problem.
    #[error("{source_name}: {err}")]
    Param {
        /// Where from.
        source_name: String,
        /// What.
        err: ParamError,
    },
    /// A malformed `-p` override.
    #[error("bad override `{0}`: expected key=value (or key:=value)")]
    BadOverride(String),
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

/// Loads the parameter file (`None`: the embedded default) and applies
/// the overrides in order.
pub fn load(
    params_file: Option<&Path>,
    overrides: &[(String, Value)],
) -> Result<Config, ConfigError> {
    let (text, source_name) = match params_file {
        Some(p) => (
            std::fs::read_to_string(p).map_err(|e| ConfigError::Read {
                path: p.display().to_string(),
                source: e,
            })?,
            p.display().to_string(),
        ),
        None => (
            DEFAULT_PARAMS_YAML.to_string(),
            "embedded default parameters".to_string(),
        ),
    };
    let perr = |err| ConfigError::Param {
        source_name: source_name.clone(),
        err,
    };
    // A user file is layered over the embedded default, so it may give only
    // the keys it changes.
    let mut map = ros_parameters(DEFAULT_PARAMS_YAML, NODE_NAME).map_err(perr)?;
    if params_file.is_some() {
        let user = ros_parameters(&text, NODE_NAME).map_err(perr)?;
        merge(&mut map, &user);
    }
    for (k, v) in overrides {
        apply_override(&mut map, k, v.clone()).map_err(perr)?;
    }
    from_mapping(map).map_err(perr)
}

/// The configuration of a merged `ros__parameters` mapping (model groups
/// and `node`), every range checked.
pub fn from_mapping(map: Mapping) -> Result<Config, ParamError> {
    let model = ModelParams::from_mapping(&map, &["node"])?;
    let node_val = map
        .get("node")
        .cloned()
        .unwrap_or(Value::Mapping(Mapping::new()));
    let node: NodeParams = serde_path_to_error_node(node_val)?;
    node.validate(model.sim.ts)?;
    Ok(Config {
        model,
        node,
        mapping: map,
    })
}

fn serde_path_to_error_node(v: Value) -> Result<NodeParams, ParamError> {
    NodeParams::deserialize(v).map_err(|e| ParamError::Invalid {
        key: "node".into(),
        reason: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_default_loads() {
        let c = load(None, &[]).unwrap();
        assert_eq!(c.model, ModelParams::embedded_default());
        assert_eq!(c.node, NodeParams::default());
    }

    #[test]
    fn override_and_errors_name_the_key() {
        let o = vec![split_override("motor.r=1.6").unwrap()];
        assert_eq!(load(None, &o).unwrap().model.motor.r, 1.6);
        let e = load(None, &[split_override("motor.rr=1").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("motor"), "{e}");
        assert!(e.to_string().contains("rr"), "{e}");
        let e = load(None, &[split_override("node.publish_rate=-1").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("node.publish_rate"), "{e}");
        let e = load(None, &[split_override("node.bogus=1").unwrap()]).unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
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
            load(None, &[split_override(o).unwrap()]).unwrap();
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
            let e = load(None, &[split_override(o).unwrap()]).unwrap_err();
            assert!(e.to_string().contains(key), "{o}: {e}");
        }
    }
}
