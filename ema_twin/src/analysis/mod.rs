//! Analysis subcommands of `ema_twin`: thin CLI wrappers (options, progress,
//! JSON, plots) around the pure computations of `ema_analysis`.
//!
//! | command | module |
//! |---|---|
//! | `identify` | [`identify`] |
//! | `compliance` | [`compliance`] |
//! | `sweep` | [`sweep`] |
//! | `montecarlo` | [`montecarlo`] |
//! | `montecarlo-merge` | [`merge`] |
//! | `report` | [`report`] |
//! | `stability` | [`stability`] |

pub mod compliance;
pub mod identify;
pub mod merge;
pub mod montecarlo;
pub mod report;
pub mod stability;
pub mod sweep;

use crate::offline::OfflineError;
use clap::Subcommand;
use ema_model::params::SensorProfile;

/// `--sensors` of `identify` and `montecarlo`: the sensor errors of the
/// virtual tests or samples, as the parameter `sensors.profile`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SensorsArg {
    /// No error, no quantisation.
    Ideal,
    /// Quantisation at the resolutions (plus any configured bias and noise).
    Quantised,
    /// Table 1: quantisation, per-sensor bias within ±accuracy and once-per-turn nonlinearity.
    Table1,
}

impl From<SensorsArg> for SensorProfile {
    fn from(s: SensorsArg) -> Self {
        match s {
            SensorsArg::Ideal => SensorProfile::Ideal,
            SensorsArg::Quantised => SensorProfile::Quantised,
            SensorsArg::Table1 => SensorProfile::Table1,
        }
    }
}

/// The analysis subcommands (flattened into [`crate::cli::Command`]).
#[derive(Debug, Subcommand)]
pub enum AnalysisCommand {
    /// Virtual identification: the paper's tests 1–5 on the twin, Table 3 recovered.
    Identify(identify::Args),
    /// Dynamic compliance θo/Text (1–200 Hz, SES on/off) and load rejection.
    Compliance(compliance::Args),
    /// Failure transient over the values of one parameter.
    Sweep(sweep::Args),
    /// Monitor-robustness Monte Carlo of random hardovers and nominal holds.
    Montecarlo(montecarlo::Args),
    /// Combine the JSON of `montecarlo --shard K/N` runs into the whole run's result.
    MontecarloMerge(merge::Args),
    /// Regenerate docs/report.md and its figures.
    Report(report::Args),
    /// Discrete linearisation of the closed loops: poles, gain and phase margins.
    Stability(stability::Args),
}

/// Runs an analysis subcommand.
pub fn run(cmd: &AnalysisCommand) -> Result<(), OfflineError> {
    match cmd {
        AnalysisCommand::Identify(a) => identify::run(a),
        AnalysisCommand::Compliance(a) => compliance::run(a),
        AnalysisCommand::Sweep(a) => sweep::run(a),
        AnalysisCommand::Montecarlo(a) => montecarlo::run(a),
        AnalysisCommand::MontecarloMerge(a) => merge::run(a),
        AnalysisCommand::Report(a) => report::run(a),
        AnalysisCommand::Stability(a) => stability::run(a),
    }
}
