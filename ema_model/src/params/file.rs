//! Reading parameters from a ROS 2 parameter file
//! (`<node_name>: ros__parameters: {...}`) and applying `key=value`
//! overrides with dotted keys (`motor.r=1.6`).

use super::{ModelParams, ParamError};
use serde_yaml::{Mapping, Value};

/// Extracts the `ros__parameters` mapping of `node_name` from a ROS 2
/// parameter file. A `/**` wildcard entry is accepted too (its parameters
/// come first; the node's own entry overrides them).
pub fn ros_parameters(text: &str, node_name: &str) -> Result<Mapping, ParamError> {
    let root: Value = serde_yaml::from_str(text).map_err(|e| ParamError::Yaml(e.to_string()))?;
    let Value::Mapping(root) = root else {
        return Err(ParamError::Layout(
            "the file's top level must be a mapping `<node_name>: ros__parameters: ...`".into(),
        ));
    };
    let mut out = Mapping::new();
    let mut found = false;
    for (key, body) in &root {
        let Some(name) = key.as_str() else {
            return Err(ParamError::Layout(format!(
                "top-level key {key:?} is not a node name"
            )));
        };
        let name_trim = name.trim_start_matches('/');
        if name_trim != node_name && name_trim != "**" {
            continue;
        }
        found = true;
        let Some(params) = body.get("ros__parameters") else {
            return Err(ParamError::Layout(format!(
                "`{name}` has no `ros__parameters` mapping"
            )));
        };
        let Value::Mapping(params) = params else {
            return Err(ParamError::Layout(format!(
                "`{name}.ros__parameters` is not a mapping"
            )));
        };
        merge(&mut out, params);
    }
    if !found {
        return Err(ParamError::Layout(format!(
            "no `{node_name}:` (or `/**:`) entry with `ros__parameters`"
        )));
    }
    Ok(out)
}

/// Deep-merges `src` into `dst` (mappings merge, everything else replaces):
/// how a later parameter file layers on an earlier one.
pub fn merge(dst: &mut Mapping, src: &Mapping) {
    for (k, v) in src {
        match (dst.get_mut(k), v) {
            (Some(Value::Mapping(d)), Value::Mapping(s)) => merge(d, s),
            _ => {
                dst.insert(k.clone(), v.clone());
            }
        }
    }
}

/// Parses a value the way `ros2 param set` / `-p name:=value` do: a YAML
/// scalar or flow sequence (`1.5`, `true`, `[1, 2]`, `vector`).
pub fn parse_scalar(text: &str) -> Value {
    serde_yaml::from_str::<Value>(text).unwrap_or_else(|_| Value::String(text.to_string()))
}

/// Sets a dotted key (`monitors.osm_filter_hz`) in a parameter mapping.
/// Intermediate groups are created when missing; unknown names are caught
/// later by deserialisation, which names the key.
pub fn apply_override(params: &mut Mapping, key: &str, value: Value) -> Result<(), ParamError> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ParamError::BadKey(key.to_string()));
    }
    let mut cur = params;
    for (i, part) in parts.iter().enumerate() {
        let k = Value::String((*part).to_string());
        if i + 1 == parts.len() {
            cur.insert(k, value);
            return Ok(());
        }
        let entry = cur
            .entry(k)
            .or_insert_with(|| Value::Mapping(Mapping::new()));
        if !entry.is_mapping() {
            return Err(ParamError::BadKey(format!(
                "{key} (`{}` is a value, not a group)",
                parts[..=i].join(".")
            )));
        }
        cur = entry.as_mapping_mut().expect("checked to be a mapping");
    }
    Ok(())
}

impl ModelParams {
    /// Deserialises and validates model parameters from a `ros__parameters`
    /// mapping. Keys listed in `ignore` (e.g. the node's own `node` group)
    /// are skipped.
    pub fn from_mapping(params: &Mapping, ignore: &[&str]) -> Result<Self, ParamError> {
        let mut m = params.clone();
        for k in ignore {
            m.remove(*k);
        }
        let p: ModelParams = serde_path_to_error::deserialize(Value::Mapping(m)).map_err(|e| {
            ParamError::Invalid {
                key: e.path().to_string(),
                reason: e.inner().to_string(),
            }
        })?;
        p.validate()?;
        Ok(p)
    }

    /// Loads parameters from a parameter-file text for `node_name`, then
    /// applies the `key=value` overrides in order.
    pub fn from_yaml_with_overrides(
        text: &str,
        node_name: &str,
        overrides: &[(String, Value)],
        ignore: &[&str],
    ) -> Result<Self, ParamError> {
        let mut map = ros_parameters(text, node_name)?;
        for (k, v) in overrides {
            apply_override(&mut map, k, v.clone())?;
        }
        Self::from_mapping(&map, ignore)
    }

    /// The embedded default parameters (`ema_twin/config/default.yaml`).
    pub fn embedded_default() -> Self {
        Self::from_yaml_with_overrides(super::DEFAULT_PARAMS_YAML, "ema_twin", &[], &["node"])
            .expect("the embedded default parameter file is valid (checked by a test)")
    }
}
