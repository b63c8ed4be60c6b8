//! Dynamic compliance of the output `C(jω) = θo/Text` and the Table 2
//! load rejection (docs/model-spec.md §7.2), on the nonlinear twin.
//!
//! **Method (sine dwell).** The twin starts from its static equilibrium at
//! `scenario.theta_o` (+θomax) under the static load only (harmonics and
//! random part off), commanded to stay there. An extra output torque
//! `A sin(ω t_k)` is applied through [`Twin::set_load_extra`], held over each
//! control period (zero-order hold). After a settling time of
//! `max(settle_cycles/f, settle_min)` the true output angle `θo(t_k)` is
//! fitted over an integer number of periods (at least `measure_cycles` and
//! `measure_min` seconds) by least squares on `{sin ωt, cos ωt, 1}`:
//! `θo ≈ a sin ωt + b cos ωt + c`. The fundamental of the held torque is
//! `A sinc(ωTs/2) e^{−jωTs/2}` (sin-phasor), so
//!
//! ```text
//! C(jω) = (a + j b) / (A sinc(ωTs/2) e^{−jωTs/2})      [rad/(N·m)]
//! ```
//!
//! The fit rejects the mean (the static deflection), the harmonics of the
//! response and anything not at ω. The amplitude matters because the model
//! is nonlinear: below ~`Tsfo` the output friction `Tsfo sat(ωo/ωsfo)`
//! behaves as a 500 N·m·s/rad damper, and a dynamic shaft torque beyond the
//! static preload would cross the freeplay. The default 10 N·m (between the
//! 3 and 15 N·m lines of Table 2) keeps the shaft torque preloaded
//! (|ΔTs| ≪ 100 N·m except at the resonance) and the Coulomb friction at a
//! few per cent of the excitation. The resonance is the grid maximum of
//! `|C|`, refined on a finer grid between its neighbours.
//!
//! Reference values: `1/ks(θo)` (the drivetrain alone, which the curve
//! approaches between the position-loop bandwidth and the resonance) and
//! `sqrt(ks/Jo)` (the drivetrain mode with the motor side held).

use ema_model::scenarios::names::{self, MonitorName};
use ema_model::twin::Twin;
use ema_model::{ModelParams, ParamError};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

/// Why a compliance computation is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ComplianceError {
    /// A bad option.
    #[error("{what} = {value}: {reason}")]
    Option {
        /// Which setting.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The valid range.
        reason: &'static str,
    },
    /// The model refused.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The twin refused the load.
    #[error("load refused: {0}")]
    Load(String),
}

/// Settings of the sine dwell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplianceConfig {
    /// Lowest frequency [Hz].
    pub f_min: f64,
    /// Highest frequency [Hz].
    pub f_max: f64,
    /// Log-spaced frequencies of the grid.
    pub points: usize,
    /// Torque amplitude `A` [N·m].
    pub amplitude: f64,
    /// Settling periods before the fit.
    pub settle_cycles: f64,
    /// Minimum settling time [s].
    pub settle_min: f64,
    /// Periods fitted (at least).
    pub measure_cycles: f64,
    /// Minimum fitted time [s].
    pub measure_min: f64,
    /// Extra frequencies evaluated around the grid maximum.
    pub refine: usize,
    /// Duration of each load-rejection hold [s].
    pub rejection_time: f64,
}

impl Default for ComplianceConfig {
    fn default() -> Self {
        Self {
            f_min: 1.0,
            f_max: 200.0,
            points: 40,
            amplitude: 10.0,
            settle_cycles: 5.0,
            settle_min: 0.5,
            measure_cycles: 10.0,
            measure_min: 0.5,
            refine: 10,
            rejection_time: 2.0,
        }
    }
}

impl ComplianceConfig {
    /// Checks the ranges.
    pub fn validate(&self, p: &ModelParams) -> Result<(), ComplianceError> {
        let nyq = 0.5 / p.sim.ts;
        let bad = |what, value, reason| {
            Err(ComplianceError::Option {
                what,
                value,
                reason,
            })
        };
        if !(self.f_min.is_finite() && self.f_min > 0.0) {
            return bad("f_min", self.f_min, "must be finite and > 0 Hz");
        }
        if !(self.f_max.is_finite() && self.f_max > self.f_min && self.f_max < 0.1 * nyq) {
            return bad(
                "f_max",
                self.f_max,
                "must be above f_min and below a tenth of the Nyquist rate",
            );
        }
        if !(2..=1000).contains(&self.points) {
            return bad("points", self.points as f64, "must be in 2..=1000");
        }
        let lim = p.load.extra_max;
        if !(self.amplitude.is_finite() && self.amplitude > 0.0 && self.amplitude <= lim) {
            return bad(
                "amplitude",
                self.amplitude,
                "must be finite, > 0 and <= load.extra_max",
            );
        }
        for (what, v) in [
            ("settle_cycles", self.settle_cycles),
            ("settle_min", self.settle_min),
        ] {
            if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
                return bad(what, v, "must be in [0, 1000]");
            }
        }
        for (what, v) in [
            ("measure_cycles", self.measure_cycles),
            ("measure_min", self.measure_min),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1000.0) {
                return bad(what, v, "must be in (0, 1000]");
            }
        }
        if self.refine > 100 {
            return bad("refine", self.refine as f64, "must be <= 100");
        }
        if !(self.rejection_time.is_finite()
            && self.rejection_time > 0.0
            && self.rejection_time <= 600.0)
        {
            return bad(
                "rejection_time",
                self.rejection_time,
                "must be in (0, 600] s",
            );
        }
        Ok(())
    }

    /// The log-spaced grid [Hz].
    pub fn grid(&self) -> Vec<f64> {
        log_space(self.f_min, self.f_max, self.points)
    }
}

fn log_space(a: f64, b: f64, n: usize) -> Vec<f64> {
    let (la, lb) = (a.ln(), b.ln());
    (0..n)
        .map(|i| (la + (lb - la) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// One frequency of the compliance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodePoint {
    /// Frequency [Hz].
    pub f: f64,
    /// |C| [rad/(N·m)].
    pub mag: f64,
    /// arg C [deg] (0: the output moves with the load).
    pub phase_deg: f64,
    /// Re C [rad/(N·m)].
    pub re: f64,
    /// Im C [rad/(N·m)].
    pub im: f64,
    /// Amplitude of the output motion at this frequency [rad].
    pub theta_amplitude: f64,
}

/// One compliance curve (SES on or off).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplianceCurve {
    /// SES enabled.
    pub ses: bool,
    /// Points, ascending in frequency (grid and refinement).
    pub points: Vec<BodePoint>,
    /// Frequency of the largest |C| [Hz].
    pub resonance_hz: f64,
    /// The largest |C| [rad/(N·m)].
    pub resonance_mag: f64,
    /// |C| at the lowest frequency [rad/(N·m)].
    pub low_freq_mag: f64,
}

/// A Table 2 hold (static + harmonics + random part), SES on or off.
/// Read back from JSON, the time histories are empty (not serialised).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadRejection {
    /// SES enabled.
    pub ses: bool,
    /// Duration [s].
    pub t_end: f64,
    /// RMS of θo − θcmd [rad].
    pub rms_error: f64,
    /// Largest |θo − θcmd| [rad].
    pub max_error: f64,
    /// Monitors confirmed during the hold.
    #[serde(deserialize_with = "names::monitor_list")]
    pub confirmed: Vec<MonitorName>,
    /// Sample times [s] (not serialised).
    #[serde(skip)]
    pub t: Vec<f64>,
    /// θo − θcmd [rad] per sample (not serialised).
    #[serde(skip)]
    pub error: Vec<f64>,
    /// True iq [A] per sample (not serialised).
    #[serde(skip)]
    pub iq: Vec<f64>,
}

/// The whole analysis (`ema_twin compliance --json`; the report reads it
/// back whole).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComplianceResult {
    /// The settings.
    pub config: ComplianceConfig,
    /// Held output angle [rad].
    pub theta_o: f64,
    /// Static load [N·m].
    pub t_static: f64,
    /// Drivetrain stiffness there `ks(θo)` [N·m/rad].
    pub k_s: f64,
    /// `1/ks(θo)` [rad/(N·m)].
    pub drivetrain_compliance: f64,
    /// `sqrt(ks/Jo)/2π` [Hz].
    pub drivetrain_mode_hz: f64,
    /// SES on, then off.
    pub curves: Vec<ComplianceCurve>,
    /// SES on, then off.
    pub rejection: Vec<LoadRejection>,
}

fn with_ses(p: &ModelParams, ses: bool) -> ModelParams {
    let mut q = p.clone();
    q.ses.enabled = ses;
    q
}

/// Compliance at one frequency `f` [Hz] (sine dwell, see the module doc).
pub fn dwell(
    p: &ModelParams,
    f: f64,
    cfg: &ComplianceConfig,
) -> Result<BodePoint, ComplianceError> {
    let mut q = p.clone();
    q.load.harmonics_enabled = false;
    q.load.random_enabled = false;
    let ts = q.sim.ts;
    let theta = q.scenario.theta_o;
    let mut twin = Twin::at(q, theta)?;
    let w = 2.0 * PI * f;
    let n_settle = ((cfg.settle_cycles / f).max(cfg.settle_min) / ts).ceil() as u64;
    let cycles = cfg.measure_cycles.max(cfg.measure_min * f).ceil();
    let n_meas = ((cycles / f) / ts).round().max(3.0) as u64;
    let mut ata = Matrix3::<f64>::zeros();
    let mut aty = Vector3::<f64>::zeros();
    for k in 0..n_settle + n_meas {
        let t = k as f64 * ts;
        twin.set_load_extra(cfg.amplitude * (w * t).sin())
            .map_err(|e| ComplianceError::Load(e.to_string()))?;
        let s = twin.step();
        if k >= n_settle {
            let (sn, cs) = (w * t).sin_cos();
            let row = Vector3::new(sn, cs, 1.0);
            ata += row * row.transpose();
            aty += row * s.x.theta_o;
        }
    }
    let coef = ata.lu().solve(&aty).ok_or(ComplianceError::Option {
        what: "frequency",
        value: f,
        reason: "singular fit (too few samples)",
    })?;
    let (a, b) = (coef[0], coef[1]);
    // Fundamental of the held input: A sinc(x) e^{-jx}, x = ωTs/2.
    let x = 0.5 * w * ts;
    let u_mag = cfg.amplitude * x.sin() / x;
    let (u_re, u_im) = (u_mag * x.cos(), -u_mag * x.sin());
    let den = u_re * u_re + u_im * u_im;
    let re = (a * u_re + b * u_im) / den;
    let im = (b * u_re - a * u_im) / den;
    Ok(BodePoint {
        f,
        mag: re.hypot(im),
        phase_deg: im.atan2(re).to_degrees(),
        re,
        im,
        theta_amplitude: a.hypot(b),
    })
}

/// A Table 2 hold of `t_end` [s] with the time history.
pub fn load_rejection(p: &ModelParams, t_end: f64) -> Result<LoadRejection, ComplianceError> {
    let mut q = p.clone();
    q.load.harmonics_enabled = true;
    q.load.random_enabled = true;
    let theta = q.scenario.theta_o;
    let n = (t_end / q.sim.ts).round() as usize;
    let ses = q.ses.enabled;
    let mut twin = Twin::at(q, theta)?;
    let (mut t, mut error, mut iq) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    let (mut sum2, mut max) = (0.0, 0.0f64);
    for _ in 0..n {
        let s = twin.step();
        let e = s.x.theta_o - theta;
        sum2 += e * e;
        max = max.max(e.abs());
        t.push(s.t);
        error.push(e);
        iq.push(s.x.i.iq);
    }
    Ok(LoadRejection {
        ses,
        t_end: n as f64 * twin.params().sim.ts,
        rms_error: (sum2 / n.max(1) as f64).sqrt(),
        max_error: max,
        confirmed: twin.monitors().confirmed_names(),
        t,
        error,
        iq,
    })
}

fn curve(ses: bool, mut points: Vec<BodePoint>) -> ComplianceCurve {
    points.sort_by(|a, b| a.f.total_cmp(&b.f));
    let peak = points
        .iter()
        .copied()
        .fold(None::<BodePoint>, |m, x| match m {
            Some(m) if m.mag >= x.mag => Some(m),
            _ => Some(x),
        })
        .expect("at least two points");
    ComplianceCurve {
        ses,
        low_freq_mag: points[0].mag,
        resonance_hz: peak.f,
        resonance_mag: peak.mag,
        points,
    }
}

/// Runs the analysis (SES on and off). `progress(done, total)` is called
/// from the worker threads after each dwell or hold.
pub fn run_compliance(
    p: &ModelParams,
    cfg: &ComplianceConfig,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ComplianceResult, ComplianceError> {
    p.validate()?;
    cfg.validate(p)?;
    let grid = cfg.grid();
    let total = 2 * (grid.len() + cfg.refine + 1);
    let done = AtomicUsize::new(0);
    let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    let jobs: Vec<(bool, f64)> = [true, false]
        .iter()
        .flat_map(|&s| grid.iter().map(move |&f| (s, f)))
        .collect();
    let coarse = jobs
        .par_iter()
        .map(|&(s, f)| {
            let r = dwell(&with_ses(p, s), f, cfg);
            tick();
            r
        })
        .collect::<Result<Vec<_>, _>>()?;
    let n = grid.len();
    let mut refine_jobs = Vec::new();
    for (ci, ses) in [true, false].iter().enumerate() {
        let pts = &coarse[ci * n..(ci + 1) * n];
        let imax = (0..n).fold(0, |m, i| if pts[i].mag > pts[m].mag { i } else { m });
        let lo = grid[imax.saturating_sub(1)];
        let hi = grid[(imax + 1).min(n - 1)];
        if cfg.refine > 0 && hi > lo {
            let fine = log_space(lo, hi, cfg.refine + 2);
            for &f in &fine[1..fine.len() - 1] {
                if !grid.contains(&f) {
                    refine_jobs.push((*ses, f));
                }
            }
        }
    }
    let fine = refine_jobs
        .par_iter()
        .map(|&(s, f)| {
            let r = dwell(&with_ses(p, s), f, cfg);
            tick();
            r
        })
        .collect::<Result<Vec<_>, _>>()?;
    let rejection = [true, false]
        .par_iter()
        .map(|&s| {
            let r = load_rejection(&with_ses(p, s), cfg.rejection_time);
            tick();
            r
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut curves = Vec::new();
    for (ci, ses) in [true, false].iter().enumerate() {
        let mut pts = coarse[ci * n..(ci + 1) * n].to_vec();
        pts.extend(
            refine_jobs
                .iter()
                .zip(&fine)
                .filter(|((s, _), _)| s == ses)
                .map(|(_, b)| *b),
        );
        curves.push(curve(*ses, pts));
    }
    let theta = p.scenario.theta_o;
    let k_s = p.k_s(theta);
    Ok(ComplianceResult {
        config: cfg.clone(),
        theta_o: theta,
        t_static: p.load.static_torque,
        k_s,
        drivetrain_compliance: 1.0 / k_s,
        drivetrain_mode_hz: (k_s / p.drivetrain.j_o).sqrt() / (2.0 * PI),
        curves,
        rejection,
    })
}
