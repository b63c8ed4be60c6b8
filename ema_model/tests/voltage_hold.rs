//! `inverter.voltage_hold` `[A19]`: `rotor` holds `(vd, vq)` in the rotor
//! frame over `Ts`, `stationary` holds the stationary-frame vector while the
//! rotor turns.
//!
//! * At rest (`ωm = 0` throughout) the two holds are the same model: a
//!   d-axis injection at `θm = 0` produces no torque, so the rotor stays at
//!   rest and the runs agree bit for bit.
//! * At constant speed the stationary hold applies `v0 e^{−j ωe t}` in the
//!   rotor frame. With `i = id + j iq`, `Z = R + j ωe L`, the dq equation
//!   `L di/dt = v0 e^{−jωe t} − Z i − j ωe λm` has the closed form
//!   `i(t) = e^{−Zt/L} i0 + (1 − e^{−Zt/L}) (−j ωe λm)/Z + v0 (e^{−jωe t} − e^{−Zt/L})/R`
//!   (the rotating term's denominator `Z − j ωe L` is `R`); the rotor hold
//!   replaces the last term by `(1 − e^{−Zt/L}) v0/Z`.

mod common;
use ema_model::params::{ModelParams, VoltageHold};
use ema_model::plant::{InverterMode, Plant, PlantInput, PlantState};

/// Unloaded, cogging-free parameters with `n` sub-steps and the given hold.
fn params(hold: VoltageHold, n: u32) -> ModelParams {
    let mut p = common::ideal();
    p.load.harmonics_enabled = false;
    p.load.static_torque = 0.0;
    p.sim.substeps = n;
    p.inverter.voltage_hold = hold;
    p
}

#[test]
fn holds_agree_bit_for_bit_at_rest() {
    let run = |hold| {
        let p = params(hold, 4);
        let mut plant = Plant::new(
            &p,
            PlantState {
                temperature: 20.0,
                ..Default::default()
            },
        );
        let mut out = Vec::new();
        for k in 0..500 {
            // A d-axis voltage that varies per period (no q torque: rotor stays put).
            let vd = 4.0 * ((k % 37) as f64 / 37.0 - 0.3);
            plant.advance(&PlantInput {
                vd,
                vq: 0.0,
                mode: InverterMode::Enabled,
                t_extra: 0.0,
            });
            out.push(plant.state);
        }
        out
    };
    let (a, b) = (run(VoltageHold::Rotor), run(VoltageHold::Stationary));
    assert!(
        a.iter().any(|x| x.i.id.abs() > 0.1),
        "the test drives current"
    );
    assert!(
        a.iter().all(|x| x.omega_m == 0.0),
        "the rotor stays at rest"
    );
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.i.id.to_bits(), y.i.id.to_bits(), "id at period {k}");
        assert_eq!(x.i.iq.to_bits(), y.i.iq.to_bits(), "iq at period {k}");
        assert_eq!(x.theta_m.to_bits(), y.theta_m.to_bits(), "θm at period {k}");
    }
}

/// Complex helpers on `(re, im)`.
fn cmul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0)
}
fn cdiv(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let n = b.0 * b.0 + b.1 * b.1;
    ((a.0 * b.0 + a.1 * b.1) / n, (a.1 * b.0 - a.0 * b.1) / n)
}
fn cexp(a: (f64, f64)) -> (f64, f64) {
    let m = a.0.exp();
    (m * a.1.cos(), m * a.1.sin())
}

/// Closed-form dq current after `t` at constant speed from `i0 = 0`.
fn closed_form(
    p: &ModelParams,
    omega_m: f64,
    v0: (f64, f64),
    t: f64,
    hold: VoltageHold,
) -> (f64, f64) {
    let (r, l) = (p.motor.r, p.motor.l);
    let we = p.motor.pole_pairs as f64 * omega_m;
    let z = (r, we * l);
    let decay = cexp((-r * t / l, -we * t)); // e^{−Zt/L}
    let one_minus = (1.0 - decay.0, -decay.1);
    let emf = cdiv(cmul(one_minus, (0.0, -we * p.motor.lambda_m)), z);
    let drive = match hold {
        VoltageHold::Rotor => cdiv(cmul(one_minus, v0), z),
        VoltageHold::Stationary => {
            let rot = cexp((0.0, -we * t));
            let d = (rot.0 - decay.0, rot.1 - decay.1);
            (cmul(v0, d).0 / r, cmul(v0, d).1 / r)
        }
    };
    (emf.0 + drive.0, emf.1 + drive.1)
}

#[test]
fn stationary_hold_rotates_the_applied_vector_at_speed() {
    let omega_m = 150.0;
    let v0 = (3.0, 9.0);
    let mut results = Vec::new();
    for hold in [VoltageHold::Rotor, VoltageHold::Stationary] {
        let mut p = params(hold, 64);
        p.motor.j_m = 1e12; // constant speed within the period
        p.motor.cogging_amplitudes = vec![0.0; 3];
        let tau = p.drivetrain.tau_g;
        let theta_m = 1.234;
        let mut plant = Plant::new(
            &p,
            PlantState {
                theta_m,
                omega_m,
                theta_o: theta_m / tau,
                omega_o: omega_m / tau,
                temperature: 20.0,
                ..Default::default()
            },
        );
        plant.advance(&PlantInput {
            vd: v0.0,
            vq: v0.1,
            mode: InverterMode::Enabled,
            t_extra: 0.0,
        });
        let ts = p.sim.ts;
        let i = closed_form(&p, omega_m, v0, ts, hold);
        let err = ((plant.state.i.id - i.0).powi(2) + (plant.state.i.iq - i.1).powi(2)).sqrt();
        assert!(
            err < 1e-6,
            "{hold:?}: plant {:?} vs closed form {i:?}",
            plant.state.i
        );
        // The last half step applies v0 e^{−j nd ωm (Ts − h/4)}.
        let h = ts / p.sim.substeps as f64;
        let phi = match hold {
            VoltageHold::Rotor => 0.0,
            VoltageHold::Stationary => -(p.motor.pole_pairs as f64) * omega_m * (ts - 0.25 * h),
        };
        let want = cmul(v0, (phi.cos(), phi.sin()));
        let (vd, vq) = plant.v_applied;
        assert!(
            (vd - want.0).abs() < 1e-9 && (vq - want.1).abs() < 1e-9,
            "{hold:?}: applied ({vd}, {vq}) vs {want:?}"
        );
        results.push(i);
    }
    // The two holds differ by far more than the tolerance above.
    let d = ((results[0].0 - results[1].0).powi(2) + (results[0].1 - results[1].1).powi(2)).sqrt();
    assert!(d > 1e-3, "holds indistinguishable: {d}");
}
