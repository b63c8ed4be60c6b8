//! The §7.3 failure transient: equilibrium at `scenario.theta_o` (+θomax)
//! under the static load plus the harmonics, hardover at `t_FI = 0`.
//!
//! With `scenario.settle = S > 0` the run starts from a *settled hold*: the
//! nominal loaded hold runs for `S` first, with the MON lane's monitors
//! running but their reaction inhibited; at `t_FI = S` the latches and
//! counters are cleared (the filters keep the state they have in service)
//! and the hardover is injected. Times and deviations are then reported
//! from `t_FI`, as for `S = 0`, which is exactly the static start.

use super::names::{self, MonitorName};
use super::{NoHook, Progress, SampleHook, TraceRow};
use crate::fault::{random_hardover, HardoverKind, HardoverRequest};
use crate::params::{HardoverMode, ModelParams, ParamError};
use crate::twin::Twin;
use serde::{Deserialize, Serialize};

/// Figures of one transient. Times from `t_FI = 0` [s]; deviation
/// `|θo − θo(t_FI)|` [rad]; speeds [rad/s]; currents [A] (true plant values).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransientResult {
    /// Fault detection time `t_FD` [s] (None: not detected by `t_end`).
    pub t_fd: Option<f64>,
    /// Brake engagement time `t_FC = t_FD + delay` [s].
    pub t_fc: Option<f64>,
    /// Monitor that confirmed first (docs/interface.md name).
    #[serde(deserialize_with = "names::monitor_opt")]
    pub first_monitor: Option<MonitorName>,
    /// Deviation at `t_FD` [rad].
    pub dev_at_fd: Option<f64>,
    /// Deviation at `t_FC` [rad].
    pub dev_at_fc: Option<f64>,
    /// Largest deviation over the run [rad].
    pub dev_max: f64,
    /// Peak |ωm| [rad/s].
    pub peak_omega_m: f64,
    /// Peak |iq| [A].
    pub peak_iq: f64,
    /// Peak dq vector magnitude |i| [A].
    pub peak_i: f64,
    /// Peak |id| [A].
    pub peak_id: f64,
    /// Output angle at `t_FI` [rad].
    pub theta_o0: f64,
    /// Holding current at `t_FI` [A].
    pub iq0: f64,
    /// Plant step h [s].
    pub h: f64,
    /// Hardover voltages used [V].
    pub vq_f: f64,
    /// Direct hardover voltage [V].
    pub vd_f: f64,
    /// Every monitor confirmed by `t_end`.
    #[serde(deserialize_with = "names::monitor_list")]
    pub confirmed: Vec<MonitorName>,
    /// Simulated duration [s].
    pub t_end: f64,
    /// Time history, one row per sample (when recorded).
    #[serde(skip)]
    pub trace: Vec<TraceRow>,
}

/// Runs the transient of `p.scenario` (`record`: keep the time history).
pub fn run_transient(
    p: &ModelParams,
    record: bool,
    progress: Progress<'_>,
) -> Result<TransientResult, ParamError> {
    run_transient_with(p, record, &mut NoHook, progress)
}

/// [`run_transient`] with a hook that sees (and may command) every sample.
pub fn run_transient_with(
    p: &ModelParams,
    record: bool,
    hook: &mut dyn SampleHook,
    progress: Progress<'_>,
) -> Result<TransientResult, ParamError> {
    let sc = &p.scenario;
    let vmax = p.inverter.v_dc;
    let hv = match sc.hardover {
        HardoverMode::Given => HardoverRequest {
            kind: HardoverKind::Given,
            vq: sc.vq_f,
            vd: sc.vd_f,
            seed: 0,
            delay: 0.0,
        },
        HardoverMode::Random => {
            let h = random_hardover(sc.hardover_seed, vmax);
            HardoverRequest {
                kind: HardoverKind::Given,
                vq: h.vq,
                vd: h.vd,
                seed: 0,
                delay: 0.0,
            }
        }
    };
    let mut twin = settled_twin(p)?;
    let t_fi = twin.time();
    twin.arm_fault(&hv).map_err(|e| ParamError::OutOfRange {
        key: "scenario.vq_f".into(),
        value: format!("{}/{}", hv.vq, hv.vd),
        expected: e.to_string(),
    })?;
    let n = (sc.t_end / p.sim.ts).round() as u64;
    let theta_o0 = twin.state().theta_o;
    let iq0 = twin.state().i.iq;
    let fc_samples = (p.brakes.engage_delay / p.sim.ts).round() as u64;

    let mut r = TransientResult {
        t_fd: None,
        t_fc: None,
        first_monitor: None,
        dev_at_fd: None,
        dev_at_fc: None,
        dev_max: 0.0,
        peak_omega_m: 0.0,
        peak_iq: 0.0,
        peak_i: 0.0,
        peak_id: 0.0,
        theta_o0,
        iq0,
        h: p.h(),
        vq_f: hv.vq,
        vd_f: hv.vd,
        confirmed: Vec::new(),
        t_end: n as f64 * p.sim.ts,
        trace: Vec::with_capacity(if record { n as usize + 1 } else { 0 }),
    };
    let every = (n / 100).max(1);
    for k in 0..=n {
        hook.before_sample(&mut twin);
        let s = *twin.step();
        hook.after_sample(&twin);
        let dev = (s.x.theta_o - theta_o0).abs();
        r.dev_max = r.dev_max.max(dev);
        r.peak_omega_m = r.peak_omega_m.max(s.x.omega_m.abs());
        r.peak_iq = r.peak_iq.max(s.x.i.iq.abs());
        r.peak_id = r.peak_id.max(s.x.i.id.abs());
        r.peak_i = r.peak_i.max(s.x.i.magnitude());
        if let Some(kfd) = twin.reaction().k_fd {
            if kfd == s.k {
                r.dev_at_fd = Some(dev);
            }
            if kfd + fc_samples == s.k {
                r.dev_at_fc = Some(dev);
            }
        }
        if record {
            let mut row = TraceRow::from_sample(&s, twin.monitors());
            row.t -= t_fi;
            r.trace.push(row);
        }
        if k % every == 0 {
            progress(k as f64 / n as f64);
        }
    }
    let re = twin.reaction();
    r.t_fd = re.t_fd.map(|t| t - t_fi);
    r.t_fc = re.t_fc.map(|t| t - t_fi);
    r.first_monitor = re.first.map(|m| m.name());
    r.confirmed = twin.monitors().confirmed_names();
    Ok(r)
}

/// The twin at the start of the transient: the equilibrium at
/// `scenario.theta_o`, after `scenario.settle` [s] of nominal hold with the
/// reaction inhibited and then the monitors' latches and counters cleared.
pub fn settled_twin(p: &ModelParams) -> Result<Twin, ParamError> {
    let mut twin = Twin::at(p.clone(), p.scenario.theta_o)?;
    let n = (p.scenario.settle / p.sim.ts).round() as u64;
    if n > 0 {
        twin.set_reaction_inhibited(true);
        for _ in 0..n {
            twin.step();
        }
        twin.clear_monitor_latches();
        twin.set_reaction_inhibited(false);
    }
    Ok(twin)
}
