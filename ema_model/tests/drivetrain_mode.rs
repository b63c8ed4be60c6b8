//! docs/model-spec.md §8 small signal: the free drivetrain mode matches
//! `sqrt(ks(θo)/Jo)` within 2 % at three positions (motor held by the
//! brakes, inverter open, no friction or damping, preloaded into contact).

mod common;
use ema_model::equilibrium::static_equilibrium;
use ema_model::plant::{InverterMode, Plant, PlantInput};

fn mode_frequency(theta_o: f64) -> (f64, f64) {
    let mut p = common::ideal();
    p.motor.t_sfm = 0.0;
    p.motor.d_vfm = 0.0;
    p.drivetrain.t_sfo = 0.0;
    p.drivetrain.d_vfo = 0.0;
    p.drivetrain.d_s = 0.0;
    p.brakes.d_b = 0.0;
    p.load.harmonics_enabled = false;
    p.load.static_torque = -100.0;
    let eq = static_equilibrium(&p, theta_o, -100.0);
    let mut x = eq.state;
    x.i.iq = 0.0;
    x.theta_o += 5e-4; // small perturbation, stays in contact (δfp ≈ 8 mrad)
    let mut plant = Plant::new(&p, x);
    plant.command_brakes(0.0);
    let input = PlantInput {
        vd: 0.0,
        vq: 0.0,
        mode: InverterMode::Open,
        t_extra: 0.0,
    };
    let (mut t, mut y) = (Vec::new(), Vec::new());
    for k in 0..2_000 {
        plant.advance(&input);
        t.push((k + 1) as f64 * p.sim.ts);
        y.push(plant.state.theta_o);
    }
    let w = common::zero_crossing_frequency(&t, &y);
    (w, (p.k_s(theta_o) / p.drivetrain.j_o).sqrt())
}

#[test]
fn drivetrain_mode_matches_sqrt_ks_over_jo() {
    for th in [0.0, 0.07, 0.14] {
        let (w, w0) = mode_frequency(th);
        let rel = (w - w0).abs() / w0;
        assert!(
            rel < 0.02,
            "θo = {th}: ω = {w:.2} rad/s vs sqrt(ks/Jo) = {w0:.2} ({:.3} %)",
            rel * 100.0
        );
        // 70–77 Hz over the stroke (docs/model-spec.md §2.2).
        let f = w / (2.0 * std::f64::consts::PI);
        assert!((69.0..=78.0).contains(&f), "{f} Hz");
    }
}
