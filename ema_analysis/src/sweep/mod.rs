//! Failure transient (docs/model-spec.md §7.3) over the values of one parameter.
//!
//! Every value gets its own copy of the base parameters with that one
//! parameter changed ([`keys::apply`]); all values are checked before any
//! transient runs, so a bad value refuses the whole sweep. The transients are
//! independent and run in parallel (rayon); the rows keep the order of the
//! values, and each row is bit-identical to `ema_twin transient` with the
//! same parameters.

pub mod keys;

use ema_model::scenarios::names::{self, MonitorName};
use ema_model::scenarios::{no_progress, run_transient, TransientResult};
use ema_model::{ModelParams, ParamError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

pub use keys::{KeyError, ParamKey};

/// Why a sweep is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SweepError {
    /// No values.
    #[error("the list of values is empty")]
    NoValues,
    /// Too many values.
    #[error("{0} values: at most {MAX_VALUES} per sweep")]
    TooManyValues(usize),
    /// Unknown parameter or refused value.
    #[error(transparent)]
    Key(#[from] KeyError),
    /// The model refused to run.
    #[error(transparent)]
    Param(#[from] ParamError),
}

/// Largest number of values in one sweep.
pub const MAX_VALUES: usize = 1000;

/// The transient figures of one value (the `ema_twin transient --json`
/// keys; times [s] from `t_FI = 0`, deviations [rad], speed [rad/s],
/// currents [A]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRow {
    /// The value as given.
    pub value: String,
    /// The value as a number, when it is one.
    pub x: Option<f64>,
    /// Detection time `t_FD`.
    pub t_fd: Option<f64>,
    /// Brake engagement `t_FC`.
    pub t_fc: Option<f64>,
    /// First confirmed monitor.
    #[serde(deserialize_with = "names::monitor_opt")]
    pub first_monitor: Option<MonitorName>,
    /// Deviation at `t_FD`.
    pub dev_at_fd: Option<f64>,
    /// Deviation at `t_FC`.
    pub dev_at_fc: Option<f64>,
    /// Largest deviation.
    pub dev_max: f64,
    /// Peak |ωm|.
    pub peak_omega_m: f64,
    /// Peak |iq|.
    pub peak_iq: f64,
    /// Peak |id|.
    pub peak_id: f64,
    /// Peak dq magnitude |i|.
    pub peak_i: f64,
    /// Hardover voltages [V].
    pub vq_f: f64,
    /// Direct hardover voltage [V].
    pub vd_f: f64,
}

impl SweepRow {
    fn new(value: &str, r: &TransientResult) -> Self {
        Self {
            value: value.to_string(),
            x: keys::numeric(value),
            t_fd: r.t_fd,
            t_fc: r.t_fc,
            first_monitor: r.first_monitor,
            dev_at_fd: r.dev_at_fd,
            dev_at_fc: r.dev_at_fc,
            dev_max: r.dev_max,
            peak_omega_m: r.peak_omega_m,
            peak_iq: r.peak_iq,
            peak_id: r.peak_id,
            peak_i: r.peak_i,
            vq_f: r.vq_f,
            vd_f: r.vd_f,
        }
    }
}

/// A sweep's result (`ema_twin sweep --json`; the report reads it back
/// whole).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepResult {
    /// The parameter as given.
    pub param: String,
    /// Its dotted key.
    pub key: String,
    /// One row per value, in the given order.
    pub rows: Vec<SweepRow>,
}

/// A sweep with its time histories (for plots).
#[derive(Debug, Clone)]
pub struct SweepRun {
    /// The figures.
    pub result: SweepResult,
    /// The transients, in the order of the rows (traces kept if recorded).
    pub transients: Vec<TransientResult>,
}

/// The parameter sets of a sweep, all validated: refuses an unknown
/// parameter, an empty list or any bad value before anything runs.
pub fn prepare(
    base: &ModelParams,
    param: &str,
    values: &[String],
) -> Result<(ParamKey, Vec<ModelParams>), SweepError> {
    let key = keys::resolve(base, param)?;
    if values.is_empty() {
        return Err(SweepError::NoValues);
    }
    if values.len() > MAX_VALUES {
        return Err(SweepError::TooManyValues(values.len()));
    }
    let sets = values
        .iter()
        .map(|v| keys::apply(base, &key, v))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((key, sets))
}

/// Splits a comma-separated list of values (`0,1.53,5`), trimming blanks;
/// an empty item is kept (and refused by [`prepare`]).
pub fn split_values(list: &str) -> Vec<String> {
    if list.trim().is_empty() {
        return Vec::new();
    }
    list.split(',').map(|s| s.trim().to_string()).collect()
}

/// Runs the sweep. `record` keeps the time histories; `progress(done,
/// total)` is called from the worker threads after each transient.
pub fn run_sweep(
    base: &ModelParams,
    param: &str,
    values: &[String],
    record: bool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<SweepRun, SweepError> {
    let (key, sets) = prepare(base, param, values)?;
    let done = AtomicUsize::new(0);
    let total = sets.len();
    let transients = sets
        .par_iter()
        .map(|p| {
            let r = run_transient(p, record, &mut no_progress);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            r
        })
        .collect::<Result<Vec<_>, _>>()?;
    let rows = values
        .iter()
        .zip(&transients)
        .map(|(v, r)| SweepRow::new(v, r))
        .collect();
    Ok(SweepRun {
        result: SweepResult {
            param: param.to_string(),
            key: key.key().to_string(),
            rows,
        },
        transients,
    })
}
