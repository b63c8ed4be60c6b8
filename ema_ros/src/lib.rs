//! `ema_ros`: the ROS 2 plumbing both EMA nodes share, over `ros2-client`
//! 0.12 / RustDDS, with the fixes the interop notes call for.
//!
//! * [`ros_args`]: the standard `--ros-args` (remaps, `-p`, `--params-file`,
//!   `--log-level`), which `ros2-client` leaves to the application;
//! * [`names`]: ROS 2 name resolution (namespace, `~`, remaps); the suite's
//!   default names are relative so a namespace moves them all;
//! * [`params`], [`params_file`]: parameter values and ROS 2 parameter files;
//!   [`params_describe`]: their descriptors (read-only, description, range);
//! * [`context`]: a context on `ROS_DOMAIN_ID` (`Context::new` ignores it);
//! * [`node`]: [`RosNode`], typed entities from `ema_msgs` types;
//! * [`qos`]: the suite's QoS profiles, never the crate defaults;
//! * [`outbox`]: keep-last queue to a publishing task, so a full reliable
//!   send window never stalls the task that makes the samples;
//! * [`service`]: typed servers and clients with the Enhanced mapping;
//! * [`startup`]: the start-up both nodes share (arguments, names, log,
//!   parameter overrides, a read-only node) and [`StartupError`];
//! * [`shutdown`]: SIGINT / SIGTERM handling for an orderly stop;
//! * [`cadence`]: when a `diagnostics` array is due (every period, and soon
//!   after a change);
//! * [`log`]: the nodes' rcl-style log (stderr and `/rosout`), `--log-level`;
//! * [`cdr`]: serialised messages (CDR with its encapsulation header);
//! * [`raw`]: DDS readers and writers of raw CDR, for the recorder and
//!   player.
//!
//! It knows nothing of the model: the health monitors' messages are
//! `ema_monitor::monitoring`'s.
//!
//! A typical node:
//!
//! ```no_run
//! use ema_msgs::std_types::JointState;
//! use ema_ros::{context, names::NameResolver, node, qos, RosArgs, RosNode, Shutdown};
//!
//! # fn main() -> Result<(), ema_ros::RosError> {
//! let shutdown = Shutdown::install()?;
//! let (args, _app_args) = RosArgs::from_env()?;
//! let names = NameResolver::new("my_node", "/", &args)?;
//! let params = node::parameter_overrides(&args, &names)?;
//! let context = context::make_context()?;
//! let mut ros = RosNode::new(&context, names, node::node_options(&params))?;
//! let publisher = ros.publisher::<JointState>("joint_states", &qos::reliable(10))?;
//! // ... spawn ros.spinner()?.spin(), run until shutdown.wait() ...
//! drop(publisher); // entities, then the node, then the context
//! drop(ros);
//! drop(context);
//! # Ok(()) }
//! ```

#![warn(missing_docs)]

pub mod cadence;
pub mod cdr;
pub mod context;
pub mod error;
pub mod log;
pub mod names;
pub mod node;
pub mod outbox;
pub mod params;
pub mod params_describe;
pub mod params_file;
pub mod qos;
pub mod raw;
pub mod ros_args;
pub mod service;
pub mod shutdown;
pub mod startup;
pub mod wall_clock;

pub use error::RosError;
pub use node::RosNode;
pub use ros_args::RosArgs;
pub use shutdown::Shutdown;
pub use startup::{Startup, StartupError};

/// `ros2-client`, re-exported so nodes use the same version.
pub use ros2_client;
/// The DDS layer, for the raw readers and writers' status events.
pub use rustdds;
