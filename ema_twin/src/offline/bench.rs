//! `ema_twin bench`: real-time factor and ns per control step of the model
//! (single thread, this build, the configured default step), for the
//! failure transient and a 10 s nominal hold under the full Table 2 loads.

use super::{load_config, print_json, OfflineError};
use crate::cli::Common;
use ema_model::scenarios::{no_progress, run_hold, run_transient, HoldLoads};
use serde_json::json;
use std::time::Instant;

/// Runs the command.
pub fn run(common: &Common, repeat: u32) -> Result<(), OfflineError> {
    let cfg = load_config(common)?;
    let p = cfg.model;
    let repeat = repeat.max(1);
    let ts = p.sim.ts;

    // Failure transient: 1 s of simulated time after the fault.
    let mut pt = p.clone();
    pt.scenario.t_end = 1.0;
    let mut best_t = f64::INFINITY;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let r = run_transient(&pt, false, &mut no_progress)?;
        best_t = best_t.min(t0.elapsed().as_secs_f64());
        std::hint::black_box(r);
    }
    let steps_t = (pt.scenario.t_end / ts).round() + 1.0;

    let t_hold = 10.0;
    let mut best_h = f64::INFINITY;
    for _ in 0..repeat {
        let t0 = Instant::now();
        let r = run_hold(&p, HoldLoads::Table2, t_hold, None, &mut no_progress)?;
        best_h = best_h.min(t0.elapsed().as_secs_f64());
        std::hint::black_box(r);
    }
    let steps_h = (t_hold / ts).round();
    let v = json!({
        "h": p.h(),
        "substeps": p.sim.substeps,
        "profile": if cfg!(debug_assertions) { "debug" } else { "release" },
        "transient": {
            "sim_time": pt.scenario.t_end,
            "wall_time": best_t,
            "rtf": pt.scenario.t_end / best_t,
            "ns_per_control_step": best_t / steps_t * 1e9,
        },
        "hold": {
            "sim_time": t_hold,
            "wall_time": best_h,
            "rtf": t_hold / best_h,
            "ns_per_control_step": best_h / steps_h * 1e9,
        },
        "rtf": (pt.scenario.t_end / best_t).min(t_hold / best_h),
        "ns_per_control_step": (best_t / steps_t).max(best_h / steps_h) * 1e9,
    });
    if common.json {
        print_json(&v);
    } else {
        println!(
            "model benchmark (single thread, h = {:e} s, best of {repeat})",
            p.h()
        );
        println!(
            "  failure transient  rtf {:8.1}   {:7.1} ns/control step",
            v["transient"]["rtf"].as_f64().unwrap_or(0.0),
            v["transient"]["ns_per_control_step"]
                .as_f64()
                .unwrap_or(0.0)
        );
        println!(
            "  10 s Table 2 hold  rtf {:8.1}   {:7.1} ns/control step",
            v["hold"]["rtf"].as_f64().unwrap_or(0.0),
            v["hold"]["ns_per_control_step"].as_f64().unwrap_or(0.0)
        );
    }
    Ok(())
}
