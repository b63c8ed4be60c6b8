//! `ema_twin stability`: the discrete linearisation of the closed loops at
//! `Ts` (see `ema_analysis::stability` for the model): poles (continuous
//! equivalent `ln(z)/Ts`), each loop's gain and phase margins, the closed
//! current loop and the SES figures at the drivetrain mode.

use crate::cli::Common;
use crate::offline::{load_config, print_json, OfflineError};
use ema_analysis::stability::{analyse, Point, StabilityReport};

/// Options of `stability`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub common: Common,
}

/// Runs `stability`.
pub fn run(a: &Args) -> Result<(), OfflineError> {
    let cfg = load_config(&a.common)?;
    let r = analyse(&cfg.model).map_err(|e| OfflineError::Option {
        option: "stability",
        reason: e.to_string(),
    })?;
    if a.common.json {
        print_json(&serde_json::to_value(&r).expect("serialisable"));
    } else {
        print_summary(&r);
    }
    Ok(())
}

/// `re ± im j` of the pole pair nearest `omega` [rad/s].
fn pair(p: &Point, omega: f64) -> String {
    match p.pole_near(omega) {
        Some([re, im]) => format!("{re:+.1} ± {im:.0}j"),
        None => "—".into(),
    }
}

fn opt(x: Option<f64>, prec: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.prec$}"))
}

fn print_summary(r: &StabilityReport) {
    println!(
        "Discrete linearisation at Ts = {} s (poles as ln(z)/Ts, rad/s)",
        r.ts
    );
    println!();
    println!(
        "| case | ωm [rad/s] | friction | stable | max Re [1/s] | pair near 600 rad/s | loop | GM [dB] @ Hz | PM [deg] @ Hz |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for p in &r.points {
        for (k, m) in p.margins.iter().enumerate() {
            let head = if k == 0 {
                format!(
                    "| {} | {} | {} | {} | {:+.1} | {} ",
                    p.case,
                    p.omega_m,
                    p.friction,
                    if p.stable { "yes" } else { "no" },
                    p.max_real,
                    pair(p, 600.0)
                )
            } else {
                "| | | | | | ".into()
            };
            println!(
                "{head}| {} | {} @ {} | {} @ {} |",
                m.loop_name,
                opt(m.gain_margin_db, 1),
                opt(m.phase_crossover_hz, 1),
                opt(m.phase_margin_deg, 1),
                opt(m.gain_crossover_hz, 1)
            );
        }
    }
    let c = &r.current_loop;
    println!();
    println!(
        "Closed q-current loop (rotor locked): poles at {:.1} Hz, ζ {:.3}; |iq/iq,ref| = {:.3}, phase {:.1}° at {:.1} Hz",
        c.natural_hz, c.damping, c.gain, c.phase_deg, c.at_hz
    );
    let s = &r.ses;
    println!(
        "SES (Δ in {}): centre {:.1} Hz (drivetrain mode {:.1} Hz at θo = 0.14, {:.1} Hz at 0); section gain {:.4} A/rad, phase {:.1}°; with the current loop {:.1}°; stiffness through an ideal current loop {:.0} N·m/rad",
        s.delta_units,
        s.centre_hz,
        s.mode_hz[0],
        s.mode_hz[1],
        s.gain_at_centre,
        s.phase_at_centre_deg,
        s.phase_with_current_loop_deg,
        s.stiffness_at_centre
    );
}
