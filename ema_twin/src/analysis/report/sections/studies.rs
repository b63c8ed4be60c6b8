//! Report sections: identification, compliance and the transient sweeps,
//! each run read into the result struct its command prints.

use super::prose::{self, fmt};
use crate::analysis::report::{names, Ctx};
use ema_analysis::compliance::ComplianceResult;
use ema_analysis::identify::IdentifyResult;
use ema_analysis::stability::StabilityReport;
use ema_analysis::sweep::SweepResult;
use std::fmt::Write as _;

/// "on" or "off".
fn on_off(on: bool) -> &'static str {
    if on {
        "on"
    } else {
        "off"
    }
}

/// A relative error [-] as "x.xxx %", `—` when not finite (`null` in the
/// JSON).
fn rel_pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3} %", x * 100.0)
    } else {
        "—".into()
    }
}

/// Virtual identification (identify).
pub fn identify(ctx: &mut Ctx) {
    ctx.push("## 4. Virtual identification (the paper's §2.3 tests 1–5 and test 6 of ours)\n\n");
    for sensors in ["ideal", "quantised", "table1"] {
        let (path, link) = ctx.fig(&format!("identify_{sensors}.png"));
        let _ = write!(ctx.md, "Sensors `{sensors}`:\n\n");
        let args = ["identify", "--sensors", sensors, "--plot", &path];
        let Some((id, _)) = ctx.run_typed::<IdentifyResult>("identify", &args) else {
            continue;
        };
        let mut t = String::from(
            "| parameter | true | identified | rel. error | test |\n|---|---|---|---|---|\n",
        );
        for p in &id.parameters {
            let _ = writeln!(
                t,
                "| {} | {:.5e} | {:.5e} | {} | {} |",
                p.name,
                p.truth,
                p.identified,
                rel_pct(p.rel_error),
                p.test.map_or_else(|| "—".into(), |n| n.to_string()),
            );
        }
        let _ = write!(t, "\n![identification, sensors {sensors}]({link})\n\n");
        ctx.push(&t);
    }
    ctx.push(
        "**Assumptions.** With `table1` sensors the estimates carry the Table 1 bias and \
         nonlinearity draws `[A10]`; friction estimates depend on the saturated friction law `[A4]`.\n\n",
    );
}

/// The §5 tables of the 10 N·m run: the curves' figures and the load
/// rejection.
fn compliance_tables(c: &ComplianceResult, bode_l: &str, rej_l: &str) -> String {
    let ks = c.k_s;
    let mut t = format!(
        "Drivetrain alone: `1/ks(θo)` = {:.4e} rad/(N·m), `sqrt(ks/Jo)/2π` = {} Hz.\n\n\
         | SES | resonance [Hz] | peak \\|C\\| [rad/(N·m)] | peak × ks | \\|C\\| at 1 Hz [rad/(N·m)] |\n|---|---|---|---|---|\n",
        c.drivetrain_compliance,
        fmt(Some(c.drivetrain_mode_hz), 1.0, 1)
    );
    for k in &c.curves {
        let _ = writeln!(
            t,
            "| {} | {} | {:.4e} | {:.2} | {:.4e} |",
            on_off(k.ses),
            fmt(Some(k.resonance_hz), 1.0, 2),
            k.resonance_mag,
            k.resonance_mag * ks,
            k.low_freq_mag,
        );
    }
    t.push_str(
        "\n| Table 2 hold | rms θo − θcmd [mrad] | max [mrad] | confirmed |\n|---|---|---|---|\n",
    );
    for l in &c.rejection {
        let _ = writeln!(
            t,
            "| SES {} | {} | {} | {} |",
            on_off(l.ses),
            fmt(Some(l.rms_error), 1e3, 4),
            fmt(Some(l.max_error), 1e3, 4),
            names(&l.confirmed)
        );
    }
    let _ = write!(
        t,
        "\n![Bode plot of the compliance]({bode_l})\n\n![Table 2 load rejection]({rej_l})\n\n"
    );
    t
}

/// Dynamic compliance and load rejection.
pub fn compliance(ctx: &mut Ctx) {
    ctx.push("## 5. Load-disturbance rejection and dynamic compliance (model-spec.md §7.2)\n\n");
    ctx.push(
        "Sine dwell of an extra output torque around the hold at +0.14 rad under −100 N·m \
         (method: [analyses.md](analyses.md#compliance)); `C = θo/Text`, SES on and off.\n\n",
    );
    let pts = if ctx.quick { "24" } else { "40" };
    let (bode, bode_l) = ctx.fig("compliance_bode.png");
    let (rej, rej_l) = ctx.fig("compliance_rejection.png");
    let args = [
        "compliance",
        "--amplitude",
        "10",
        "--points",
        pts,
        "--plot",
        &bode,
        "--rejection-plot",
        &rej,
    ];
    let runs_10 = ctx
        .run_typed::<ComplianceResult>("compliance", &args)
        .map(|(c, _)| c);
    if let Some(c) = &runs_10 {
        ctx.push(&compliance_tables(c, &bode_l, &rej_l));
    }
    let (mr, mr_l) = ctx.fig("compliance_bode_motor_rad.png");
    let amp_runs = amplitude_runs(ctx, pts, &mr);
    let mut r = ctx.run(&["stability"]);
    let stab = r.typed::<StabilityReport>();
    if stab.is_none() {
        ctx.fail("compliance", &r);
    }
    let text = ses_prose(
        runs_10.as_ref(),
        amp_runs.get(1).and_then(Option::as_ref),
        amp_runs.get(2).and_then(Option::as_ref),
        stab.as_ref(),
    );
    let _ = write!(
        ctx.md,
        "\n![compliance with SES on Δ in motor radians]({mr_l})\n\n{text}"
    );
}

/// The §5 amplitude-dependence table: 2 N·m, 40 N·m and Δ in motor
/// radians (its Bode plot to `mr`); the runs, `None` where one failed.
fn amplitude_runs(ctx: &mut Ctx, pts: &str, mr: &str) -> Vec<Option<ComplianceResult>> {
    ctx.push("Amplitude dependence (friction and freeplay make the model nonlinear):\n\n");
    let mut t = String::from("| command | SES | resonance [Hz] | peak × ks | \\|C\\| × ks at 1 Hz |\n|---|---|---|---|---|\n");
    let mut fails = Vec::new();
    let runs: [&[&str]; 3] = [
        &[
            "--amplitude",
            "2",
            "--points",
            pts,
            "--rejection-time",
            "0.2",
        ],
        &[
            "--amplitude",
            "40",
            "--points",
            pts,
            "--rejection-time",
            "0.2",
        ],
        &[
            "-p",
            "ses.delta_units=motor_rad",
            "--points",
            pts,
            "--plot",
            mr,
            "--rejection-time",
            "0.5",
        ],
    ];
    let mut amp_runs: Vec<Option<ComplianceResult>> = Vec::new();
    for opts in runs {
        let mut args = vec!["compliance"];
        args.extend_from_slice(opts);
        let mut r = ctx.run(&args);
        let c = r.typed::<ComplianceResult>();
        match &c {
            Some(c) => {
                for k in &c.curves {
                    let _ = writeln!(
                        t,
                        "| `{}` | {} | {} | {:.2} | {:.3} |",
                        r.shown,
                        on_off(k.ses),
                        fmt(Some(k.resonance_hz), 1.0, 2),
                        k.resonance_mag * c.k_s,
                        k.low_freq_mag * c.k_s,
                    );
                }
            }
            None => fails.push(r),
        }
        amp_runs.push(c);
    }
    ctx.push(&t);
    for r in &fails {
        ctx.fail("compliance", r);
    }
    amp_runs
}

/// The SES band of model-spec.md §4.4 [Hz].
const SES_BAND: (f64, f64) = (70.0, 90.0);

/// The §5 prose: what SES does, from the 10 N·m, 40 N·m and motor-radian
/// runs and from `stability --json` (`—` where a run is missing).
fn ses_prose(
    at_10: Option<&ComplianceResult>,
    at_40: Option<&ComplianceResult>,
    motor_rad: Option<&ComplianceResult>,
    stab: Option<&StabilityReport>,
) -> String {
    let pct = |x: Option<f64>| prose::fmt(x, 100.0, 1);
    let (lo, hi) = SES_BAND;
    let change = |r: Option<&ComplianceResult>| {
        r.and_then(|r| prose::ses_change(r, lo, hi))
            .map_or_else(|| "—".into(), |c| c.summary())
    };
    let ks = at_10.map(|r| r.k_s);
    let (cl, ses) = (stab.map(|s| &s.current_loop), stab.map(|s| &s.ses));
    format!(
        "**What SES does** (model-spec.md §4.4; `ema_twin stability` for the section and the \
         current loop). The SES gain and the units of Δ are `[A13]`. Read as the table prints it \
         (Δ in output radians, `kSES = 1e3`), the section adds {} N·m/rad at its {} Hz centre \
         through an ideal current loop, {} % of `ks(θo)`: over {lo}–{hi} Hz SES changes `|C|` by \
         {} at 10 N·m, and the peaks differ by {} %. At 40 N·m the resonant shaft torque exceeds \
         the 100 N·m preload and crosses the freeplay, so the peak is sensitive to small changes, \
         SES's included: the peaks differ by {} %. With Δ in motor radians (τg times more) SES \
         changes `|C|` over {lo}–{hi} Hz by {}. The section has the phase §4.4 asks for ({}° at \
         its centre), but the closed current loop is not slow: its poles are at {} Hz with ζ {}, \
         and at {} Hz it has gain {} and phase {}°, so the SES current reaches the motor at {}° \
         instead of 180° (part stiffness, part negative damping). The low-frequency compliance \
         is set by the position and speed loops (integral action: `C → 0` at DC); between ~10 Hz \
         and the resonance it approaches `1/ks`. The resonance's height depends on the amplitude \
         (output friction `[A4]`, freeplay).\n\n",
        prose::fmt(ses.map(|s| s.stiffness_at_centre), 1.0, 1),
        prose::fmt(ses.map(|s| s.centre_hz), 1.0, 1),
        pct(ses.zip(ks).map(|(s, k)| s.stiffness_at_centre / k)),
        change(at_10),
        pct(at_10.and_then(prose::peak_change)),
        pct(at_40.and_then(prose::peak_change)),
        change(motor_rad),
        prose::fmt(ses.map(|s| s.phase_at_centre_deg), 1.0, 1),
        prose::fmt(cl.map(|c| c.natural_hz), 1.0, 1),
        prose::fmt(cl.map(|c| c.damping), 1.0, 3),
        prose::fmt(cl.map(|c| c.at_hz), 1.0, 1),
        prose::fmt(cl.map(|c| c.gain), 1.0, 2),
        prose::fmt(cl.map(|c| c.phase_deg), 1.0, 1),
        prose::fmt(ses.map(|s| s.phase_with_current_loop_deg), 1.0, 1),
    )
}

/// One sweep's table and figures; the result, for the footer.
fn sweep_table(ctx: &mut Ctx, section: &str, args: &[&str], fig: &str) -> Option<SweepResult> {
    let (path, link) = ctx.fig(&format!("{fig}.png"));
    let mut a: Vec<&str> = args.to_vec();
    a.extend_from_slice(&["--plot", &path]);
    let (s, _) = ctx.run_typed::<SweepResult>(section, &a)?;
    let mut t = format!(
        "| {} | t_FD [ms] | first | dev@t_FD [mrad] | dev@t_FC [mrad] | dev max [mrad] | peak ωm [rad/s] | peak iq [A] | peak \\|i\\| [A] |\n|---|---|---|---|---|---|---|---|---|\n",
        s.param
    );
    for row in &s.rows {
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            row.value,
            fmt(row.t_fd, 1e3, 2),
            row.first_monitor.unwrap_or("—"),
            fmt(row.dev_at_fd, 1e3, 2),
            fmt(row.dev_at_fc, 1e3, 2),
            fmt(Some(row.dev_max), 1e3, 2),
            fmt(Some(row.peak_omega_m), 1.0, 1),
            fmt(Some(row.peak_iq), 1.0, 2),
            fmt(Some(row.peak_i), 1.0, 2),
        );
    }
    let _ = write!(
        t,
        "\n![{fig} time histories]({link}) \n\n![{fig} figures](report/{fig}_figures.png)\n\n"
    );
    ctx.push(&t);
    Some(s)
}

/// Parameter sweeps of the failure transient.
pub fn sweeps(ctx: &mut Ctx) {
    ctx.push("## 6. Failure-transient sweeps\n\n");
    ctx.push("### 6.1 BEMF damper resistance `Rd` `[A1]`, default and literal OSM\n\n");
    sweep_table(
        ctx,
        "sweeps",
        &[
            "sweep",
            "--param",
            "rd",
            "--values",
            "0,1.53,5,15,30,60,150",
        ],
        "sweep_rd",
    );
    sweep_table(
        ctx,
        "sweeps",
        &[
            "sweep",
            "--param",
            "rd",
            "--values",
            "0,1.53,5,15,30,60,150",
            "--osm-filter",
            "none",
        ],
        "sweep_rd_literal",
    );
    ctx.push(
        "The damper's braking torque `1.5 nd² λm² ω R'/(R'² + (nd ω L)²)` peaks at \
         `R' = R + Rd = nd ω L`, i.e. `Rd` ≈ 20–37 Ω over the runaway speeds (model-spec.md §2.1): \
         the deviation is smallest near 30–60 Ω and grows on both sides; it never exceeds 49 N·m at the \
         output, so it slows the runaway without stopping it.\n\n",
    );
    ctx.push("### 6.2 OSM speed filter `[A17]`: the price of no false alarm\n\n");
    ctx.facts.osm_sweep = sweep_table(
        ctx,
        "sweeps",
        &[
            "sweep",
            "--param",
            "osm_filter",
            "--values",
            "none,default,0.5,1,2,5",
        ],
        "sweep_osm",
    );
    ctx.push(
        "A lower cut-off delays the detection and lets the runaway go further; §2 and §7 give \
         the other side (false alarms).\n\n",
    );
    ctx.push("### 6.3 Signs of the static load and of the hardover voltage `[A7]`, `[A16]`\n\n");
    sweep_table(
        ctx,
        "sweeps",
        &[
            "sweep", "--param", "tstatic", "--values", "-100,100", "--t-end", "0.5",
        ],
        "sweep_tstatic",
    );
    sweep_table(
        ctx,
        "sweeps",
        &[
            "sweep", "--param", "vq", "--values", "-28,28", "--t-end", "0.5",
        ],
        "sweep_vq",
    );
    ctx.push("### 6.4 Brake engagement delay `t_FC − t_FD` (51 ms in the paper)\n\n");
    sweep_table(
        ctx,
        "sweeps",
        &[
            "sweep",
            "--param",
            "brake_delay",
            "--values",
            "0.01,0.03,0.051,0.08,0.1",
            "--t-end",
            "0.3",
        ],
        "sweep_brake_delay",
    );
}
