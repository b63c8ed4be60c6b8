//! `ema_twin identify`: the paper's identification tests 1–5 (§2.3) and
//! our test 6 (output friction at constant speed) run on the twin's plant
//! and sensors, and Table 3 recovered from the sampled
//! data by the estimators of `ema_analysis::identify` — or the same
//! estimators on recorded bags (`--bag`), e.g. of real hardware.
//!
//! Output: a table of configured ("true"), identified and relative error
//! per parameter, or with `--json` one object
//! `{"parameters": [{"name", "true", "identified", "rel_error", "test"}, ...], ...}`
//! (`ema_analysis::identify::IdentifyResult`; with `--seeds`,
//! `SeedsResult`).

#[path = "identify/bag.rs"]
mod bag;

use super::SensorsArg;
use crate::cli::Common;
use crate::offline::OfflineError;
use crate::offline::{load_config, print_json};
use crate::plots::{self, Panel, Series as PlotSeries};
use crate::progress::Progress;
use ema_analysis::identify::{
    comparison::unit, comparison::SPREAD_BAND, fitted::fitted, identify, identify_seeds,
    run_campaign, table, Design, Identified, IdentifyResult, ParamRow, SeedsResult, Series,
};
use ema_model::params::{ModelParams, SensorProfile};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Options of `identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// Sensor errors of the virtual tests [default: ideal, or the
    /// `sensors.profile` of -p / --params when given; a -p that disagrees is refused].
    #[arg(long, value_enum)]
    pub sensors: Option<SensorsArg>,
    /// Run the virtual campaign once per seed (`sim.seed`: the sensors'
    /// error draws), e.g. `1-5` or `1,3,7`, and print each parameter's spread.
    #[arg(long, value_name = "LIST", conflicts_with_all = ["bag", "write_bag", "plot"])]
    pub seeds: Option<String>,
    /// Identify from a rosbag2 bag (or a directory of bags, one per test
    /// run) holding /joint_states and /ema/currents, instead of the virtual tests.
    #[arg(long, value_name = "BAG")]
    pub bag: Option<PathBuf>,
    /// The test (1-6) a bag holds, for bags whose metadata does not say.
    #[arg(long, value_name = "N", requires = "bag")]
    pub test: Option<u8>,
    /// Also write each virtual test run as a bag DIR/<run>/ (e.g. DIR/test4).
    #[arg(long, value_name = "DIR", conflicts_with = "bag")]
    pub write_bag: Option<PathBuf>,
    /// Write a PNG of measured against fitted for each test.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,
}

/// Runs `identify`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    let cfg = load_config(&a.common)?;
    let mut p = cfg.model;
    if a.bag.is_some() && a.sensors.is_some() {
        return Err(OfflineError::Option {
            option: "--sensors",
            reason: "applies to the virtual tests, not to --bag data".into(),
        });
    }
    if let Some(t) = a.test {
        if !(1..=6).contains(&t) {
            return Err(OfflineError::Option {
                option: "--test",
                reason: format!("{t} is not a test number 1-6"),
            });
        }
    }
    p.sensors.profile = sensor_profile(a, &p)?;
    p.validate()?;
    if let Some(list) = &a.seeds {
        let seeds = parse_seeds(list)?;
        return run_seeds(a, &p, &seeds);
    }
    let (series, source) = match &a.bag {
        Some(path) => (bag::read(path, a.test)?, format!("bag {}", path.display())),
        None => {
            let prog = Mutex::new(Progress::new("identify"));
            let s = run_campaign(&p, &|f| {
                if let Ok(mut g) = prog.lock() {
                    g.set(f);
                }
            })
            .map_err(analysis_err)?;
            (s, "virtual tests".to_string())
        }
    };
    if let Some(dir) = &a.write_bag {
        bag::write(dir, &series)?;
    }
    let id = identify(&series, &p).map_err(analysis_err)?;
    let rows = table(&id, &p);
    if let Some(path) = &a.plot {
        plot(path, &series, &id, &p)?;
    }
    let sensors = match &a.bag {
        Some(_) => "recorded",
        None => profile_name(p.sensors.profile),
    };
    if a.common.json {
        let r = IdentifyResult::new(rows, &id, sensors, &source, &series, notes(&series));
        print_json(&serde_json::to_value(&r).expect("serialisable"));
    } else {
        print_table(&rows, &id, sensors, &source);
        for n in notes(&series) {
            println!("  note: {n}");
        }
    }
    Ok(())
}

/// The JSON / printed name of a sensor profile (as `--sensors` spells it).
fn profile_name(p: SensorProfile) -> &'static str {
    match p {
        SensorProfile::Ideal => "ideal",
        SensorProfile::Quantised => "quantised",
        SensorProfile::Table1 => "table1",
    }
}

/// The sensor profile of the virtual tests: `--sensors`; else a
/// `-p sensors.profile=` override or the `--params` file's
/// `sensors.profile` (already in `p`); else ideal. A `-p sensors.profile`
/// that disagrees with `--sensors` is refused, and so is any `-p sensors.*`
/// the chosen profile (or `--bag` data) would ignore, never dropped
/// silently.
fn sensor_profile(a: &Args, p: &ModelParams) -> Result<SensorProfile, OfflineError> {
    let sources = a.common.sources()?;
    let keys: Vec<String> = sources
        .overrides
        .iter()
        .map(|(k, _, _)| k.clone())
        .filter(|k| k == "sensors" || k.starts_with("sensors."))
        .collect();
    if a.bag.is_some() {
        if let Some(k) = keys.first() {
            return Err(OfflineError::Option {
                option: "-p",
                reason: format!(
                    "{k} sets the virtual sensors; --bag data comes with its own sensors"
                ),
            });
        }
        return Ok(p.sensors.profile);
    }
    let overridden = keys
        .iter()
        .any(|k| k == "sensors.profile" || k == "sensors");
    let from_cli = a.sensors.map(SensorProfile::from);
    let profile = match from_cli {
        Some(c) if overridden && c != p.sensors.profile => {
            return Err(OfflineError::Option {
                option: "--sensors",
                reason: format!(
                    "--sensors {} conflicts with -p sensors.profile={}; give one of them",
                    profile_name(c),
                    profile_name(p.sensors.profile)
                ),
            });
        }
        Some(c) => c,
        None if overridden || files_set_profile(&sources)? => p.sensors.profile,
        None => SensorProfile::Ideal,
    };
    // Channel settings the profile does not use.
    let ignored: &[&str] = match profile {
        SensorProfile::Ideal => &["resolution", "accuracy", "bias", "noise_sigma"],
        SensorProfile::Quantised => &["accuracy"],
        SensorProfile::Table1 => &[],
    };
    if let Some(k) = keys
        .iter()
        .find(|k| ignored.iter().any(|f| k.ends_with(&format!(".{f}"))))
    {
        return Err(OfflineError::Option {
            option: "-p",
            reason: format!(
                "{k} has no effect with {} sensors; choose --sensors {}",
                profile_name(profile),
                if k.ends_with(".accuracy") {
                    "table1"
                } else {
                    "quantised or table1"
                }
            ),
        });
    }
    Ok(profile)
}

/// Whether a parameter file sets `sensors.profile` for the node.
fn files_set_profile(sources: &crate::config::ParamSources) -> Result<bool, OfflineError> {
    for path in &sources.files {
        let file = ema_ros::params_file::ParamsFile::read(path)
            .map_err(crate::config::ConfigError::from)?;
        let given = file.yaml_params_for(&sources.node_fqn).unwrap_or_default();
        if given.iter().any(|(k, _)| k == "sensors.profile") {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Most seeds `--seeds` takes.
const MAX_SEEDS: usize = 1000;

/// `1-5`, `1,3,7`, `2,10-12` → the seeds, in order, each once.
fn parse_seeds(list: &str) -> Result<Vec<u64>, OfflineError> {
    let bad = |reason: String| OfflineError::Option {
        option: "--seeds",
        reason,
    };
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| bad(format!("{t:?} is not a seed (a non-negative integer)")))
    };
    let mut seeds = Vec::new();
    for item in list.split(',') {
        let (lo, hi) = match item.split_once('-') {
            Some((a, b)) => (num(a)?, num(b)?),
            None => {
                let v = num(item)?;
                (v, v)
            }
        };
        if hi < lo {
            return Err(bad(format!("range {item:?} is empty")));
        }
        if hi - lo >= MAX_SEEDS as u64 || seeds.len() + ((hi - lo) as usize) >= MAX_SEEDS {
            return Err(bad(format!("more than {MAX_SEEDS} seeds")));
        }
        for v in lo..=hi {
            if !seeds.contains(&v) {
                seeds.push(v);
            }
        }
    }
    Ok(seeds)
}

/// `--seeds`: one campaign per seed, the per-seed tables and the spread.
fn run_seeds(a: &Args, p: &ModelParams, seeds: &[u64]) -> Result<(), OfflineError> {
    let prog = Mutex::new(Progress::new("identify"));
    let runs = identify_seeds(p, seeds, &|f| {
        if let Ok(mut g) = prog.lock() {
            g.set(f);
        }
    })
    .map_err(analysis_err)?;
    let sensors = profile_name(p.sensors.profile);
    let res = SeedsResult::new(sensors, seeds, &runs);
    if a.common.json {
        print_json(&serde_json::to_value(&res).expect("serialisable"));
        return Ok(());
    }
    println!(
        "identification from virtual tests (sensors: {sensors}), seeds {:?}",
        seeds
    );
    println!(
        "  {:<10} {:>12} {:>12} {:>9} {:>9} {:>9} {:>6}  unit",
        "parameter", "true", "mean", "std", "min err", "max err", "in10%"
    );
    for s in &res.spread {
        println!(
            "  {:<10} {:>12.5e} {:>12.5e} {:>8.3}% {:>+8.3}% {:>+8.3}% {:>3}/{:<2}  {}",
            s.name,
            s.truth,
            s.mean,
            100.0 * s.std / s.truth.abs(),
            100.0 * s.min_rel_error,
            100.0 * s.max_rel_error,
            s.within_band,
            runs.len(),
            unit(s.name)
        );
    }
    println!("  (std in % of the true value; in10%: seeds within ±10 %)");
    for r in &res.per_seed {
        let off: Vec<String> = r
            .parameters
            .iter()
            .filter(|x| x.rel_error.abs() > SPREAD_BAND)
            .map(|x| format!("{} {:+.1}%", x.name, 100.0 * x.rel_error))
            .collect();
        println!(
            "  seed {:<4} {:>2}/{} within ±10 %{}{}",
            r.seed,
            r.within_band,
            r.parameters.len(),
            if off.is_empty() { "" } else { "; off: " },
            off.join(", ")
        );
    }
    Ok(())
}

fn analysis_err(e: ema_analysis::identify::IdentifyError) -> OfflineError {
    OfflineError::Option {
        option: "identify",
        reason: e.to_string(),
    }
}

/// What the data lacks that the user should know: test 6 is optional
/// (it is not one of the paper's tests), and without it the output
/// friction comes from test 5.
fn notes(series: &[Series]) -> Vec<String> {
    let has = |t: u8| series.iter().any(|s| s.test == t);
    let mut v = Vec::new();
    if has(5) && !has(6) {
        v.push(
            "no test-6 data (output friction at constant speed): T_sfo, omega_sfo and d_vfo \
             come from test 5, which excites them weakly (see docs/identify.md)"
                .to_string(),
        );
    }
    v
}

fn print_table(rows: &[ParamRow], id: &Identified, sensors: &str, source: &str) {
    println!("identification from {source} (sensors: {sensors})");
    println!(
        "  {:<10} {:>13} {:>13} {:>10}  {:<5} unit",
        "parameter", "true", "identified", "error", "test"
    );
    for r in rows {
        let test = r.test.map(|t| t.to_string()).unwrap_or_else(|| "-".into());
        println!(
            "  {:<10} {:>13.5e} {:>13.5e} {:>+9.3}%  {:<5} {}",
            r.name,
            r.truth,
            r.identified,
            100.0 * r.rel_error,
            test,
            unit(r.name)
        );
    }
    let harm: Vec<String> = id
        .cogging
        .iter()
        .map(|h| format!("n={} {:.3e} N m", h.index, h.amplitude))
        .collect();
    println!(
        "  cogging harmonics{}: {}",
        if id.cogging_identified {
            " found"
        } else {
            " (configured)"
        },
        harm.join(", ")
    );
    if !id.checks.is_empty() {
        println!("  cross-checks:");
        for c in &id.checks {
            println!(
                "    {:<24} {:>13.5e}  ({:+.3}% of {:.5e})",
                c.name,
                c.value,
                100.0 * (c.value - c.reference) / c.reference.abs(),
                c.reference
            );
        }
    }
    println!("  (a parameter with test '-' had no data and keeps its configured value)");
}

/// One panel per test (its first run): measured against fitted.
fn plot(
    path: &Path,
    series: &[Series],
    id: &Identified,
    p: &ModelParams,
) -> Result<(), OfflineError> {
    let d = Design::from_params(p);
    let mut fits = Vec::new();
    for t in 1..=5 {
        if let Some(s) = series.iter().find(|s| s.test == t) {
            fits.push(fitted(s, id, &d));
        }
    }
    let decim: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = fits
        .iter()
        .map(|f| {
            let step = (f.t.len() / 20_000).max(1);
            let pick = |v: &[f64]| v.iter().step_by(step).copied().collect::<Vec<f64>>();
            (pick(&f.t), pick(&f.measured), pick(&f.fitted))
        })
        .collect();
    let panels: Vec<Panel> = fits
        .iter()
        .zip(&decim)
        .map(|(f, (t, m, y))| Panel {
            ylabel: format!("test {} {}: {}", f.test, f.label, f.quantity),
            series: vec![
                PlotSeries {
                    label: "measured".into(),
                    x: t,
                    y: m.clone(),
                    color: 0,
                },
                PlotSeries {
                    label: "fitted".into(),
                    x: t,
                    y: y.clone(),
                    color: 1,
                },
            ],
            log_x: false,
        })
        .collect();
    plots::stacked(
        path,
        "Identification tests 1-5: measured vs fitted",
        "t [s]",
        &panels,
        &[],
    )?;
    Ok(())
}
