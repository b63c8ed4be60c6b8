//! The error type of this crate's node-building functions.

use crate::names::NameError;
use crate::params_file::ParamsFileError;
use crate::ros_args::RosArgsError;

/// Anything that can stop a node from starting, or an entity from being
/// created. Every variant names what it was about.
#[derive(Debug, thiserror::Error)]
pub enum RosError {
    /// Bad `--ros-args`.
    #[error(transparent)]
    Args(#[from] RosArgsError),
    /// A bad node, topic or service name.
    #[error(transparent)]
    Name(#[from] NameError),
    /// A bad parameter file.
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
    /// `ROS_DOMAIN_ID` is set to something that is not a domain id.
    #[error("ROS_DOMAIN_ID={value:?} is not a valid domain id: use an integer from 0 to {max} (0 to 101 is safe everywhere)")]
    BadDomainId {
        /// The variable's value.
        value: String,
        /// The largest domain id accepted.
        max: u16,
    },
    /// The DDS participant could not be created.
    #[error("cannot create the ROS context (DDS participant) on domain {domain}: {source}")]
    Context {
        /// Domain id.
        domain: u16,
        /// Cause.
        source: ros2_client::CreateError,
    },
    /// The node could not be created.
    #[error("cannot create node {name}: {source}")]
    Node {
        /// Node FQN.
        name: String,
        /// Cause.
        source: ros2_client::NodeCreateError,
    },
    /// A publisher, subscription, server, client or spinner could not be created.
    #[error("cannot create {what}: {source}")]
    Entity {
        /// What, with its resolved name.
        what: String,
        /// Cause.
        source: ros2_client::CreateError,
    },
    /// No RIHS01 type hash for a type (every type the suite puts on the
    /// wire must be in the `ema_msgs` registry).
    #[error("no RIHS01 type hash for {type_name}: {reason}")]
    TypeHash {
        /// `pkg/msg/Type` or `pkg/srv/Type`.
        type_name: String,
        /// Why.
        reason: String,
    },
    /// The signal handler could not be installed.
    #[error("cannot install the SIGINT/SIGTERM handler: {0}")]
    Signal(#[from] ctrlc::Error),
}
