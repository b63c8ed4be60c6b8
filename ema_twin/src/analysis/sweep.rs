//! `ema_twin sweep` (to be written).

use crate::cli::Common;
use crate::offline::OfflineError;

/// Options of `sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `sweep`.
pub fn run(_a: &Args) -> Result<(), OfflineError> {
    Err(OfflineError::Option {
        option: "sweep",
        reason: "not implemented yet".into(),
    })
}
