//! docs/model-spec.md §8 energy: with the controls off (zero voltage applied, phases
//! shorted through a negligible R), no damping, no friction, no load and a
//! constant ks, mechanical + magnetic energy is conserved to integrator
//! accuracy, and the error falls with the step as a second-order method's.

mod common;
use ema_model::plant::{drivetrain, pmsm, InverterMode, Plant, PlantInput, PlantState};
use ema_model::ModelParams;

fn energy(p: &ModelParams, x: &PlantState) -> f64 {
    let d = &p.drivetrain;
    let m = &p.motor;
    let delta = x.theta_m / d.tau_g - x.theta_o;
    let dfp = drivetrain::dead_zone(delta, 0.5 * d.freeplay);
    let u_cog: f64 = (0..m.cogging_amplitudes.len())
        .map(|i| {
            let n = m.cogging_indices[i] as f64;
            -m.cogging_amplitudes[i] / n * (n * x.theta_m + m.cogging_phases[i]).cos()
        })
        .sum();
    0.5 * m.j_m * x.omega_m * x.omega_m
        + 0.5 * d.j_o * x.omega_o * x.omega_o
        + 0.5 * d.k_s_min * dfp * dfp
        + pmsm::magnetic_energy(x.i, m.l)
        + u_cog
}

fn drift(substeps: u32) -> f64 {
    let mut p = common::ideal();
    p.sim.substeps = substeps;
    p.motor.r = 1e-9;
    p.motor.t_sfm = 0.0;
    p.motor.d_vfm = 0.0;
    p.drivetrain.t_sfo = 0.0;
    p.drivetrain.d_vfo = 0.0;
    p.drivetrain.d_s = 0.0;
    p.drivetrain.gamma_k = 0.0;
    p.load.harmonics_enabled = false;
    p.load.static_torque = 0.0;
    let x0 = PlantState {
        theta_m: 500.0 * 0.012,
        omega_m: 40.0,
        theta_o: 0.0,
        omega_o: 0.05,
        temperature: 20.0,
        ..Default::default()
    };
    let e0 = energy(&p, &x0);
    let mut plant = Plant::new(&p, x0);
    let input = PlantInput {
        vd: 0.0,
        vq: 0.0,
        mode: InverterMode::Enabled,
        t_extra: 0.0,
    };
    let mut worst: f64 = 0.0;
    for _ in 0..5_000 {
        plant.advance(&input);
        worst = worst.max((energy(&p, &plant.state) - e0).abs() / e0);
    }
    worst
}

#[test]
fn energy_conserved_to_integrator_accuracy() {
    let (e1, e2, e4) = (drift(1), drift(2), drift(4));
    assert!(e1 < 2e-3, "relative energy error {e1} at h = Ts");
    assert!(e4 < 2e-4, "relative energy error {e4} at h = Ts/4");
    assert!(
        e2 < 0.5 * e1 && e4 < 0.5 * e2,
        "error must fall with h: {e1} {e2} {e4}"
    );
}
