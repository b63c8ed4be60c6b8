//! The offline analysis commands: thin wrappers that load the parameters,
//! call the pure scenario functions of `ema_model::scenarios`, and print,
//! write CSV and plot.

pub mod bench;
pub mod converge;
pub mod hold;
pub mod transient;

use crate::cli::{Common, OnOff, TransientArgs};
use crate::config::{self, Config, ConfigError};
use ema_model::params::{HardoverMode, ModelParams, ParamError};
use std::io::Write;
use thiserror::Error;

/// A failure of an offline command (exit code 2).
#[derive(Debug, Error)]
pub enum OfflineError {
    /// Configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A bad option value.
    #[error("option {option}: {reason}")]
    Option {
        /// The option.
        option: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// Model parameters refused.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// Writing an output.
    #[error("cannot write {path}: {source}")]
    Write {
        /// File.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// Plotting.
    #[error(transparent)]
    Plot(#[from] crate::plots::PlotError),
}

/// Loads the configuration of the common options.
pub fn load_config(c: &Common) -> Result<Config, OfflineError> {
    for w in c.ros_args_warnings()? {
        eprintln!("ema_twin: warning: {w}");
    }
    Ok(config::load(&c.sources()?)?)
}

fn finite(option: &'static str, v: f64) -> Result<f64, OfflineError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(OfflineError::Option {
            option,
            reason: format!("{v} is not finite"),
        })
    }
}

/// Applies the transient options to the parameters and validates them.
pub fn apply_transient_args(p: &mut ModelParams, a: &TransientArgs) -> Result<(), OfflineError> {
    if let Some(d) = a.damper {
        p.inverter.damper_fitted = d == OnOff::On;
    }
    if let Some(rd) = a.rd {
        p.inverter.r_d = finite("--rd", rd)?;
    }
    if let Some(t) = a.tstatic {
        p.load.static_torque = finite("--tstatic", t)?;
    }
    if let Some(v) = a.vq {
        p.scenario.vq_f = finite("--vq", v)?;
    }
    if let Some(v) = a.vd {
        p.scenario.vd_f = finite("--vd", v)?;
    }
    if let Some(seed) = a.fault_random {
        p.scenario.hardover = HardoverMode::Random;
        p.scenario.hardover_seed = seed;
    }
    if let Some(f) = &a.osm_filter {
        apply_osm_filter(p, f)?;
    }
    if let Some(t) = a.t_end {
        p.scenario.t_end = finite("--t-end", t)?;
    }
    if let Some(t) = a.settle {
        p.scenario.settle = finite("--settle", t)?;
    }
    p.validate()?;
    Ok(())
}

/// The monitor set of `--osm-filter` (`none`, `default`, a cut-off in Hz:
/// an `ema_model::params::OsmFilterChoice`; `default:W`, `sustained:E`,
/// `dcommand:V`: see `ema_analysis::sweep::keys::apply_osm_filter`).
pub fn apply_osm_filter(p: &mut ModelParams, f: &str) -> Result<(), OfflineError> {
    *p = ema_analysis::sweep::keys::apply_osm_filter(p, f).map_err(|e| OfflineError::Option {
        option: "--osm-filter",
        reason: e.to_string(),
    })?;
    Ok(())
}

/// Prints a JSON value (one object, one line) on stdout.
pub fn print_json(v: &serde_json::Value) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{v}");
}

/// Formats an optional figure with a unit and a scale (e.g. ms, mrad).
pub fn fmt_opt(v: Option<f64>, scale: f64, unit: &str) -> String {
    match v {
        Some(x) => format!("{:.3} {unit}", x * scale),
        None => "—".to_string(),
    }
}
