//! The project's default monitor set `[A20]`–`[A22]` (docs/model.md §4):
//! quiet in nominal operation over several seeds and load phases, fast on
//! the §7.3 worst case and on random hardovers, the literal set untouched,
//! and the settled-hold start of `scenario.settle`.

mod common;
use ema_model::mon::MonitorId;
use ema_model::params::{OsmFilter, SensorProfile};
use ema_model::scenarios::transient::settled_twin;
use ema_model::scenarios::{no_progress, run_hold, run_transient, HoldLoads};
use ema_model::{ModelParams, Twin};
use std::f64::consts::TAU;

/// Table 1 sensor errors drawn from `seed`, harmonic phases from `phase`.
fn nominal(seed: u64, phase: f64) -> ModelParams {
    let mut p = common::defaults();
    p.sim.seed = seed;
    p.sensors.profile = SensorProfile::Table1;
    for (j, ph) in p.load.harmonic_phases.iter_mut().enumerate() {
        *ph = (phase * (j as f64 + 1.0)).rem_euclid(TAU);
    }
    p
}

#[test]
fn the_set_is_the_six_then_the_added_ones_and_none_is_the_literal_six() {
    let p = common::defaults();
    assert_eq!(p.monitors.osm_filter, OsmFilter::Extended);
    let ids: Vec<_> = Twin::new(p.clone())
        .unwrap()
        .monitors()
        .states()
        .iter()
        .map(|s| s.id)
        .collect();
    let expected: Vec<_> = MonitorId::ALL.into_iter().chain(MonitorId::ADDED).collect();
    assert_eq!(ids, expected);
    let mut q = p;
    for f in [OsmFilter::None, OsmFilter::Lowpass] {
        q.monitors.osm_filter = f;
        let tw = Twin::new(q.clone()).unwrap();
        let ids: Vec<_> = tw.monitors().states().iter().map(|s| s.id).collect();
        assert_eq!(ids, MonitorId::ALL.to_vec(), "{f:?}");
    }
}

#[test]
fn no_false_alarm_in_table2_holds_over_seeds_and_phases() {
    for (seed, phase) in [(1, 0.0), (7, 1.3), (23, 2.9), (101, 4.4), (5, 5.7)] {
        let p = nominal(seed, phase);
        let r = run_hold(&p, HoldLoads::Table2, 4.0, None, &mut no_progress).unwrap();
        assert!(
            r.confirmed.is_empty(),
            "seed {seed}, phase {phase}: {:?} at {:?} s",
            r.confirmed,
            r.t_fd
        );
    }
}

#[test]
fn the_paper_case_is_detected_within_35_ms_and_35_mrad() {
    let p = common::defaults();
    let r = run_transient(&p, false, &mut no_progress).unwrap();
    let t_fd = r.t_fd.expect("detected");
    assert!(t_fd <= 0.035, "t_FD {t_fd}");
    assert!(r.dev_max <= 0.035, "dev max {}", r.dev_max);
    // Faster than the 0.3 Hz low-pass OSM alone, which the set contains.
    let mut q = p.clone();
    q.monitors.osm_filter = OsmFilter::Lowpass;
    let lp = run_transient(&q, false, &mut no_progress).unwrap();
    assert!(t_fd < lp.t_fd.unwrap(), "{t_fd} vs {:?}", lp.t_fd);
}

#[test]
fn random_hardovers_from_settled_holds_are_caught_before_they_are_hazardous() {
    let hazard = common::defaults().monitors.position_threshold;
    for (i, seed) in [3u64, 8, 19, 42, 77, 1234].into_iter().enumerate() {
        let mut p = nominal(seed, 0.7 * i as f64);
        p.scenario.hardover = ema_model::params::HardoverMode::Random;
        p.scenario.hardover_seed = seed;
        p.scenario.settle = 0.5;
        p.scenario.t_end = 0.5;
        let r = run_transient(&p, false, &mut no_progress).unwrap();
        match r.t_fd {
            Some(t) => assert!(
                r.dev_at_fd.unwrap() <= hazard,
                "seed {seed} ({:.1} V, {:.1} V): t_FD {t} with {} rad already",
                r.vq_f,
                r.vd_f,
                r.dev_at_fd.unwrap()
            ),
            None => assert!(
                r.dev_max <= hazard,
                "seed {seed}: missed with dev max {}",
                r.dev_max
            ),
        }
    }
}

#[test]
fn a_settled_start_is_the_static_start_advanced_by_the_hold() {
    let mut p = common::defaults();
    p.monitors.osm_filter = OsmFilter::None; // the literal OSM trips during the hold
    p.load.random_enabled = true;
    // settle = 0 is the static start itself.
    let a = settled_twin(&p).unwrap();
    let b = Twin::at(p.clone(), p.scenario.theta_o).unwrap();
    assert_eq!(a.state(), b.state());
    assert_eq!(a.time(), 0.0);
    // settle = S: exactly S of the same hold, reaction inhibited.
    p.scenario.settle = 0.4;
    let s = settled_twin(&p).unwrap();
    let mut manual = Twin::at(p.clone(), p.scenario.theta_o).unwrap();
    let mut reacting = manual.clone();
    manual.set_reaction_inhibited(true);
    for _ in 0..4000 {
        manual.step();
        reacting.step();
    }
    assert_eq!(s.k(), 4000);
    assert_eq!(s.state(), manual.state(), "same plant state");
    // The literal OSM confirms in this hold: a reacting copy detects (and
    // leaves the hold); in the settled one the reaction was inhibited, the
    // monitor confirmed all the same, and its latch was cleared at t_FI.
    assert!(
        reacting.reaction().detected(),
        "literal OSM trips in the hold"
    );
    assert_ne!(reacting.state(), s.state());
    assert!(
        manual
            .monitors()
            .state(MonitorId::OverSpeed)
            .unwrap()
            .confirmed
    );
    assert!(!s.reaction().detected());
    assert!(s.sample().inverter_enabled && !s.plant().brakes_commanded());
    for m in s.monitors().states().iter() {
        assert!(!m.confirmed && m.counter == 0, "{:?}", m);
    }
    // The state is the hold's, not the equilibrium's.
    assert_ne!(s.state(), b.state());
}

#[test]
fn a_settled_start_keeps_the_filters_in_service() {
    let mut p = common::defaults();
    p.scenario.settle = 1.0;
    let s = settled_twin(&p).unwrap();
    let osm = s.monitors().state(MonitorId::OverSpeed).unwrap();
    assert!(osm.value > 0.0, "OSM filter output {}", osm.value);
    // From the settled start the transient times count from t_FI.
    p.scenario.t_end = 0.1;
    let r = run_transient(&p, false, &mut no_progress).unwrap();
    let t = r.t_fd.expect("detected");
    assert!(t > 0.0 && t < 0.1, "t_FD from t_FI: {t}");
}
