//! Virtual identification: the seed's tests 1–5 on the twin recover
//! Table 3 (ideal sensors, ≤ 2 %), and each estimator recovers known
//! parameters from synthetic signals made without the model.

use ema_analysis::identify::{
    bemf, brake, cogging::Harmonic, electrical, friction::Friction, identify, inertia,
    run_campaign, series::Series, table, Design, PARAMETER_NAMES,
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
}

/// With the Table 1 errors on, the identification still runs and is
/// deterministic; its accuracy is reported (docs/identify.md), not asserted.
#[test]
fn table1_sensors_run_and_are_deterministic() {
    let p = params(SensorProfile::Table1);
    let a = identify(&run_campaign(&p, &|_| {}).unwrap(), &p).unwrap();
    let b = identify(&run_campaign(&p, &|_| {}).unwrap(), &p).unwrap();
    assert_eq!(a, b);
    eprintln!("table1 cogging {:?}", a.cogging);
    for r in table(&a, &p) {
        eprintln!(
            "table1 {:10} true {:12.5e} identified {:12.5e} {:+.3} %",
            r.name,
            r.truth,
            r.identified,
            100.0 * r.rel_error
        );
        assert!(r.identified.is_finite(), "{}", r.name);
    }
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
    let m = inertia::fit_motor_side(&[&s], &design(), kt, 0.0).unwrap();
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
    let b = brake::fit(&[&s], &design(), kt, &fr, &cog, 0.0).unwrap();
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
