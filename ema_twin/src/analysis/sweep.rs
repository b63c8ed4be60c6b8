//! `ema_twin sweep`: the §7.3 failure transient over the values of one
//! parameter (`--param rd --values 0,1.53,5,15`), in parallel; a table (or
//! `--json`) and a PNG of the figures against the value and of the
//! deviation histories.

use crate::cli::{Common, TransientArgs};
use crate::offline::{apply_transient_args, fmt_opt, load_config, print_json, OfflineError};
use crate::plots::{self, Panel, Series};
use crate::progress::Progress;
use ema_analysis::sweep::{run_sweep, split_values, SweepRun};
use std::path::Path;
use std::sync::Mutex;

/// Options of `sweep`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
    /// The parameter: rd, tstatic, vq, vd, brake_delay, damper, osm_filter,
    /// osm_filter_hz, t_end, or any dotted key (monitors.osm_threshold).
    #[arg(long, value_name = "NAME")]
    pub param: String,
    /// Comma-separated values (`0,1.53,5`; `none,default,0.3,2` for osm_filter).
    #[arg(long, value_name = "V1,V2,...", allow_hyphen_values = true)]
    pub values: String,
    /// The transient options, applied before the swept parameter.
    #[command(flatten)]
    pub transient: TransientArgs,
}

/// Runs `sweep`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    if a.transient.csv.is_some() {
        return Err(OfflineError::Option {
            option: "--csv",
            reason: "not available for a sweep (use transient for one time history)".into(),
        });
    }
    for (given, option) in [
        (a.transient.cmd_bag.is_some(), "--cmd-bag"),
        (a.transient.record.is_some(), "--record"),
    ] {
        if given {
            return Err(OfflineError::Option {
                option,
                reason: "not available for a sweep (use transient for one bag-driven run)".into(),
            });
        }
    }
    let cfg = load_config(&a.common)?;
    let mut p = cfg.model;
    apply_transient_args(&mut p, &a.transient)?;
    let values = split_values(&a.values);
    let opt = |e: ema_analysis::sweep::SweepError| OfflineError::Option {
        option: "--param/--values",
        reason: e.to_string(),
    };
    // Refuse bad names or values before running anything.
    ema_analysis::sweep::prepare(&p, &a.param, &values).map_err(opt)?;
    let prog = Mutex::new(Progress::new("sweep"));
    let cb = |d: usize, t: usize| {
        if let Ok(mut g) = prog.lock() {
            g.set(d as f64 / t as f64);
        }
    };
    let r = run_sweep(&p, &a.param, &values, a.transient.plot.is_some(), &cb).map_err(opt);
    drop(prog);
    let r = r?;
    if let Some(path) = &a.transient.plot {
        plot(path, &r)?;
    }
    if a.common.json {
        print_json(&serde_json::to_value(&r.result).expect("serialisable"));
    } else {
        print_table(&r);
    }
    Ok(())
}

fn print_table(r: &SweepRun) {
    let s = &r.result;
    println!("failure transient over {} ({})", s.param, s.key);
    println!("| {} | t_FD [ms] | t_FC [ms] | first | dev@FD [mrad] | dev@FC [mrad] | dev max [mrad] | peak ωm [rad/s] | peak iq [A] | peak |i| [A] |", s.param);
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for row in &s.rows {
        println!(
            "| {} | {} | {} | {} | {} | {} | {:.3} | {:.1} | {:.3} | {:.3} |",
            row.value,
            fmt_opt(row.t_fd, 1e3, ""),
            fmt_opt(row.t_fc, 1e3, ""),
            row.first_monitor.unwrap_or("none"),
            fmt_opt(row.dev_at_fd, 1e3, ""),
            fmt_opt(row.dev_at_fc, 1e3, ""),
            row.dev_max * 1e3,
            row.peak_omega_m,
            row.peak_iq,
            row.peak_i
        );
    }
}

/// Top: the deviation |θo − θo(t_FI)| against time, one curve per value;
/// below: the figures against the value (its number, or its position in the
/// list for non-numeric values) — in a second PNG `<stem>_figures.png`.
///
/// Long because it draws two charts top to bottom (axes, series, legends);
/// the steps share the chart contexts, which do not split well.
fn plot(path: &Path, r: &SweepRun) -> Result<(), OfflineError> {
    let s = &r.result;
    let numeric = s.rows.iter().all(|x| x.x.is_some());
    let xs: Vec<f64> = s
        .rows
        .iter()
        .enumerate()
        .map(|(i, x)| {
            if numeric {
                x.x.unwrap_or(i as f64)
            } else {
                i as f64
            }
        })
        .collect();
    let ts: Vec<Vec<f64>> = r
        .transients
        .iter()
        .map(|t| t.trace.iter().map(|x| x.t * 1e3).collect())
        .collect();
    let mut dev = Vec::new();
    let mut om = Vec::new();
    for (i, (t, row)) in r.transients.iter().zip(&s.rows).enumerate() {
        let th0 = t.theta_o0;
        dev.push(Series {
            label: format!("{} = {}", s.param, row.value),
            x: &ts[i],
            y: t.trace
                .iter()
                .map(|x| (x.theta_o - th0).abs() * 1e3)
                .collect(),
            color: i,
        });
        om.push(Series {
            label: format!("{} = {}", s.param, row.value),
            x: &ts[i],
            y: t.trace.iter().map(|x| x.omega_m).collect(),
            color: i,
        });
    }
    let title = format!("Failure transient over {} ({})", s.param, s.key);
    plots::stacked(
        path,
        &title,
        "t [ms]",
        &[
            Panel {
                ylabel: "|θo − θo(t_FI)| [mrad]".into(),
                series: dev,
                log_x: false,
            },
            Panel {
                ylabel: "ωm [rad/s]".into(),
                series: om,
                log_x: false,
            },
        ],
        &[],
    )?;
    let opt_col = |f: fn(&ema_analysis::sweep::SweepRow) -> Option<f64>, k: f64| -> Vec<f64> {
        s.rows
            .iter()
            .map(|x| f(x).map(|v| v * k).unwrap_or(f64::NAN))
            .collect()
    };
    let panels = vec![
        Panel {
            ylabel: "deviation [mrad]".into(),
            series: vec![
                Series {
                    label: "dev at t_FD".into(),
                    x: &xs,
                    y: opt_col(|x| x.dev_at_fd, 1e3),
                    color: 0,
                },
                Series {
                    label: "dev at t_FC".into(),
                    x: &xs,
                    y: opt_col(|x| x.dev_at_fc, 1e3),
                    color: 1,
                },
                Series {
                    label: "dev max".into(),
                    x: &xs,
                    y: s.rows.iter().map(|x| x.dev_max * 1e3).collect(),
                    color: 2,
                },
            ],
            log_x: false,
        },
        Panel {
            ylabel: "t_FD [ms]".into(),
            series: vec![Series {
                label: "t_FD".into(),
                x: &xs,
                y: opt_col(|x| x.t_fd, 1e3),
                color: 0,
            }],
            log_x: false,
        },
        Panel {
            ylabel: "peak ωm [rad/s]".into(),
            series: vec![Series {
                label: "peak |ωm|".into(),
                x: &xs,
                y: s.rows.iter().map(|x| x.peak_omega_m).collect(),
                color: 0,
            }],
            log_x: false,
        },
        Panel {
            ylabel: "peak current [A]".into(),
            series: vec![
                Series {
                    label: "peak |iq|".into(),
                    x: &xs,
                    y: s.rows.iter().map(|x| x.peak_iq).collect(),
                    color: 0,
                },
                Series {
                    label: "peak |i|".into(),
                    x: &xs,
                    y: s.rows.iter().map(|x| x.peak_i).collect(),
                    color: 1,
                },
            ],
            log_x: false,
        },
    ];
    let xlabel = if numeric {
        s.param.clone()
    } else {
        let names: Vec<String> = s
            .rows
            .iter()
            .enumerate()
            .map(|(i, x)| format!("{i}: {}", x.value))
            .collect();
        format!("{} ({})", s.param, names.join(", "))
    };
    plots::stacked(
        &figures_path(path),
        &format!("Transient figures against {}", s.param),
        &xlabel,
        &panels,
        &[],
    )?;
    Ok(())
}

/// `<stem>_figures.png` next to `path`.
pub fn figures_path(path: &Path) -> std::path::PathBuf {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("sweep");
    path.with_file_name(format!("{stem}_figures.png"))
}
