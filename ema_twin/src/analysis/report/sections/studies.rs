//! Report sections: identification, compliance and the transient sweeps.

use super::cmd_block;
use super::prose::{self, parse, ComplianceRun, StabilityFig, SweepFig};
use crate::analysis::report::{num, text, Ctx};
use serde_json::Value;
use std::fmt::Write as _;

/// Virtual identification (identify).
pub fn identify(ctx: &mut Ctx) {
    ctx.push("## 4. Virtual identification (the paper's §2.3 tests 1–5 and test 6 of ours)\n\n");
    for sensors in ["ideal", "quantised", "table1"] {
        let (path, link) = ctx.fig(&format!("identify_{sensors}.png"));
        let r = ctx.run(&["identify", "--sensors", sensors, "--plot", &path]);
        let _ = write!(ctx.md, "Sensors `{sensors}`:\n\n");
        cmd_block(ctx, &r);
        match &r.out {
            Ok(v) => {
                let mut t = String::from("| parameter | true | identified | rel. error | test |\n|---|---|---|---|---|\n");
                for p in v
                    .get("parameters")
                    .and_then(Value::as_array)
                    .cloned()
                    .unwrap_or_default()
                {
                    let _ = writeln!(
                        t,
                        "| {} | {} | {} | {} | {} |",
                        text(&p, "name"),
                        p.get("true")
                            .and_then(Value::as_f64)
                            .map(|x| format!("{x:.5e}"))
                            .unwrap_or("—".into()),
                        p.get("identified")
                            .and_then(Value::as_f64)
                            .map(|x| format!("{x:.5e}"))
                            .unwrap_or("—".into()),
                        p.get("rel_error")
                            .and_then(Value::as_f64)
                            .map(|x| format!("{:.3} %", x * 100.0))
                            .unwrap_or("—".into()),
                        p.get("test")
                            .map(|x| x.as_str().map(str::to_string).unwrap_or(x.to_string()))
                            .unwrap_or("—".into()),
                    );
                }
                let _ = write!(t, "\n![identification, sensors {sensors}]({link})\n\n");
                ctx.push(&t);
            }
            Err(_) => ctx.fail("identify", &r),
        }
    }
    ctx.push(
        "**Assumptions.** With `table1` sensors the estimates carry the Table 1 bias and \
         nonlinearity draws `[A10]`; friction estimates depend on the saturated friction law `[A4]`.\n\n",
    );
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
    let r = ctx.run(&[
        "compliance",
        "--amplitude",
        "10",
        "--points",
        pts,
        "--plot",
        &bode,
        "--rejection-plot",
        &rej,
    ]);
    cmd_block(ctx, &r);
    let runs_10 = r.out.as_ref().ok().and_then(parse::<ComplianceRun>);
    match &r.out {
        Ok(v) => {
            let ks = v.get("k_s").and_then(Value::as_f64).unwrap_or(f64::NAN);
            let mut t = format!(
                "Drivetrain alone: `1/ks(θo)` = {} rad/(N·m), `sqrt(ks/Jo)/2π` = {} Hz.\n\n\
                 | SES | resonance [Hz] | peak \\|C\\| [rad/(N·m)] | peak × ks | \\|C\\| at 1 Hz [rad/(N·m)] |\n|---|---|---|---|---|\n",
                v.get("drivetrain_compliance").and_then(Value::as_f64).map(|x| format!("{x:.4e}")).unwrap_or("—".into()),
                num(v, "drivetrain_mode_hz", 1.0, 1)
            );
            for c in v
                .get("curves")
                .and_then(Value::as_array)
                .cloned()
                .unwrap_or_default()
            {
                let _ = writeln!(
                    t,
                    "| {} | {} | {:.4e} | {:.2} | {:.4e} |",
                    if c.get("ses") == Some(&Value::Bool(true)) {
                        "on"
                    } else {
                        "off"
                    },
                    num(&c, "resonance_hz", 1.0, 2),
                    c.get("resonance_mag")
                        .and_then(Value::as_f64)
                        .unwrap_or(f64::NAN),
                    c.get("resonance_mag")
                        .and_then(Value::as_f64)
                        .unwrap_or(f64::NAN)
                        * ks,
                    c.get("low_freq_mag")
                        .and_then(Value::as_f64)
                        .unwrap_or(f64::NAN),
                );
            }
            t.push_str("\n| Table 2 hold | rms θo − θcmd [mrad] | max [mrad] | confirmed |\n|---|---|---|---|\n");
            for l in v
                .get("rejection")
                .and_then(Value::as_array)
                .cloned()
                .unwrap_or_default()
            {
                let _ = writeln!(
                    t,
                    "| SES {} | {} | {} | {} |",
                    if l.get("ses") == Some(&Value::Bool(true)) {
                        "on"
                    } else {
                        "off"
                    },
                    num(&l, "rms_error", 1e3, 4),
                    num(&l, "max_error", 1e3, 4),
                    text(&l, "confirmed")
                );
            }
            let _ = write!(t, "\n![Bode plot of the compliance]({bode_l})\n\n![Table 2 load rejection]({rej_l})\n\n");
            ctx.push(&t);
        }
        Err(_) => ctx.fail("compliance", &r),
    }
    ctx.push("Amplitude dependence (friction and freeplay make the model nonlinear):\n\n");
    let mut t = String::from("| command | SES | resonance [Hz] | peak × ks | \\|C\\| × ks at 1 Hz |\n|---|---|---|---|---|\n");
    let mut fails = Vec::new();
    let (mr, mr_l) = ctx.fig("compliance_bode_motor_rad.png");
    let runs: Vec<Vec<String>> = vec![
        vec![
            "compliance".into(),
            "--amplitude".into(),
            "2".into(),
            "--points".into(),
            pts.into(),
            "--rejection-time".into(),
            "0.2".into(),
        ],
        vec![
            "compliance".into(),
            "--amplitude".into(),
            "40".into(),
            "--points".into(),
            pts.into(),
            "--rejection-time".into(),
            "0.2".into(),
        ],
        vec![
            "compliance".into(),
            "-p".into(),
            "ses.delta_units=motor_rad".into(),
            "--points".into(),
            pts.into(),
            "--plot".into(),
            mr.clone(),
            "--rejection-time".into(),
            "0.5".into(),
        ],
    ];
    let mut amp_runs: Vec<Option<ComplianceRun>> = Vec::new();
    for args in runs {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let r = ctx.run(&refs);
        amp_runs.push(r.out.as_ref().ok().and_then(parse::<ComplianceRun>));
        match &r.out {
            Ok(v) => {
                let ks = v.get("k_s").and_then(Value::as_f64).unwrap_or(f64::NAN);
                for c in v
                    .get("curves")
                    .and_then(Value::as_array)
                    .cloned()
                    .unwrap_or_default()
                {
                    let _ = writeln!(
                        t,
                        "| `{}` | {} | {} | {:.2} | {:.3} |",
                        r.shown,
                        if c.get("ses") == Some(&Value::Bool(true)) {
                            "on"
                        } else {
                            "off"
                        },
                        num(&c, "resonance_hz", 1.0, 2),
                        c.get("resonance_mag")
                            .and_then(Value::as_f64)
                            .unwrap_or(f64::NAN)
                            * ks,
                        c.get("low_freq_mag")
                            .and_then(Value::as_f64)
                            .unwrap_or(f64::NAN)
                            * ks,
                    );
                }
            }
            Err(_) => fails.push(r),
        }
    }
    ctx.push(&t);
    for r in &fails {
        ctx.fail("compliance", r);
    }
    let r = ctx.run(&["stability"]);
    let stab = r.out.as_ref().ok().and_then(parse::<StabilityFig>);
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

/// The SES band of model-spec.md §4.4 [Hz].
const SES_BAND: (f64, f64) = (70.0, 90.0);

/// The §5 prose: what SES does, from the 10 N·m, 40 N·m and motor-radian
/// runs and from `stability --json` (`—` where a run is missing).
fn ses_prose(
    at_10: Option<&ComplianceRun>,
    at_40: Option<&ComplianceRun>,
    motor_rad: Option<&ComplianceRun>,
    stab: Option<&StabilityFig>,
) -> String {
    let pct = |x: Option<f64>| prose::fmt(x, 100.0, 1);
    let (lo, hi) = SES_BAND;
    let change = |r: Option<&ComplianceRun>| {
        r.and_then(|r| r.ses_change(lo, hi))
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
        pct(at_10.and_then(ComplianceRun::peak_change)),
        pct(at_40.and_then(ComplianceRun::peak_change)),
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

fn sweep_table(ctx: &mut Ctx, section: &str, args: &[&str], fig: &str) -> Option<SweepFig> {
    let (path, link) = ctx.fig(&format!("{fig}.png"));
    let mut a: Vec<&str> = args.to_vec();
    a.extend_from_slice(&["--plot", &path]);
    let r = ctx.run(&a);
    cmd_block(ctx, &r);
    match &r.out {
        Ok(v) => {
            let param = text(v, "param");
            let mut t = format!(
                "| {param} | t_FD [ms] | first | dev@t_FD [mrad] | dev@t_FC [mrad] | dev max [mrad] | peak ωm [rad/s] | peak iq [A] | peak \\|i\\| [A] |\n|---|---|---|---|---|---|---|---|---|\n"
            );
            for row in v
                .get("rows")
                .and_then(Value::as_array)
                .cloned()
                .unwrap_or_default()
            {
                let _ = writeln!(
                    t,
                    "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    text(&row, "value"),
                    num(&row, "t_fd", 1e3, 2),
                    text(&row, "first_monitor"),
                    num(&row, "dev_at_fd", 1e3, 2),
                    num(&row, "dev_at_fc", 1e3, 2),
                    num(&row, "dev_max", 1e3, 2),
                    num(&row, "peak_omega_m", 1.0, 1),
                    num(&row, "peak_iq", 1.0, 2),
                    num(&row, "peak_i", 1.0, 2),
                );
            }
            let _ = write!(
                t,
                "\n![{fig} time histories]({link}) \n\n![{fig} figures](report/{fig}_figures.png)\n\n"
            );
            ctx.push(&t);
        }
        Err(_) => ctx.fail(section, &r),
    }
    r.out.as_ref().ok().and_then(parse::<SweepFig>)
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
