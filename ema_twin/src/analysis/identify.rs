//! `ema_twin identify`: the seed's identification tests 1–5 (§2.3) run on
//! the twin's plant and sensors, and Table 3 recovered from the sampled
//! data by the estimators of `ema_analysis::identify` — or the same
//! estimators on recorded bags (`--bag`), e.g. of real hardware.
//!
//! Output: a table of configured ("true"), identified and relative error
//! per parameter, or with `--json` one object
//! `{"parameters": [{"name", "true", "identified", "rel_error", "test"}, ...], ...}`.

#[path = "identify/bag.rs"]
mod bag;

use super::super::offline::{load_config, print_json};
use crate::cli::Common;
use crate::offline::OfflineError;
use crate::plots::{self, Panel, Series as PlotSeries};
use crate::progress::Progress;
use ema_analysis::identify::{
    fitted::fitted, identify, report::unit, run_campaign, table, Design, Identified, ParamRow,
    Series,
};
use ema_model::params::{ModelParams, SensorProfile};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// Sensor errors of the virtual tests.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SensorsArg {
    /// No error, no quantisation.
    Ideal,
    /// Table 1: quantisation, per-sensor bias within ±accuracy and once-per-turn nonlinearity.
    Table1,
}

/// Options of `identify`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// Sensor errors of the virtual tests [default: ideal].
    #[arg(long, value_enum)]
    pub sensors: Option<SensorsArg>,
    /// Identify from a rosbag2 bag (or a directory of bags, one per test
    /// run) holding /joint_states and /ema/currents, instead of the virtual tests.
    #[arg(long, value_name = "BAG")]
    pub bag: Option<PathBuf>,
    /// The test (1-5) a bag holds, for bags whose metadata does not say.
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
        if !(1..=5).contains(&t) {
            return Err(OfflineError::Option {
                option: "--test",
                reason: format!("{t} is not a test number 1-5"),
            });
        }
    }
    p.sensors.profile = match a.sensors.unwrap_or(SensorsArg::Ideal) {
        SensorsArg::Ideal => SensorProfile::Ideal,
        SensorsArg::Table1 => SensorProfile::Table1,
    };
    p.validate()?;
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
    let sensors = match (&a.bag, p.sensors.profile) {
        (Some(_), _) => "recorded",
        (None, SensorProfile::Table1) => "table1",
        _ => "ideal",
    };
    if a.common.json {
        print_json(&to_json(&rows, &id, sensors, &source, &series));
    } else {
        print_table(&rows, &id, sensors, &source);
    }
    Ok(())
}

fn analysis_err(e: ema_analysis::identify::IdentifyError) -> OfflineError {
    OfflineError::Option {
        option: "identify",
        reason: e.to_string(),
    }
}

fn to_json(
    rows: &[ParamRow],
    id: &Identified,
    sensors: &str,
    source: &str,
    series: &[Series],
) -> serde_json::Value {
    json!({
        "parameters": rows,
        "sensors": sensors,
        "source": source,
        "runs": series.iter().map(|s| json!({"test": s.test, "run": s.label, "samples": s.len(), "dt": s.dt})).collect::<Vec<_>>(),
        "cogging": id.cogging.iter().map(|h| json!({"index": h.index, "amplitude": h.amplitude, "phase": h.phase})).collect::<Vec<_>>(),
        "checks": id.checks.iter().map(|c| json!({"name": c.name, "value": c.value, "reference": c.reference,
            "rel_error": (c.value - c.reference) / c.reference.abs()})).collect::<Vec<_>>(),
    })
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
