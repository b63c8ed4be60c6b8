//! docs/model-spec.md §8 convergence: halving h changes the failure-transient figures
//! by less than 0.5 %, for the default and the literal OSM, with and
//! without the damper, and under the vector limit. With the literal set
//! (the paper's figures) the default step also meets the stricter 0.1 %
//! rule of `ema_twin converge`; with the default set the detection comes
//! at 5 ms, where `dev_at_fd` is 0.76 mrad and its first-order error of
//! 1 µrad is 0.13 % of it (docs/model.md §6), so there the deviations are
//! held to 0.1 % of the position-deviation threshold instead.

mod common;
use ema_model::params::{OsmFilter, VoltageLimit};
use ema_model::scenarios::{converge::max_rel_change, no_progress, run_transient};

fn check(mut p: ema_model::ModelParams, what: &str, strict: bool) {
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
    if strict {
        assert!(
            c < 0.001,
            "{what}: default N misses the 0.1 % rule ({fig}: {:.4} %)",
            c * 100.0
        );
    }
    // Every deviation figure moves by less than 0.1 % of the 10 mrad
    // position-deviation threshold (10 µrad).
    let scale = 0.001 * p.monitors.position_threshold;
    for (x, y) in [
        (ra.dev_at_fd, rb.dev_at_fd),
        (ra.dev_at_fc, rb.dev_at_fc),
        (Some(ra.dev_max), Some(rb.dev_max)),
    ] {
        let (x, y) = (x.unwrap(), y.unwrap());
        assert!(
            (x - y).abs() < scale,
            "{what}: a deviation moves {x} → {y} rad"
        );
    }
}

#[test]
fn default_configuration_is_converged() {
    check(common::defaults(), "default", false);
}

#[test]
fn literal_osm_is_converged() {
    let mut p = common::defaults();
    p.monitors.osm_filter = OsmFilter::None;
    check(p, "literal OSM", true);
}

#[test]
fn no_damper_is_converged() {
    let mut p = common::defaults();
    p.inverter.damper_fitted = false;
    check(p, "no damper", false);
}

#[test]
fn vector_limit_is_converged() {
    let mut p = common::defaults();
    p.inverter.voltage_limit = VoltageLimit::Vector;
    check(p, "vector limit", false);
}
