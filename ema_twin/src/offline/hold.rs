//! `ema_twin hold`: a nominal hold at +θomax under load.

use super::transient::bag_error;
use super::{fmt_opt, load_config, print_json, OfflineError};
use crate::bag::sim_record::BagHook;
use crate::cli::{Common, HoldLoadsArg};
use crate::progress::Progress;
use ema_model::scenarios::{run_hold_with, HoldLoads, LoadStep};
use std::path::Path;

/// The bag options of `hold`.
#[derive(Debug, Clone, Copy, Default)]
pub struct BagIo<'a> {
    /// `--cmd-bag`: commands to drive the hold with.
    pub cmd_bag: Option<&'a Path>,
    /// `--record`: the bag of simulated topics to write.
    pub record: Option<&'a Path>,
}

/// Runs the command.
pub fn run(
    common: &Common,
    t_end: f64,
    loads: HoldLoadsArg,
    load_step: Option<LoadStep>,
    bags: BagIo<'_>,
) -> Result<(), OfflineError> {
    let cfg = load_config(common)?;
    if !(t_end.is_finite() && t_end > 0.0 && t_end <= 3600.0) {
        return Err(OfflineError::Option {
            option: "--t-end",
            reason: format!("{t_end} must be in (0, 3600] s"),
        });
    }
    let loads = match loads {
        HoldLoadsArg::Static => HoldLoads::Static,
        HoldLoadsArg::Table2 => HoldLoads::Table2,
    };
    let (mut hook, report) = BagHook::new(
        &cfg.node,
        cfg.model.sim.ts,
        (cfg.model.scenario.theta_o, 0.0),
        bags.cmd_bag,
        bags.record,
    )
    .map_err(bag_error)?;
    let mut prog = Progress::new("hold");
    let r = run_hold_with(
        &cfg.model,
        loads,
        t_end,
        load_step,
        &mut hook,
        &mut prog.callback(),
    )?;
    drop(prog);
    hook.finish(report).map_err(bag_error)?.print(bags.cmd_bag);
    if common.json {
        print_json(&serde_json::to_value(&r).expect("serialisable"));
    } else {
        println!(
            "hold at theta = {:.4} rad, Tstatic = {} N m, {:.1} s",
            r.theta_o, r.t_static, r.t_end
        );
        if let Some(st) = r.load_step {
            println!("  load step    {} N m at {} s", st.torque, st.at);
        }
        println!(
            "  iq mean      {:.4} A (Tstatic/(tau_g kt) = {:.4} A)",
            r.iq_mean, r.iq_expected
        );
        println!(
            "  |pos err|    max {:.3e} rad, at end {:.3e} rad",
            r.pos_err_max, r.pos_err_end
        );
        println!("  OSM value    max {:.4} rad/s", r.osm_value_max);
        println!(
            "  confirmed    {}   (first at {})",
            if r.confirmed.is_empty() {
                "none".into()
            } else {
                r.confirmed.join(", ")
            },
            fmt_opt(r.t_fd, 1.0, "s")
        );
    }
    Ok(())
}
