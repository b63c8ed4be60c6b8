//! Node, topic and service names, resolved as ROS 2 resolves them.
//!
//! A name is expanded to a fully qualified name (FQN) first:
//!
//! * `/a/b` is absolute and stays as is;
//! * `a/b` is relative: the node's namespace is put in front
//!   (namespace `/left`: `/left/a/b`; namespace `/`: `/a/b`);
//! * `~` and `~/a` are private: the node's FQN goes in front
//!   (`/left/ema_twin/a`);
//! * `{node}` and `{ns}` (or `{namespace}`) are substituted.
//!
//! Then the remap rules for the node are tried in command-line order; the
//! first whose expanded `from` equals the FQN gives the result (its `to`,
//! expanded the same way).
//!
//! **Convention of the suite.** Default topic and service names are written
//! relative (`joint_states`, `ema/flap_cmd`, `ema/currents`, `diagnostics`,
//! `ema/inject_fault`, ...), so `-r __ns:=/left` moves all of one
//! actuator's names at once and two actuators can run side by side; with
//! the default namespace `/` they are the names of docs/interface.md. `/clock` is
//! written absolute and stays shared (there is one time per ROS graph);
//! any name can still be remapped one by one with `-r from:=to`.

use ros2_client::Name;

use crate::ros_args::{is_valid_namespace, is_valid_node_name, RemapRule, RosArgs};

/// An invalid name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("invalid ROS name `{name}`: {reason}")]
pub struct NameError {
    /// The name as given.
    pub name: String,
    /// What is wrong.
    pub reason: String,
}

fn name_error(name: &str, reason: impl Into<String>) -> NameError {
    NameError {
        name: name.to_owned(),
        reason: reason.into(),
    }
}

fn check_token(name: &str, token: &str) -> Result<(), NameError> {
    if token.is_empty() {
        return Err(name_error(name, "empty token (doubled or trailing `/`)"));
    }
    if token.starts_with(|c: char| c.is_ascii_digit()) {
        return Err(name_error(
            name,
            format!("token `{token}` starts with a digit"),
        ));
    }
    if let Some(bad) = token
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Err(name_error(
            name,
            format!("character {bad:?} is not allowed"),
        ));
    }
    if token.contains("__") {
        return Err(name_error(name, "repeated `_` is not allowed"));
    }
    Ok(())
}

/// Checks the syntax of a topic or service name as written (relative,
/// absolute or private, substitutions allowed).
pub fn validate_name(name: &str) -> Result<(), NameError> {
    if name.is_empty() {
        return Err(name_error(name, "empty name"));
    }
    let body = if name == "~" {
        return Ok(());
    } else if let Some(rest) = name.strip_prefix("~/") {
        rest
    } else if name.starts_with('~') {
        return Err(name_error(name, "`~` must be followed by `/`"));
    } else {
        name.strip_prefix('/').unwrap_or(name)
    };
    for token in body.split('/') {
        let plain = token
            .replace("{node}", "n")
            .replace("{namespace}", "n")
            .replace("{ns}", "n");
        if plain.contains(['{', '}']) {
            return Err(name_error(name, "unknown or unbalanced `{}` substitution"));
        }
        check_token(name, &plain)?;
    }
    Ok(())
}

/// Resolves names for one node: its final name and namespace after
/// `__node` / `__ns` remaps, and its topic/service remap rules.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameResolver {
    node_name: String,
    namespace: String,
    remaps: Vec<RemapRule>,
}

impl NameResolver {
    /// The resolver of a node that the code calls `default_name` in
    /// `default_namespace` (usually `/`), after the command line's rules.
    pub fn new(
        default_name: &str,
        default_namespace: &str,
        args: &RosArgs,
    ) -> Result<NameResolver, NameError> {
        let node_name = args.node_name(default_name);
        let namespace = args.namespace(default_name, default_namespace);
        if !is_valid_node_name(&node_name) {
            return Err(name_error(&node_name, "not a valid node name"));
        }
        if !is_valid_namespace(&namespace) {
            return Err(name_error(&namespace, "not a valid absolute namespace"));
        }
        let remaps = args.remaps_for(&node_name).cloned().collect();
        Ok(NameResolver {
            node_name,
            namespace,
            remaps,
        })
    }

    /// A resolver with no rules (node `name` in `namespace`).
    pub fn plain(name: &str, namespace: &str) -> Result<NameResolver, NameError> {
        NameResolver::new(name, namespace, &RosArgs::default())
    }

    /// The node's name.
    pub fn node_name(&self) -> &str {
        &self.node_name
    }

    /// The node's namespace (`/` or `/a/b`).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// The node's fully qualified name, e.g. `/left/ema_twin`.
    pub fn node_fqn(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.node_name)
        } else {
            format!("{}/{}", self.namespace, self.node_name)
        }
    }

    /// Expands a name to its FQN, without applying remaps.
    pub fn expand(&self, name: &str) -> Result<String, NameError> {
        validate_name(name)?;
        let substituted = name
            .replace("{node}", &self.node_name)
            .replace("{namespace}", &self.namespace)
            .replace("{ns}", &self.namespace);
        let fqn = if substituted == "~" {
            self.node_fqn()
        } else if let Some(rest) = substituted.strip_prefix("~/") {
            format!("{}/{rest}", self.node_fqn())
        } else if substituted.starts_with('/') {
            substituted
        } else if self.namespace == "/" {
            format!("/{substituted}")
        } else {
            format!("{}/{substituted}", self.namespace)
        };
        // Substitutions may have produced `//` (e.g. `{ns}/x` in `/`).
        let fqn = fqn.replace("//", "/");
        for token in fqn[1..].split('/') {
            check_token(name, token)?;
        }
        Ok(fqn)
    }

    /// The FQN a name resolves to: expanded, then remapped.
    pub fn resolve(&self, name: &str) -> Result<String, NameError> {
        let fqn = self.expand(name)?;
        for rule in &self.remaps {
            if self.expand(&rule.from)? == fqn {
                return self.expand(&rule.to);
            }
        }
        Ok(fqn)
    }

    /// [`Self::resolve`], as the absolute `ros2-client` [`Name`].
    pub fn resolve_name(&self, name: &str) -> Result<Name, NameError> {
        let fqn = self.resolve(name)?;
        Name::parse(&fqn).map_err(|e| name_error(&fqn, e.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn resolver(args: &[&str]) -> NameResolver {
        let mut argv = vec!["--ros-args"];
        argv.extend_from_slice(args);
        let (args, _) = RosArgs::parse(argv).unwrap();
        NameResolver::new("ema_twin", "/", &args).unwrap()
    }

    #[test]
    fn namespace_moves_relative_names_only() {
        let r = resolver(&["-r", "__ns:=/left"]);
        assert_eq!(r.node_fqn(), "/left/ema_twin");
        assert_eq!(r.resolve("ema/flap_cmd").unwrap(), "/left/ema/flap_cmd");
        assert_eq!(r.resolve("joint_states").unwrap(), "/left/joint_states");
        assert_eq!(r.resolve("/clock").unwrap(), "/clock");
        assert_eq!(r.resolve("/joint_states").unwrap(), "/joint_states");
        assert_eq!(r.resolve("~/status").unwrap(), "/left/ema_twin/status");
        assert_eq!(r.resolve("~").unwrap(), "/left/ema_twin");
        assert_eq!(r.resolve("{node}/x").unwrap(), "/left/ema_twin/x");
    }

    #[test]
    fn default_namespace_gives_interface_names() {
        let r = resolver(&[]);
        assert_eq!(r.resolve("ema/flap_cmd").unwrap(), "/ema/flap_cmd");
        assert_eq!(r.resolve("{ns}/x").unwrap(), "/x");
        assert_eq!(
            r.resolve_name("diagnostics").unwrap().to_string(),
            "/diagnostics"
        );
    }

    #[test]
    fn remaps_match_fully_qualified_names_first_rule_wins() {
        let r = resolver(&[
            "-r",
            "__ns:=/left",
            "-r",
            "/left/ema/flap_cmd:=cmd",
            "-r",
            "ema/flap_cmd:=/never",
            "-r",
            "other_node:joint_states:=/x",
            "-r",
            "ema_twin:diagnostics:=/diag_all",
            "-r",
            "~/status:=/s",
        ]);
        assert_eq!(r.resolve("ema/flap_cmd").unwrap(), "/left/cmd");
        assert_eq!(r.resolve("joint_states").unwrap(), "/left/joint_states");
        assert_eq!(r.resolve("diagnostics").unwrap(), "/diag_all");
        assert_eq!(r.resolve("~/status").unwrap(), "/s");
    }

    #[test]
    fn node_rename_applies_before_node_specific_remaps() {
        let r = resolver(&["-r", "__node:=foo", "-r", "foo:a:=b", "-r", "ema_twin:a:=c"]);
        assert_eq!(r.node_name(), "foo");
        assert_eq!(r.resolve("a").unwrap(), "/b");
    }

    #[test]
    fn bad_names_are_errors() {
        let r = resolver(&[]);
        for bad in [
            "", "a//b", "a/", "1a", "a b", "~a", "a__b", "{x}/a", "a/{node",
        ] {
            assert!(r.resolve(bad).is_err(), "{bad:?} should be rejected");
        }
        assert!(NameResolver::plain("9x", "/").is_err());
        assert!(NameResolver::plain("x", "left").is_err());
    }
}
