//! Sweeps of the failure transient: the known behaviours of docs/model.md
//! §7–§8 and the refusal of bad input.

use ema_analysis::sweep::{run_sweep, split_values, SweepError, SweepResult};
use ema_model::scenarios::{no_progress, run_transient};
use ema_model::ModelParams;

fn values(s: &str) -> Vec<String> {
    split_values(s)
}

fn sweep(p: &ModelParams, param: &str, v: &str) -> Vec<ema_analysis::sweep::SweepRow> {
    run_sweep(p, param, &values(v), false, &|_, _| {})
        .unwrap()
        .result
        .rows
}

/// Each row is exactly `run_transient` with that parameter set.
#[test]
fn rows_are_the_transient_figures() {
    let p = ModelParams::default();
    let rows = sweep(&p, "rd", "5,15");
    let mut q = p.clone();
    q.inverter.r_d = 5.0;
    let r = run_transient(&q, false, &mut no_progress).unwrap();
    assert_eq!(rows[0].dev_max, r.dev_max);
    assert_eq!(rows[0].t_fd, r.t_fd);
    assert_eq!(rows[0].peak_omega_m, r.peak_omega_m);
    assert_eq!(rows[1].x, Some(15.0));
}

/// `sweep --json` reads back to the same result; an unknown monitor name
/// or an extra field is refused.
#[test]
fn the_json_reads_back_to_the_same_result() {
    let p = ModelParams::default();
    let r = run_sweep(&p, "rd", &values("5,15"), false, &|_, _| {})
        .unwrap()
        .result;
    let js = serde_json::to_value(&r).unwrap();
    assert_eq!(
        serde_json::from_value::<SweepResult>(js.clone()).unwrap(),
        r
    );
    let mut bad = js.clone();
    bad["rows"][0]["first_monitor"] = "no_such_monitor".into();
    let e = serde_json::from_value::<SweepResult>(bad).unwrap_err();
    assert!(
        e.to_string().contains("unknown monitor `no_such_monitor`"),
        "{e}"
    );
    let mut extra = js;
    extra["rows"][1]["surprise"] = 1.into();
    assert!(serde_json::from_value::<SweepResult>(extra).is_err());
}

/// Without the damper the back-driven runaway after t_FD is free: larger
/// deviation and speed; detection (before the inverter is cut) unchanged.
#[test]
fn damper_off_gives_larger_deviation() {
    for osm in ["none", "default"] {
        let p = ema_analysis::sweep::keys::apply_osm_filter(&ModelParams::default(), osm).unwrap();
        let rows = sweep(&p, "damper", "on,off");
        assert_eq!(rows[0].t_fd, rows[1].t_fd, "{osm}");
        assert!(rows[1].dev_max > rows[0].dev_max, "{osm}");
        assert!(
            rows[1].dev_at_fc.unwrap() > rows[0].dev_at_fc.unwrap(),
            "{osm}"
        );
        assert!(rows[1].peak_omega_m > rows[0].peak_omega_m, "{osm}");
    }
}

/// The damper torque 1.5 nd² λm² ω R'/(R'² + (nd ω L)²) is best at
/// R' = nd ω L (Rd ≈ 20–37 Ω over the runaway speeds): the deviation has an
/// interior minimum, below both Rd = 0 and Rd = 150 Ω.
#[test]
fn damper_resistance_has_an_interior_optimum() {
    let p = ema_analysis::sweep::keys::apply_osm_filter(&ModelParams::default(), "none").unwrap();
    let rows = sweep(&p, "rd", "0,30,150");
    assert!(rows[1].dev_max < rows[0].dev_max);
    assert!(rows[1].dev_max < rows[2].dev_max);
}

/// A lower OSM cut-off delays the detection and the deviation grows with
/// it (the price of [A17]); the literal monitor is the fastest.
#[test]
fn osm_cutoff_trades_detection_time() {
    let rows = sweep(&ModelParams::default(), "osm_filter", "none,5,1,0.3");
    for w in rows.windows(2) {
        assert!(
            w[1].t_fd.unwrap() > w[0].t_fd.unwrap(),
            "{} -> {}",
            w[0].value,
            w[1].value
        );
        assert!(w[1].dev_at_fc.unwrap() > w[0].dev_at_fc.unwrap());
    }
}

/// A longer brake delay lets the runaway go further (t_FD unchanged,
/// t_FC = t_FD + delay exactly).
#[test]
fn brake_delay_moves_t_fc() {
    let rows = sweep(&ModelParams::default(), "brake_delay", "0.02,0.051");
    assert_eq!(rows[0].t_fd, rows[1].t_fd);
    let t_fd = rows[0].t_fd.unwrap();
    assert!((rows[1].t_fc.unwrap() - t_fd - 0.051).abs() < 1e-9);
    assert!(rows[1].dev_at_fc.unwrap() > rows[0].dev_at_fc.unwrap());
}

/// A dotted key reaches its parameter: with the paper's literal monitor set
/// (where the OSM confirms first), a higher OSM threshold delays `t_FD`.
#[test]
fn dotted_keys_work() {
    let mut p = ModelParams::default();
    p.monitors.osm_filter = ema_model::params::OsmFilter::None;
    let rows = sweep(&p, "monitors.osm_threshold", "0.0175,0.05");
    assert_eq!(rows[0].first_monitor, Some("over_speed"));
    assert!(rows[1].t_fd.unwrap() > rows[0].t_fd.unwrap());
}

#[test]
fn bad_input_is_refused() {
    let p = ModelParams::default();
    let run = |param: &str, v: &str| run_sweep(&p, param, &values(v), false, &|_, _| {});
    assert!(matches!(
        run("monitors.osm_limit", "1"),
        Err(SweepError::Key(_))
    ));
    assert!(matches!(run("bogus", "1"), Err(SweepError::Key(_))));
    assert!(matches!(run("rd", ""), Err(SweepError::NoValues)));
    assert!(matches!(run("rd", "1,nan"), Err(SweepError::Key(_))));
    assert!(matches!(run("rd", "1,,2"), Err(SweepError::Key(_))));
    assert!(matches!(run("rd", "inf"), Err(SweepError::Key(_))));
    assert!(
        matches!(run("rd", "-1"), Err(SweepError::Key(_))),
        "validation refuses a negative Rd"
    );
    assert!(matches!(run("osm_filter", "fast"), Err(SweepError::Key(_))));
    assert!(matches!(
        run("vq", "40"),
        Err(SweepError::Param(_)) | Err(SweepError::Key(_))
    ));
}
