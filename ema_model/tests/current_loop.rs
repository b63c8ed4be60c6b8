//! docs/model-spec.md §8: the current loop's step response matches the linear dq
//! model. With the rotor held (ω ≈ 0) the q axis is `L di/dt = v − R i`,
//! whose zero-order-hold solution is `i₁ = a i₀ + g v`, `a = e^{−R Ts/L}`,
//! `g = (1 − a)/R`. Closed by the §4.1 PI with forward Euler
//! (`v_k = Kp e_k + Ki z_k`, `z_{k+1} = z_k + Ts e_k`), a unit step has the
//! characteristic polynomial `(z − a)(z − 1) + g (Kp (z − 1) + Ki Ts)`, so
//! `i_k = 1 + A p₁^k + B p₂^k` with `i₀ = 0`, `i₁ = g Kp`. The reference is
//! that response (by the polynomial's recurrence), written from the Table 4 gains alone
//! (no `Pi` code): swapping Kp and Ki, or integrating before the output,
//! breaks the match.

mod common;
use ema_model::com::pi::Pi;
use ema_model::plant::{InverterMode, Plant, PlantInput, PlantState};

/// `i_1 … i_n` of the unit step response: the error `e_k = i_k − 1` obeys
/// the characteristic polynomial's recurrence `e_{k+2} = −b e_{k+1} − c e_k`
/// with `b = g Kp − a − 1`, `c = a − g Kp + g Ki Ts`, `e₀ = −1`,
/// `e₁ = g Kp − 1` (its roots are the closed loop's poles).
fn step_response(a: f64, g: f64, kp: f64, ki: f64, ts: f64, n: usize) -> Vec<f64> {
    let b = g * kp - a - 1.0;
    let c = a - g * kp + g * ki * ts;
    let (mut e0, mut e1) = (-1.0, g * kp - 1.0);
    let mut out = vec![1.0 + e1];
    for _ in 1..n {
        let e2 = -b * e1 - c * e0;
        out.push(1.0 + e2);
        (e0, e1) = (e1, e2);
    }
    out
}

#[test]
fn q_current_step_matches_linear_dq_model() {
    let mut p = common::ideal();
    p.load.harmonics_enabled = false;
    p.load.static_torque = 0.0;
    p.motor.cogging_amplitudes = vec![0.0; 3];
    p.motor.j_m = 1e3; // rotor held: no BEMF, no cross-coupling
    let ts = p.sim.ts;
    let (l, r) = (p.motor.l, p.motor.r);
    let a = (-r * ts / l).exp();
    let g = (1.0 - a) / r;
    let c = &p.control.current;

    let mut plant = Plant::new(
        &p,
        PlantState {
            temperature: 20.0,
            ..Default::default()
        },
    );
    let mut pi = Pi::new(c, ts);
    let want = step_response(a, g, c.kp, c.ki, ts, 4000);
    let mut max_err: f64 = 0.0;
    let mut overshoot: f64 = 0.0;
    for want_k in want.iter().take(400) {
        let iq = plant.state.i.iq;
        let v = pi.step(1.0 - iq);
        assert!(v.abs() < c.limit, "unsaturated: the closed form is linear");
        plant.advance(&PlantInput {
            vd: 0.0,
            vq: v,
            mode: InverterMode::Enabled,
            t_extra: 0.0,
        });
        max_err = max_err.max((plant.state.i.iq - want_k).abs());
        overshoot = overshoot.max(plant.state.i.iq - 1.0);
    }
    assert!(
        max_err < 1e-4,
        "largest difference {max_err} A on a 1 A step"
    );
    // The closed form itself: ζ ≈ 0.27 overshoots by ~40 % and settles at 1.
    assert!(overshoot > 0.2, "overshoot {overshoot}");
    assert!((want[3999] - 1.0).abs() < 1e-9);
}

/// The reference separates the Table 4 gains from their swap (the check
/// above could not pass with Kp and Ki exchanged in the regulator).
#[test]
fn reference_distinguishes_a_gain_swap() {
    let p = common::ideal();
    let ts = p.sim.ts;
    let (l, r) = (p.motor.l, p.motor.r);
    let a = (-r * ts / l).exp();
    let g = (1.0 - a) / r;
    let c = &p.control.current;
    let (x, y) = (
        step_response(a, g, c.kp, c.ki, ts, 200),
        step_response(a, g, c.ki, c.kp, ts, 200),
    );
    let d = x
        .iter()
        .zip(&y)
        .map(|(u, v)| (u - v).abs())
        .fold(0.0, f64::max);
    assert!(d > 1e-2, "{d}");
}
