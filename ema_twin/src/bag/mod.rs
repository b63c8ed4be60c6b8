//! Bag commands of `ema_twin` (rosbag2 MCAP through [`ema_bag`]):
//!
//! * `record` ([`record`]): topics into a bag directory, like
//!   `ros2 bag record -o DIR`;
//! * `play` ([`play`]): a bag's command topics with their recorded timing;
//! * `plot` ([`plot`]): a recorded run of the suite drawn into a PNG;
//! * [`sim_record`]: offline runs driven by a command bag and written as a
//!   bag (`transient|hold --cmd-bag BAG --record OUT`).
//!
//! [`ema_ros::raw`] moves serialized CDR between DDS and the bag untouched;
//! [`suite`] knows the suite's topics, types, schemas and QoS.

pub mod play;
pub mod plot;
pub mod record;
pub mod sim_record;
pub mod suite;

use std::path::PathBuf;

use clap::Subcommand;

/// The bag subcommands (flattened into [`crate::cli::Command`]).
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Record topics into a rosbag2 MCAP bag directory (default: every suite
    /// topic): `record -o DIR [TOPIC ...] [--ros-args ...]`.
    Record(record::RecordArgs),
    /// Play a bag's /ema/flap_cmd and /ema/load_cmd with their recorded timing.
    Play(play::PlayArgs),
    /// Draw a recorded run of the suite (θo, command, ωm, iq, both lanes'
    /// detections) into a PNG: `plot BAG -o FILE.png`.
    Plot(plot::PlotArgs),
}

/// Why a bag command failed (exit status 2).
#[derive(Debug, thiserror::Error)]
pub enum BagCmdError {
    /// The bag cannot be read or written.
    #[error(transparent)]
    Bag(#[from] ema_bag::BagError),
    /// ROS plumbing.
    #[error(transparent)]
    Ros(#[from] ema_ros::RosError),
    /// A bad option or argument.
    #[error("{0}")]
    Usage(String),
    /// A topic cannot be recorded or played.
    #[error("topic {topic}: {reason}")]
    Topic {
        /// The topic.
        topic: String,
        /// What is wrong.
        reason: String,
    },
    /// The bag is readable but not what the command needs.
    #[error("{path}: {reason}")]
    Invalid {
        /// The bag.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Any other I/O failure.
    #[error("{0}")]
    Io(String),
}

/// Runs a bag subcommand; on error prints it and exits with status 2.
pub fn run(cmd: &BagCommand) -> Result<(), crate::offline::OfflineError> {
    let r = match cmd {
        BagCommand::Record(a) => record::run(a),
        BagCommand::Play(a) => play::run(a),
        BagCommand::Plot(a) => plot::run(a),
    };
    if let Err(e) = r {
        eprintln!("ema_twin: error: {e}");
        std::process::exit(2);
    }
    Ok(())
}
