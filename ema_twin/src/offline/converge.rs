//! `ema_twin converge`: the §8 step-size study.

use super::{fmt_opt, load_config, print_json, OfflineError};
use crate::cli::Common;
use crate::progress::Progress;
use ema_model::scenarios::run_converge;

/// Runs the command.
pub fn run(common: &Common, max_substeps: u32, tolerance: f64) -> Result<(), OfflineError> {
    let cfg = load_config(common)?;
    if !(1..=1000).contains(&max_substeps) {
        return Err(OfflineError::Option {
            option: "--max-substeps",
            reason: format!("{max_substeps} must be in 1..=1000"),
        });
    }
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(OfflineError::Option {
            option: "--tolerance",
            reason: format!("{tolerance} must be finite and > 0"),
        });
    }
    let mut ns = vec![1u32];
    while *ns.last().expect("non-empty") * 2 <= max_substeps {
        ns.push(ns.last().expect("non-empty") * 2);
    }
    let mut prog = Progress::new("converge");
    let r = run_converge(&cfg.model, &ns, tolerance, &mut prog.callback())?;
    drop(prog);
    if common.json {
        print_json(&serde_json::to_value(&r).expect("serialisable"));
        return Ok(());
    }
    println!("| N | h [s] | t_FD [ms] | dev@FD [mrad] | dev@FC [mrad] | dev max [mrad] | peak ωm [rad/s] | peak |i| [A] | max rel. change vs h/2 |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for row in &r.rows {
        let f = &row.figures;
        println!(
            "| {} | {:.3e} | {} | {} | {} | {:.4} | {:.3} | {:.4} | {} |",
            row.substeps,
            row.h,
            fmt_opt(f.t_fd, 1e3, ""),
            fmt_opt(f.dev_at_fd, 1e3, ""),
            fmt_opt(f.dev_at_fc, 1e3, ""),
            f.dev_max * 1e3,
            f.peak_omega_m,
            f.peak_i,
            match (row.max_rel_change, row.worst_figure) {
                (Some(c), Some(w)) => format!("{:.4} % ({w})", c * 100.0),
                _ => "—".into(),
            }
        );
    }
    println!(
        "coarsest N with every figure changing < {} % on halving h: {}; configured: {}",
        tolerance * 100.0,
        r.recommended_substeps
            .map(|n| n.to_string())
            .unwrap_or("none".into()),
        r.configured_substeps
    );
    Ok(())
}
