//! The sustained-deviation monitor `[A23]` in the default set
//! (docs/model.md §4, default monitor set): quiet with margin in nominal
//! holds over seeds, phases and ±100 N·m load steps; it confirms the slow
//! hardovers that settle 10–20 mrad off, which the paper's
//! position-deviation monitor leaves unconfirmed; absent from the literal
//! set.

mod common;
use common::Peak;
use ema_model::mon::MonitorId;
use ema_model::params::{HardoverMode, SensorProfile};
use ema_model::scenarios::{no_progress, run_hold_with, run_transient, HoldLoads, LoadStep};
use ema_model::ModelParams;

#[test]
fn it_is_in_the_default_set_only() {
    let m = common::defaults().monitors;
    common::assert_in_default_set_only(
        MonitorId::SustainedDeviation,
        "sustained_deviation",
        m.sustained_threshold,
        m.sustained_count,
    );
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
        let p = common::nominal(SensorProfile::Table1, seed, phase);
        let step = step.map(|torque| LoadStep { at: 0.5, torque });
        let mut peak = Peak::of(MonitorId::SustainedDeviation);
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
            peak.max
        );
        // The monitor did run and saw the hold's error.
        assert!(peak.max > 0.0, "seed {seed}: idle");
    }
}

/// A held voltage near the holding voltage: the output drifts slowly away
/// and settles off the demand, below the runaway speed and the
/// current-magnitude threshold. The d-axis command monitor `[A24]`, which
/// catches these within milliseconds (`monitors_d_axis.rs`), is put out of
/// reach: this is the test of `[A23]` as the last line behind it.
fn slow_drift(seed: u64, vq: f64, vd: f64) -> ModelParams {
    let mut p = common::nominal(SensorProfile::Table1, seed, 0.9);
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
