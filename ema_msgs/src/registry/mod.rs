//! Interface definitions of every type the suite uses, and what is derived
//! from them: rosbag2 `ros2msg` schemas and RIHS01 type hashes.
//!
//! The `ema_msgs` texts are the package's own `msg/` and `srv/` files
//! (`include_str!`), the standard ones byte-exact copies of Jazzy's.
//!
//! Type names are `pkg/msg/Type` or `pkg/srv/Type`; the `.msg`-style
//! `pkg/Type` is accepted for messages too (that is how `.msg` files and
//! rosbag2 schemas name dependencies).

mod defs;
mod hash;
pub mod parse;
mod schema;

use defs::DEFINITIONS;

/// What can go wrong looking up or deriving a definition.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RegistryError {
    /// The name is not of the form `pkg/msg/Type`, `pkg/srv/Type` or `pkg/Type`.
    #[error("`{0}` is not a ROS interface type name (expected pkg/msg/Type or pkg/srv/Type)")]
    BadTypeName(String),
    /// The registry has no definition of this type.
    #[error("no definition of `{0}` in the ema_msgs registry")]
    UnknownType(String),
    /// The type is known but refers to a type the registry does not have.
    #[error("`{type_name}` depends on `{dependency}`, which the ema_msgs registry does not have")]
    MissingDependency {
        /// The type asked for.
        type_name: String,
        /// The missing type.
        dependency: String,
    },
    /// A definition text does not parse.
    #[error("definition of `{type_name}`, line {line}: {message}")]
    Parse {
        /// The type whose text is wrong.
        type_name: String,
        /// 1-based line (0 if not known).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// Dependencies nest deeper than rosbag2 allows (or form a cycle).
    #[error("definition of `{0}` nests too deeply")]
    TooDeep(String),
}

/// Whether a name denotes a message or a service.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Msg,
    Srv,
}

fn is_name_part(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Splits `pkg/msg/Type`, `pkg/srv/Type` or `pkg/Type` into its parts.
pub(crate) fn split_type_name(type_name: &str) -> Result<(&str, Kind, &str), RegistryError> {
    let bad = || RegistryError::BadTypeName(type_name.to_owned());
    let parts: Vec<&str> = type_name.split('/').collect();
    let (package, kind, base) = match parts.as_slice() {
        [package, "msg", base] => (*package, Kind::Msg, *base),
        [package, "srv", base] => (*package, Kind::Srv, *base),
        [package, base] => (*package, Kind::Msg, *base),
        _ => return Err(bad()),
    };
    if is_name_part(package) && is_name_part(base) {
        Ok((package, kind, base))
    } else {
        Err(bad())
    }
}

/// The definition text of a name in any accepted form.
pub(crate) fn lookup(type_name: &str) -> Option<&'static str> {
    let (package, kind, base) = split_type_name(type_name).ok()?;
    let kind = match kind {
        Kind::Msg => "msg",
        Kind::Srv => "srv",
    };
    let canonical = format!("{package}/{kind}/{base}");
    DEFINITIONS
        .iter()
        .find(|d| d.type_name == canonical)
        .map(|d| d.text)
}

/// The `.msg` (or `.srv`) text of a type, e.g. `sensor_msgs/msg/JointState`.
/// `None` if the registry does not have it.
pub fn definition(type_name: &str) -> Option<&'static str> {
    lookup(type_name)
}

/// Names (`pkg/msg/Type`, `pkg/srv/Type`) of all definitions in the registry.
pub fn type_names() -> impl Iterator<Item = &'static str> {
    DEFINITIONS.iter().map(|d| d.type_name)
}

/// Every name [`type_hash`] answers for: all [`type_names`] plus, for each
/// service `S`, `S_Request`, `S_Response` and `S_Event`.
pub fn hashable_type_names() -> Vec<String> {
    let mut names = Vec::new();
    for name in type_names() {
        names.push(name.to_owned());
        if name.contains("/srv/") {
            for suffix in ["_Request", "_Response", "_Event"] {
                names.push(format!("{name}{suffix}"));
            }
        }
    }
    names
}

/// The complete definition of a type as rosbag2 stores it in an MCAP
/// `ros2msg` schema: the type's text, then every dependency (recursively,
/// each once, depth first, in sorted order of the dependency names as the
/// `.msg` files write them) after a line of 80 `=` and a line
/// `MSG: pkg/Type`. Services start with such a delimiter and
/// `SRV: pkg/srv/Type`.
pub fn ros2msg_schema(type_name: &str) -> Result<String, RegistryError> {
    schema::ros2msg_schema(type_name)
}

/// The RIHS01 type hash (`RIHS01_` + 64 hex digits) of a message, a service
/// or a service's `_Request`, `_Response` or `_Event` type, as rosidl
/// computes it (REP 2011).
pub fn type_hash(type_name: &str) -> Result<String, RegistryError> {
    hash::type_hash(type_name)
}

/// The canonical JSON of a type's description that [`type_hash`] hashes.
pub fn hashable_type_description(type_name: &str) -> Result<String, RegistryError> {
    hash::hashable_json(type_name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_all_name_forms() {
        let text = definition("std_msgs/msg/Header").unwrap();
        assert_eq!(definition("std_msgs/Header"), Some(text));
        assert!(definition("std_srvs/srv/Trigger").unwrap().contains("---"));
        assert_eq!(definition("std_msgs/msg/Nope"), None);
        assert_eq!(definition("nonsense"), None);
    }

    #[test]
    fn bad_names_are_errors_not_panics() {
        for name in ["", "/", "a//b", "a/b/c/d", "a/action/B", "a b/msg/C"] {
            assert_eq!(
                type_hash(name),
                Err(RegistryError::BadTypeName(name.to_owned())),
                "{name}"
            );
        }
        assert_eq!(
            type_hash("std_msgs/msg/Nope"),
            Err(RegistryError::UnknownType("std_msgs/msg/Nope".into()))
        );
        assert_eq!(
            ros2msg_schema("std_srvs/srv/Nope_Request"),
            Err(RegistryError::UnknownType(
                "std_srvs/srv/Nope_Request".into()
            ))
        );
    }

    // Published values, read out of the Jazzy wheels' generated type
    // descriptions (ros-jazzy-std-msgs 5.3.6: share/std_msgs/msg/Float64.json,
    // ros-jazzy-builtin-interfaces 2.0.3: share/builtin_interfaces/msg/Time.json,
    // ros-jazzy-std-srvs 5.3.6: share/std_srvs/srv/Trigger.json).
    #[test]
    fn known_hashes_of_standard_types() {
        let known = [
            (
                "std_msgs/msg/Float64",
                "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a",
            ),
            (
                "builtin_interfaces/msg/Time",
                "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
            ),
            (
                "std_srvs/srv/Trigger_Request",
                "RIHS01_d010825374ce8918e72bfd826c82603e60f45419e932ea976f807b74a863a199",
            ),
            (
                "std_srvs/srv/Trigger",
                "RIHS01_eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f",
            ),
        ];
        for (name, hash) in known {
            assert_eq!(type_hash(name).as_deref(), Ok(hash), "{name}");
        }
    }
}
