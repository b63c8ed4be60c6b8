//! The monitor node's parameters.
//!
//! Sources, later ones winning: the model defaults ([`ModelParams::default`],
//! documented by `ema_twin/config/default.yaml`), every `--params-file FILE` section that
//! matches the node (`/**`, `ema_monitor`, `/left/ema_monitor`, ...), then
//! every `-p name:=value`, merged by [`ema_ros::node::parameter_overrides`].
//!
//! *Model groups* (`monitors.*`, `drivetrain.*`, `control.*`, `sim.*`, and
//! every other group of [`ModelParams`]) are read and validated by
//! [`ModelParams`] exactly as the twin reads them, so one parameter file
//! (model groups under `/**`) configures the twin's MON lane and this node
//! alike. The node uses:
//!
//! | parameter | use |
//! |---|---|
//! | `monitors.*` | thresholds, persistence counts and rule, OSM filter (docs/model-spec.md §6) |
//! | `sim.ts` [s] | the unit of the persistence counts (`count × Ts` of symptom time) |
//! | `drivetrain.tau_g` | `ωo = ωm / τg`, `δ = θm / τg − θo` |
//! | `control.theta_cmd_max` [rad], `control.theta_rate_max` [rad/s] | the command shaping that gives `θdem` |
//!
//! Other model parameters are accepted (and validated) and have no effect.
//!
//! *Node parameters* (`node.*`, give them in the monitor's own section):
//!
//! | parameter | type | default | meaning |
//! |---|---|---|---|
//! | `node.input_timeout` | double [s] | 0.1 | a sensor input (`joint_states`, `ema/currents`, `ema/stator_temperature`) not received for longer (wall time), or stamped this much older than the newest input, is *stale*: the monitors that need it report `stale` / STALE |
//! | `node.cmd_timeout` | double [s] | 0 | the same for `ema/flap_cmd`; 0: a command holds until the next one (a set point, not a stream) |
//! | `node.hardware_id` | string | `ema_twin` | `hardware_id` of the diagnostics (the actuator watched) |
//! | `node.source` | string | `""` | `MonitorFlags.source`; empty: the node name |
//! | `node.joint_prefix` | string | `""` | prefix of the joint names `ema_motor`, `ema_output` |
//! | `node.diagnostics_period` | double [s] | 1.0 | period of `diagnostics` (and on every level change) |
//! | `use_sim_time` | bool | false | accepted for tooling; no effect (persistence runs on the inputs' stamps, staleness on the wall clock) |
//!
//! Unknown names, wrong types and out-of-range values refuse start-up with
//! a message naming the parameter. All parameters are declared read-only.

use ema_model::params::{apply_flat, ModelParams};
use ema_ros::params::{flatten, to_yaml, ParameterValue};
use ema_ros::params_describe::{self, DocTable, Undocumented};
use ema_ros::ros2_client::parameters::ParameterDescriptor;
use serde_yaml::Value;

/// The ROS built-in `use_sim_time`.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// The node's own parameters (`node.*`).
#[derive(Debug, Clone, PartialEq)]
pub struct MonitorNodeParams {
    /// Sensor-input timeout [s].
    pub input_timeout: f64,
    /// Command timeout [s]; 0 = none.
    pub cmd_timeout: f64,
    /// `hardware_id` of the diagnostics.
    pub hardware_id: String,
    /// `MonitorFlags.source` (empty: the node name).
    pub source: String,
    /// Joint-name prefix.
    pub joint_prefix: String,
    /// Diagnostics period [s].
    pub diagnostics_period: f64,
}

impl Default for MonitorNodeParams {
    fn default() -> Self {
        MonitorNodeParams {
            input_timeout: 0.1,
            cmd_timeout: 0.0,
            hardware_id: "ema_twin".to_owned(),
            source: String::new(),
            joint_prefix: String::new(),
            diagnostics_period: 1.0,
        }
    }
}

/// The whole configuration.
#[derive(Debug, Clone)]
pub struct MonitorConfig {
    /// Model parameters (the node uses the groups listed in the module doc).
    pub model: ModelParams,
    /// `node.*`.
    pub node: MonitorNodeParams,
    /// `use_sim_time` as given (no effect).
    pub use_sim_time: bool,
    /// Parameters declared on the node, with their effective values.
    pub declared: Vec<(String, ParameterValue)>,
}

pub use ema_ros::params::ParamsError;

fn refuse(name: &str, value: &ParameterValue, reason: impl Into<String>) -> ParamsError {
    ParamsError::refuse(name, value, reason)
}

fn double(name: &str, v: &ParameterValue) -> Result<f64, ParamsError> {
    match v {
        ParameterValue::Double(d) => Ok(*d),
        ParameterValue::Integer(i) => Ok(*i as f64),
        other => Err(refuse(name, other, "must be a number")),
    }
}

fn string(name: &str, v: &ParameterValue) -> Result<String, ParamsError> {
    match v {
        ParameterValue::String(s) => Ok(s.clone()),
        other => Err(refuse(name, other, "must be a string")),
    }
}

fn node_param(
    p: &mut MonitorNodeParams,
    name: &str,
    v: &ParameterValue,
) -> Result<(), ParamsError> {
    let key = name.strip_prefix("node.").unwrap_or(name);
    match key {
        "input_timeout" => {
            let t = double(name, v)?;
            if !(t.is_finite() && t > 0.0 && t <= 3600.0) {
                return Err(refuse(name, v, "must be in (0, 3600] s"));
            }
            p.input_timeout = t;
        }
        "cmd_timeout" => {
            let t = double(name, v)?;
            if !(t.is_finite() && (0.0..=3600.0).contains(&t)) {
                return Err(refuse(name, v, "must be in [0, 3600] s (0: no timeout)"));
            }
            p.cmd_timeout = t;
        }
        "diagnostics_period" => {
            let t = double(name, v)?;
            if !(t.is_finite() && (0.01..=3600.0).contains(&t)) {
                return Err(refuse(name, v, "must be in [0.01, 3600] s"));
            }
            p.diagnostics_period = t;
        }
        "hardware_id" => p.hardware_id = string(name, v)?,
        "source" => p.source = string(name, v)?,
        "joint_prefix" => p.joint_prefix = string(name, v)?,
        _ => {
            return Err(refuse(
                name,
                v,
                "unknown node parameter of ema_monitor (known: node.input_timeout, \
                 node.cmd_timeout, node.hardware_id, node.source, node.joint_prefix, \
                 node.diagnostics_period); the twin's node.* parameters belong in its own \
                 section of the parameter file",
            ))
        }
    }
    Ok(())
}

/// The model groups the node uses, declared with their effective values.
const USED: &[&str] = &[
    "monitors.",
    "sim.ts",
    "drivetrain.tau_g",
    "control.theta_cmd_max",
    "control.theta_rate_max",
];

/// Loads the configuration from the merged `overrides` (see the module doc).
pub fn load(overrides: &[(String, ParameterValue)]) -> Result<MonitorConfig, ParamsError> {
    let mut node = MonitorNodeParams::default();
    let mut use_sim_time = false;
    let mut given_model: Vec<(String, ParameterValue)> = Vec::new();
    let mut model_overrides: Vec<(String, Value)> = Vec::new();
    for (name, value) in overrides {
        if name == USE_SIM_TIME {
            match value {
                ParameterValue::Boolean(b) => use_sim_time = *b,
                other => return Err(refuse(name, other, "must be a bool (true or false)")),
            }
        } else if name == "node" || name.starts_with("node.") {
            node_param(&mut node, name, value)?;
        } else {
            let yaml = to_yaml(value).map_err(|r| refuse(name, value, r.to_string()))?;
            model_overrides.push((name.clone(), yaml));
            given_model.push((name.clone(), value.clone()));
        }
    }
    let model = ModelParams::from_flat(&model_overrides)
        .map_err(|e| ParamsError::of_key(e.key(), e.to_string(), &given_model))?;
    let mut declared = Vec::new();
    if let Ok(Value::Mapping(m)) = serde_yaml::to_value(&model) {
        let mut all = Vec::new();
        flatten("", &m, &mut all);
        for (name, value) in all {
            let used = USED
                .iter()
                .any(|u| name == *u || (u.ends_with('.') && name.starts_with(u)));
            let given = given_model.iter().any(|(n, _)| *n == name);
            if used || given {
                declared.push((name, value));
            }
        }
    }
    let n = &node;
    declared.extend([
        (
            "node.input_timeout".to_owned(),
            ParameterValue::Double(n.input_timeout),
        ),
        (
            "node.cmd_timeout".to_owned(),
            ParameterValue::Double(n.cmd_timeout),
        ),
        (
            "node.hardware_id".to_owned(),
            ParameterValue::String(n.hardware_id.clone()),
        ),
        (
            "node.source".to_owned(),
            ParameterValue::String(n.source.clone()),
        ),
        (
            "node.joint_prefix".to_owned(),
            ParameterValue::String(n.joint_prefix.clone()),
        ),
        (
            "node.diagnostics_period".to_owned(),
            ParameterValue::Double(n.diagnostics_period),
        ),
        (
            USE_SIM_TIME.to_owned(),
            ParameterValue::Boolean(use_sim_time),
        ),
    ]);
    Ok(MonitorConfig {
        model,
        node,
        use_sim_time,
        declared,
    })
}

/// The descriptions of the node's parameters: the model's field docs and
/// this module's node-parameter table.
pub fn doc_table() -> DocTable {
    let mut docs = DocTable::default();
    docs.add_structs(ema_model::params::DOC_SOURCES, "ModelParams", "")
        .add_doc_tables(include_str!("params.rs"));
    docs
}

/// Whether the node would start with parameter `name` set to `value`, the
/// others as in `cfg`.
pub fn accepts(cfg: &MonitorConfig, name: &str, value: &ParameterValue) -> bool {
    if name == USE_SIM_TIME {
        return matches!(value, ParameterValue::Boolean(_));
    }
    if name.starts_with("node.") {
        return node_param(&mut cfg.node.clone(), name, value).is_ok();
    }
    let base = cfg.model.to_mapping();
    let accepts = params_describe::yaml_accepts(|name, yaml| {
        let mut m = base.clone();
        apply_flat(&mut m, &[(name.to_owned(), yaml)]).is_ok()
            && ModelParams::from_mapping(&m, &[]).is_ok()
    });
    accepts(name, value)
}

/// The read-only descriptors of every declared parameter.
pub fn descriptors(cfg: &MonitorConfig) -> Result<Vec<ParameterDescriptor>, Undocumented> {
    params_describe::descriptors(&cfg.declared, &doc_table(), &|n, v| accepts(cfg, n, v))
}

/// Why the node's parameters are read-only once it runs (`ros2 param set`
/// is refused with this reason; `use_sim_time` is checked by `ros2-client`
/// itself, any bool).
pub const READ_ONLY_REASON: &str = "ema_monitor does not change its checks while it runs";

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use ParameterValue as P;

    fn p(name: &str, v: P) -> (String, P) {
        (name.to_owned(), v)
    }

    fn declared(c: &MonitorConfig, n: &str) -> Option<P> {
        c.declared
            .iter()
            .find(|(k, _)| k == n)
            .map(|(_, v)| v.clone())
    }

    #[test]
    fn defaults_are_the_models() {
        let c = load(&[]).unwrap();
        assert_eq!(c.model.monitors, ModelParams::default().monitors);
        assert_eq!(c.node, MonitorNodeParams::default());
        assert_eq!(declared(&c, "monitors.osm_count"), Some(P::Integer(250)));
        assert_eq!(declared(&c, "node.input_timeout"), Some(P::Double(0.1)));
        assert_eq!(
            declared(&c, "motor.r"),
            None,
            "unused groups are not declared"
        );
    }

    #[test]
    fn overrides_apply() {
        let c = load(&[
            p("monitors.osm_filter_hz", P::Integer(1)),
            p("node.input_timeout", P::Double(0.5)),
            p("node.hardware_id", P::String("left".into())),
            p("motor.r", P::Double(1.6)),
        ])
        .unwrap();
        assert_eq!(c.model.monitors.osm_filter_hz, 1.0);
        assert_eq!(c.node.input_timeout, 0.5);
        assert_eq!(c.node.hardware_id, "left");
        assert_eq!(declared(&c, "motor.r"), Some(P::Double(1.6)));
    }

    #[test]
    fn refusals_name_the_parameter() {
        for (name, value) in [
            p("monitors.no_such", P::Double(1.0)),
            p("monitors.osm_count", P::String("many".into())),
            p("monitors.osm_threshold", P::Double(-1.0)),
            p("node.input_timeout", P::Double(0.0)),
            p("node.input_timeout", P::String("soon".into())),
            p("node.publish_rate", P::Double(100.0)),
            p("node.hardware_id", P::Integer(3)),
            p(USE_SIM_TIME, P::Integer(1)),
            p("nonsense", P::Integer(1)),
        ] {
            let ok = p("monitors.osm_filter_hz", P::Double(0.5));
            let e = load(&[ok, (name.clone(), value)]).unwrap_err().to_string();
            assert!(e.contains(&format!("`{name}`")), "{e}");
        }
    }

    #[test]
    fn sets_are_refused_once_frozen() {
        let frozen = Arc::new(AtomicBool::new(false));
        let v = ema_ros::params::read_only_validator(frozen.clone(), READ_ONLY_REASON);
        assert!(v("node.input_timeout", &P::Double(2.0)).is_ok());
        frozen.store(true, Ordering::SeqCst);
        assert!(v("node.input_timeout", &P::Double(2.0))
            .unwrap_err()
            .contains("read-only"));
    }
}
