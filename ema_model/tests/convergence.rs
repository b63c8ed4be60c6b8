//! docs/model-spec.md §8 convergence: halving h changes the failure-transient figures
//! by less than 0.5 % (and the default step meets the 0.1 % rule of
//! `ema_twin converge`), for the default and the literal OSM, with and
//! without the damper, and under the vector voltage limit.

mod common;
use ema_model::params::{OsmFilter, VoltageLimit};
use ema_model::scenarios::{converge::max_rel_change, no_progress, run_transient};

fn check(mut p: ema_model::ModelParams, what: &str) {
    p.scenario.t_end = 0.15;
    let mut a = p.clone();
    a.sim.substeps = p.sim.substeps;
    let mut b = p.clone();
    b.sim.substeps = 2 * p.sim.substeps;
    let ra = run_transient(&a, false, &mut no_progress).unwrap();
    let rb = run_transient(&b, false, &mut no_progress).unwrap();
    assert!(ra.t_fd.is_some(), "{what}: the fault must be detected");
    let (c, fig) = max_rel_change(&ra, &rb);
    assert!(
        c < 0.005,
        "{what}: {fig} changes by {:.4} % on halving h",
        c * 100.0
    );
    assert!(
        c < 0.001,
        "{what}: default N misses the 0.1 % rule ({fig}: {:.4} %)",
        c * 100.0
    );
}

#[test]
fn default_configuration_is_converged() {
    check(common::defaults(), "default");
}

#[test]
fn literal_osm_is_converged() {
    let mut p = common::defaults();
    p.monitors.osm_filter = OsmFilter::None;
    check(p, "literal OSM");
}

#[test]
fn no_damper_is_converged() {
    let mut p = common::defaults();
    p.inverter.damper_fitted = false;
    check(p, "no damper");
}

#[test]
fn vector_limit_is_converged() {
    let mut p = common::defaults();
    p.inverter.voltage_limit = VoltageLimit::Vector;
    check(p, "vector limit");
}
