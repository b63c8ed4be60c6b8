//! `ema_twin transient`: the §7.3 failure transient.

use super::{apply_transient_args, fmt_opt, load_config, print_json, OfflineError};
use crate::bag::sim_record::BagHook;
use crate::cli::{Common, TransientArgs};
use crate::plots::{self, Marker, Panel, Series};
use crate::progress::Progress;
use ema_model::mon::MonitorId;
use ema_model::scenarios::{run_transient_with, TraceRow, TransientResult};
use std::io::Write;
use std::path::Path;

/// Runs the command.
pub fn run(common: &Common, args: &TransientArgs) -> Result<(), OfflineError> {
    let cfg = load_config(common)?;
    let mut p = cfg.model;
    apply_transient_args(&mut p, args)?;
    let record = args.csv.is_some() || args.plot.is_some();
    let (mut hook, report) = BagHook::new(
        &cfg.node,
        p.sim.ts,
        (p.scenario.theta_o, 0.0),
        args.cmd_bag.as_deref(),
        args.record.as_deref(),
    )
    .map_err(bag_error)?;
    let mut prog = Progress::new("transient");
    let r = run_transient_with(&p, record, &mut hook, &mut prog.callback())?;
    drop(prog);
    hook.finish(report)
        .map_err(bag_error)?
        .print(args.cmd_bag.as_deref());
    if let Some(path) = &args.csv {
        write_csv(path, &r.trace)?;
    }
    if let Some(path) = &args.plot {
        plot(path, &r)?;
    }
    if common.json {
        print_json(&serde_json::to_value(&r).expect("serialisable"));
    } else {
        print_summary(&r);
    }
    Ok(())
}

/// A bag option's failure as an offline error.
pub fn bag_error(e: crate::bag::BagCmdError) -> OfflineError {
    OfflineError::Option {
        option: "--cmd-bag/--record",
        reason: e.to_string(),
    }
}

/// Readable summary.
pub fn print_summary(r: &TransientResult) {
    println!(
        "failure transient (hardover vq = {:.2} V, vd = {:.2} V at t_FI = 0, h = {:e} s)",
        r.vq_f, r.vd_f, r.h
    );
    println!(
        "  start: theta_o = {:.4} rad, iq = {:.4} A",
        r.theta_o0, r.iq0
    );
    println!(
        "  t_FD            {}   first monitor: {}",
        fmt_opt(r.t_fd, 1e3, "ms"),
        r.first_monitor.unwrap_or("none")
    );
    println!("  t_FC            {}", fmt_opt(r.t_fc, 1e3, "ms"));
    println!("  dev at t_FD     {}", fmt_opt(r.dev_at_fd, 1e3, "mrad"));
    println!("  dev at t_FC     {}", fmt_opt(r.dev_at_fc, 1e3, "mrad"));
    println!("  dev max         {:.3} mrad", r.dev_max * 1e3);
    println!("  peak |omega_m|  {:.2} rad/s", r.peak_omega_m);
    println!(
        "  peak |iq|       {:.3} A   peak |id| {:.3} A   peak |i| {:.3} A",
        r.peak_iq, r.peak_id, r.peak_i
    );
    println!(
        "  confirmed       {}",
        if r.confirmed.is_empty() {
            "none".into()
        } else {
            r.confirmed.join(", ")
        }
    );
}

/// Writes the trace as CSV.
pub fn write_csv(path: &Path, trace: &[TraceRow]) -> Result<(), OfflineError> {
    let werr = |e| OfflineError::Write {
        path: path.display().to_string(),
        source: e,
    };
    let f = std::fs::File::create(path).map_err(werr)?;
    let mut w = std::io::BufWriter::new(f);
    writeln!(w, "{}", TraceRow::CSV_HEADER).map_err(werr)?;
    for row in trace {
        writeln!(w, "{}", row.csv()).map_err(werr)?;
    }
    w.flush().map_err(werr)
}

/// θo, ωm, currents and monitor flags against time, t_FD and t_FC marked.
///
/// Long because it draws four stacked panels (axes, series, markers,
/// legends) that share the chart contexts, which do not split well.
pub fn plot(path: &Path, r: &TransientResult) -> Result<(), OfflineError> {
    let t: Vec<f64> = r.trace.iter().map(|x| x.t * 1e3).collect();
    let col = |f: fn(&TraceRow) -> f64| r.trace.iter().map(f).collect::<Vec<f64>>();
    let mut flags = Vec::new();
    for (i, m) in MonitorId::ALL.iter().enumerate() {
        let y: Vec<f64> = r
            .trace
            .iter()
            .map(|x| {
                let on = (x.symptoms >> i) & 1 == 1;
                let conf = (x.confirmed >> i) & 1 == 1;
                i as f64 * 1.5
                    + if conf {
                        1.0
                    } else if on {
                        0.5
                    } else {
                        0.0
                    }
            })
            .collect();
        flags.push(Series {
            label: format!("{} (½ symptom, 1 confirmed)", m.name()),
            x: &t,
            y,
            color: i,
        });
    }
    let panels = vec![
        Panel {
            ylabel: "theta_o [rad]".into(),
            series: vec![
                Series {
                    label: "theta_o".into(),
                    x: &t,
                    y: col(|x| x.theta_o),
                    color: 0,
                },
                Series {
                    label: "theta_dem".into(),
                    x: &t,
                    y: col(|x| x.theta_dem),
                    color: 1,
                },
            ],
            log_x: false,
        },
        Panel {
            ylabel: "omega_m [rad/s]".into(),
            series: vec![Series {
                label: "omega_m".into(),
                x: &t,
                y: col(|x| x.omega_m),
                color: 0,
            }],
            log_x: false,
        },
        Panel {
            ylabel: "current [A]".into(),
            series: vec![
                Series {
                    label: "iq".into(),
                    x: &t,
                    y: col(|x| x.iq),
                    color: 0,
                },
                Series {
                    label: "id".into(),
                    x: &t,
                    y: col(|x| x.id),
                    color: 1,
                },
                Series {
                    label: "|i|".into(),
                    x: &t,
                    y: col(|x| x.i_mag),
                    color: 2,
                },
            ],
            log_x: false,
        },
        Panel {
            ylabel: "monitor flags".into(),
            series: flags,
            log_x: false,
        },
    ];
    let mut markers = Vec::new();
    if let Some(v) = r.t_fd {
        markers.push(Marker {
            x: v * 1e3,
            label: format!("t_FD {:.1} ms", v * 1e3),
        });
    }
    if let Some(v) = r.t_fc {
        markers.push(Marker {
            x: v * 1e3,
            label: format!("t_FC {:.1} ms", v * 1e3),
        });
    }
    let title = format!(
        "Control hardover vq={:.1} V vd={:.1} V: t_FD {}, dev max {:.2} mrad",
        r.vq_f,
        r.vd_f,
        fmt_opt(r.t_fd, 1e3, "ms"),
        r.dev_max * 1e3
    );
    plots::stacked(path, &title, "t [ms]", &panels, &markers)?;
    Ok(())
}
