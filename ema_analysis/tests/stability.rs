//! `ema_analysis::stability`: the discrete linearisation of the COM lane's
//! loops, against an independent linearisation's figures and against the
//! nonlinear twin's own speed-loop rig (identification test 5's bench with
//! Table 4's speed PI).

use ema_analysis::identify::rig::{Drive, Rig, RigSetup};
use ema_analysis::stability::{
    analyse, current_loop, hold, ses_figures, ses_response, speed_loop, FrictionTreatment,
    StabilityReport,
};
use ema_model::params::{SensorProfile, SesDeltaUnits};
use ema_model::ModelParams;

/// The speed-loop mode is near 600 rad/s (~97 Hz).
const MODE: f64 = 600.0;

fn ideal() -> ModelParams {
    let mut p = ModelParams::default();
    p.sensors.profile = SensorProfile::Ideal;
    p
}

/// An independent discrete linearisation (ZOH plant, forward-Euler PIs,
/// backward difference + 1 kHz low-pass) found the speed-loop pole pair at
/// +13.5 ± 605j 1/s near ωm = 0, −53 1/s at 20 rad/s, unstable below about
/// 8 rad/s and above about 50 rad/s, stable from 10 to 40 rad/s.
#[test]
fn speed_loop_pole_pair_matches_the_independent_linearisation() {
    let p = ideal();
    let pt = |w: f64| speed_loop(&p, w).unwrap();
    let z = pt(0.0).pole_near(MODE).unwrap();
    assert!(
        (z[0] - 13.5).abs() < 2.0 && (z[1] - 605.0).abs() < 10.0,
        "ωm = 0: {z:?}"
    );
    // At 20 rad/s the speed-loop pair has moved up to ~640 rad/s.
    let z = pt(20.0).pole_near(640.0).unwrap();
    assert!((z[0] + 53.0).abs() < 5.0, "ωm = 20: {z:?}");
    for w in [0.0, 5.0, 60.0, 100.0] {
        assert!(!pt(w).stable, "unstable at {w} rad/s: {:?}", pt(w).poles);
    }
    for w in [10.0, 20.0, 40.0] {
        assert!(pt(w).stable, "stable at {w} rad/s: {:?}", pt(w).poles);
    }
    // The crossings: below ~8 rad/s and above ~50 rad/s.
    assert!(!pt(7.0).stable && pt(11.0).stable);
    assert!(pt(45.0).stable && !pt(55.0).stable);
}

/// Peak-to-peak / 2 of the motor speed over the last 0.1 s of a 0.6 s
/// speed-loop run at `omega_ref`, and its zero-crossing frequency [rad/s].
fn rig_oscillation(p: &ModelParams, omega_ref: f64) -> (f64, f64) {
    let setup = RigSetup {
        test: 5,
        theta_m0: 0.0,
        brakes: false,
        drag: false,
        speed_pi: None, // Table 4
    };
    let mut rig = Rig::new(p, setup, "speed").unwrap();
    let n = (0.6 / p.sim.ts).round() as usize;
    for _ in 0..n {
        rig.step(Drive::Speed { omega_ref });
    }
    let s = rig.finish();
    let tail = &s.omega_m[n - (0.1 / p.sim.ts).round() as usize..];
    let (lo, hi) = tail
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &w| {
            (a.min(w), b.max(w))
        });
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    let crossings = tail
        .windows(2)
        .filter(|w| (w[0] - mean).signum() != (w[1] - mean).signum())
        .count();
    let freq = std::f64::consts::PI * crossings as f64 / 0.1;
    (0.5 * (hi - lo), freq)
}

/// The pole pair's sign against the nonlinear rig: a sustained oscillation
/// at 2 rad/s demand (unstable pair), decayed at 10 rad/s (stable pair),
/// large at 100 rad/s (unstable pair); the rig's oscillation frequency is
/// the pair's within 10 %.
#[test]
fn pole_pair_sign_change_matches_the_speed_loop_rig() {
    let p = ideal();
    // At 10 rad/s the pair (−1.2 1/s) decays too slowly for a 0.6 s run: use 20 rad/s.
    for (w, unstable) in [(2.0, true), (20.0, false), (100.0, true)] {
        let pt = speed_loop(&p, w).unwrap();
        assert_eq!(!pt.stable, unstable, "{w} rad/s: {:?}", pt.poles);
        let (amp, freq) = rig_oscillation(&p, w);
        eprintln!(
            "{w} rad/s: max Re {:+.1}, rig ±{amp:.3} rad/s at {:.1} Hz",
            pt.max_real,
            freq / std::f64::consts::TAU
        );
        if unstable {
            assert!(amp > 1.0, "{w} rad/s: a sustained oscillation, got ±{amp}");
        } else {
            assert!(amp < 0.05 * w, "{w} rad/s: decays, got ±{amp}");
        }
        if w == 2.0 {
            let pair = pt.pole_near(MODE).unwrap();
            assert!(
                (freq / pair[1] - 1.0).abs() < 0.10,
                "rig {freq} rad/s vs pair {pair:?}"
            );
        }
    }
}

/// The closed q-current loop (rotor locked): the continuous model
/// `L s² + (R + Kp) s + Ki` has ωn = 523 rad/s (83 Hz), ζ = 0.275; the
/// zero-order hold's half-sample delay lowers the discrete loop's damping
/// by about `ωn Ts/2` (0.026).
#[test]
fn closed_current_loop_poles() {
    let p = ideal();
    let c = current_loop(&p, 77.5);
    let (l, r) = (p.motor.l, p.motor.r);
    let (kp, ki) = (p.control.current.kp, p.control.current.ki);
    let wn = (ki / l).sqrt();
    let zeta = (r + kp) / l / (2.0 * wn);
    let two_pi = 2.0 * std::f64::consts::PI;
    assert!(
        (c.natural_hz * two_pi / wn - 1.0).abs() < 0.03,
        "{c:?} vs {wn}"
    );
    let zeta_d = zeta - 0.5 * wn * p.sim.ts;
    assert!((c.damping - zeta_d).abs() < 0.01, "{c:?} vs {zeta_d}");
    // Well below the loop's natural frequency the gain is ~1; at 77.5 Hz
    // (near ωn, ζ 0.27) it amplifies and lags.
    assert!(
        c.gain > 1.5 && c.phase_deg < -30.0 && c.phase_deg > -90.0,
        "{c:?}"
    );
}

/// SES (§4.4): the section's phase at its centre is −180° (a stiffness
/// opposing Δ) and within ±20° of −180° over 70–90 Hz; the drivetrain mode
/// at θo = 0 lies at the centre (77.5 Hz). With Δ in output radians the
/// stiffness it adds through an ideal current loop is ~1 % of ks, in motor
/// radians τg = 500 times more (~4× ks).
#[test]
fn ses_phase_at_the_drivetrain_mode() {
    let mut p = ideal();
    let f = ses_figures(&p);
    assert!((f.phase_at_centre_deg.abs() - 180.0).abs() < 1.0, "{f:?}");
    assert!((f.mode_hz[1] / f.centre_hz - 1.0).abs() < 0.01, "{f:?}");
    let ks = p.k_s(0.0);
    assert!(
        f.stiffness_at_centre / ks > 0.005 && f.stiffness_at_centre / ks < 0.02,
        "{f:?}"
    );
    for hz in [70.0, 75.0, 80.0, 85.0, 90.0] {
        let (_, phase) = ses_response(&p, hz);
        assert!(phase.abs() > 160.0, "{hz} Hz: SES phase {phase}°");
    }
    p.ses.delta_units = SesDeltaUnits::MotorRad;
    let g = ses_figures(&p);
    assert!((g.stiffness_at_centre / f.stiffness_at_centre - p.drivetrain.tau_g).abs() < 1e-6);
    assert!(
        g.stiffness_at_centre / ks > 3.0 && g.stiffness_at_centre / ks < 6.0,
        "{g:?}"
    );
    // Through the closed current loop the SES torque lags the section by the
    // loop's phase at the centre: no longer a stiffness there.
    let lag = g.phase_with_current_loop_deg - g.phase_at_centre_deg;
    let lag = (lag + 540.0) % 360.0 - 180.0;
    assert!(lag < -30.0, "current-loop lag at the mode: {lag}");
    // At the drivetrain mode itself, at θo = +0.14 rad (the hold) and at 0:
    // the section is within ±20° of −180° (a stiffness), but SES then the
    // closed current loop is more than 30° from it (the current loop's own
    // phase there, independent of the units of Δ).
    for mode in g.mode_hz {
        let (_, phase) = ses_response(&p, mode);
        assert!(phase.abs() > 160.0, "{mode} Hz: SES phase {phase}°");
        let cl = current_loop(&p, mode);
        let chain = (phase + cl.phase_deg + 540.0) % 360.0 - 180.0;
        assert!(
            chain.abs() < 150.0 && cl.phase_deg < -30.0,
            "{mode} Hz: SES and current loop at {chain}° ({cl:?})"
        );
    }
}

/// The full hold at +0.14 rad under −100 N·m: with the output friction's
/// tangent (stick band) the loop is stable; the report carries both
/// friction treatments, four loops' margins, every point finite.
#[test]
fn hold_points_and_report() {
    let p = ideal();
    let t = hold(&p, FrictionTreatment::Tangent).unwrap();
    assert_eq!(t.case, "hold");
    assert_eq!(t.margins.len(), 4);
    let r = analyse(&p).unwrap();
    assert_eq!(r.points.len(), 9);
    let speeds: Vec<f64> = r
        .points
        .iter()
        .filter(|x| x.case == "speed_loop")
        .map(|x| x.omega_m)
        .collect();
    assert_eq!(speeds, vec![0.0, 5.0, 10.0, 20.0, 40.0, 60.0, 100.0]);
    for x in &r.points {
        assert!(
            x.poles.iter().all(|z| z[0].is_finite() && z[1].is_finite()),
            "{x:?}"
        );
        assert_eq!(x.stable, x.max_real < 0.0);
    }
    let js = serde_json::to_value(&r).unwrap();
    let pt = &js["points"][0];
    assert_eq!(pt["case"], "speed_loop");
    assert!(pt["poles"][0].as_array().unwrap().len() == 2);
    // The JSON reads back to the same report; an unknown name is refused.
    let back: StabilityReport = serde_json::from_value(js.clone()).unwrap();
    assert_eq!(back, r);
    let mut bad = js.clone();
    bad["points"][0]["margins"][0]["loop"] = "no_such_loop".into();
    let e = serde_json::from_value::<StabilityReport>(bad).unwrap_err();
    assert!(e.to_string().contains("unknown loop `no_such_loop`"), "{e}");
}
