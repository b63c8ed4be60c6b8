//! `ema_twin compliance` (to be written).

use crate::cli::Common;
use crate::offline::OfflineError;

/// Options of `compliance`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `compliance`.
pub fn run(_a: &Args) -> Result<(), OfflineError> {
    Err(OfflineError::Option {
        option: "compliance",
        reason: "not implemented yet".into(),
    })
}
