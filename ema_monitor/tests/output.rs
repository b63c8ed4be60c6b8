//! `MonitorFlags` and diagnostics of the monitor node ([`ema_monitor::output`]).

use std::time::{Duration, Instant};

use ema_model::ModelParams;
use ema_monitor::checks::Checks;
use ema_monitor::monitoring::{ERROR, OK, STALE};
use ema_monitor::output::{monitor_flags, MonitorNodeDiagnostics, HOLDOFF};
use ema_monitor::params::MonitorNodeParams;
use ema_msgs::msg::MotorCurrents;
use ema_msgs::std_types::{Header, JointState, Temperature, Time};

fn feed(c: &mut Checks, ns: i64, iq: f64, now: Instant) {
    let header = Header {
        stamp: Time::from_nanos(ns),
        frame_id: String::new(),
    };
    c.on_joint_states(
        &JointState {
            header: header.clone(),
            name: vec!["ema_motor".into(), "ema_output".into()],
            position: vec![0.0, 0.0],
            velocity: vec![0.0, 0.0],
            effort: vec![0.0, 0.0],
        },
        now,
    );
    c.on_currents(
        &MotorCurrents {
            header: header.clone(),
            iq,
            inverter_enabled: true,
            ..MotorCurrents::default()
        },
        now,
    );
    c.on_temperature(
        &Temperature {
            header,
            temperature: 30.0,
            variance: 0.0,
        },
        now,
    );
    c.flush(now);
}

#[test]
fn flags_and_diagnostics_follow_the_checks() {
    // The paper's six monitors (with the [A17] OSM filter): these tests pin
    // the node's plumbing by monitor index; the added monitors of the
    // default set are tested in ema_model/tests/default_monitors.rs.
    let mut p = ModelParams::default();
    p.monitors.osm_filter = ema_model::params::OsmFilter::Lowpass;
    let mut c = Checks::new(&p, &MonitorNodeParams::default());
    let t0 = Instant::now();
    let at = |ms: u64| t0 + Duration::from_millis(ms);
    let mut d = MonitorNodeDiagnostics::new("ema_monitor", "hw", p.sim.ts, 1.0);
    // Before any input: everything stale, stamped with the wall clock.
    let f = monitor_flags(&c, "mon", at(0));
    assert_eq!(f.source, "mon");
    assert!(
        f.monitors.iter().all(|m| m.stale && m.value.is_nan()),
        "never OK before any input"
    );
    assert!(!f.fault_detected && f.first_monitor.is_empty());
    assert!(d.due(&c, at(0)));
    let a = d.build(&c, at(0));
    assert_eq!(a.status.len(), 8);
    assert_eq!(a.status[6].name, "ema_monitor: inputs");
    assert_eq!(a.status[6].level, STALE);
    assert!(a.status[6].message.contains("never received"));
    assert!(!d.due(&c, at(1)), "nothing changed, period not over");

    c.on_flap_cmd(0.0, at(1)).unwrap();
    let base = 5_000_000_000;
    for k in 0..3 {
        feed(&mut c, base + k * 1_000_000, 1.0, at(2 + k as u64));
    }
    let f = monitor_flags(&c, "mon", at(5));
    assert_eq!(f.header.stamp, Time::from_nanos(base + 2_000_000));
    assert!(f.monitors.iter().all(|m| !m.stale && !m.symptom));
    assert!(f.inverter_enabled && !f.brake_commanded && !f.fault_detected);
    // The change (inputs now fresh) is sent after the hold-off.
    assert!(!d.due(&c, at(5)));
    let later = at(0) + HOLDOFF + Duration::from_millis(1);
    assert!(d.due(&c, later));
    let a = d.build(&c, later);
    assert!(a.status.iter().all(|s| s.level == OK), "{:?}", a.status);
    assert_eq!(a.header.stamp, Time::from_nanos(base + 2_000_000));

    // Over-current confirmed: flags and the detection status say so.
    let mut k = 3;
    while c.detection().is_none() {
        feed(&mut c, base + k * 1_000_000, 6.0, at(100 + k as u64));
        k += 1;
        assert!(k < 20);
    }
    let now = at(200);
    let f = monitor_flags(&c, "mon", now);
    assert!(f.fault_detected);
    assert_eq!(f.first_monitor, "over_current");
    assert_eq!(
        f.fault_detected_stamp,
        Time::from_nanos(c.detection().unwrap().stamp_ns)
    );
    assert!(d.due(&c, now));
    let a = d.build(&c, now);
    assert_eq!(a.status[1].level, ERROR);
    assert_eq!(a.status[7].name, "ema_monitor: detection");
    assert_eq!(a.status[7].level, ERROR);
    assert!(a.status[7].message.contains("over_current"));
    // The inputs stop: their going stale is a change; the latch stays ERROR.
    let stale = now + Duration::from_millis(500);
    c.flush(stale);
    assert!(d.due(&c, stale));
    let a = d.build(&c, stale);
    assert_eq!(a.status[6].level, STALE);
    assert_eq!(a.status[1].level, ERROR);
    assert_eq!(a.status[0].level, STALE);
    // Periodic: due again only after the period with no change.
    assert!(!d.due(&c, stale + Duration::from_millis(500)));
    assert!(d.due(&c, stale + Duration::from_millis(1001)));
}
