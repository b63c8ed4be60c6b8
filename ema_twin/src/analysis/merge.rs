//! `ema_twin montecarlo-merge FILES...`: combines the JSON of
//! `montecarlo --shard K/N --json` runs into exactly the JSON the unsharded
//! run prints. Refuses shards of different campaigns, overlapping or
//! missing shards; nothing is printed or plotted then.

use super::montecarlo::{finish, mc_err};
use crate::cli::Common;
use crate::offline::OfflineError;
use ema_analysis::montecarlo::{merge, McResult};
use std::path::PathBuf;

/// Options of `montecarlo-merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// The shard JSON files (one `montecarlo --shard K/N --json` output each).
    #[arg(value_name = "FILES", required = true)]
    pub files: Vec<PathBuf>,
    /// Write the histograms of the merged campaign as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// Runs `montecarlo-merge`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    if a.common.gives_params() {
        return Err(OfflineError::Option {
            option: "--params/-p/--ros-args",
            reason: "a merge takes its parameters from the shards; give none".into(),
        });
    }
    let mut parts = Vec::new();
    for f in &a.files {
        let name = f.display().to_string();
        let text = std::fs::read_to_string(f).map_err(|e| OfflineError::Option {
            option: "FILES",
            reason: format!("cannot read {name}: {e}"),
        })?;
        let r = McResult::from_json(&text).map_err(|e| OfflineError::Option {
            option: "FILES",
            reason: format!("{name} is not the JSON of `montecarlo --json`: {e}"),
        })?;
        parts.push((name, r));
    }
    let r = merge(parts).map_err(mc_err)?;
    finish(&r, a.common.json, a.plot.as_deref())
}
