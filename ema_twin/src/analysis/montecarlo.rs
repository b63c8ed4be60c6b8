//! `ema_twin montecarlo` (to be written).

use crate::cli::Common;
use crate::offline::OfflineError;

/// Options of `montecarlo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `montecarlo`.
pub fn run(_a: &Args) -> Result<(), OfflineError> {
    Err(OfflineError::Option {
        option: "montecarlo",
        reason: "not implemented yet".into(),
    })
}
