//! `ema_twin report` (to be written).

use crate::cli::Common;
use crate::offline::OfflineError;

/// Options of `report`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `report`.
pub fn run(_a: &Args) -> Result<(), OfflineError> {
    Err(OfflineError::Option {
        option: "report",
        reason: "not implemented yet".into(),
    })
}
