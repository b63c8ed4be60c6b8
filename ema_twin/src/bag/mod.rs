//! Bag commands of `ema_twin`: `record` and `play` (rosbag2 MCAP, `ema_bag`).

use clap::Subcommand;

/// The bag subcommands (flattened into [`crate::cli::Command`]).
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Record topics into a rosbag2 MCAP bag directory.
    Record {
        /// Output bag directory.
        #[arg(short = 'o', long = "output", value_name = "DIR")]
        output: std::path::PathBuf,
    },
}

/// Runs a bag subcommand.
pub fn run(cmd: &BagCommand) -> Result<(), crate::offline::OfflineError> {
    match cmd {
        BagCommand::Record { .. } => Err(crate::offline::OfflineError::Option {
            option: "command",
            reason: "not implemented yet".into(),
        }),
    }
}
