//! `ema_twin montecarlo N --seed S`: the monitor-robustness campaign
//! (`ema_analysis::montecarlo`), in parallel over the cores, optionally one
//! shard `--shard K/N` of it; `montecarlo-merge` combines shard JSONs.
//! The wall time and rate are printed on stderr (never in the JSON, which
//! must be identical however the campaign is split).

use super::SensorsArg;
use crate::cli::Common;
use crate::offline::{fmt_opt, load_config, OfflineError};
use crate::plots::{self, Panel, Series};
use crate::progress::Progress;
use ema_analysis::montecarlo::{run_campaign, Histogram, McConfig, McError, McResult, ShardSpec};
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

/// Options of `montecarlo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// Number of random-hardover transients.
    #[arg(value_name = "N")]
    pub n: u64,
    /// Campaign seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Run only the K-th of N disjoint parts (0 <= K < N).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// ± range of the Table 3 parameter perturbation [%].
    #[arg(long, value_name = "PCT", default_value_t = 10.0)]
    pub perturb: f64,
    /// Number of nominal holds (false-alarm check).
    #[arg(long, value_name = "M", default_value_t = 20)]
    pub holds: u64,
    /// Duration of each nominal hold [s].
    #[arg(long, value_name = "S", default_value_t = 10.0)]
    pub hold_time: f64,
    /// Simulated time of each transient after the fault [s].
    #[arg(long, value_name = "S", default_value_t = 0.3)]
    pub t_end: f64,
    /// Settled-hold pre-roll of each transient before the fault [s] (0: the
    /// static-equilibrium start).
    #[arg(long, value_name = "S", default_value_t = 1.0)]
    pub settle: f64,
    /// Sensor profile of the samples.
    #[arg(long, value_enum, default_value_t = SensorsArg::Table1)]
    pub sensors: SensorsArg,
    /// Monitor-set variants compared (none = the paper's six, default = the
    /// project's set, a cut-off in Hz = the six with the OSM low-passed,
    /// default:W = the default set with runaway speed W rad/s, sustained:E =
    /// the default set with sustained-deviation threshold E rad [A23],
    /// dcommand:V = the default set with d-axis command threshold V volts
    /// [A24]).
    #[arg(long, value_name = "V1,V2", default_value = "none,default")]
    pub osm_variants: String,
    /// Histogram bins.
    #[arg(long, default_value_t = 30)]
    pub bins: usize,
    /// Write the histograms of t_FD and dev max as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<std::path::PathBuf>,
}

/// `McError` as a command error.
pub fn mc_err(e: McError) -> OfflineError {
    OfflineError::Option {
        option: "montecarlo",
        reason: e.to_string(),
    }
}

/// Runs `montecarlo`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    let cfg = load_config(&a.common)?;
    let shard = match &a.shard {
        Some(s) => ShardSpec::parse(s).map_err(mc_err)?,
        None => ShardSpec::WHOLE,
    };
    let mc = McConfig {
        n: a.n,
        seed: a.seed,
        perturb_pct: a.perturb,
        holds: a.holds,
        hold_time: a.hold_time,
        t_end: a.t_end,
        settle: a.settle,
        sensors: a.sensors.into(),
        osm_variants: a
            .osm_variants
            .split(',')
            .map(|s| s.trim().to_string())
            .collect(),
        bins: a.bins,
    };
    mc.validate(&cfg.model).map_err(mc_err)?;
    let t0 = Instant::now();
    let prog = Mutex::new(Progress::new("montecarlo"));
    let cb = |d: u64, t: u64| {
        if let Ok(mut g) = prog.lock() {
            g.set(d as f64 / t.max(1) as f64);
        }
    };
    let r = run_campaign(&cfg.model, &mc, shard, &cb).map_err(mc_err);
    drop(prog);
    let r = r?;
    let wall = t0.elapsed().as_secs_f64();
    let nt = r.transients.len() * mc.osm_variants.len();
    eprintln!(
        "montecarlo: shard {}/{}: {} transients and {} holds ({} OSM variants) in {:.2} s wall on {} threads: {:.0} transients/s, 1000 transients (one variant, without holds) take {:.2} s at this rate",
        r.shard.k,
        r.shard.n,
        r.transients.len(),
        r.holds.len(),
        mc.osm_variants.len(),
        wall,
        rayon::current_num_threads(),
        nt as f64 / wall,
        1000.0 * wall / nt.max(1) as f64 * transient_share(&mc, &r)
    );
    finish(&r, a.common.json, a.plot.as_deref())
}

/// Fraction of the work that was transients (by simulated control periods).
fn transient_share(mc: &McConfig, r: &McResult) -> f64 {
    let t = r.transients.len() as f64 * (mc.t_end + mc.settle + 1e-4);
    let h = r.holds.len() as f64 * mc.hold_time;
    if t + h > 0.0 {
        t / (t + h)
    } else {
        1.0
    }
}

/// Prints (JSON or summary) and plots a campaign result.
pub fn finish(r: &McResult, json: bool, plot_path: Option<&Path>) -> Result<(), OfflineError> {
    if let Some(p) = plot_path {
        plot(p, r)?;
    }
    if json {
        println!("{}", r.to_json());
    } else {
        print_summary(r);
    }
    Ok(())
}

fn print_summary(r: &McResult) {
    let c = &r.campaign.config;
    println!(
        "monitor-robustness Monte Carlo: {} transients, {} holds x {} s, seed {}, perturbation ±{} %, sensors {:?}, shard {}/{}",
        c.n, c.holds, c.hold_time, c.seed, c.perturb_pct, c.sensors, r.shard.k, r.shard.n
    );
    for v in &r.summary {
        println!("  OSM {}:", v.osm);
        println!(
            "    detected {}/{}  missed {} (hazardous, dev max > {:.1} mrad: {})  first monitor: {:?}",
            v.detected,
            v.transients,
            v.missed,
            r.campaign.hazard_threshold * 1e3,
            v.missed_hazardous,
            v.first_monitor
        );
        if let Some(s) = &v.t_fd {
            println!(
                "    t_FD [ms]      p5 {:.2}  p50 {:.2}  p95 {:.2}  p99 {:.2}  max {:.2}",
                s.p05 * 1e3,
                s.p50 * 1e3,
                s.p95 * 1e3,
                s.p99 * 1e3,
                s.max * 1e3
            );
        }
        if let Some(s) = &v.dev_max {
            println!(
                "    dev max [mrad] p5 {:.2}  p50 {:.2}  p95 {:.2}  p99 {:.2}  max {:.2}",
                s.p05 * 1e3,
                s.p50 * 1e3,
                s.p95 * 1e3,
                s.p99 * 1e3,
                s.max * 1e3
            );
        }
        println!(
            "    false alarms {}/{} holds ({:.0} s nominal){}  first at {}",
            v.false_alarms,
            v.holds,
            v.hold_time_total,
            if v.false_alarm_monitors.is_empty() {
                String::new()
            } else {
                format!(" {:?}", v.false_alarm_monitors)
            },
            fmt_opt(v.t_first_alarm.as_ref().map(|s| s.min), 1.0, "s (earliest)")
        );
    }
}

fn step_curve(h: &Histogram, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let e = h.edges();
    let (mut x, mut y) = (vec![e[0] * scale], vec![0.0]);
    for (i, &c) in h.counts.iter().enumerate() {
        x.push(e[i] * scale);
        y.push(c as f64);
        x.push(e[i + 1] * scale);
        y.push(c as f64);
    }
    x.push(e[e.len() - 1] * scale);
    y.push(0.0);
    (x, y)
}

/// Histograms of t_FD and of the largest deviation, one outline per OSM
/// variant; the dev-max histogram goes to `<stem>_dev.png`.
fn plot(path: &Path, r: &McResult) -> Result<(), OfflineError> {
    let c = &r.campaign.config;
    let tf: Vec<(Vec<f64>, Vec<f64>)> = r
        .summary
        .iter()
        .map(|v| step_curve(&v.hist_t_fd, 1e3))
        .collect();
    let dv: Vec<(Vec<f64>, Vec<f64>)> = r
        .summary
        .iter()
        .map(|v| step_curve(&v.hist_dev_max, 1e3))
        .collect();
    let label = |v: &ema_analysis::montecarlo::VariantSummary,
                 s: Option<&ema_analysis::montecarlo::Stats>,
                 unit: &str| {
        let f = |x: Option<f64>| {
            x.map(|x| format!("{:.1} {unit}", x * 1e3))
                .unwrap_or("—".into())
        };
        format!(
            "OSM {} (p50 {}, p95 {}, missed {})",
            v.osm,
            f(s.map(|s| s.p50)),
            f(s.map(|s| s.p95)),
            v.missed
        )
    };
    let t_series = r
        .summary
        .iter()
        .enumerate()
        .map(|(i, v)| Series {
            label: label(v, v.t_fd.as_ref(), "ms"),
            x: &tf[i].0,
            y: tf[i].1.clone(),
            color: i,
        })
        .collect();
    let d_series = r
        .summary
        .iter()
        .enumerate()
        .map(|(i, v)| Series {
            label: label(v, v.dev_max.as_ref(), "mrad"),
            x: &dv[i].0,
            y: dv[i].1.clone(),
            color: i,
        })
        .collect();
    let head = format!(
        "{} random hardovers, ±{} % Table 3, sensors {:?}, seed {}",
        c.n, c.perturb_pct, c.sensors, c.seed
    );
    plots::stacked(
        path,
        &format!("t_FD distribution: {head}"),
        "t_FD [ms]",
        &[Panel {
            ylabel: "count".into(),
            series: t_series,
            log_x: false,
        }],
        &[],
    )?;
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("montecarlo");
    plots::stacked(
        &path.with_file_name(format!("{stem}_dev.png")),
        &format!("Largest deviation: {head}"),
        "dev max [mrad]",
        &[Panel {
            ylabel: "count".into(),
            series: d_series,
            log_x: false,
        }],
        &[],
    )?;
    Ok(())
}
