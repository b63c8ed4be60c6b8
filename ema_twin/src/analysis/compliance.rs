//! `ema_twin compliance`: dynamic compliance θo/Text (sine dwell on the
//! nonlinear twin, 1–200 Hz, SES on and off) and the Table 2 load
//! rejection (see `ema_analysis::compliance` for the method).

use crate::cli::Common;
use crate::offline::{load_config, print_json, OfflineError};
use crate::plots::{self, Panel, Series};
use crate::progress::Progress;
use ema_analysis::compliance::{run_compliance, ComplianceConfig, ComplianceResult};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Options of `compliance`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// Amplitude of the sinusoidal external torque [N m] (the model is
    /// nonlinear: friction and freeplay make the compliance amplitude-dependent).
    #[arg(long, value_name = "NM", default_value_t = 10.0)]
    pub amplitude: f64,
    /// Lowest frequency [Hz].
    #[arg(long, value_name = "HZ", default_value_t = 1.0)]
    pub f_min: f64,
    /// Highest frequency [Hz].
    #[arg(long, value_name = "HZ", default_value_t = 200.0)]
    pub f_max: f64,
    /// Log-spaced frequencies.
    #[arg(long, default_value_t = 40)]
    pub points: usize,
    /// Duration of the Table 2 load-rejection holds [s].
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub rejection_time: f64,
    /// Write the Bode plot (|C| and phase, SES on/off) as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
    /// Write the load-rejection time histories (SES on/off) as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub rejection_plot: Option<PathBuf>,
}

/// Runs `compliance`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    let cfg = load_config(&a.common)?;
    let c = ComplianceConfig {
        amplitude: a.amplitude,
        f_min: a.f_min,
        f_max: a.f_max,
        points: a.points,
        rejection_time: a.rejection_time,
        ..ComplianceConfig::default()
    };
    let opt = |e: ema_analysis::compliance::ComplianceError| OfflineError::Option {
        option: "compliance",
        reason: e.to_string(),
    };
    c.validate(&cfg.model).map_err(opt)?;
    let prog = Mutex::new(Progress::new("compliance"));
    let cb = |d: usize, t: usize| {
        if let Ok(mut p) = prog.lock() {
            p.set(d as f64 / t as f64);
        }
    };
    let r = run_compliance(&cfg.model, &c, &cb).map_err(opt);
    drop(prog);
    let r = r?;
    if let Some(p) = &a.plot {
        plot_bode(p, &r)?;
    }
    if let Some(p) = &a.rejection_plot {
        plot_rejection(p, &r)?;
    }
    if a.common.json {
        print_json(&serde_json::to_value(&r).expect("serialisable"));
    } else {
        print_summary(&r);
    }
    Ok(())
}

fn print_summary(r: &ComplianceResult) {
    println!(
        "dynamic compliance theta_o/Text at theta_o = {:.3} rad, Tstatic = {} N m, amplitude {} N m",
        r.theta_o, r.t_static, r.config.amplitude
    );
    println!(
        "  drivetrain alone: 1/ks = {:.4e} rad/(N m), sqrt(ks/Jo) = {:.1} Hz",
        r.drivetrain_compliance, r.drivetrain_mode_hz
    );
    for c in &r.curves {
        println!(
            "  SES {:3}: resonance {:.2} Hz, peak {:.4e} rad/(N m) ({:.2} x 1/ks); |C| at {} Hz = {:.4e}",
            if c.ses { "on" } else { "off" },
            c.resonance_hz,
            c.resonance_mag,
            c.resonance_mag / r.drivetrain_compliance,
            r.config.f_min,
            c.low_freq_mag
        );
    }
    for l in &r.rejection {
        println!(
            "  Table 2 hold {:.1} s, SES {:3}: rms error {:.4} mrad, max {:.4} mrad, confirmed: {}",
            l.t_end,
            if l.ses { "on" } else { "off" },
            l.rms_error * 1e3,
            l.max_error * 1e3,
            if l.confirmed.is_empty() {
                "none".into()
            } else {
                l.confirmed.join(", ")
            }
        );
    }
}

/// |C| normalised by the drivetrain compliance 1/ks (in dB, so 0 dB is the
/// drivetrain alone) and arg C against log frequency.
fn plot_bode(path: &Path, r: &ComplianceResult) -> Result<(), OfflineError> {
    // x = log10(f): a linear axis of log10 f (the shared log-x panel pads its
    // range linearly, which breaks a log axis).
    let xs: Vec<Vec<f64>> = r
        .curves
        .iter()
        .map(|c| c.points.iter().map(|p| p.f.log10()).collect())
        .collect();
    let mut mag = Vec::new();
    let mut ph = Vec::new();
    for (i, c) in r.curves.iter().enumerate() {
        let name = if c.ses { "SES on" } else { "SES off" };
        mag.push(Series {
            label: format!("{name} (peak {:.1} Hz)", c.resonance_hz),
            x: &xs[i],
            y: c.points
                .iter()
                .map(|p| 20.0 * (p.mag * r.k_s).log10())
                .collect(),
            color: i,
        });
        ph.push(Series {
            label: name.into(),
            x: &xs[i],
            y: c.points.iter().map(|p| p.phase_deg).collect(),
            color: i,
        });
    }
    let panels = vec![
        Panel {
            ylabel: "|C| ks(θo) [dB] (0 dB = 1/ks)".into(),
            series: mag,
            log_x: false,
        },
        Panel {
            ylabel: "arg C [deg]".into(),
            series: ph,
            log_x: false,
        },
    ];
    let title = format!(
        "Dynamic compliance θo/Text at θo={:.2} rad, Tstatic={} N·m, A={} N·m (1/ks={:.2e} rad/N·m)",
        r.theta_o, r.t_static, r.config.amplitude, r.drivetrain_compliance
    );
    plots::stacked(
        path,
        &title,
        "log10(f / 1 Hz)   (0 = 1 Hz, 1 = 10 Hz, 2 = 100 Hz)",
        &panels,
        &[],
    )?;
    Ok(())
}

fn plot_rejection(path: &Path, r: &ComplianceResult) -> Result<(), OfflineError> {
    let ts: Vec<Vec<f64>> = r.rejection.iter().map(|l| l.t.clone()).collect();
    let mut err = Vec::new();
    let mut iq = Vec::new();
    for (i, l) in r.rejection.iter().enumerate() {
        let name = if l.ses { "SES on" } else { "SES off" };
        err.push(Series {
            label: format!("{name} (rms {:.3} mrad)", l.rms_error * 1e3),
            x: &ts[i],
            y: l.error.iter().map(|e| e * 1e3).collect(),
            color: i,
        });
        iq.push(Series {
            label: name.into(),
            x: &ts[i],
            y: l.iq.clone(),
            color: i,
        });
    }
    let panels = vec![
        Panel {
            ylabel: "θo − θcmd [mrad]".into(),
            series: err,
            log_x: false,
        },
        Panel {
            ylabel: "iq [A]".into(),
            series: iq,
            log_x: false,
        },
    ];
    let title = format!(
        "Table 2 load rejection at θo={:.2} rad (static {} N·m + harmonics + random part)",
        r.theta_o, r.t_static
    );
    plots::stacked(path, &title, "t [s]", &panels, &[])?;
    Ok(())
}
