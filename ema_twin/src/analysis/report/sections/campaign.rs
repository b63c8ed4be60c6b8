//! Report section: the Monte Carlo campaign and the CLI-level shard check.

use super::prose::{counts, fmt};
use crate::analysis::report::{CommandRun, Ctx};
use ema_analysis::montecarlo::{McResult, Stats, VariantSummary};
use std::fmt::Write as _;

/// A statistic `q` of `s` [s or rad] in ms or mrad, one decimal; `—`
/// without values.
fn st(s: Option<&Stats>, q: fn(&Stats) -> f64) -> String {
    fmt(s.map(q), 1e3, 1)
}

/// The cells both §7 tables open a variant's row with: OSM variant,
/// detected, missed, missed with a hazardous deviation, first monitors.
fn detection_cells(s: &VariantSummary) -> String {
    format!(
        "{} | {} | {} | {} | {}",
        s.osm,
        s.detected,
        s.missed,
        s.missed_hazardous,
        counts(&s.first_monitor)
    )
}

/// The §7 table's row of one variant.
fn summary_row(s: &VariantSummary) -> String {
    format!(
        "| {} | {} / {} / {} / {} | {} / {} / {} | {} / {} | {} |",
        detection_cells(s),
        st(s.t_fd.as_ref(), |x| x.p05),
        st(s.t_fd.as_ref(), |x| x.p50),
        st(s.t_fd.as_ref(), |x| x.p95),
        st(s.t_fd.as_ref(), |x| x.max),
        st(s.dev_max.as_ref(), |x| x.p50),
        st(s.dev_max.as_ref(), |x| x.p95),
        st(s.dev_max.as_ref(), |x| x.max),
        s.false_alarms,
        s.holds,
        counts(&s.false_alarm_monitors),
    )
}

/// The Monte Carlo campaign and the shard check.
pub fn montecarlo(ctx: &mut Ctx) {
    ctx.push("## 7. Monitor robustness: Monte Carlo (the paper's open question)\n\n");
    let n = ctx.mc_n.to_string();
    let (holds, hold_time) = if ctx.quick { ("6", "5") } else { ("20", "10") };
    let (path, link) = ctx.fig("montecarlo.png");
    let args = [
        "montecarlo",
        &n,
        "--seed",
        "1",
        "--holds",
        holds,
        "--hold-time",
        hold_time,
        "--plot",
        &path,
    ];
    if let Some((m, r)) = ctx.run_typed::<McResult>("montecarlo", &args) {
        ctx.push(&campaign_text(&m, &r, &link));
    }
    long_window(ctx, &n);
    ctx.push(
        "**Assumptions.** Everything here depends on the monitor thresholds and counters \
         `[A15]`, the persistence rule `[A14]`, the OSM filter `[A17]`, the monitor set `[A20]`–`[A24]` \
         (the d-axis command monitor `[A24]` is silent on commands at the voltage limit), the sensor error model \
         `[A10]` (the phase-current sensors clip at ±10 A: a large random `vd` drives the \
         currents past the range, and the clipped phases then trip the currents-consistency \
         monitor), the random-load model `[A8]`, the voltage limit `[A18]` and the choice of the \
         perturbed parameters and their uniform ± range. A missed detection is \"no confirmed \
         monitor within `t_end`\"; it matters when the deviation is large.\n\n",
    );
    shard_check(ctx);
}

/// The §7 campaign's description and table (figures of `m`); the run
/// time from the command's stderr (`r`).
fn campaign_text(m: &McResult, r: &CommandRun, link: &str) -> String {
    let cfg = &m.campaign.config;
    let mut t = format!(
        "{} random hardovers (`vq`, `vd` uniform in ±28 V at `t_FI = 0`), random harmonic \
         phases, the random load part, Table 1 sensor-error draws and every Table 3 \
         parameter perturbed uniformly within ±{} %, run to {} s; {} nominal holds of {} s \
         under the full Table 2 loads with the same kinds of draws. Each sample runs with \
         both OSM variants (paired).\n\n\
         | OSM | detected | missed | missed with dev max > {:.0} mrad | first monitor | t_FD p5 / p50 / p95 / max [ms] | dev max p50 / p95 / max [mrad] | false alarms / holds | false-alarm monitors |\n|---|---|---|---|---|---|---|---|---|\n",
        cfg.n,
        fmt(Some(cfg.perturb_pct), 1.0, 1),
        fmt(Some(cfg.t_end), 1.0, 2),
        cfg.holds,
        fmt(Some(cfg.hold_time), 1.0, 1),
        m.campaign.hazard_threshold * 1e3
    );
    for s in &m.summary {
        let _ = writeln!(t, "{}", summary_row(s));
    }
    let bench: Vec<&str> = r
        .stderr
        .lines()
        .filter(|l| l.contains("transients/s"))
        .collect();
    let _ = write!(
        t,
        "\nRun time (this machine, printed by the command on stderr): {} ({:.1} s wall for the whole command).\n\n\
         ![t_FD histogram]({link})\n\n![dev max histogram](report/montecarlo_dev.png)\n\n",
        bench.first().map(|s| s.trim_start_matches("montecarlo: ")).unwrap_or("—"),
        r.wall
    );
    t
}

/// The longer observation window (no holds, `t_end` = 1 s) on `n` transients.
fn long_window(ctx: &mut Ctx, n: &str) {
    ctx.push("Longer observation window (are the missed detections only late?):\n\n");
    let args = [
        "montecarlo",
        n,
        "--seed",
        "1",
        "--holds",
        "0",
        "--t-end",
        "1",
    ];
    let Some((m, _)) = ctx.run_typed::<McResult>("montecarlo", &args) else {
        return;
    };
    let mut t = String::from(
        "| OSM | detected | missed | missed with dev max > threshold | first monitor | t_FD p95 / max [ms] |\n|---|---|---|---|---|---|\n",
    );
    for s in &m.summary {
        let _ = writeln!(
            t,
            "| {} | {} / {} |",
            detection_cells(s),
            st(s.t_fd.as_ref(), |x| x.p95),
            st(s.t_fd.as_ref(), |x| x.max),
        );
    }
    t.push('\n');
    ctx.push(&t);
}

fn shard_check(ctx: &mut Ctx) {
    ctx.push("### 7.1 Sharding check\n\n");
    let dir = std::env::temp_dir().join(format!("ema_report_{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        let _ = write!(
            ctx.md,
            "> **MISSING** — cannot create {}: {e}\n\n",
            dir.display()
        );
        ctx.failed.push("shard check".into());
        return;
    }
    let base = [
        "montecarlo",
        "40",
        "--seed",
        "7",
        "--holds",
        "2",
        "--hold-time",
        "1",
    ];
    let whole = ctx.run(&base);
    let mut files = Vec::new();
    let mut ok = whole.out.is_ok();
    for k in 0..3 {
        let spec = format!("{k}/3");
        let mut a = base.to_vec();
        a.extend_from_slice(&["--shard", &spec]);
        let r = ctx.run(&a);
        match &r.out {
            Ok(_) => {
                let f = dir.join(format!("shard{k}.json"));
                ok &= std::fs::write(&f, &r.stdout).is_ok();
                files.push(f.display().to_string());
            }
            Err(_) => ok = false,
        }
    }
    let mut m = vec!["montecarlo-merge"];
    m.extend(files.iter().rev().map(String::as_str));
    let merged = ctx.run(&m);
    let same = whole.out.is_ok() && merged.out.is_ok() && whole.stdout == merged.stdout;
    let _ = std::fs::remove_dir_all(&dir);
    if ok && same {
        ctx.push(
            "`ema_twin montecarlo 40 --seed 7 --holds 2 --hold-time 1 --shard K/3 --json` for \
             K = 0, 1, 2, merged by `ema_twin montecarlo-merge` (files in reverse order), gives \
             byte for byte the JSON of the unsharded run (also checked by \
             `ema_analysis/tests/montecarlo.rs` and `tests/test_analyses_cli.py`).\n\n",
        );
    } else {
        ctx.push("> **MISSING — the shard check failed**: the merged result differs from the unsharded run, or a command failed.\n\n");
        if let Err(e) = &merged.out {
            let _ = write!(ctx.md, "> merge: {e}\n\n");
        }
        ctx.failed.push("shard check".into());
    }
}
