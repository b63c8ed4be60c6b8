//! `ema_twin merge` (to be written).

use crate::cli::Common;
use crate::offline::OfflineError;

/// Options of `merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `merge`.
pub fn run(_a: &Args) -> Result<(), OfflineError> {
    Err(OfflineError::Option {
        option: "merge",
        reason: "not implemented yet".into(),
    })
}
