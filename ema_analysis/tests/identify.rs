//! Virtual identification: the paper's tests 1–5 and our test 6 (output
//! friction at constant speed) on the twin recover Table 3 (ideal
//! sensors ≤ 2 %; quantised ≤ 2 %, `dvfo` ≤ 10 %; Table 1 sensors on five
//! seeds, ≥ 14 of 16 within 10 % and `Jo` within 5 %), and each estimator
//! recovers known parameters from synthetic signals made without the model.

use ema_analysis::identify::{
    bemf, brake, cogging::Harmonic, electrical, friction::Friction, identify, identify_seeds,
    inertia, output, output_friction, run_campaign, series::Series, spread, table, DeltaZero,
    Design, IdentifyResult, SeedsResult, PARAMETER_NAMES,
};
use ema_model::params::{ModelParams, SensorProfile};

const TS: f64 = 1e-4;

fn params(profile: SensorProfile) -> ModelParams {
    let mut p = ModelParams::default();
    p.sensors.profile = profile;
    p
}

/// The ≤ 2 % bound of the issue, on every parameter of Table 3 the tests
/// identify, against the configured values.
#[test]
fn ideal_sensors_recover_table3_within_2_percent() {
    let p = params(SensorProfile::Ideal);
    let series = run_campaign(&p, &|_| {}).unwrap();
    let id = identify(&series, &p).unwrap();
    let rows = table(&id, &p);
    let names: Vec<&str> = rows.iter().map(|r| r.name).collect();
    assert_eq!(names, PARAMETER_NAMES);
    for r in &rows {
        eprintln!(
            "{:10} true {:12.5e} identified {:12.5e} {:+.4} %",
            r.name,
            r.truth,
            r.identified,
            100.0 * r.rel_error
        );
        assert!(r.test.is_some(), "{} not identified", r.name);
        assert!(
            r.rel_error.abs() <= 0.02,
            "{}: {:+.3} %",
            r.name,
            100.0 * r.rel_error
        );
    }
    // Test 2 confirms R and L at both rotor angles; test 1 at both angles
    // shows L independent of the rotor angle; test 4 sees the same Jm.
    assert!(id.checks.len() >= 9);
    for c in &id.checks {
        let e = (c.value - c.reference) / c.reference;
        assert!(e.abs() <= 0.02, "{}: {:+.3} %", c.name, 100.0 * e);
    }
    // The cogging harmonics found are exactly the configured ones (M = 3, nhd = 10, 20, 24).
    let idx: Vec<u32> = id.cogging.iter().map(|h| h.index).collect();
    assert_eq!(idx, p.motor.cogging_indices, "{:?}", id.cogging);
    json_reads_back(IdentifyResult::new(
        rows,
        &id,
        "ideal",
        "virtual tests",
        &series,
        vec![],
    ));
}

/// `identify --json` reads back to the same result; a `null` relative
/// error (a parameter whose true value is 0) reads as NaN; an unknown
/// parameter name is refused.
fn json_reads_back(r: IdentifyResult) {
    let js = serde_json::to_value(&r).unwrap();
    assert_eq!(js["runs"][0]["run"], r.runs[0].run.as_str());
    assert_eq!(
        serde_json::from_value::<IdentifyResult>(js.clone()).unwrap(),
        r
    );
    let mut inf = js.clone();
    inf["parameters"][0]["rel_error"] = serde_json::Value::Null;
    let back = serde_json::from_value::<IdentifyResult>(inf).unwrap();
    assert!(back.parameters[0].rel_error.is_nan());
    let mut bad = js;
    bad["parameters"][1]["name"] = "R_s".into();
    let e = serde_json::from_value::<IdentifyResult>(bad).unwrap_err();
    assert!(e.to_string().contains("unknown parameter `R_s`"), "{e}");
}

/// Quantisation alone (the twin's default sensors): the target,
/// every parameter of Table 3 within 2 % and `dvfo` within 10 %; the
/// output friction comes from test 6 (test 5 alone gave `Tsfo` −9 %,
/// `ωsfo` −12 %, `dvfo` +265 %, which stay as cross-checks).
#[test]
fn quantised_sensors_recover_table3() {
    let p = params(SensorProfile::Quantised);
    let id = identify(&run_campaign(&p, &|_| {}).unwrap(), &p).unwrap();
    let mut off = Vec::new();
    for r in table(&id, &p) {
        let bound = if r.name == "d_vfo" { 0.10 } else { 0.02 };
        if r.test.is_none() || r.rel_error.abs() > bound {
            off.push(format!("{} {:+.3} %", r.name, 100.0 * r.rel_error));
        }
        if matches!(r.name, "T_sfo" | "omega_sfo" | "d_vfo") {
            assert_eq!(r.test, Some(6), "{r:?}");
        }
    }
    assert!(off.is_empty(), "{off:?}");
    // Test 5's output friction is kept as a cross-check.
    for name in ["T_sfo (test 5)", "omega_sfo (test 5)", "d_vfo (test 5)"] {
        assert!(id.checks.iter().any(|c| c.name == name), "{name}");
    }
}

/// Quantisation alone: the output inertia, which the previous estimator
/// (twice-differentiated angles) put at −79 %, within 2 %, and the motor
/// side, the electrical parameters and the brake within 2 %.
#[test]
fn quantised_sensors_recover_inertias_and_motor_side() {
    let p = params(SensorProfile::Quantised);
    let id = identify(&run_campaign(&p, &|_| {}).unwrap(), &p).unwrap();
    for r in table(&id, &p) {
        eprintln!(
            "quantised {:10} true {:12.5e} identified {:12.5e} {:+.3} %",
            r.name,
            r.truth,
            r.identified,
            100.0 * r.rel_error
        );
        if matches!(r.name, "T_sfo" | "omega_sfo" | "d_vfo") {
            continue;
        }
        assert!(
            r.rel_error.abs() <= 0.02,
            "{}: {:+.3} %",
            r.name,
            100.0 * r.rel_error
        );
    }
    let idx: Vec<u32> = id.cogging.iter().map(|h| h.index).collect();
    assert_eq!(idx, p.motor.cogging_indices, "{:?}", id.cogging);
}

fn table1_seeds() -> Vec<ema_analysis::identify::SeedRun> {
    let p = params(SensorProfile::Table1);
    let runs = identify_seeds(&p, &[1, 2, 3, 4, 5], &|_| {}).unwrap();
    for r in &runs {
        let off: Vec<String> = r
            .rows
            .iter()
            .filter(|x| x.rel_error.abs() > 0.10)
            .map(|x| format!("{} {:+.1} %", x.name, 100.0 * x.rel_error))
            .collect();
        eprintln!(
            "table1 seed {}: off by > 10 %: {off:?}, delta zero {:?}",
            r.seed, r.identified.delta_zero
        );
    }
    runs
}

/// Table 1 sensors (quantisation, bias within ±accuracy, once-per-turn
/// nonlinearity) on seeds 1–5, run in parallel: `Jo` within 5 % on every
/// seed (the output encoder's bias exceeds the freeplay's half-width on
/// seeds 2, 4, 5, where the one-pass deformation zero failed), the
/// spread is consistent, and the result is deterministic.
#[test]
fn table1_sensors_recover_j_o_on_seeds_1_to_5() {
    let runs = table1_seeds();
    assert_eq!(
        runs.iter().map(|r| r.seed).collect::<Vec<_>>(),
        [1, 2, 3, 4, 5]
    );
    for r in &runs {
        let j_o = r.rows.iter().find(|x| x.name == "J_o").unwrap();
        assert!(j_o.rel_error.abs() <= 0.05, "seed {}: {j_o:?}", r.seed);
        // Every other inertia and the electrical and brake parameters within 2 %.
        for x in &r.rows {
            if matches!(
                x.name,
                "L" | "R" | "lambda_m" | "J_m" | "k_b" | "d_b" | "T_sfm" | "d_vfm"
            ) {
                assert!(x.rel_error.abs() <= 0.02, "seed {}: {x:?}", r.seed);
            }
        }
    }
    let sp = spread(&runs.iter().map(|r| r.rows.clone()).collect::<Vec<_>>());
    assert_eq!(sp.len(), PARAMETER_NAMES.len());
    for s in &sp {
        assert!(s.min_rel_error <= s.max_rel_error && s.std >= 0.0, "{s:?}");
        assert!(s.within_band <= runs.len(), "{s:?}");
    }
    let p = params(SensorProfile::Table1);
    let again = identify_seeds(&p, &[2], &|_| {}).unwrap();
    assert_eq!(again[0], runs[1]);
    // `identify --seeds --json` reads back to the same result.
    let res = SeedsResult::new("table1", &[1, 2, 3, 4, 5], &runs);
    assert_eq!(res.spread, sp);
    let js = serde_json::to_value(&res).unwrap();
    assert_eq!(serde_json::from_value::<SeedsResult>(js).unwrap(), res);
}

/// The Table 1 target: on every seed 1–5 at least 14 of the 16
/// parameters within 10 % (`Jo` within 5 %:
/// [`table1_sensors_recover_j_o_on_seeds_1_to_5`]). With test 5 alone
/// seed 2 had 13 (`ωsfo` +13 %, `dvfo`, `T_hd1` −22 %).
#[test]
fn table1_sensors_recover_14_of_16_on_seeds_1_to_5() {
    let runs = table1_seeds();
    assert_eq!(runs.len(), 5);
    let bad: Vec<String> = runs
        .iter()
        .filter(|r| r.rows.iter().filter(|x| x.rel_error.abs() > 0.10).count() > 2)
        .map(|r| format!("seed {}", r.seed))
        .collect();
    assert!(bad.is_empty(), "{bad:?}");
}

/// A series with only the columns an estimator reads.
fn series(test: u8, n: usize) -> Series {
    Series {
        test,
        label: "synthetic".into(),
        t0: 0.0,
        dt: TS,
        theta_m: vec![0.0; n],
        theta_o: vec![0.0; n],
        omega_m: vec![0.0; n],
        omega_o: vec![0.0; n],
        i_abc: vec![[0.0; 3]; n],
        id: vec![0.0; n],
        iq: vec![0.0; n],
        id_ref: vec![0.0; n],
        iq_ref: vec![0.0; n],
        vd: vec![0.0; n],
        vq: vec![0.0; n],
        inverter_enabled: vec![true; n],
        t_m: vec![0.0; n],
        t_shaft: vec![0.0; n],
    }
}

/// R–L circuit with piecewise-constant voltage: the exact solution
/// `i[k+1] = a i[k] + (1 − a) v[k]/R`, `a = e^{−R Ts/L}`.
#[test]
fn electrical_estimator_recovers_r_and_l_from_an_exact_rl_response() {
    let (r, l) = (2.2, 7.0e-3);
    let a = (-r * TS / l).exp();
    let n = 8000;
    let mut s = series(1, n);
    for k in 0..n {
        // Pseudo-random binary voltage (LFSR), ±3 V.
        let bit = ((k / 37) as u32).wrapping_mul(2654435761) >> 31;
        s.vd[k] = if bit == 1 { 3.0 } else { -3.0 };
        if k + 1 < n {
            s.id[k + 1] = a * s.id[k] + (1.0 - a) * s.vd[k] / r;
        }
    }
    let f = electrical::fit(&s, electrical::Axis::D, 4.0).unwrap();
    assert!((f.r / r - 1.0).abs() < 1e-4, "{f:?}");
    assert!((f.l / l - 1.0).abs() < 1e-4, "{f:?}");
}

/// Open-circuit voltage `nd ω λm (−sin φ, cos φ)` at a sweep of speeds.
#[test]
fn bemf_estimator_recovers_the_flux_linkage() {
    let (lambda, phi, nd): (f64, f64, f64) = (0.031, 0.4, 7.0);
    let n = 6000;
    let mut s = series(3, n);
    let wf = 2.0 * std::f64::consts::PI * 2.0;
    for k in 0..n {
        let t = k as f64 * TS;
        // ω = 50 sin(wf t) + 20 rad/s and its exact angle.
        let w = 50.0 * (wf * t).sin() + 20.0;
        s.theta_m[k] = -50.0 / wf * (wf * t).cos() + 20.0 * t;
        s.inverter_enabled[k] = false;
        s.vd[k] = -nd * w * lambda * phi.sin();
        s.vq[k] = nd * w * lambda * phi.cos();
    }
    let f = bemf::fit(&[&s], nd).unwrap();
    assert!((f.lambda_m / lambda - 1.0).abs() < 1e-3, "{f:?}");
    assert!((f.phase - phi).abs() < 1e-3, "{f:?}");
}

/// Classical RK4 of `J ω' = T(t) − f(θ, ω)`, `θ' = ω`, with `m` sub-steps per `TS`.
fn integrate(
    n: usize,
    m: usize,
    j: f64,
    torque: impl Fn(f64) -> f64,
    load: impl Fn(f64, f64) -> f64,
) -> Vec<f64> {
    let h = TS / m as f64;
    let (mut th, mut w) = (0.0, 0.0);
    let mut out = Vec::with_capacity(n);
    let acc = |t: f64, th: f64, w: f64| (torque(t) - load(th, w)) / j;
    for k in 0..n {
        out.push(th);
        for i in 0..m {
            let t = k as f64 * TS + i as f64 * h;
            let (k1t, k1w) = (w, acc(t, th, w));
            let (k2t, k2w) = (
                w + 0.5 * h * k1w,
                acc(t + 0.5 * h, th + 0.5 * h * k1t, w + 0.5 * h * k1w),
            );
            let (k3t, k3w) = (
                w + 0.5 * h * k2w,
                acc(t + 0.5 * h, th + 0.5 * h * k2t, w + 0.5 * h * k2w),
            );
            let (k4t, k4w) = (w + h * k3w, acc(t + h, th + h * k3t, w + h * k3w));
            th += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
            w += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        }
    }
    out
}

fn design() -> Design {
    Design {
        pole_pairs: 4.0,
        tau_g: 100.0,
        k_s_min: 1e4,
        gamma_k: 0.0,
        theta_o_max: 0.2,
        d_s: 0.0,
        // The output follows at θm/τg: inside the freeplay, no shaft torque.
        freeplay: 1.0,
    }
}

/// A free rotor with friction and cogging driven by a smooth torque
/// (several speed levels, both signs, one slow segment inside `ωsf`).
#[test]
fn motor_side_estimator_recovers_inertia_friction_and_cogging() {
    let (j, tsf, wsf, dv) = (6e-5, 0.02, 0.2, 2e-4);
    let cog = [(12u32, 3e-3, 0.3), (30u32, 1e-3, -1.0)];
    let kt = 0.5;
    let fr = Friction {
        t_sf: tsf,
        omega_sf: wsf,
        d_v: dv,
    };
    let tcog = |th: f64| {
        cog.iter()
            .map(|&(n, a, ph)| a * (n as f64 * th + ph).sin())
            .sum::<f64>()
    };
    let drive = |t: f64| {
        0.03 * (2.0 * std::f64::consts::PI * 1.3 * t).sin()
            + 0.025 * (2.0 * std::f64::consts::PI * 7.1 * t).sin()
            + 0.006 * (2.0 * std::f64::consts::PI * 0.21 * t).cos()
    };
    let n = 40_000;
    let th = integrate(n, 20, j, drive, |th, w| fr.torque(w) + tcog(th));
    let mut s = series(5, n);
    for (k, &thk) in th.iter().enumerate() {
        s.theta_m[k] = thk;
        s.theta_o[k] = thk / design().tau_g;
        s.iq[k] = drive(k as f64 * TS) / kt;
    }
    let m = inertia::fit_motor_side(&[&s], &design(), kt, &DeltaZero::default()).unwrap();
    // The estimator's own error on exact data, well inside the 2 % budget
    // (what remains comes from smoothing the nonlinear terms, see
    // `inertia::SMOOTHING`).
    let e = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(e(m.j_m, j) < 5e-3, "{m:?}");
    assert!(e(m.friction.t_sf, tsf) < 5e-3, "{m:?}");
    assert!(e(m.friction.omega_sf, wsf) < 1e-2, "{m:?}");
    assert!(e(m.friction.d_v, dv) < 1e-2, "{m:?}");
    let idx: Vec<u32> = m.cogging.iter().map(|h| h.index).collect();
    assert_eq!(idx, vec![12, 30], "{m:?}");
    for (h, &(_, a, ph)) in m.cogging.iter().zip(&cog) {
        assert!(
            e(h.amplitude, a) < 1e-2 && (h.phase - ph).abs() < 2e-2,
            "{h:?}"
        );
    }
}

/// The output shaft on the drivetrain spring (freeplay, damping) behind
/// a motor whose speed follows square waves, integrated by RK4 with 20
/// sub-steps; the output angle read by a quantised encoder with a zero
/// error larger than the freeplay's half-width (the motor angle exact).
#[test]
fn output_side_estimator_recovers_inertia_friction_and_the_deformation_zero() {
    let d = Design {
        pole_pairs: 4.0,
        tau_g: 400.0,
        k_s_min: 1.2e4,
        gamma_k: 0.0,
        theta_o_max: 0.2,
        d_s: 2.0,
        freeplay: 1.2e-3,
    };
    let (j, fr) = (
        0.05,
        Friction {
            t_sf: 0.4,
            omega_sf: 2e-3,
            d_v: 0.15,
        },
    );
    let (bias, q) = (1.1e-3, 2.0 * std::f64::consts::PI / 1_048_576.0);
    // Motor speed [rad/s]: square waves of 0.1 s, 2 ms raised-cosine edges.
    let levels = [80.0, -80.0, 30.0, -30.0, 8.0, -8.0, 1.0, -1.0];
    let wm = move |t: f64| {
        let i = ((t / 0.1).floor() as usize).min(levels.len() * 2 - 1);
        let tau = t - i as f64 * 0.1;
        let level = |k: usize| {
            if k == 0 {
                0.0
            } else {
                levels[(k - 1) % levels.len()]
            }
        };
        let (a, b) = (level(i), level(i + 1));
        if tau < 2e-3 {
            a + (b - a) * (0.5 - 0.5 * (std::f64::consts::PI * tau / 2e-3).cos())
        } else {
            b
        }
    };
    let n = 16_000;
    let m = 20;
    let h = TS / m as f64;
    let f = |t: f64, x: [f64; 3]| {
        let (thm, tho, wo) = (x[0], x[1], x[2]);
        let ts = d.shaft_torque_at(thm / d.tau_g - tho, tho, wm(t) / d.tau_g - wo);
        [wm(t), wo, (ts - fr.torque(wo)) / j]
    };
    let mut x = [0.0; 3];
    let mut s = series(5, n);
    for k in 0..n {
        s.theta_m[k] = x[0];
        s.theta_o[k] = ((x[1] + bias) / q).round() * q;
        for i in 0..m {
            let t = k as f64 * TS + i as f64 * h;
            let add = |a: [f64; 3], b: [f64; 3], c: f64| {
                [a[0] + c * b[0], a[1] + c * b[1], a[2] + c * b[2]]
            };
            let k1 = f(t, x);
            let k2 = f(t + 0.5 * h, add(x, k1, 0.5 * h));
            let k3 = f(t + 0.5 * h, add(x, k2, 0.5 * h));
            let k4 = f(t + h, add(x, k3, h));
            for c in 0..3 {
                x[c] += h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]);
            }
        }
    }
    let o = output::fit_output_side(&[&s], &d).unwrap();
    let e = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(e(o.j_o, j) < 0.02, "{o:?}");
    assert!(e(o.friction.t_sf, fr.t_sf) < 0.02, "{o:?}");
    assert!(e(o.friction.d_v, fr.d_v) < 0.10, "{o:?}");
    // The zero: −bias (δ = θm/τg − θo reads θo + bias).
    assert!((o.delta_zero.offset + bias).abs() < 1e-5, "{o:?}");
}

/// Test 6's estimator on an exact steady state: the output moving at
/// constant speeds forward and back (stops between the plateaus), the
/// drivetrain in contact on the side of the motion, deformed by
/// `Tfo(v)/ks(θo)`; the motor angle read with a zero error of more than
/// the freeplay (output-referred) and the output angle by a quantised
/// encoder with a scale error (a `δ0(θo)` the estimator never sees).
#[test]
fn output_friction_estimator_recovers_the_friction_law_from_constant_speed_plateaus() {
    let d = Design {
        pole_pairs: 4.0,
        tau_g: 400.0,
        k_s_min: 1.2e4,
        gamma_k: 1e5,
        theta_o_max: 0.14,
        d_s: 2.0,
        freeplay: 1.2e-3,
    };
    let fr = Friction {
        t_sf: 0.4,
        omega_sf: 2e-3,
        d_v: 0.15,
    };
    let (bias, scale, q) = (1.1e-3, 4e-4, 2.0 * std::f64::consts::PI / 1_048_576.0);
    let levels = [5e-4, 1.2e-3, 6e-3, 0.03, 0.1, 0.25];
    let stop = 0.1;
    let hold = |v: f64| (0.1 / v).min(0.8);
    let mut s = series(6, 0);
    let mut x: f64 = 0.0;
    let mut thm = 0.0;
    let push = |s: &mut Series, thm: f64, tho: f64| {
        s.theta_m.push(thm + d.tau_g * bias);
        s.theta_o.push(((tho + scale * tho) / q).round() * q);
    };
    for v in levels {
        for sign in [1.0, -1.0] {
            for _ in 0..(stop / TS) as usize {
                push(&mut s, thm, x);
            }
            let w = sign * v;
            for _ in 0..(hold(v) / TS) as usize {
                x += w * TS;
                let delta = sign * 0.5 * d.freeplay + fr.torque(w) / d.stiffness(x);
                thm = d.tau_g * (x + delta);
                push(&mut s, thm, x);
            }
        }
    }
    let n = s.theta_m.len();
    let full = series(6, n);
    let s = Series {
        theta_m: s.theta_m,
        theta_o: s.theta_o,
        ..full
    };
    let f = output_friction::fit(&[&s], &d).unwrap();
    assert_eq!(f.levels.len(), levels.len(), "{f:?}");
    assert!(f.omega_sf_identified, "{f:?}");
    let e = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(e(f.friction.t_sf, fr.t_sf) < 2e-3, "{f:?}");
    assert!(e(f.friction.omega_sf, fr.omega_sf) < 5e-3, "{f:?}");
    assert!(e(f.friction.d_v, fr.d_v) < 1e-2, "{f:?}");
    // Without a level inside the band, ωsf is reported as not identified.
    let fast: Vec<f64> = levels[2..].to_vec();
    let cut: usize = levels[..2]
        .iter()
        .map(|&v| 2 * ((stop / TS) as usize + (hold(v) / TS) as usize))
        .sum();
    let tail = Series {
        theta_m: s.theta_m[cut..].to_vec(),
        theta_o: s.theta_o[cut..].to_vec(),
        ..series(6, n - cut)
    };
    let g = output_friction::fit(&[&tail], &d).unwrap();
    assert_eq!(g.levels.len(), fast.len(), "{g:?}");
    assert!(!g.omega_sf_identified, "{g:?}");
    assert!(e(g.friction.t_sf, fr.t_sf) < 2e-3, "{g:?}");
    // A run that never holds a speed is refused with the reason.
    let e = output_friction::fit(&[&series(6, 20_000)], &d).unwrap_err();
    assert!(e.to_string().contains("constant-speed levels"), "{e}");
}

/// A rotor on a spring–damper (the brake) driven by current steps.
#[test]
fn brake_estimator_recovers_stiffness_and_damping() {
    let (j, kb, db) = (5e-5, 120.0, 0.03);
    let fr = Friction {
        t_sf: 0.01,
        omega_sf: 0.05,
        d_v: 1e-4,
    };
    let cog = vec![Harmonic {
        index: 8,
        amplitude: 2e-3,
        phase: 0.7,
        std_err: 0.0,
    }];
    let kt = 0.3;
    // Levels of 20 ms joined by 1 ms raised-cosine transitions (a current
    // loop's output is continuous).
    let levels = [0.0, 1.0, -1.0, 2.5, -2.5, 0.5];
    let iq = move |t: f64| {
        let i = (t / 0.02).floor() as usize;
        let tau = t - i as f64 * 0.02;
        let (a, b) = (levels[(i + 5) % 6], levels[i % 6]);
        if tau < 1e-3 {
            a + (b - a) * (0.5 - 0.5 * (std::f64::consts::PI * tau / 1e-3).cos())
        } else {
            b
        }
    };
    let th_lock = 0.0;
    let n = 12_000;
    let th = integrate(
        n,
        20,
        j,
        |t| kt * iq(t),
        |th, w| kb * (th - th_lock) + db * w + fr.torque(w) + cog[0].torque(th),
    );
    let mut s = series(4, n);
    for (k, &thk) in th.iter().enumerate() {
        s.theta_m[k] = thk;
        s.theta_o[k] = thk / design().tau_g;
        s.iq[k] = iq(k as f64 * TS);
    }
    let b = brake::fit(&[&s], &design(), kt, &fr, &cog, &DeltaZero::default()).unwrap();
    assert!((b.k_b / kb - 1.0).abs() < 2e-3, "{b:?}");
    assert!((b.d_b / db - 1.0).abs() < 2e-2, "{b:?}");
    assert!((b.j_m / j - 1.0).abs() < 1e-2, "{b:?}");
}

/// An unusable series is refused with the reason, not a panic.
#[test]
fn bad_series_is_refused_clearly() {
    let mut s = series(1, 50);
    let e = electrical::fit(&s, electrical::Axis::D, 4.0).unwrap_err();
    assert!(e.to_string().contains("at least 100"), "{e}");
    s = series(1, 500);
    s.vd.pop();
    let e = electrical::fit(&s, electrical::Axis::D, 4.0).unwrap_err();
    assert!(e.to_string().contains("vd"), "{e}");
    let s = series(3, 500);
    let e = bemf::fit(&[&s], 4.0).unwrap_err();
    assert!(e.to_string().contains("lambda_m"), "{e}");
    assert!(identify(&[], &ModelParams::default()).is_err());
}
