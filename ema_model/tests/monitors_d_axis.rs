//! The d-axis command monitor `[A24]` (docs/model.md §4, default monitor
//! set): the MON-lane replica of the d-axis current law against the command
//! the COM lane transmits. Quiet with margin in nominal operation (loaded
//! holds over seeds, phases, sensor profiles and +100 N·m load steps, a move
//! across the stroke, the vector voltage limit); it confirms hardovers that
//! the other monitors see late or never, within milliseconds; absent from
//! the literal set.

mod common;
use common::Peak;
use ema_model::mon::MonitorId;
use ema_model::params::{HardoverMode, SensorProfile, VoltageLimit};
use ema_model::scenarios::{no_progress, run_hold_with, run_transient, HoldLoads, LoadStep};
use ema_model::{ModelParams, Twin};

#[test]
fn it_is_in_the_default_set_only() {
    let m = common::defaults().monitors;
    common::assert_in_default_set_only(
        MonitorId::DAxisCommand,
        "d_axis_command",
        m.d_command_threshold,
        m.d_command_count,
    );
}

/// Runs a 2 s loaded hold (step at 0.5 s); asserts that nothing confirms
/// and that the residual stayed below half its threshold. Prints the peak
/// (`cargo test --release -p ema_model --test monitors_d_axis --
/// --nocapture`: the nominal envelope docs/analyses.md quotes).
fn assert_quiet(p: &ModelParams, step: Option<f64>, what: &str) {
    let mut peak = Peak::of(MonitorId::DAxisCommand);
    let step = step.map(|torque| LoadStep { at: 0.5, torque });
    let r = run_hold_with(p, HoldLoads::Table2, 2.0, step, &mut peak, &mut no_progress).unwrap();
    assert!(
        r.confirmed.is_empty(),
        "{what}: {:?} at {:?} s (residual peak {} V)",
        r.confirmed,
        r.t_fd,
        peak.max
    );
    let limit = p.monitors.d_command_threshold;
    println!("{what}: [A24] residual peak {:.3} V", peak.max);
    assert!(
        peak.max > 0.0 && peak.max < 0.5 * limit,
        "{what}: residual peak {} V against V_d = {limit} V",
        peak.max
    );
}

#[test]
fn quiet_with_margin_in_loaded_holds_and_after_load_steps() {
    // +100 N·m from the −100 N·m hold at +θomax: the speed loop rings and
    // both voltages reach the limit (the −100 N·m step asks for 200 N·m,
    // beyond the actuator: every set confirms there).
    let profiles = [
        SensorProfile::Ideal,
        SensorProfile::Quantised,
        SensorProfile::Table1,
    ];
    for (i, seed) in [1u64, 7, 23, 5].into_iter().enumerate() {
        for profile in profiles {
            for step in [None, Some(100.0)] {
                let p = common::nominal(profile, seed, 1.3 * i as f64);
                assert_quiet(
                    &p,
                    step,
                    &format!("seed {seed}, {profile:?}, step {step:?}"),
                );
            }
        }
    }
}

/// With the vector limit (`|v| ≤ Vdc/√3`) the other monitors of the set
/// are not all quiet in these holds (the 0.3 Hz OSM confirms in the first
/// tens of milliseconds of some), so this runs with the reaction inhibited
/// and looks at `[A24]` alone.
#[test]
fn quiet_with_the_vector_voltage_limit() {
    for seed in [2u64, 9] {
        let mut p = common::nominal(SensorProfile::Table1, seed, 0.4);
        p.inverter.voltage_limit = VoltageLimit::Vector;
        let mut twin = Twin::at(p.clone(), p.scenario.theta_o).unwrap();
        twin.set_reaction_inhibited(true);
        let mut peak = Peak::of(MonitorId::DAxisCommand);
        while twin.time() < 2.0 {
            if (twin.time() - 0.5).abs() < 0.5 * p.sim.ts {
                twin.set_load_extra(100.0).unwrap();
            }
            twin.step();
            peak.see(&twin);
        }
        let s = twin.monitors().state(MonitorId::DAxisCommand).unwrap();
        assert!(!s.confirmed, "seed {seed}: confirmed (peak {} V)", peak.max);
        assert!(
            peak.max > 0.0 && peak.max < 0.5 * p.monitors.d_command_threshold,
            "seed {seed}: residual peak {} V",
            peak.max
        );
    }
}

#[test]
fn quiet_on_a_move_across_the_stroke_under_table2_loads() {
    // From +θomax to −θomax and back at the rate limit, Table 1 sensors.
    let p = common::nominal(SensorProfile::Table1, 3, 2.2);
    let mut twin = Twin::at(p.clone(), p.scenario.theta_o).unwrap();
    let mut peak = Peak::of(MonitorId::DAxisCommand);
    let theta = p.scenario.theta_o;
    let leg = 2.0 * theta / p.control.theta_rate_max + 1.0;
    for target in [-theta, theta] {
        twin.set_flap_cmd(target).unwrap();
        let end = twin.time() + leg;
        while twin.time() < end {
            twin.step();
            peak.see(&twin);
        }
        let theta_o = twin.state().theta_o;
        assert!(
            (theta_o - target).abs() < 5e-3,
            "the move to {target} rad did not arrive: {theta_o} rad"
        );
    }
    assert!(
        twin.monitors().confirmed_names().is_empty(),
        "{:?}",
        twin.monitors().confirmed_names()
    );
    assert!(
        peak.max < 0.5 * p.monitors.d_command_threshold,
        "residual peak {} V",
        peak.max
    );
}

/// The transient of a held `(vq, vd)` from a 0.5 s settled Table 1 hold.
fn held(seed: u64, vq: f64, vd: f64) -> ModelParams {
    let mut p = common::nominal(SensorProfile::Table1, seed, 0.9);
    p.scenario.hardover = HardoverMode::Given;
    p.scenario.vq_f = vq;
    p.scenario.vd_f = vd;
    p.scenario.settle = 0.5;
    p.scenario.t_end = 1.0;
    p
}

#[test]
fn it_catches_the_hardovers_the_other_monitors_see_late_or_never() {
    // Held voltages that stall the motor against the load or let the
    // output drift slowly (docs/analyses.md: the misses and the p95 tail
    // of the set without [A24]), and the holding voltage itself: the law
    // no longer acts, which is the fault, whatever the output does yet.
    let cases = [
        (8u64, 3.0, 0.0),
        (3, -3.0, 8.0),
        (8, -3.0, 8.0),
        (1, 2.1, 2.5),
        (2, 0.6, 2.7),
        (3, 22.7, 0.5),
        (1, 19.8, -7.7),
        (2, 1.45, 0.0),
    ];
    let hazard = common::defaults().monitors.position_threshold;
    for (seed, vq, vd) in cases {
        let p = held(seed, vq, vd);
        let r = run_transient(&p, false, &mut no_progress).unwrap();
        let t_fd = r.t_fd.unwrap_or_else(|| panic!("({vq} V, {vd} V): missed"));
        assert_eq!(r.first_monitor, Some("d_axis_command"), "({vq} V, {vd} V)");
        // Within the current's rise (L/R ≈ 10 ms) and the persistence.
        assert!(t_fd <= 0.025, "({vq} V, {vd} V): t_FD {t_fd}");
        assert!(r.dev_at_fd.unwrap() < hazard, "({vq} V, {vd} V)");
        // The same set with [A24] out of reach is later, or misses.
        let mut q = p.clone();
        q.monitors.d_command_threshold = 1e6;
        let without = run_transient(&q, false, &mut no_progress).unwrap();
        assert!(
            without.t_fd.is_none_or(|t| t > t_fd + 0.01),
            "({vq} V, {vd} V): without [A24] {:?} vs {t_fd}",
            without.t_fd
        );
    }
}
