//! rosbag2 `ros2msg` schema text, laid out exactly as rosbag2's
//! `LocalMessageDefinitionSource::get_full_text` (Jazzy) writes it.
//!
//! The layout: the top-level definition's text as is; then, for each type
//! it depends on, in sorted order of the dependency names *as written* in
//! the `.msg` (e.g. `std_msgs/Header`, a bare `KeyValue` becomes
//! `diagnostic_msgs/KeyValue`), depth first and each name only once: `"\n"`,
//! a line of 80 `=`, a line `MSG: <name as written>`, and that dependency's
//! text followed by its own not yet seen dependencies. A service starts with
//! the delimiter and an `SRV: pkg/srv/Type` line before its text.

use std::collections::BTreeSet;

use super::parse::PRIMITIVE_TYPES;
use super::{lookup, split_type_name, Kind, RegistryError};

/// Nesting deeper than this is reported as an error (rosbag2 uses 50).
const MAX_DEPTH: usize = 50;

fn delimiter(kind: &str, name: &str) -> String {
    format!("{}\n{kind}: {name}\n", "=".repeat(80))
}

/// Dependency names of a definition text, the way rosbag2 finds them: the
/// leading type token of every line that is not a primitive, prefixed with
/// the package when it has no `/`. Sorted and unique (a `std::set`).
pub(crate) fn dependency_names(text: &str, package: &str) -> BTreeSet<String> {
    let mut deps = BTreeSet::new();
    for line in text.lines() {
        let line = line.trim_start();
        let token_len = line
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '/'))
            .unwrap_or(line.len());
        if token_len == 0 {
            continue;
        }
        let (token, mut rest) = line.split_at(token_len);
        if let Some(after_bracket) = rest.strip_prefix('[') {
            match after_bracket.find(']') {
                Some(close) => rest = &after_bracket[close + 1..],
                None => continue,
            }
        }
        if !rest.starts_with(char::is_whitespace) || PRIMITIVE_TYPES.contains(&token) {
            continue;
        }
        if token.contains('/') {
            deps.insert(token.to_owned());
        } else {
            deps.insert(format!("{package}/{token}"));
        }
    }
    deps
}

fn append_recursive(
    name: &str,
    depth: usize,
    seen: &mut BTreeSet<String>,
) -> Result<String, RegistryError> {
    if depth == 0 {
        return Err(RegistryError::TooDeep(name.to_owned()));
    }
    let (package, kind, _) = split_type_name(name)?;
    if kind == Kind::Srv {
        return Err(RegistryError::BadTypeName(name.to_owned()));
    }
    let text = lookup(name).ok_or_else(|| RegistryError::UnknownType(name.to_owned()))?;
    let mut result = text.to_owned();
    for dep in dependency_names(text, package) {
        if seen.insert(dep.clone()) {
            result.push('\n');
            result.push_str(&delimiter("MSG", &dep));
            result.push_str(&append_recursive(&dep, depth - 1, seen)?);
        }
    }
    Ok(result)
}

/// See [`super::ros2msg_schema`].
pub(crate) fn ros2msg_schema(type_name: &str) -> Result<String, RegistryError> {
    let (package, kind, _) = split_type_name(type_name)?;
    let mut seen = BTreeSet::new();
    // A dependency that is not in the registry is the caller's real problem.
    let name_missing = |e: RegistryError| match e {
        RegistryError::UnknownType(dep) if dep != type_name => RegistryError::MissingDependency {
            type_name: type_name.to_owned(),
            dependency: dep,
        },
        other => other,
    };
    match kind {
        Kind::Msg => append_recursive(type_name, MAX_DEPTH, &mut seen).map_err(name_missing),
        Kind::Srv => {
            let text =
                lookup(type_name).ok_or_else(|| RegistryError::UnknownType(type_name.into()))?;
            let mut result = delimiter("SRV", type_name);
            result.push_str(text);
            for dep in dependency_names(text, package) {
                if seen.insert(dep.clone()) {
                    result.push('\n');
                    result.push_str(&delimiter("MSG", &dep));
                    let nested = append_recursive(&dep, MAX_DEPTH, &mut seen);
                    result.push_str(&nested.map_err(name_missing)?);
                }
            }
            Ok(result)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_dependencies_as_written() {
        let text = "# c\nstd_msgs/Header header # x\nKeyValue[] v\nbyte OK=0\n  float64 x\n";
        let deps: Vec<String> = dependency_names(text, "diagnostic_msgs")
            .into_iter()
            .collect();
        assert_eq!(deps, ["diagnostic_msgs/KeyValue", "std_msgs/Header"]);
    }

    fn text(name: &str) -> &'static str {
        lookup(name).unwrap()
    }

    fn section(name: &str) -> String {
        format!("\n{}{}", delimiter("MSG", name), text(name))
    }

    #[test]
    fn message_schema_is_depth_first_sorted_and_unique() {
        // DiagnosticArray -> {diagnostic_msgs/DiagnosticStatus -> KeyValue, std_msgs/Header -> Time}
        let expected = [
            text("diagnostic_msgs/msg/DiagnosticArray").to_owned(),
            section("diagnostic_msgs/DiagnosticStatus"),
            section("diagnostic_msgs/KeyValue"),
            section("std_msgs/Header"),
            section("builtin_interfaces/Time"),
        ]
        .concat();
        assert_eq!(
            ros2msg_schema("diagnostic_msgs/msg/DiagnosticArray").unwrap(),
            expected
        );
        // MonitorFlags names Time itself and through Header: written once, first.
        let expected = [
            text("ema_msgs/msg/MonitorFlags").to_owned(),
            section("builtin_interfaces/Time"),
            section("ema_msgs/MonitorState"),
            section("std_msgs/Header"),
        ]
        .concat();
        assert_eq!(
            ros2msg_schema("ema_msgs/msg/MonitorFlags").unwrap(),
            expected
        );
        assert_eq!(
            ros2msg_schema("std_msgs/msg/Float64").unwrap(),
            text("std_msgs/msg/Float64")
        );
    }

    #[test]
    fn service_schema_starts_with_srv_delimiter() {
        let expected = [
            delimiter("SRV", "ema_msgs/srv/InjectFault"),
            text("ema_msgs/srv/InjectFault").to_owned(),
            section("builtin_interfaces/Time"),
        ]
        .concat();
        assert_eq!(
            ros2msg_schema("ema_msgs/srv/InjectFault").unwrap(),
            expected
        );
        assert!(delimiter("MSG", "a/B").starts_with(&format!("{}\nMSG: a/B\n", "=".repeat(80))));
    }
}
