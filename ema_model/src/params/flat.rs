//! Parameters as flat `(dotted name, value)` pairs.
//!
//! Every source of parameters ends up in this form once it is read: the
//! sections of a ROS 2 parameter file that match the node (matched by
//! `ema_ros::params_file` with the `rcl` rules), `-p name:=value` overrides,
//! the keys of a sweep. [`apply_flat`] lays the pairs, in order (a later
//! pair wins), over a mapping of defaults; [`ModelParams::from_flat`] does so
//! over [`ModelParams::default`], the single source of the model's defaults,
//! and names the failing parameter: an unknown name, a wrong type (from
//! deserialisation) or a value out of range (from
//! [`ModelParams::validate`]).

use super::{ModelParams, ParamError};
use serde_yaml::{Mapping, Value};

/// Parses a value the way `ros2 param set` / `-p name:=value` do: a YAML
/// scalar or flow sequence (`1.5`, `true`, `[1, 2]`, `vector`).
pub fn parse_scalar(text: &str) -> Value {
    serde_yaml::from_str::<Value>(text).unwrap_or_else(|_| Value::String(text.to_string()))
}

/// Sets a dotted key (`monitors.osm_filter_hz`) in a parameter mapping.
/// Intermediate groups are created when missing; unknown names are caught
/// later by deserialisation, which names the key. (Use [`apply_flat`] to
/// refuse names the defaults do not have.)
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

/// What a dotted name is in a mapping of defaults.
enum Slot {
    /// A parameter (a leaf: scalar or list).
    Value,
    /// A group of parameters.
    Group,
    /// Not there.
    Missing,
}

fn slot(defaults: &Mapping, key: &str) -> Slot {
    let mut cur = defaults;
    let mut parts = key.split('.').peekable();
    while let Some(part) = parts.next() {
        match cur.get(part) {
            None => return Slot::Missing,
            Some(Value::Mapping(inner)) => {
                if parts.peek().is_none() {
                    return Slot::Group;
                }
                cur = inner;
            }
            Some(_) if parts.peek().is_none() => return Slot::Value,
            Some(_) => return Slot::Missing,
        }
    }
    Slot::Missing
}

/// Applies `pairs` in order over `map`, a mapping that holds every
/// parameter with its default: a name that is not a parameter of `map` (an
/// unknown name, or a group such as `motor`) is refused, naming it, and
/// `map` may then hold the pairs before it.
pub fn apply_flat(map: &mut Mapping, pairs: &[(String, Value)]) -> Result<(), ParamError> {
    for (key, value) in pairs {
        match slot(map, key) {
            Slot::Value => apply_override(map, key, value.clone())?,
            Slot::Group => {
                return Err(ParamError::Unknown {
                    key: key.clone(),
                    reason: "is a group of parameters, not a parameter".into(),
                })
            }
            Slot::Missing => {
                if key.split('.').any(str::is_empty) {
                    return Err(ParamError::BadKey(key.clone()));
                }
                return Err(ParamError::Unknown {
                    key: key.clone(),
                    reason: "is not a parameter".into(),
                });
            }
        }
    }
    Ok(())
}

impl ModelParams {
    /// The parameters as the nested mapping of a parameter file's
    /// `ros__parameters` (groups as mappings).
    pub fn to_mapping(&self) -> Mapping {
        match serde_yaml::to_value(self) {
            Ok(Value::Mapping(m)) => m,
            // ModelParams is a struct of plain fields: it always serialises
            // to a mapping.
            _ => unreachable!("ModelParams serialises to a mapping"),
        }
    }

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

    /// The defaults with the flat `(dotted name, value)` pairs applied in
    /// order, validated; the error names the failing parameter.
    pub fn from_flat(pairs: &[(String, Value)]) -> Result<Self, ParamError> {
        let mut map = Self::default().to_mapping();
        apply_flat(&mut map, pairs)?;
        Self::from_mapping(&map, &[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair(k: &str, v: &str) -> (String, Value) {
        (k.to_owned(), parse_scalar(v))
    }

    #[test]
    fn the_defaults_round_trip_through_their_mapping() {
        let d = ModelParams::default();
        assert_eq!(ModelParams::from_mapping(&d.to_mapping(), &[]).unwrap(), d);
        assert_eq!(ModelParams::from_flat(&[]).unwrap(), d);
    }

    #[test]
    fn later_pairs_win_and_errors_name_the_parameter() {
        let p = ModelParams::from_flat(&[pair("motor.r", "1.6"), pair("motor.r", "1.7")]).unwrap();
        assert_eq!(p.motor.r, 1.7);
        for (k, v, needle) in [
            ("motor.rr", "1", "`motor.rr` is not a parameter"),
            ("motor", "1", "`motor` is a group"),
            ("motor.r.x", "1", "`motor.r.x` is not a parameter"),
            ("motor..r", "1", "bad parameter name"),
            ("motor.pole_pairs", "ten", "motor.pole_pairs"),
            ("motor.r", "-1", "motor.r"),
        ] {
            let e = ModelParams::from_flat(&[pair(k, v)])
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{k}={v}: `{e}` lacks `{needle}`");
        }
    }
}
