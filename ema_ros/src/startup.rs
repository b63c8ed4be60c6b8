//! The start-up every node of the suite shares, in the order rcl nodes do
//! it, and the errors that stop it.
//!
//! 1. [`Startup::from_args`]: the command line. ROS arguments are parsed
//!    ([`RosArgs`]), anything else is refused, the node's names are resolved
//!    (`__node`, `__ns`, remaps), the log level is set and the argument
//!    warnings are logged, and the parameter overrides for the node are
//!    gathered from every `--params-file` and `-p`. The node then checks them
//!    with its own loader: nothing on the network exists yet, so a refusal
//!    exits with status 2 ([`exit_status`]) before any DDS traffic.
//! 2. [`Startup::read_only_node`]: the node, with its parameters declared
//!    and described, and read-only once it runs; the log then also goes to
//!    `/rosout`.
//!
//! The caller creates the [`Shutdown`](crate::Shutdown) handler and the
//! context between the two, and drops entities, node and context in the
//! reverse order.

use std::fmt::Display;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use ros2_client::parameters::ParameterDescriptor;
use ros2_client::Context;

use crate::error::RosError;
use crate::log::{Level, Logger};
use crate::names::NameResolver;
use crate::node::{node_options, parameter_overrides, with_descriptors};
use crate::params::{read_only_validator, ParameterValue, ParamsError};
use crate::ros_args::RosArgs;
use crate::RosNode;

/// Why a node of the suite did not start.
#[derive(Debug, thiserror::Error)]
pub enum StartupError {
    /// ROS plumbing (arguments, names, parameter files, context, entities,
    /// signals).
    #[error(transparent)]
    Ros(#[from] RosError),
    /// An argument that is not a ROS argument.
    #[error("unexpected argument `{arg}`: `{command}` takes ROS arguments only (`{command} --ros-args -p name:=value ...`)")]
    AppArgs {
        /// How the node is run, e.g. `ema_twin run`.
        command: &'static str,
        /// The first argument refused.
        arg: String,
    },
    /// A refused parameter.
    #[error(transparent)]
    Params(#[from] ParamsError),
}

/// A node's command line, read: its names, its log and its parameter
/// overrides (step 1 of the module doc).
pub struct Startup {
    /// The ROS arguments.
    pub ros_args: RosArgs,
    /// The node's resolved names.
    pub names: NameResolver,
    /// The node's log (stderr until [`Startup::read_only_node`]).
    pub logger: Logger,
    /// The parameter overrides for this node: every `--params-file` in
    /// order, then every `-p`, one entry per name (later ones winning).
    pub overrides: Vec<(String, ParameterValue)>,
}

impl Startup {
    /// Reads `args` (the command line after the program and subcommand
    /// names) for the node `node_name`; `command` is how the user runs it,
    /// for the message that refuses an argument that is not a ROS argument.
    pub fn from_args(
        node_name: &str,
        command: &'static str,
        args: &[String],
    ) -> Result<Startup, StartupError> {
        let (ros_args, app_args) = RosArgs::parse(args.iter().cloned()).map_err(RosError::from)?;
        if let Some(first) = app_args.first() {
            return Err(StartupError::AppArgs {
                command,
                arg: first.clone(),
            });
        }
        let names = NameResolver::new(node_name, "/", &ros_args).map_err(RosError::from)?;
        let logger = Logger::new(
            names.node_name(),
            Level::from_args(&ros_args, names.node_name()),
        );
        for warning in ros_args.warnings() {
            logger.warn(&warning);
        }
        let overrides = parameter_overrides(&ros_args, &names)?;
        Ok(Startup {
            ros_args,
            names,
            logger,
            overrides,
        })
    }

    /// The node on `context` (step 2 of the module doc): `declared`
    /// parameters with their `descriptors`, which `ros2 param set` may not
    /// change once it runs (`why` says why, e.g. "ema_twin does not change
    /// its physics while it runs"). Its log goes to `/rosout` from now on;
    /// call `logger.detach_rosout()` before dropping the node.
    pub fn read_only_node(
        self,
        context: &Context,
        declared: &[(String, ParameterValue)],
        descriptors: Vec<ParameterDescriptor>,
        why: &'static str,
    ) -> Result<(RosNode, Logger), RosError> {
        let frozen = Arc::new(AtomicBool::new(false));
        let options = with_descriptors(
            node_options(declared).parameter_validator(read_only_validator(frozen.clone(), why)),
            descriptors,
        );
        let ros = RosNode::new(context, self.names, options)?;
        // Declarations made while the node was created are in; sets are not.
        frozen.store(true, Ordering::SeqCst);
        self.logger.attach_rosout(ros.node().logging_handle());
        Ok((ros, self.logger))
    }
}

/// The exit status of a node's run: 0, or 2 after printing
/// `program: error: <e>` on stderr.
pub fn exit_status<E: Display>(program: &str, result: Result<(), E>) -> i32 {
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("{program}: error: {e}");
            2
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn an_application_argument_is_refused_naming_it_and_the_command() {
        let Err(e) = Startup::from_args("n", "n run", &args(&["--fast"])) else {
            panic!("accepted an application argument");
        };
        let text = e.to_string();
        assert!(matches!(e, StartupError::AppArgs { .. }), "{e:?}");
        assert!(
            text.contains("`--fast`")
                && text.contains("`n run` takes ROS arguments only (`n run --ros-args")
        );
    }

    #[test]
    fn names_and_overrides_follow_the_ros_arguments() {
        let a = args(&[
            "--ros-args",
            "-r",
            "__ns:=/left",
            "-r",
            "__node:=m",
            "-p",
            "x:=1",
            "-p",
            "x:=2",
            "-p",
            "y:=true",
        ]);
        let s = Startup::from_args("n", "n", &a).unwrap();
        assert_eq!(s.names.node_fqn(), "/left/m");
        assert_eq!(
            s.overrides,
            vec![
                ("x".to_owned(), ParameterValue::Integer(2)),
                ("y".to_owned(), ParameterValue::Boolean(true)),
            ]
        );
    }

    #[test]
    fn bad_ros_arguments_are_a_ros_error() {
        let e = Startup::from_args("n", "n", &args(&["--ros-args", "-r", "__node:=bad-name"]));
        assert!(matches!(e, Err(StartupError::Ros(_))));
    }

    #[test]
    fn exit_status_is_two_on_error() {
        assert_eq!(exit_status::<String>("n", Ok(())), 0);
        assert_eq!(exit_status("n", Err("bad")), 2);
    }
}
