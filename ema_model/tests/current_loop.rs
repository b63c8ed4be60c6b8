//! MODEL.md §8: the current loop's step response matches the linear dq
//! model. With the rotor held (ω ≈ 0) the q axis is `L di/dt = v − R i`;
//! its exact zero-order-hold solution `i₁ = a i₀ + (1 − a) v/R`,
//! `a = e^{−R Ts/L}`, closed by the same discrete PI, is the reference.

mod common;
use ema_model::com::pi::Pi;
use ema_model::plant::{InverterMode, Plant, PlantInput, PlantState};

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

    let mut plant = Plant::new(
        &p,
        PlantState {
            temperature: 20.0,
            ..Default::default()
        },
    );
    let mut pi_twin = Pi::new(&p.control.current, ts);
    let mut pi_ref = Pi::new(&p.control.current, ts);
    let mut i_ref_model = 0.0;
    let iq_dem = 1.0;
    let mut max_err: f64 = 0.0;
    let mut reached = 0.0;
    for k in 0..400 {
        let iq = plant.state.i.iq;
        let v = pi_twin.step(iq_dem - iq);
        plant.advance(&PlantInput {
            vd: 0.0,
            vq: v,
            mode: InverterMode::Enabled,
            t_extra: 0.0,
        });
        let vr = pi_ref.step(iq_dem - i_ref_model);
        i_ref_model = a * i_ref_model + (1.0 - a) * vr / r;
        max_err = max_err.max((plant.state.i.iq - i_ref_model).abs());
        if k == 399 {
            reached = plant.state.i.iq;
        }
    }
    assert!(
        max_err < 1e-4,
        "largest difference {max_err} A on a 1 A step"
    );
    assert!(
        (reached - iq_dem).abs() < 0.05,
        "settles near the demand: {reached}"
    );
}
