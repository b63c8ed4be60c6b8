//! The sustained-deviation monitor `[A23]` in the default set
//! (docs/model.md §4, default monitor set): quiet with margin in nominal
//! holds over seeds, phases and ±100 N·m load steps; it confirms the slow
//! hardovers that settle 10–20 mrad off, which the paper's
//! position-deviation monitor leaves unconfirmed; absent from the literal
//! set.

mod common;
use ema_model::mon::MonitorId;
use ema_model::params::{HardoverMode, OsmFilter, SensorProfile};
use ema_model::scenarios::{
    no_progress, run_hold_with, run_transient, HoldLoads, LoadStep, SampleHook,
};
use ema_model::{ModelParams, Twin};
use std::f64::consts::TAU;

/// Table 1 sensor errors drawn from `seed`, harmonic phases from `phase`,
/// the Table 2 random part on.
fn nominal(seed: u64, phase: f64) -> ModelParams {
    let mut p = common::defaults();
    p.sim.seed = seed;
    p.sensors.profile = SensorProfile::Table1;
    p.load.random_enabled = true;
    for (j, ph) in p.load.harmonic_phases.iter_mut().enumerate() {
        *ph = (phase * (j as f64 + 1.0)).rem_euclid(TAU);
    }
    p
}

/// Largest value of the sustained-deviation monitor over a run [rad].
#[derive(Default)]
struct Peak(f64);

impl SampleHook for Peak {
    fn after_sample(&mut self, twin: &Twin) {
        let s = twin
            .monitors()
            .state(MonitorId::SustainedDeviation)
            .expect("in the default set");
        if !s.stale {
            self.0 = self.0.max(s.value);
        }
    }
}

#[test]
fn it_is_in_the_default_set_only() {
    let p = common::defaults();
    let tw = Twin::new(p.clone()).unwrap();
    let s = tw.monitors().state(MonitorId::SustainedDeviation).unwrap();
    assert_eq!(s.limit, p.monitors.sustained_threshold);
    assert_eq!(s.counter_limit, p.monitors.sustained_count);
    assert_eq!(
        MonitorId::from_name("sustained_deviation"),
        Some(MonitorId::SustainedDeviation)
    );
    for f in [OsmFilter::None, OsmFilter::Lowpass] {
        let mut q = p.clone();
        q.monitors.osm_filter = f;
        let tw = Twin::new(q).unwrap();
        assert!(tw.monitors().state(MonitorId::SustainedDeviation).is_none());
    }
}

#[test]
fn quiet_in_loaded_holds_and_after_load_steps_over_seeds() {
    // +100 N·m from the −100 N·m hold at +θomax (the −100 N·m step asks
    // for 200 N·m, beyond the actuator: every set confirms there).
    let cases = [
        (1u64, 0.0, None),
        (7, 1.3, Some(100.0)),
        (23, 2.9, Some(100.0)),
        (26, 4.4, Some(100.0)),
        (5, 5.7, Some(100.0)),
        (11, 0.8, Some(100.0)),
    ];
    for (seed, phase, step) in cases {
        let p = nominal(seed, phase);
        let step = step.map(|torque| LoadStep { at: 0.5, torque });
        let mut peak = Peak::default();
        let r = run_hold_with(
            &p,
            HoldLoads::Table2,
            2.5,
            step,
            &mut peak,
            &mut no_progress,
        )
        .unwrap();
        assert!(
            r.confirmed.is_empty(),
            "seed {seed}, phase {phase}, step {step:?}: {:?} at {:?} s (peak {} rad)",
            r.confirmed,
            r.t_fd,
            peak.0
        );
        // The monitor did run and saw the hold's error.
        assert!(peak.0 > 0.0, "seed {seed}: idle");
    }
}

/// A held voltage near the holding voltage: the output drifts slowly away
/// and settles off the demand, below the runaway speed and the
/// current-magnitude threshold. The d-axis command monitor `[A24]`, which
/// catches these within milliseconds (`monitors_d_axis.rs`), is put out of
/// reach: this is the test of `[A23]` as the last line behind it.
fn slow_drift(seed: u64, vq: f64, vd: f64) -> ModelParams {
    let mut p = nominal(seed, 0.9);
    p.monitors.d_command_threshold = 1e9;
    p.scenario.hardover = HardoverMode::Given;
    p.scenario.vq_f = vq;
    p.scenario.vd_f = vd;
    p.scenario.settle = 0.5;
    p.scenario.t_end = 1.0;
    p
}

#[test]
fn slow_drifts_that_settle_off_the_demand_are_confirmed() {
    let hazard = common::defaults().monitors.position_threshold;
    // Held voltages (seed of the Table 1 draw, vq_f, vd_f [V]) whose output
    // drifts slowly and settles more than 10 mrad off.
    for (seed, vq, vd) in [(8u64, 3.0, 0.0), (3, -3.0, 8.0), (8, -3.0, 8.0)] {
        let p = slow_drift(seed, vq, vd);
        let r = run_transient(&p, false, &mut no_progress).unwrap();
        // The same set with the monitor out of reach: no monitor confirms
        // within 1 s although the deviation is hazardous.
        let mut q = p.clone();
        q.monitors.sustained_threshold = 1.0;
        let without = run_transient(&q, false, &mut no_progress).unwrap();
        assert!(
            without.t_fd.is_none() && without.dev_max > hazard,
            "seed {seed} ({vq} V, {vd} V): without [A23] {:?}, dev max {}",
            without.t_fd,
            without.dev_max
        );
        let t_fd = r.t_fd.unwrap_or_else(|| {
            panic!(
                "seed {seed} ({vq} V, {vd} V): missed, dev max {}",
                r.dev_max
            )
        });
        assert!(t_fd < p.scenario.t_end, "seed {seed}: t_FD {t_fd}");
        assert_eq!(r.first_monitor, Some("sustained_deviation"), "seed {seed}");
    }
}
