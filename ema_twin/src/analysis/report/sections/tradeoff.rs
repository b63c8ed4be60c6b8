//! Report section: the monitor trade-off `[A20]` — the paper's literal set,
//! the 0.3 Hz low-pass OSM, the project's default set and a sweep of its
//! main knob (the threshold `V_d` of the d-axis command monitor `[A24]`,
//! the monitor that confirms first), on one paired campaign.

use super::prose::{counts, fmt};
use crate::analysis::report::Ctx;
use crate::plots::{self, Panel, Series};
use ema_analysis::montecarlo::{McResult, Stats, VariantSummary};
use std::fmt::Write as _;
use std::path::Path;

/// The d-axis command thresholds `V_d` [V] of the knob sweep besides the
/// default's (`dcommand:V`; the `default` variant is the sweep's point at
/// `monitors.d_command_threshold`, so it is not run twice).
pub const KNOB: [f64; 5] = [1.0, 2.0, 3.0, 8.0, 12.0];

/// The default set's `V_d` [V] (the embedded parameters).
fn default_v_d() -> f64 {
    ema_model::ModelParams::default()
        .monitors
        .d_command_threshold
}

/// The variants of the trade-off campaign, as `--osm-variants` takes them.
pub fn variants() -> String {
    let mut v = vec!["none".to_string(), "0.3".into(), "default".into()];
    v.extend(KNOB.iter().map(|w| format!("dcommand:{w}")));
    v.join(",")
}

/// A statistic `q` of `s` [s or rad], NaN without values (a gap in the plot).
fn stat(s: Option<&Stats>, q: fn(&Stats) -> f64) -> f64 {
    s.map_or(f64::NAN, q)
}

/// The trade-off table and plot.
pub fn tradeoff(ctx: &mut Ctx) {
    ctx.push("### 7.2 Monitor trade-off: false alarms against detection `[A20]`\n\n");
    let n = ctx.mc_n.to_string();
    let holds = if ctx.quick { "10" } else { "40" };
    let vars = variants();
    let args = [
        "montecarlo",
        &n,
        "--seed",
        "13",
        "--t-end",
        "1",
        "--holds",
        holds,
        "--osm-variants",
        &vars,
    ];
    let Some((m, _)) = ctx.run_typed::<McResult>("trade-off", &args) else {
        return;
    };
    let summary = &m.summary;
    let mut t = format!(
        "Settled-hold starts (`--settle`, default 1 s), every variant on the same draws. \
         `none`: the paper's six monitors as specified; `0.3`: the six with the OSM low-passed \
         at 0.3 Hz `[A17]`; `default`: the project's set (the six, the 0.3 Hz OSM, `runaway` \
         `[A21]`, `current_magnitude` `[A22]`, `sustained_deviation` `[A23]`, `d_axis_command` \
         `[A24]` at V_d = {} V); `dcommand:V`: the same with V_d = V volts.\n\n\
         | variant | false alarms / holds | t_FD p50 / p95 [ms] | dev max p95 [mrad] | missed | hazardous misses | first monitor |\n|---|---|---|---|---|---|---|\n",
        default_v_d()
    );
    for s in summary {
        let _ = writeln!(
            t,
            "| {} | {} / {} | {} / {} | {} | {} | {} | {} |",
            s.osm,
            s.false_alarms,
            s.holds,
            fmt(s.t_fd.as_ref().map(|x| x.p50), 1e3, 1),
            fmt(s.t_fd.as_ref().map(|x| x.p95), 1e3, 1),
            fmt(s.dev_max.as_ref().map(|x| x.p95), 1e3, 1),
            s.missed,
            s.missed_hazardous,
            counts(&s.first_monitor),
        );
    }
    let (path, link) = ctx.fig("monitor_tradeoff.png");
    match knob_plot(Path::new(&path), summary) {
        Ok(()) => {
            let _ = write!(t, "\n![monitor trade-off]({link})\n\n");
        }
        Err(e) => {
            let _ = write!(t, "\n> **MISSING** — trade-off plot: {e}\n\n");
            ctx.failed.push("trade-off plot".into());
        }
    }
    t.push_str(
        "A held command stops answering the d-axis current error, so the residual `|z|` of \
         `[A24]` grows by about Ki·Ts·|id| per sample from the fault on: lowering V_d confirms \
         sooner until the nominal residual (the COM/MON angle difference, the load-step \
         ringing: below 1.7 V, docs/model.md §4) reaches it; raising it waits for more current, \
         and past a few tens of volts leaves the slow hardovers to `runaway`, \
         `sustained_deviation` and `position_deviation`, the set without the cross-check \
         (docs/analyses.md, default monitor set). The Monte Carlo holds carry no load step; \
         the load-step margin is tested in `ema_model/tests/monitors_d_axis.rs`.\n\n",
    );
    ctx.push(&t);
}

/// The `dcommand:V` variants and `default` against `V_d` [V]: `t_FD` [ms],
/// dev max [mrad], false alarms and hazardous misses [count].
fn knob_plot(path: &Path, summary: &[VariantSummary]) -> Result<(), KnobPlotError> {
    let mut knob: Vec<(f64, &VariantSummary)> = summary
        .iter()
        .filter_map(|s| {
            let w: f64 = match s.osm.as_str() {
                "default" => default_v_d(),
                o => o.strip_prefix("dcommand:")?.parse().ok()?,
            };
            Some((w, s))
        })
        .collect();
    knob.sort_by(|a, b| a.0.total_cmp(&b.0));
    if knob.is_empty() {
        return Err(KnobPlotError::NoVariant);
    }
    let x: Vec<f64> = knob.iter().map(|(w, _)| *w).collect();
    let col =
        |f: &dyn Fn(&VariantSummary) -> f64| knob.iter().map(|(_, s)| f(s)).collect::<Vec<_>>();
    let panels = [
        Panel {
            ylabel: "t_FD [ms]".into(),
            series: vec![
                Series {
                    label: "p50".into(),
                    x: &x,
                    y: col(&|s| stat(s.t_fd.as_ref(), |x| x.p50) * 1e3),
                    color: 0,
                },
                Series {
                    label: "p95".into(),
                    x: &x,
                    y: col(&|s| stat(s.t_fd.as_ref(), |x| x.p95) * 1e3),
                    color: 1,
                },
            ],
            log_x: false,
        },
        Panel {
            ylabel: "dev max p95 [mrad]".into(),
            series: vec![Series {
                label: "dev max p95".into(),
                x: &x,
                y: col(&|s| stat(s.dev_max.as_ref(), |x| x.p95) * 1e3),
                color: 2,
            }],
            log_x: false,
        },
        Panel {
            ylabel: "count".into(),
            series: vec![
                Series {
                    label: "false alarms".into(),
                    x: &x,
                    y: col(&|s| s.false_alarms as f64),
                    color: 3,
                },
                Series {
                    label: "hazardous misses".into(),
                    x: &x,
                    y: col(&|s| s.missed_hazardous as f64),
                    color: 4,
                },
            ],
            log_x: false,
        },
    ];
    plots::stacked(
        path,
        "Default monitor set: d-axis command threshold V_d against detection and false alarms",
        "d-axis command threshold V_d [V]",
        &panels,
        &[],
    )?;
    Ok(())
}

/// Why the trade-off figure was not drawn.
#[derive(Debug, thiserror::Error)]
enum KnobPlotError {
    /// The campaign has no `dcommand:V` (or `default`) variant to plot.
    #[error("no dcommand:V variant in the campaign")]
    NoVariant,
    /// The plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plots::PlotError),
}
