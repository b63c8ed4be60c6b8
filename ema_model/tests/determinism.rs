//! docs/model-spec.md §8 determinism: same configuration and seed ⇒ bit-identical
//! output over the whole trace; another seed ⇒ a different trace.

mod common;
use ema_model::params::SensorProfile;
use ema_model::scenarios::{no_progress, run_transient, TraceRow};

fn bits(trace: &[TraceRow]) -> Vec<u64> {
    trace
        .iter()
        .flat_map(|r| {
            [
                r.t,
                r.theta_o,
                r.omega_o,
                r.theta_m,
                r.omega_m,
                r.id,
                r.iq,
                r.i_mag,
                r.vd,
                r.vq,
                r.theta_dem,
                r.t_shaft,
                r.temperature,
            ]
            .map(f64::to_bits)
            .into_iter()
            .chain([r.symptoms as u64, r.confirmed as u64])
        })
        .collect()
}

fn run(seed: u64) -> Vec<u64> {
    let mut p = common::defaults();
    p.sim.seed = seed;
    p.sensors.profile = SensorProfile::Table1;
    p.sensors.current.noise_sigma = 0.01;
    p.load.random_enabled = true;
    p.scenario.t_end = 0.1;
    bits(&run_transient(&p, true, &mut no_progress).unwrap().trace)
}

#[test]
fn same_seed_is_bit_identical_other_seed_differs() {
    let a = run(7);
    let b = run(7);
    let c = run(8);
    assert_eq!(a.len(), b.len());
    assert!(a == b, "same seed must give bit-identical traces");
    assert!(a != c, "another seed must change the trace");
}

#[test]
fn reset_repeats_the_first_run() {
    let mut p = common::defaults();
    p.load.random_enabled = true;
    let mut tw = ema_model::Twin::at(p, 0.1).unwrap();
    let first: Vec<u64> = (0..2000).map(|_| tw.step().x.theta_o.to_bits()).collect();
    tw.reset();
    let again: Vec<u64> = (0..2000).map(|_| tw.step().x.theta_o.to_bits()).collect();
    assert_eq!(first, again);
}
