//! The random draws of one Monte Carlo sample, derived from the campaign
//! seed and the sample's index only (so a shard computes exactly the
//! samples the whole run would).
//!
//! Per sample: a sample seed `s = mix(seed, domain, index)`; `sim.seed = s`
//! (the twin's own streams: load noise `[A8]`, and each sensor's Table 1
//! bias and nonlinearity `[A10]`); the harmonic phases `φ_j` uniform in
//! `[0, 2π)` `[A3]`; each perturbed Table 3 parameter multiplied by
//! `1 + (pct/100) u`, `u` uniform in `[−1, 1)`; for a transient, the
//! hardover `(vq, vd)` uniform in ±Vmax (`fault::random_hardover(s, Vmax)`).

use ema_model::fault::random_hardover;
use ema_model::params::{HardoverMode, SensorProfile};
use ema_model::rng::Rng;
use ema_model::ModelParams;
use std::f64::consts::PI;

/// Which kind of sample (separate seed domains).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// A random-hardover failure transient.
    Transient = 1,
    /// A nominal hold (false-alarm check).
    Hold = 2,
}

/// Stream id of the campaign's own draws (phases, perturbations), distinct
/// from the twin's stream ids (1, 2, 16+).
const STREAM_DRAWS: u64 = 0x4D43;

/// The Table 3 parameters perturbed by `--perturb` (continuous physical
/// values). Design values are not: `nd`, `τg`, `θomax`, the cogging
/// indices, `Vmax`, `Iqmax`, `ωm max` (the lanes use `τg` and `nd`).
pub const PERTURBED: [&str; 18] = [
    "motor.l",
    "motor.r",
    "motor.lambda_m",
    "motor.j_m",
    "motor.t_sfm",
    "motor.omega_sfm",
    "motor.d_vfm",
    "drivetrain.k_s_min",
    "drivetrain.gamma_k",
    "drivetrain.d_s",
    "drivetrain.j_o",
    "drivetrain.t_sfo",
    "drivetrain.omega_sfo",
    "drivetrain.d_vfo",
    "drivetrain.freeplay",
    "brakes.k_b",
    "brakes.d_b",
    "motor.cogging_amplitudes[*]",
];

fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// The seed of sample `index` of `domain` in campaign `seed`.
pub fn sample_seed(seed: u64, domain: Domain, index: u64) -> u64 {
    splitmix(splitmix(seed ^ (domain as u64).wrapping_mul(0xA076_1D64_78BD_642F)) ^ index)
}

fn scale(r: &mut Rng, x: &mut f64, frac: f64) {
    *x *= 1.0 + frac * (2.0 * r.uniform() - 1.0);
}

/// The parameters of one sample: `base` with the draws applied.
/// `perturb_pct` is the ± range of the Table 3 perturbation [%].
pub fn sample_params(
    base: &ModelParams,
    seed: u64,
    domain: Domain,
    index: u64,
    perturb_pct: f64,
    sensors: SensorProfile,
) -> ModelParams {
    let s = sample_seed(seed, domain, index);
    let mut r = Rng::new(s, STREAM_DRAWS);
    let mut p = base.clone();
    p.sim.seed = s;
    p.sensors.profile = sensors;
    p.load.harmonics_enabled = true;
    p.load.random_enabled = true;
    for ph in p.load.harmonic_phases.iter_mut() {
        *ph = 2.0 * PI * r.uniform();
    }
    let f = perturb_pct / 100.0;
    let m = &mut p.motor;
    for x in [
        &mut m.l,
        &mut m.r,
        &mut m.lambda_m,
        &mut m.j_m,
        &mut m.t_sfm,
        &mut m.omega_sfm,
        &mut m.d_vfm,
    ] {
        scale(&mut r, x, f);
    }
    for a in m.cogging_amplitudes.iter_mut() {
        scale(&mut r, a, f);
    }
    let d = &mut p.drivetrain;
    for x in [
        &mut d.k_s_min,
        &mut d.gamma_k,
        &mut d.d_s,
        &mut d.j_o,
        &mut d.t_sfo,
        &mut d.omega_sfo,
        &mut d.d_vfo,
        &mut d.freeplay,
    ] {
        scale(&mut r, x, f);
    }
    scale(&mut r, &mut p.brakes.k_b, f);
    scale(&mut r, &mut p.brakes.d_b, f);
    if domain == Domain::Transient {
        let h = random_hardover(s, p.inverter.v_dc);
        p.scenario.hardover = HardoverMode::Given;
        p.scenario.vq_f = h.vq;
        p.scenario.vd_f = h.vd;
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_depend_on_seed_domain_and_index_only() {
        let a = sample_seed(1, Domain::Transient, 5);
        assert_eq!(a, sample_seed(1, Domain::Transient, 5));
        assert_ne!(a, sample_seed(2, Domain::Transient, 5));
        assert_ne!(a, sample_seed(1, Domain::Hold, 5));
        assert_ne!(a, sample_seed(1, Domain::Transient, 6));
    }

    #[test]
    fn perturbation_stays_in_range() {
        let b = ModelParams::default();
        for i in 0..50 {
            let p = sample_params(&b, 3, Domain::Transient, i, 10.0, SensorProfile::Table1);
            assert!(p.validate().is_ok());
            let rel = p.motor.r / b.motor.r - 1.0;
            assert!(rel.abs() <= 0.1 + 1e-12, "{rel}");
            assert!(p.scenario.vq_f.abs() <= b.inverter.v_dc);
            assert_eq!(p.drivetrain.tau_g, b.drivetrain.tau_g);
        }
    }
}
