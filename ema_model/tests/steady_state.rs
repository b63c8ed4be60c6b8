//! docs/model-spec.md §8 steady states: a hold at a commanded angle under static load
//! has zero steady error (integral action) and iq ≈ Tstatic/(τg kt) within
//! the cogging band ΣThd/kt.
//!
//! With the Table 3 friction the PI loops hunt around the set point (a
//! friction limit cycle of some 1e-5 rad): the *mean* error is zero and the
//! hunting stays small. Without friction the error itself goes to zero.

mod common;
use ema_model::Twin;

struct Hold {
    err_end: f64,
    err_mean: f64,
    err_max: f64,
    diq: f64,
    band: f64,
}

fn hold(theta: f64, t_static: f64, ideal: bool, friction: bool) -> Hold {
    let mut p = if ideal {
        common::ideal()
    } else {
        common::defaults()
    };
    if !friction {
        // Without friction the Table 4 speed loop destabilises the 77 Hz
        // drivetrain mode (docs/model.md, "loop stability"); the linear check
        // of integral action uses half the speed-loop gains, where the loop
        // is stable.
        p.control.speed.kp *= 0.5;
        p.control.speed.ki *= 0.5;
    }
    p.load.static_torque = t_static;
    p.load.harmonics_enabled = false;
    p.load.random_enabled = false;
    if !friction {
        p.motor.t_sfm = 0.0;
        p.drivetrain.t_sfo = 0.0;
    }
    let mut tw = Twin::at(p.clone(), theta).unwrap();
    // Step away and back, so the loop must really settle (not just start there).
    tw.set_flap_cmd(theta - 0.003).unwrap();
    for _ in 0..5_000 {
        tw.step();
    }
    tw.set_flap_cmd(theta).unwrap();
    let (mut iq_sum, mut e_sum, mut e_max, mut n) = (0.0, 0.0, 0.0f64, 0);
    for k in 0..60_000 {
        let s = *tw.step();
        if k >= 20_000 {
            iq_sum += s.x.i.iq;
            let e = s.x.theta_o - theta;
            e_sum += e;
            e_max = e_max.max(e.abs());
            n += 1;
        }
    }
    let iq_expected = -t_static / (p.drivetrain.tau_g * p.kt());
    assert!(
        tw.monitors().confirmed_names().is_empty(),
        "{:?}",
        tw.monitors().confirmed_names()
    );
    Hold {
        err_end: (tw.state().theta_o - theta).abs(),
        err_mean: e_sum / n as f64,
        err_max: e_max,
        diq: iq_sum / n as f64 - iq_expected,
        band: p.motor.cogging_amplitudes.iter().sum::<f64>() / p.kt(),
    }
}

#[test]
fn integral_action_removes_the_error_without_friction() {
    for (theta, t) in [(0.14, -100.0), (0.0, -100.0), (-0.07, 60.0)] {
        let h = hold(theta, t, true, false);
        assert!(
            h.err_end < 1e-8,
            "theta {theta}, T {t}: steady error {}",
            h.err_end
        );
        assert!(
            h.diq.abs() <= h.band,
            "theta {theta}, T {t}: iq off by {} > {}",
            h.diq,
            h.band
        );
    }
}

#[test]
fn hold_with_friction_has_zero_mean_error_and_table_current() {
    for (theta, t) in [(0.14, -100.0), (0.1, 100.0)] {
        let h = hold(theta, t, true, true);
        assert!(
            h.err_mean.abs() < 5e-6,
            "theta {theta}: mean error {}",
            h.err_mean
        );
        assert!(
            h.err_max < 2e-4,
            "theta {theta}: hunting amplitude {}",
            h.err_max
        );
        assert!(
            h.diq.abs() <= h.band,
            "theta {theta}: iq off by {} > {}",
            h.diq,
            h.band
        );
    }
}

#[test]
fn holding_current_with_quantised_sensors() {
    let h = hold(0.14, -100.0, false, true);
    assert!(h.err_mean.abs() < 1e-5, "mean error {}", h.err_mean);
    assert!(h.diq.abs() <= h.band, "iq off by {} > {}", h.diq, h.band);
}
