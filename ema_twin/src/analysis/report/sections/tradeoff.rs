//! Report section: the monitor trade-off `[A20]` — the paper's literal set,
//! the 0.3 Hz low-pass OSM, the project's default set and a sweep of its
//! main knob (the runaway speed `ω_r` of `[A21]`), on one paired campaign.

use super::cmd_block;
use crate::analysis::report::{num, text, Ctx};
use crate::plots::{self, Panel, Series};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// The runaway speeds `ω_r` [rad/s] of the knob sweep (`default:W`).
pub const KNOB: [f64; 5] = [0.015, 0.02, 0.03, 0.05, 0.1];

/// The variants of the trade-off campaign, as `--osm-variants` takes them.
pub fn variants() -> String {
    let mut v = vec!["none".to_string(), "0.3".into(), "default".into()];
    v.extend(KNOB.iter().map(|w| format!("default:{w}")));
    v.join(",")
}

fn stat(s: &Value, key: &str, q: &str) -> f64 {
    s.get(key)
        .and_then(|x| x.get(q))
        .and_then(Value::as_f64)
        .unwrap_or(f64::NAN)
}

/// The trade-off table and plot.
pub fn tradeoff(ctx: &mut Ctx) {
    ctx.push("### 7.2 Monitor trade-off: false alarms against detection `[A20]`\n\n");
    let n = ctx.mc_n.to_string();
    let holds = if ctx.quick { "10" } else { "40" };
    let vars = variants();
    let r = ctx.run(&[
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
    ]);
    cmd_block(ctx, &r);
    let Ok(v) = &r.out else {
        ctx.fail("trade-off", &r);
        return;
    };
    let summary = v
        .get("summary")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let mut t = String::from(
        "Settled-hold starts (`--settle`, default 1 s), every variant on the same draws. \
         `none`: the paper's six monitors as specified; `0.3`: the six with the OSM low-passed \
         at 0.3 Hz `[A17]`; `default`: the project's set (the six, the 0.3 Hz OSM, `runaway` \
         `[A21]` at ω_r = 0.1 rad/s, `current_magnitude` `[A22]`); `default:W`: the same with \
         ω_r = W rad/s.\n\n\
         | variant | false alarms / holds | t_FD p50 / p95 [ms] | dev max p95 [mrad] | missed | hazardous misses | first monitor |\n|---|---|---|---|---|---|---|\n",
    );
    for s in &summary {
        let _ = writeln!(
            t,
            "| {} | {} / {} | {:.1} / {:.1} | {:.1} | {} | {} | {} |",
            text(s, "osm"),
            num(s, "false_alarms", 1.0, 0),
            num(s, "holds", 1.0, 0),
            stat(s, "t_fd", "p50") * 1e3,
            stat(s, "t_fd", "p95") * 1e3,
            stat(s, "dev_max", "p95") * 1e3,
            num(s, "missed", 1.0, 0),
            num(s, "missed_hazardous", 1.0, 0),
            s.get("first_monitor")
                .map(|x| x.to_string())
                .unwrap_or_default(),
        );
    }
    let (path, link) = ctx.fig("monitor_tradeoff.png");
    match knob_plot(Path::new(&path), &summary) {
        Ok(()) => {
            let _ = write!(t, "\n![monitor trade-off]({link})\n\n");
        }
        Err(e) => {
            let _ = write!(t, "\n> **MISSING** — trade-off plot: {e}\n\n");
            ctx.failed.push("trade-off plot".into());
        }
    }
    t.push_str(
        "Lowering ω_r detects the slow runaways earlier until the runaway monitor starts to \
         confirm on the nominal motion (false alarms); raising it leaves the fast runaways to \
         the slower monitors. The slowest hardovers (a held voltage close to the holding \
         voltage) move the output only as fast as the voltage error divided by the back-EMF \
         constant allows; they are caught by `position_deviation` or not at all within 1 s, \
         and they are hazardous only when they drift past 10 mrad (docs/model.md §4, default monitor set).\n\n",
    );
    ctx.push(&t);
}

fn knob_plot(path: &Path, summary: &[Value]) -> Result<(), String> {
    let knob: Vec<(f64, &Value)> = summary
        .iter()
        .filter_map(|s| {
            let osm = s.get("osm")?.as_str()?;
            let w: f64 = osm.strip_prefix("default:")?.parse().ok()?;
            Some((w, s))
        })
        .collect();
    if knob.is_empty() {
        return Err("no default:W variant in the campaign".into());
    }
    let x: Vec<f64> = knob.iter().map(|(w, _)| *w).collect();
    let col = |f: &dyn Fn(&Value) -> f64| knob.iter().map(|(_, s)| f(s)).collect::<Vec<_>>();
    fn count(k: &'static str) -> impl Fn(&Value) -> f64 {
        move |s: &Value| s.get(k).and_then(Value::as_f64).unwrap_or(f64::NAN)
    }
    let panels = [
        Panel {
            ylabel: "t_FD [ms]".into(),
            series: vec![
                Series {
                    label: "p50".into(),
                    x: &x,
                    y: col(&|s| stat(s, "t_fd", "p50") * 1e3),
                    color: 0,
                },
                Series {
                    label: "p95".into(),
                    x: &x,
                    y: col(&|s| stat(s, "t_fd", "p95") * 1e3),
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
                y: col(&|s| stat(s, "dev_max", "p95") * 1e3),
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
                    y: col(&count("false_alarms")),
                    color: 3,
                },
                Series {
                    label: "hazardous misses".into(),
                    x: &x,
                    y: col(&count("missed_hazardous")),
                    color: 4,
                },
            ],
            log_x: false,
        },
    ];
    plots::stacked(
        path,
        "Default monitor set: runaway speed ω_r against detection and false alarms",
        "runaway speed ω_r [rad/s]",
        &panels,
        &[],
    )
    .map_err(|e| e.to_string())
}
