//! The standard ROS 2 command-line arguments, which `ros2-client` does not
//! parse (it leaves them to the application).
//!
//! As in `rcl`: a `--ros-args` opens a section of ROS arguments, a `--`
//! closes it, and there may be several sections. Everything outside the
//! sections is the application's, in order (`argv[0]` included, if given).
//! Within a section:
//!
//! | form | meaning |
//! |---|---|
//! | `-r` / `--remap [node:]from:=to` | topic / service remap; `__ns:=/ns`, `__node:=name` (or `__name`) rename the node |
//! | `-p` / `--param name:=value` | parameter override; the value is a YAML scalar or flow sequence (`true`, `3`, `2.5`, `abc`, `'3'`, `[1, 2]`) |
//! | `--params-file FILE` | a ROS 2 parameter YAML file (see [`crate::params_file`]) |
//! | `--log-level LEVEL` / `--log-level logger:=LEVEL` | log level (`debug`, `info`, `warn`, `error`, `fatal`, `unset`) |
//! | `-e` / `--enclave X`, `--log-config-file F`, `--enable-*-logs`, `--disable-*-logs` | accepted and ignored, with a warning in [`RosArgs::ignored`] |
//!
//! Anything else inside a section is an error naming the argument.

use std::path::PathBuf;

use crate::params::{parse_value, ParamValue};

/// A remap rule `[node:]from:=to`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RemapRule {
    /// Only for this node (by name), if given.
    pub node: Option<String>,
    /// Name to match (relative, absolute or `~` private).
    pub from: String,
    /// Replacement.
    pub to: String,
}

/// A parameter override `-p [node:]name:=value`.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamOverride {
    /// Only for this node (by name), if given.
    pub node: Option<String>,
    /// Parameter name (dotted for nested ones).
    pub name: String,
    /// Parsed value.
    pub value: ParamValue,
}

/// A log level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// Not set: inherit.
    Unset,
    /// Debug.
    Debug,
    /// Info.
    Info,
    /// Warn.
    Warn,
    /// Error.
    Error,
    /// Fatal.
    Fatal,
}

impl LogLevel {
    fn parse(text: &str) -> Option<LogLevel> {
        Some(match text.to_ascii_lowercase().as_str() {
            "unset" => LogLevel::Unset,
            "debug" => LogLevel::Debug,
            "info" => LogLevel::Info,
            "warn" | "warning" => LogLevel::Warn,
            "error" => LogLevel::Error,
            "fatal" => LogLevel::Fatal,
            _ => return None,
        })
    }
}

/// A `--log-level` setting, for one logger or (no name) the default.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogLevelRule {
    /// Logger name, or `None` for the default level.
    pub logger: Option<String>,
    /// The level.
    pub level: LogLevel,
}

/// The ROS arguments of one command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// Node name from `__node:=` / `__name:=` rules (last one wins), with
    /// the node the rule was restricted to, if any.
    pub node_name_rules: Vec<(Option<String>, String)>,
    /// Namespace from `__ns:=` rules, with their node restriction.
    pub namespace_rules: Vec<(Option<String>, String)>,
    /// Topic and service remaps, in command-line order (first match wins).
    pub remaps: Vec<RemapRule>,
    /// `-p` overrides, in order (later ones win).
    pub params: Vec<ParamOverride>,
    /// `--params-file` files, in order.
    pub params_files: Vec<PathBuf>,
    /// `--log-level` settings.
    pub log_levels: Vec<LogLevelRule>,
    /// Arguments that were understood but are ignored by this suite.
    pub ignored: Vec<String>,
}

/// A malformed ROS argument.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RosArgsError {
    /// An option that needs a value came last.
    #[error("ROS argument `{0}` needs a value after it")]
    MissingValue(String),
    /// An unknown argument inside a `--ros-args` section.
    #[error("unknown ROS argument `{0}` (after --ros-args; end the ROS arguments with `--`)")]
    Unknown(String),
    /// A rule without `:=`.
    #[error("ROS argument `{flag} {rule}` is not of the form name:=value")]
    NotARule {
        /// The option (`-r`, `-p`, `--log-level`).
        flag: String,
        /// The offending rule.
        rule: String,
    },
    /// A bad node name, namespace or remap name.
    #[error("ROS argument `{rule}`: {reason}")]
    BadName {
        /// The offending rule.
        rule: String,
        /// What is wrong.
        reason: String,
    },
    /// A `-p` value that does not parse.
    #[error("ROS argument `-p {rule}`: {reason}")]
    BadParam {
        /// The offending rule.
        rule: String,
        /// What is wrong.
        reason: String,
    },
    /// An unknown log level.
    #[error(
        "ROS argument `--log-level {0}`: level must be debug, info, warn, error, fatal or unset"
    )]
    BadLogLevel(String),
}

/// `[node:]name:=value` split into its parts.
fn split_rule<'a>(
    flag: &str,
    rule: &'a str,
) -> Result<(Option<&'a str>, &'a str, &'a str), RosArgsError> {
    let not_a_rule = || RosArgsError::NotARule {
        flag: flag.to_owned(),
        rule: rule.to_owned(),
    };
    let (lhs, rhs) = rule.split_once(":=").ok_or_else(not_a_rule)?;
    let (node, name) = match lhs.split_once(':') {
        Some((node, name)) => (Some(node), name),
        None => (None, lhs),
    };
    if name.is_empty() || node == Some("") {
        return Err(not_a_rule());
    }
    Ok((node, name, rhs))
}

/// Whether `s` is a valid ROS node name (`[A-Za-z_][A-Za-z0-9_]*`).
pub fn is_valid_node_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `s` is a valid absolute namespace (`/` or `/a/b`).
pub fn is_valid_namespace(s: &str) -> bool {
    s == "/"
        || (s.starts_with('/')
            && s[1..].split('/').all(|token| {
                is_valid_node_name(token) && !token.starts_with(|c: char| c.is_ascii_digit())
            }))
}

impl RosArgs {
    fn add_remap(&mut self, rule: &str) -> Result<(), RosArgsError> {
        let (node, from, to) = split_rule("-r", rule)?;
        let bad = |reason: &str| RosArgsError::BadName {
            rule: rule.to_owned(),
            reason: reason.to_owned(),
        };
        if let Some(node) = node {
            if !is_valid_node_name(node) {
                return Err(bad("the node name before `:` is not a valid node name"));
            }
        }
        let node = node.map(str::to_owned);
        match from {
            "__node" | "__name" => {
                if !is_valid_node_name(to) {
                    return Err(bad(
                        "a node name is letters, digits and `_`, not starting with a digit",
                    ));
                }
                self.node_name_rules.push((node, to.to_owned()));
            }
            "__ns" => {
                if !is_valid_namespace(to) {
                    return Err(bad(
                        "a namespace must be absolute, e.g. `/left` (no trailing `/`)",
                    ));
                }
                self.namespace_rules.push((node, to.to_owned()));
            }
            _ => {
                crate::names::validate_name(from).map_err(|e| bad(&e.to_string()))?;
                crate::names::validate_name(to).map_err(|e| bad(&e.to_string()))?;
                self.remaps.push(RemapRule {
                    node,
                    from: from.to_owned(),
                    to: to.to_owned(),
                });
            }
        }
        Ok(())
    }

    fn add_param(&mut self, rule: &str) -> Result<(), RosArgsError> {
        let (node, name, value) = split_rule("-p", rule)?;
        let bad = |reason: String| RosArgsError::BadParam {
            rule: rule.to_owned(),
            reason,
        };
        let valid = name.split('.').all(|part| {
            !part.is_empty() && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        });
        if !valid {
            return Err(bad(format!("`{name}` is not a valid parameter name")));
        }
        let value = parse_value(value).map_err(|e| bad(e.to_string()))?;
        self.params.push(ParamOverride {
            node: node.map(str::to_owned),
            name: name.to_owned(),
            value,
        });
        Ok(())
    }

    fn add_log_level(&mut self, arg: &str) -> Result<(), RosArgsError> {
        let rule = match arg.split_once(":=") {
            Some((logger, level)) if !logger.is_empty() => LogLevelRule {
                logger: Some(logger.to_owned()),
                level: LogLevel::parse(level)
                    .ok_or_else(|| RosArgsError::BadLogLevel(arg.into()))?,
            },
            _ => LogLevelRule {
                logger: None,
                level: LogLevel::parse(arg).ok_or_else(|| RosArgsError::BadLogLevel(arg.into()))?,
            },
        };
        self.log_levels.push(rule);
        Ok(())
    }

    /// Splits a command line into ROS arguments and the application's own.
    ///
    /// Returns the parsed [`RosArgs`] and the remaining arguments in order.
    pub fn parse<I, S>(args: I) -> Result<(RosArgs, Vec<String>), RosArgsError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut ros = RosArgs::default();
        let mut app = Vec::new();
        let mut in_section = false;
        let mut iter = args.into_iter().map(Into::into);
        while let Some(arg) = iter.next() {
            if !in_section {
                if arg == "--ros-args" {
                    in_section = true;
                } else {
                    app.push(arg);
                }
                continue;
            }
            let mut value = |flag: &str| {
                iter.next()
                    .ok_or_else(|| RosArgsError::MissingValue(flag.to_owned()))
            };
            match arg.as_str() {
                "--" => in_section = false,
                "--ros-args" => {}
                "-r" | "--remap" => ros.add_remap(&value(&arg)?)?,
                "-p" | "--param" => ros.add_param(&value(&arg)?)?,
                "--params-file" => ros.params_files.push(PathBuf::from(value(&arg)?)),
                "--log-level" => ros.add_log_level(&value(&arg)?)?,
                "-e" | "--enclave" | "--log-config-file" => {
                    let v = value(&arg)?;
                    ros.ignored.push(format!("{arg} {v}"));
                }
                "--enable-rosout-logs"
                | "--disable-rosout-logs"
                | "--enable-stdout-logs"
                | "--disable-stdout-logs"
                | "--enable-external-lib-logs"
                | "--disable-external-lib-logs" => ros.ignored.push(arg),
                _ => return Err(RosArgsError::Unknown(arg)),
            }
        }
        Ok((ros, app))
    }

    /// [`Self::parse`] of this process's command line (`argv[0]` stays in
    /// the application's arguments).
    pub fn from_env() -> Result<(RosArgs, Vec<String>), RosArgsError> {
        RosArgs::parse(std::env::args())
    }

    /// The node name for a node whose name in the code is `default_name`:
    /// the last `__node` rule for it or for every node, else the default.
    pub fn node_name(&self, default_name: &str) -> String {
        last_rule_for(&self.node_name_rules, default_name)
            .unwrap_or_else(|| default_name.to_owned())
    }

    /// The namespace for the node whose name in the code is `default_name`:
    /// the last `__ns` rule for it or for every node, else `default_ns`.
    pub fn namespace(&self, default_name: &str, default_ns: &str) -> String {
        last_rule_for(&self.namespace_rules, default_name).unwrap_or_else(|| default_ns.to_owned())
    }

    /// Remap rules that apply to the node now named `node_name`, in order.
    pub fn remaps_for<'a>(
        &'a self,
        node_name: &'a str,
    ) -> impl Iterator<Item = &'a RemapRule> + 'a {
        self.remaps
            .iter()
            .filter(move |r| r.node.as_deref().is_none_or(|n| n == node_name))
    }

    /// `-p` overrides that apply to the node now named `node_name`, in
    /// order (later ones win).
    pub fn params_for<'a>(
        &'a self,
        node_name: &'a str,
    ) -> impl Iterator<Item = &'a ParamOverride> + 'a {
        self.params
            .iter()
            .filter(move |p| p.node.as_deref().is_none_or(|n| n == node_name))
    }

    /// The default log level, if `--log-level LEVEL` was given (last wins).
    pub fn default_log_level(&self) -> Option<LogLevel> {
        self.log_levels
            .iter()
            .rev()
            .find(|r| r.logger.is_none())
            .map(|r| r.level)
    }

    /// One warning line per ignored argument, for the node to print.
    pub fn warnings(&self) -> Vec<String> {
        self.ignored
            .iter()
            .map(|a| format!("ROS argument `{a}` is not supported by this node and is ignored"))
            .collect()
    }
}

fn last_rule_for(rules: &[(Option<String>, String)], node: &str) -> Option<String> {
    rules
        .iter()
        .rev()
        .find(|(only, _)| only.as_deref().is_none_or(|n| n == node))
        .map(|(_, v)| v.clone())
}

#[cfg(test)]
#[path = "ros_args_tests.rs"]
mod tests;
