//! Nominal hold at `scenario.theta_o` under load: the steady-state check of
//! §8 (`static`) and the false-alarm check of §6.1 (`table2`).

use super::names::{self, MonitorName};
use super::{NoHook, Progress, SampleHook};
use crate::params::{ModelParams, ParamError};
use crate::twin::Twin;
use serde::{Deserialize, Serialize};

/// Which loads act during the hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HoldLoads {
    /// The static load only.
    Static,
    /// Static + harmonics + the random part (full Table 2).
    Table2,
}

/// A load step during a hold: `torque` [N·m] added to the load from
/// `at` [s] on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadStep {
    /// Step time [s].
    pub at: f64,
    /// Added torque [N·m] (positive toward +θ).
    pub torque: f64,
}

/// Figures of a hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldResult {
    /// Mean true iq over the hold [A].
    pub iq_mean: f64,
    /// Expected `Tstatic/(τg kt)` magnitude with the sign of the hold [A].
    pub iq_expected: f64,
    /// Largest |θo − θcmd| [rad].
    pub pos_err_max: f64,
    /// |θo − θcmd| at the end [rad].
    pub pos_err_end: f64,
    /// Monitors confirmed during the hold (must be empty).
    #[serde(deserialize_with = "names::monitor_list")]
    pub confirmed: Vec<MonitorName>,
    /// Time of the first confirmation [s], if any.
    pub t_fd: Option<f64>,
    /// Held angle [rad].
    pub theta_o: f64,
    /// Static load [N·m].
    pub t_static: f64,
    /// Duration [s].
    pub t_end: f64,
    /// Largest filtered OSM value seen [rad/s].
    pub osm_value_max: f64,
    /// The load step applied, if any.
    pub load_step: Option<LoadStep>,
}

/// Runs a hold of `t_end` [s] with `loads`.
pub fn run_hold(
    p: &ModelParams,
    loads: HoldLoads,
    t_end: f64,
    load_step: Option<LoadStep>,
    progress: Progress<'_>,
) -> Result<HoldResult, ParamError> {
    run_hold_with(p, loads, t_end, load_step, &mut NoHook, progress)
}

/// [`run_hold`] with a hook that sees (and may command) every sample; the
/// position error is then measured against the flap command in force.
pub fn run_hold_with(
    p: &ModelParams,
    loads: HoldLoads,
    t_end: f64,
    load_step: Option<LoadStep>,
    hook: &mut dyn SampleHook,
    progress: Progress<'_>,
) -> Result<HoldResult, ParamError> {
    if let Some(st) = load_step {
        if !(st.at.is_finite() && st.at >= 0.0 && st.torque.is_finite()) {
            return Err(ParamError::OutOfRange {
                key: "load_step".into(),
                value: format!("{} N·m at {} s", st.torque, st.at),
                expected: "finite torque at a finite time >= 0".into(),
            });
        }
    }
    let mut p = p.clone();
    match loads {
        HoldLoads::Static => {
            p.load.harmonics_enabled = false;
            p.load.random_enabled = false;
        }
        HoldLoads::Table2 => {
            p.load.harmonics_enabled = true;
            p.load.random_enabled = true;
        }
    }
    if !(t_end.is_finite() && t_end > 0.0 && t_end <= 3600.0) {
        return Err(ParamError::OutOfRange {
            key: "t_end".into(),
            value: t_end.to_string(),
            expected: "must be in (0, 3600] s".into(),
        });
    }
    let theta = p.scenario.theta_o;
    let mut twin = Twin::at(p.clone(), theta)?;
    let n = (t_end / p.sim.ts).round() as u64;
    let (mut sum_iq, mut err_max, mut err_end, mut osm_max) = (0.0, 0.0f64, 0.0, 0.0f64);
    let every = (n / 200).max(1);
    let k_step = load_step.map(|st| (st.at / p.sim.ts).round() as u64);
    for k in 0..n {
        if Some(k) == k_step {
            let st = load_step.expect("k_step implies a step");
            twin.set_load_extra(st.torque)
                .map_err(|e| ParamError::OutOfRange {
                    key: "load_step".into(),
                    value: st.torque.to_string(),
                    expected: e.to_string(),
                })?;
        }
        hook.before_sample(&mut twin);
        let s = *twin.step();
        hook.after_sample(&twin);
        sum_iq += s.x.i.iq;
        err_end = (s.x.theta_o - twin.flap_cmd()).abs();
        err_max = err_max.max(err_end);
        osm_max = osm_max.max(twin.monitors().states()[0].value);
        if k % every == 0 {
            progress(k as f64 / n as f64);
        }
    }
    Ok(HoldResult {
        iq_mean: sum_iq / n as f64,
        iq_expected: -p.load.static_torque / (p.drivetrain.tau_g * p.kt()),
        pos_err_max: err_max,
        pos_err_end: err_end,
        confirmed: twin.monitors().confirmed_names(),
        t_fd: twin.reaction().t_fd,
        theta_o: theta,
        t_static: p.load.static_torque,
        t_end: n as f64 * p.sim.ts,
        osm_value_max: osm_max,
        load_step,
    })
}
