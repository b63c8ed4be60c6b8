//! The node's parameters.
//!
//! Sources, later ones winning: the defaults (`config/default.yaml` lists them), every
//! `--params-file FILE` (ROS 2 layout; sections `/**`, `ema_twin`,
//! `/left/ema_twin`, ... that match the node's resolved name), then every
//! `-p name:=value` (dotted names, e.g. `monitors.osm_filter_hz:=0.5`).
//! They are merged by [`ema_ros::node::parameter_overrides`] and applied over
//! the defaults with [`crate::config::from_flat`], so unknown names, wrong
//! types and out-of-range values are refused by the same checks as the
//! offline commands; the refusal names the parameter.
//!
//! Besides the model's and `node.*` parameters of `config.rs` the node takes:
//!
//! | name | type | meaning |
//! |---|---|---|
//! | `use_sim_time` | bool | accepted for tooling; the twin *is* the clock source, so it has no effect |
//! | `node.fault_at_start` | bool | arm the `scenario.*` hardover (`hardover`, `vq_f`, `vd_f`, `hardover_seed`) at twin time 0, before the first sample, so a run repeats `ema_twin transient` sample for sample (default false) |
//!
//! All parameters are declared on the node (so `ros2 param list/get/describe`
//! show the effective values) and are read-only: a set through the parameter
//! services is refused with the reason (the physics cannot change under a
//! running twin; restart with `-p`). `describe_parameters` reports each as
//! read-only, with its description (the doc comment of its field, or its row
//! above) and its valid range, probed from the same checks as start-up
//! ([`descriptors`], [`ema_ros::params_describe`]).

use ema_ros::params::{flatten, to_yaml, ParameterValue};
use ema_ros::params_describe::{self, DocTable};
use ema_ros::ros2_client::parameters::ParameterDescriptor;
use serde_yaml::Value;

use crate::config::{self, Config};
use ema_model::params::apply_flat;

/// `node.fault_at_start`.
pub const FAULT_AT_START: &str = "node.fault_at_start";
/// The ROS built-in `use_sim_time`.
pub const USE_SIM_TIME: &str = "use_sim_time";

/// The node's configuration.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    /// Model and `node.*` parameters.
    pub config: Config,
    /// `node.fault_at_start`.
    pub fault_at_start: bool,
    /// `use_sim_time` as given (no effect, see the module doc).
    pub use_sim_time: bool,
    /// Every parameter with its effective value, dotted names, for the node.
    pub declared: Vec<(String, ParameterValue)>,
}

pub use ema_ros::params::ParamsError;

fn bool_param(name: &str, v: &ParameterValue) -> Result<bool, ParamsError> {
    match v {
        ParameterValue::Boolean(b) => Ok(*b),
        other => Err(ParamsError::refuse(
            name,
            other,
            "must be a bool (true or false)",
        )),
    }
}

/// Loads the configuration from the merged `overrides` (see the module doc).
pub fn load(overrides: &[(String, ParameterValue)]) -> Result<NodeConfig, ParamsError> {
    let mut fault_at_start = false;
    let mut use_sim_time = false;
    let mut model_overrides: Vec<(String, Value)> = Vec::with_capacity(overrides.len());
    let mut given: Vec<(String, ParameterValue)> = Vec::with_capacity(overrides.len());
    for (name, value) in overrides {
        match name.as_str() {
            FAULT_AT_START => fault_at_start = bool_param(name, value)?,
            USE_SIM_TIME => use_sim_time = bool_param(name, value)?,
            _ => {
                let yaml =
                    to_yaml(value).map_err(|e| ParamsError::refuse(name, value, e.to_string()))?;
                model_overrides.push((name.clone(), yaml));
                given.push((name.clone(), value.clone()));
            }
        }
    }
    let config = config::from_flat(&model_overrides)
        .map_err(|e| ParamsError::of_key(e.key(), e.to_string(), &given))?;
    let mut declared = Vec::new();
    if let Ok(Value::Mapping(m)) = serde_yaml::to_value(&config.model) {
        flatten("", &m, &mut declared);
    }
    if let Ok(Value::Mapping(m)) = serde_yaml::to_value(&config.node) {
        flatten("node", &m, &mut declared);
    }
    declared.push((
        FAULT_AT_START.to_owned(),
        ParameterValue::Boolean(fault_at_start),
    ));
    declared.push((
        USE_SIM_TIME.to_owned(),
        ParameterValue::Boolean(use_sim_time),
    ));
    Ok(NodeConfig {
        config,
        fault_at_start,
        use_sim_time,
        declared,
    })
}

/// The descriptions of the node's parameters: the model's and `node.*`
/// field docs, and this module's table.
pub fn doc_table() -> DocTable {
    let mut docs = DocTable::default();
    docs.add_structs(ema_model::params::DOC_SOURCES, "ModelParams", "")
        .add_structs(&[include_str!("../config.rs")], "NodeParams", "node")
        .add_doc_tables(include_str!("params.rs"));
    docs
}

/// Whether the node would start with parameter `name` set to `value`, the
/// others as in `cfg`.
pub fn accepts(cfg: &NodeConfig, name: &str, value: &ParameterValue) -> bool {
    match name {
        FAULT_AT_START | USE_SIM_TIME => bool_param(name, value).is_ok(),
        _ => params_describe::yaml_accepts(|name, yaml| {
            let mut m = cfg.config.mapping.clone();
            apply_flat(&mut m, &[(name.to_owned(), yaml)]).is_ok()
                && config::from_mapping(m).is_ok()
        })(name, value),
    }
}

/// The read-only descriptors of every declared parameter.
pub fn descriptors(cfg: &NodeConfig) -> Result<Vec<ParameterDescriptor>, ParamsError> {
    Ok(params_describe::descriptors(
        &cfg.declared,
        &doc_table(),
        &|n, v| accepts(cfg, n, v),
    )?)
}

/// Why the node's parameters are read-only once it runs (`ros2 param set`
/// is refused with this reason; `use_sim_time` is checked by `ros2-client`
/// itself, any bool).
pub const READ_ONLY_REASON: &str = "ema_twin does not change its physics or timing while it runs";

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::Arc;
    use ParameterValue as P;

    fn p(name: &str, v: P) -> (String, P) {
        (name.to_owned(), v)
    }

    #[test]
    fn defaults_load_and_are_declared() {
        let c = load(&[]).unwrap();
        assert!(!c.fault_at_start);
        let get = |n: &str| {
            c.declared
                .iter()
                .find(|(k, _)| k == n)
                .map(|(_, v)| v.clone())
        };
        assert_eq!(get("motor.r"), Some(P::Double(1.53)));
        assert_eq!(get("node.publish_rate"), Some(P::Double(1000.0)));
        assert_eq!(get("node.time_mode"), Some(P::String("realtime".into())));
        assert_eq!(get("sensors.current.range"), Some(P::Double(10.0)));
        assert_eq!(get(FAULT_AT_START), Some(P::Boolean(false)));
    }

    #[test]
    fn overrides_apply_with_ros_types() {
        let c = load(&[
            p("initial.theta_o", P::Double(0.14)),
            p("monitors.osm_filter_hz", P::Integer(1)),
            p("node.time_mode", P::String("fast".into())),
            p(FAULT_AT_START, P::Boolean(true)),
            p("load.harmonic_phases", P::DoubleArray(vec![0.0; 5])),
        ])
        .unwrap();
        assert_eq!(c.config.model.initial.theta_o, 0.14);
        assert_eq!(c.config.model.monitors.osm_filter_hz, 1.0);
        assert_eq!(c.config.node.time_mode, crate::config::TimeMode::Fast);
        assert!(c.fault_at_start);
    }

    #[test]
    fn refusals_name_the_parameter() {
        let cases = [
            p("motor.rr", P::Double(1.0)),
            p("node.time_mode", P::String("warp".into())),
            p("node.publish_rate", P::Double(-1.0)),
            p("monitors.osm_count", P::String("many".into())),
            p(FAULT_AT_START, P::Integer(1)),
            p("initial.theta_o", P::Double(1.0)),
        ];
        for (name, value) in cases {
            let ok = p("motor.r", P::Double(1.6));
            let e = load(&[ok, (name.clone(), value)]).unwrap_err().to_string();
            assert!(e.contains(&format!("`{name}`")), "{e}");
        }
    }

    #[test]
    fn every_parameter_is_described_with_the_range_start_up_accepts() {
        use ema_ros::ros2_client::parameters::NumericRange;
        let c = load(&[]).unwrap();
        let d = descriptors(&c).unwrap();
        assert_eq!(d.len(), c.declared.len());
        let find = |n: &str| d.iter().find(|x| x.name == n).unwrap();
        assert!(d.iter().all(|x| x.read_only && !x.description.is_empty()));
        assert!(
            find("motor.r").description.contains("[Ω]"),
            "{:?}",
            find("motor.r")
        );
        assert!(find("node.fault_at_start").description.contains("hardover"));
        // Every numeric range: its bounds load, the values just outside do not.
        let mut ranged = 0;
        for x in &d {
            let outside = match x.range {
                NumericRange::FloatingPointRange {
                    from_value,
                    to_value,
                    ..
                } => [
                    (from_value, from_value.next_down()),
                    (to_value, to_value.next_up()),
                ]
                .map(|(b, o)| (P::Double(b), P::Double(o))),
                NumericRange::IntegerRange {
                    from_value,
                    to_value,
                    ..
                } => [
                    (
                        P::Integer(from_value),
                        P::Integer(from_value.saturating_sub(1)),
                    ),
                    (P::Integer(to_value), P::Integer(to_value.saturating_add(1))),
                ],
                NumericRange::NotSpecified => continue,
            };
            ranged += 1;
            for (bound, out) in outside {
                assert!(
                    load(&[p(&x.name, bound.clone())]).is_ok(),
                    "{} = {bound:?}",
                    x.name
                );
                if out != bound {
                    assert!(
                        load(&[p(&x.name, out.clone())]).is_err(),
                        "{} = {out:?}",
                        x.name
                    );
                }
            }
        }
        assert!(ranged > 50, "{ranged} ranges");
        let r = |n: &str| &find(n).range;
        assert_eq!(
            *r("drivetrain.theta_stop"),
            NumericRange::FloatingPointRange {
                from_value: 0.14,
                to_value: f64::MAX,
                step: 0.0
            }
        );
        assert_eq!(
            *r("node.publish_rate"),
            NumericRange::FloatingPointRange {
                from_value: f64::from_bits(1),
                to_value: 1e4,
                step: 0.0
            }
        );
        assert_eq!(
            *r("sim.substeps"),
            NumericRange::IntegerRange {
                from_value: 1,
                to_value: 1000,
                step: 0
            }
        );
    }

    #[test]
    fn sets_are_refused_once_frozen() {
        let frozen = Arc::new(AtomicBool::new(false));
        let v = ema_ros::params::read_only_validator(frozen.clone(), READ_ONLY_REASON);
        assert!(v("motor.r", &P::Double(2.0)).is_ok());
        frozen.store(true, Ordering::SeqCst);
        let e = v("motor.r", &P::Double(2.0)).unwrap_err();
        assert!(e.contains("read-only") && e.contains("motor.r:=2"), "{e}");
    }
}
