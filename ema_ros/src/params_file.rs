//! ROS 2 parameter files (`--params-file`), in the `rcl` layout:
//!
//! ```yaml
//! /left/ema_twin:          # node, fully qualified; a bare `ema_twin` means `/ema_twin`
//!   ros__parameters:
//!     publish_rate_hz: 1000
//!     motor:               # nested mappings give dotted names: motor.kt
//!       kt: 0.12
//! /**:                     # `*` matches one name token, `**` any number
//!   ros__parameters:
//!     use_sim_time: false
//! ```
//!
//! Namespaces may also be written as nested keys (`left: ema_twin:
//! ros__parameters:`). Every section whose node pattern matches the node's
//! fully qualified name contributes, in file order (later wins).

use std::path::{Path, PathBuf};

use serde_yaml::{Mapping, Value};

use crate::params::{from_yaml, ParameterValue, ValueError};

/// A parameter file that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    /// The file cannot be read.
    #[error("cannot read parameter file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The file is not valid YAML.
    #[error("parameter file {path} is not valid YAML: {source}")]
    Yaml {
        /// The file.
        path: PathBuf,
        /// Parser error (with line and column).
        source: serde_yaml::Error,
    },
    /// The YAML is not in the ROS 2 parameter layout.
    #[error("parameter file {path}: {source}")]
    Layout {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the key.
        #[source]
        source: LayoutError,
    },
}

/// Why parameter-file text is not in the ROS 2 layout
/// (`<node pattern>: ros__parameters: {name: value, ...}`). Each variant
/// names the key concerned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// The text is not YAML (parser message, with line and column).
    #[error("{0}")]
    Yaml(String),
    /// The top level is not a mapping of node names.
    #[error("the top level must be a mapping of node names")]
    TopLevel,
    /// A node-level key that is not a name.
    #[error("key {key} is not a node name")]
    NodeKey {
        /// The key (debug form).
        key: String,
    },
    /// A node-level value that is not a mapping.
    #[error("`{path}` should be a mapping (node name: ros__parameters: ...)")]
    NotMapping {
        /// The node path of the value, e.g. `/left/ema_twin`.
        path: String,
    },
    /// `ros__parameters` at the top level.
    #[error("`ros__parameters` must be under a node name")]
    RosParametersAtTop,
    /// A parameter key that is not a name.
    #[error("parameter key {key} is not a name")]
    ParameterKey {
        /// The key (debug form).
        key: String,
    },
    /// A value that is no ROS parameter value.
    #[error("parameter `{name}`: {source}")]
    Value {
        /// The dotted parameter name.
        name: String,
        /// Why.
        #[source]
        source: ValueError,
    },
}

/// Whether the node pattern (`/a/*/b`, `/**`) matches a fully qualified name.
pub fn node_pattern_matches(pattern: &str, node_fqn: &str) -> bool {
    fn tokens(s: &str) -> Vec<&str> {
        s.split('/').filter(|t| !t.is_empty()).collect()
    }
    fn matches(p: &[&str], n: &[&str]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(&"**"), _) => matches(&p[1..], n) || (!n.is_empty() && matches(p, &n[1..])),
            (Some(&"*"), Some(_)) => matches(&p[1..], &n[1..]),
            (Some(a), Some(b)) if a == b => matches(&p[1..], &n[1..]),
            _ => false,
        }
    }
    matches(&tokens(pattern), &tokens(node_fqn))
}

fn key_text(key: &Value) -> Option<String> {
    match key {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        Value::Bool(b) => Some(b.to_string()),
        _ => None,
    }
}

fn collect_sections(
    node_path: &str,
    map: &Mapping,
    sections: &mut Vec<(String, Mapping)>,
) -> Result<(), LayoutError> {
    for (key, value) in map {
        let key = key_text(key).ok_or_else(|| LayoutError::NodeKey {
            key: format!("{key:?}"),
        })?;
        let Value::Mapping(inner) = value else {
            return Err(LayoutError::NotMapping {
                path: format!("{node_path}/{key}"),
            });
        };
        if key == "ros__parameters" {
            if node_path.is_empty() {
                return Err(LayoutError::RosParametersAtTop);
            }
            sections.push((node_path.to_owned(), inner.clone()));
        } else {
            let path = format!("{node_path}/{}", key.trim_matches('/'));
            collect_sections(&path, inner, sections)?;
        }
    }
    Ok(())
}

/// A parameter file, read and checked for the layout: its sections in file
/// order, each a node pattern with its `ros__parameters`.
#[derive(Debug, Clone)]
pub struct ParamsFile {
    sections: Vec<(String, Mapping)>,
}

impl ParamsFile {
    /// Parses parameter-file text (an empty file has no sections).
    pub fn parse(text: &str) -> Result<ParamsFile, LayoutError> {
        let yaml: Value =
            serde_yaml::from_str(text).map_err(|e| LayoutError::Yaml(e.to_string()))?;
        let map = match yaml {
            Value::Mapping(map) => map,
            Value::Null => Mapping::new(),
            _ => return Err(LayoutError::TopLevel),
        };
        let mut sections = Vec::new();
        collect_sections("", &map, &mut sections)?;
        Ok(ParamsFile { sections })
    }

    /// Reads and parses a parameter file.
    pub fn read(path: &Path) -> Result<ParamsFile, ParamsFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Io {
            path: path.to_owned(),
            source,
        })?;
        if let Err(source) = serde_yaml::from_str::<Value>(&text) {
            return Err(ParamsFileError::Yaml {
                path: path.to_owned(),
                source,
            });
        }
        ParamsFile::parse(&text).map_err(|source| ParamsFileError::Layout {
            path: path.to_owned(),
            source,
        })
    }

    /// The node patterns of the sections, in file order (`/left/ema_twin`,
    /// `/**`; nested namespaces joined with `/`).
    pub fn patterns(&self) -> impl Iterator<Item = &str> {
        self.sections.iter().map(|(p, _)| p.as_str())
    }

    /// Whether any section applies to the node `node_fqn`.
    pub fn has_section_for(&self, node_fqn: &str) -> bool {
        self.patterns().any(|p| node_pattern_matches(p, node_fqn))
    }

    /// The parameters for the node `node_fqn` as ROS parameter values, in
    /// order, later ones winning.
    pub fn params_for(&self, node_fqn: &str) -> Result<Vec<(String, ParameterValue)>, LayoutError> {
        self.yaml_params_for(node_fqn)?
            .into_iter()
            .map(|(name, value)| match from_yaml(&value) {
                Ok(v) => Ok((name, v)),
                Err(source) => Err(LayoutError::Value { name, source }),
            })
            .collect()
    }

    /// The parameters for the node `node_fqn` with their YAML values as
    /// written (lists of any length, no ROS typing), in order, later ones
    /// winning: what an offline command lays over its defaults.
    pub fn yaml_params_for(&self, node_fqn: &str) -> Result<Vec<(String, Value)>, LayoutError> {
        let mut out = Vec::new();
        for (pattern, params) in &self.sections {
            if node_pattern_matches(pattern, node_fqn) {
                flatten_yaml("", params, &mut out)?;
            }
        }
        Ok(out)
    }
}

fn flatten_yaml(
    prefix: &str,
    map: &Mapping,
    out: &mut Vec<(String, Value)>,
) -> Result<(), LayoutError> {
    for (key, value) in map {
        let key = key_text(key).ok_or_else(|| LayoutError::ParameterKey {
            key: format!("{key:?}"),
        })?;
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            Value::Mapping(inner) => flatten_yaml(&name, inner, out)?,
            other => out.push((name, other.clone())),
        }
    }
    Ok(())
}

/// Parses parameter-file text and returns the parameters for the node
/// `node_fqn` (e.g. `/left/ema_twin`), in order, later ones winning.
pub fn parse_params(
    text: &str,
    node_fqn: &str,
) -> Result<Vec<(String, ParameterValue)>, LayoutError> {
    ParamsFile::parse(text)?.params_for(node_fqn)
}

/// Reads a parameter file and returns the parameters for `node_fqn`.
pub fn load_params_file(
    path: &Path,
    node_fqn: &str,
) -> Result<Vec<(String, ParameterValue)>, ParamsFileError> {
    ParamsFile::read(path)?
        .params_for(node_fqn)
        .map_err(|source| ParamsFileError::Layout {
            path: path.to_owned(),
            source,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParameterValue as P;

    #[test]
    fn patterns_match_like_rcl() {
        assert!(node_pattern_matches("/**", "/left/ema_twin"));
        assert!(node_pattern_matches("/ema_twin", "/ema_twin"));
        assert!(node_pattern_matches("ema_twin", "/ema_twin"));
        assert!(!node_pattern_matches("ema_twin", "/left/ema_twin"));
        assert!(node_pattern_matches("/*/ema_twin", "/left/ema_twin"));
        assert!(node_pattern_matches("/**/ema_twin", "/ema_twin"));
        assert!(!node_pattern_matches("/*/ema_twin", "/ema_twin"));
    }

    #[test]
    fn sections_merge_in_order_and_flatten() {
        let text = "/**:\n  ros__parameters:\n    rate: 100\n    use_sim_time: false\n\
                    left:\n  ema_twin:\n    ros__parameters:\n      rate: 500\n      \
                    motor:\n        kt: 0.12\n        names: [a, b]\n\
                    right/ema_twin:\n  ros__parameters:\n    rate: 7\n";
        let got = parse_params(text, "/left/ema_twin").unwrap();
        assert_eq!(
            got,
            vec![
                ("rate".into(), P::Integer(100)),
                ("use_sim_time".into(), P::Boolean(false)),
                ("rate".into(), P::Integer(500)),
                ("motor.kt".into(), P::Double(0.12)),
                (
                    "motor.names".into(),
                    P::StringArray(vec!["a".into(), "b".into()])
                ),
            ]
        );
    }

    #[test]
    fn sections_are_listed_and_yaml_values_kept() {
        let text = "/**/ema_twin:\n  ros__parameters:\n    motor:\n      c: []\n\
                    left:\n  ema_monitor:\n    ros__parameters:\n      x: 1\n";
        let f = ParamsFile::parse(text).unwrap();
        assert_eq!(
            f.patterns().collect::<Vec<_>>(),
            ["/**/ema_twin", "/left/ema_monitor"]
        );
        assert!(f.has_section_for("/ema_twin"));
        assert!(f.has_section_for("/left/ema_twin"));
        assert!(!f.has_section_for("/ema_monitor"));
        assert_eq!(
            f.yaml_params_for("/a/b/ema_twin").unwrap(),
            vec![("motor.c".to_owned(), Value::Sequence(vec![]))]
        );
        assert!(f.yaml_params_for("/other").unwrap().is_empty());
    }

    #[test]
    fn layout_errors_name_the_key() {
        let e = parse_params("n:\n  ros__parameters:\n    x: [1, a]\n", "/n").unwrap_err();
        assert!(
            matches!(&e, LayoutError::Value { name, .. } if name == "x"),
            "{e:?}"
        );
        assert!(e.to_string().contains("`x`"), "{e}");
        assert_eq!(
            parse_params("ros__parameters:\n  x: 1\n", "/n"),
            Err(LayoutError::RosParametersAtTop)
        );
        assert_eq!(parse_params("- a\n", "/n"), Err(LayoutError::TopLevel));
        assert_eq!(
            parse_params("n: 3\n", "/n"),
            Err(LayoutError::NotMapping { path: "/n".into() })
        );
        let missing = load_params_file(Path::new("/nonexistent/p.yaml"), "/n").unwrap_err();
        assert!(missing.to_string().contains("/nonexistent/p.yaml"));
    }
}
