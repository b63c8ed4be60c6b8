//! `ema_twin identify` (to be written).

use crate::cli::Common;
use crate::offline::OfflineError;

/// Options of `identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `identify`.
pub fn run(_a: &Args) -> Result<(), OfflineError> {
    Err(OfflineError::Option {
        option: "identify",
        reason: "not implemented yet".into(),
    })
}
