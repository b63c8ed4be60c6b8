//! The monitor node's checks ([`ema_monitor::checks::Checks`]) on synthetic
//! samples, and against the twin's own MON lane on the same run.

use std::time::{Duration, Instant};

use ema_model::fault::{HardoverKind, HardoverRequest};
use ema_model::mon::MonitorId;
use ema_model::{ModelParams, Twin};
use ema_monitor::checks::{Checks, Input};
use ema_monitor::monitoring::{monitor_level, ERROR, OK, STALE, WARN};
use ema_monitor::params::MonitorNodeParams;
use ema_msgs::msg::MotorCurrents;
use ema_msgs::std_types::{Header, JointState, Temperature, Time};

const PERIOD_NS: i64 = 1_000_000; // 1 kHz topics

fn header(ns: i64) -> Header {
    Header {
        stamp: Time::from_nanos(ns),
        frame_id: String::new(),
    }
}

fn joints(ns: i64, theta_m: f64, omega_m: f64, theta_o: f64) -> JointState {
    JointState {
        header: header(ns),
        name: vec!["ema_motor".into(), "ema_output".into()],
        position: vec![theta_m, theta_o],
        velocity: vec![omega_m, omega_m / 500.0],
        effort: vec![0.0, 0.0],
    }
}

fn currents(ns: i64, iq: f64, i_abc: [f64; 3]) -> MotorCurrents {
    MotorCurrents {
        header: header(ns),
        ia: i_abc[0],
        ib: i_abc[1],
        ic: i_abc[2],
        iq,
        inverter_enabled: true,
        ..MotorCurrents::default()
    }
}

fn temperature(ns: i64, t: f64) -> Temperature {
    Temperature {
        header: header(ns),
        temperature: t,
        variance: 0.0,
    }
}

/// A healthy hold at θo = 0.1 rad; `iq` [A] on `ema/currents`.
struct Feed {
    checks: Checks,
    start: Instant,
    ns: i64,
}

impl Feed {
    fn new() -> Feed {
        // The paper's six monitors (with the [A17] OSM filter): these tests pin
        // the node's plumbing by monitor index; the added monitors of the
        // default set are tested in ema_model/tests/default_monitors.rs.
        let mut p = ModelParams::default();
        p.monitors.osm_filter = ema_model::params::OsmFilter::Lowpass;
        Feed {
            checks: Checks::new(&p, &MonitorNodeParams::default()),
            start: Instant::now(),
            ns: 1_000_000_000,
        }
    }

    fn at(&self, ns: i64) -> Instant {
        self.start + Duration::from_nanos(ns as u64)
    }

    /// One period of all three sensor topics, completed by the watchdog's
    /// flush; returns what it confirmed.
    fn period(&mut self, iq: f64) -> Option<MonitorId> {
        self.ns += PERIOD_NS;
        let (ns, now) = (self.ns, self.at(self.ns));
        // In the period, in an order that differs from the twin's.
        let b = self
            .checks
            .on_currents(&currents(ns, iq, [0.5, -0.25, -0.25]), now);
        let c = self.checks.on_temperature(&temperature(ns, 40.0), now);
        let a = self
            .checks
            .on_joint_states(&joints(ns, 50.0, 0.0, 0.1), now);
        assert!(
            a.or(b).or(c).is_none(),
            "the first sample of a stamp completes nothing here"
        );
        let step = self.checks.flush(now);
        assert_eq!(step.stamp_ns, ns);
        step.confirmed.map(|d| d.first)
    }

    fn levels(&self) -> Vec<u8> {
        self.checks.states().iter().map(monitor_level).collect()
    }
}

#[test]
fn healthy_symptom_confirmation_in_source_time() {
    let mut f = Feed::new();
    f.checks.on_flap_cmd(0.1, f.at(f.ns)).unwrap();
    for _ in 0..20 {
        assert_eq!(f.period(1.0), None);
    }
    // The counter counts from the second period on (the first has no dt).
    assert_eq!(f.levels(), vec![OK; 6]);
    // Over-current: 4.4 A, 50 samples of Ts = 5 ms of symptom time. The
    // period in which iq rises 1 → 5 A counts the part past 4.4 A of the
    // linear rise, (5 − 4.4)/(5 − 1) of 1 ms = 1.5 samples; every later
    // period 10 samples: 1.5, 11.5, …, 41.5 in five periods, and the
    // sixth confirms (51.5 ≥ 50), where a whole first period would have
    // confirmed in the fifth.
    let count = f.checks.states()[1].counter_limit;
    assert_eq!(count, 50);
    let first_part = (5.0 - 4.4) / (5.0 - 1.0) * 10.0; // samples of Ts
    let mut k = 0;
    loop {
        let elapsed = first_part + 10.0 * f64::from(k);
        if elapsed >= f64::from(count) {
            break;
        }
        assert_eq!(f.period(5.0), None, "confirmed too early at period {k}");
        let s = &f.checks.states()[1];
        assert_eq!(monitor_level(s), WARN);
        assert!(s.symptom && !s.confirmed);
        assert_eq!(
            s.counter,
            elapsed.floor() as u32,
            "counter in samples of Ts"
        );
        k += 1;
    }
    assert_eq!(k, 5, "five periods below the count");
    assert_eq!(f.period(5.0), Some(MonitorId::OverCurrent));
    let d = f.checks.detection().unwrap();
    assert_eq!(d.stamp_ns, f.ns);
    assert_eq!(monitor_level(&f.checks.states()[1]), ERROR);
    // Latched, and the first monitor stays the first.
    assert_eq!(f.period(1.0), None);
    assert_eq!(monitor_level(&f.checks.states()[1]), ERROR);
    assert_eq!(f.checks.detection().unwrap().first, MonitorId::OverCurrent);
    f.checks.reset();
    assert_eq!(f.period(1.0), None);
    assert_eq!(f.levels(), vec![OK; 6]);
}

#[test]
fn up_down_persistence_falls_while_the_symptom_is_gone() {
    let mut f = Feed::new();
    f.checks.on_flap_cmd(0.1, f.at(f.ns)).unwrap();
    for _ in 0..4 {
        f.period(5.0);
    }
    for _ in 0..4 {
        f.period(1.0);
    }
    assert_eq!(f.checks.states()[1].counter, 0);
    for _ in 0..4 {
        assert_eq!(f.period(5.0), None, "the counter restarted from 0");
    }
}

#[test]
fn missing_inputs_are_stale_never_ok() {
    let mut f = Feed::new();
    // No command yet: position deviation cannot be judged.
    f.period(1.0);
    assert_eq!(monitor_level(&f.checks.states()[4]), STALE);
    f.checks.on_flap_cmd(0.1, f.at(f.ns)).unwrap();
    f.period(1.0);
    assert_eq!(f.levels(), vec![OK; 6]);
    // Currents stop: after the timeout (0.1 s) only its two monitors go stale.
    let stop = f.ns;
    for _ in 0..150 {
        f.ns += PERIOD_NS;
        let now = f.at(f.ns);
        f.checks.on_joint_states(&joints(f.ns, 50.0, 0.0, 0.1), now);
        f.checks.on_temperature(&temperature(f.ns, 40.0), now);
        f.checks.flush(now);
        let stale = (f.ns - stop) as f64 * 1e-9 > 0.1;
        assert_eq!(f.checks.fresh(Input::Currents, now), !stale);
    }
    assert_eq!(f.levels(), vec![OK, STALE, STALE, OK, OK, OK]);
    // Nothing arrives at all: the watchdog's update makes every monitor stale.
    let later = f.at(f.ns) + Duration::from_millis(200);
    f.checks.flush(later);
    assert_eq!(f.levels(), vec![STALE; 6]);
    assert!(f
        .checks
        .states()
        .iter()
        .all(|s| s.value.is_nan() && !s.symptom));
    // A confirmed monitor stays ERROR when its input goes stale.
    let mut g = Feed::new();
    g.checks.on_flap_cmd(0.1, g.at(g.ns)).unwrap();
    while g.period(5.0).is_none() {}
    g.checks.flush(g.at(g.ns) + Duration::from_millis(200));
    assert_eq!(monitor_level(&g.checks.states()[1]), ERROR);
}

#[test]
fn non_finite_and_malformed_samples_are_stale_and_counted() {
    let mut f = Feed::new();
    f.checks.on_flap_cmd(0.1, f.at(f.ns)).unwrap();
    f.period(1.0);
    f.ns += PERIOD_NS;
    let now = f.at(f.ns);
    f.checks
        .on_joint_states(&joints(f.ns, f64::NAN, 0.0, 0.1), now);
    f.checks
        .on_currents(&currents(f.ns, f64::INFINITY, [0.0, 0.0, 0.0]), now);
    f.checks.on_temperature(&temperature(f.ns, 40.0), now);
    f.checks.flush(now);
    // θm NaN: mechanical consistency stale; ωm fine: over-speed still judged;
    // iq infinite: over-current stale; phase currents fine.
    assert_eq!(f.levels(), vec![OK, STALE, OK, STALE, OK, OK]);
    assert_eq!(f.checks.stats(Input::Joints).bad, 1);
    assert_eq!(f.checks.stats(Input::Currents).bad, 1);
    // A JointState without the actuator's joints.
    let mut other = joints(f.ns + PERIOD_NS, 50.0, 0.0, 0.1);
    other.name = vec!["wheel".into(), "arm".into()];
    f.ns += PERIOD_NS;
    f.checks.on_joint_states(&other, f.at(f.ns));
    f.checks.flush(f.at(f.ns));
    assert_eq!(monitor_level(&f.checks.states()[0]), STALE);
    assert_eq!(monitor_level(&f.checks.states()[4]), STALE);
    // A non-finite command is refused: the last valid one is kept.
    f.checks.on_flap_cmd(f64::NAN, f.at(f.ns)).unwrap_err();
    assert_eq!(f.checks.flap_cmd(), Some(0.1));
    assert_eq!(f.checks.stats(Input::FlapCmd).bad, 1);
    f.period(1.0);
    assert_eq!(f.levels(), vec![OK; 6]);
}

#[test]
fn a_gap_in_the_inputs_is_not_symptom_time() {
    let mut f = Feed::new();
    f.checks.on_flap_cmd(0.1, f.at(f.ns)).unwrap();
    f.period(5.0);
    f.period(5.0);
    assert_eq!(
        f.checks.states()[1].counter,
        10,
        "one period of symptom time"
    );
    // 10 s without samples, then one more symptom sample: the gap adds nothing.
    f.ns += 10_000_000_000 - PERIOD_NS;
    f.period(5.0);
    assert_eq!(f.checks.states()[1].counter, 10);
    f.period(5.0);
    assert_eq!(
        f.checks.states()[1].counter,
        20,
        "counting resumes with the stream"
    );
    assert!(f.checks.detection().is_none());
}

/// The twin's MON lane and the node's checks on the twin's 1 kHz topics,
/// through the §7.3 hardover: same first monitor, and t_FD within one
/// publish period plus that monitor's persistence.
/// `ema/currents` as the twin's node fills it from a sample (the COM
/// lane's `id`, `iq`; the applied `vd`, `vq`; the inverter state).
fn currents_of(ns: i64, s: &ema_model::Sample) -> MotorCurrents {
    MotorCurrents {
        id: s.com.id,
        vd: s.vd,
        vq: s.vq,
        inverter_enabled: s.inverter_enabled,
        damper_active: s.damper_active,
        ..currents(ns, s.com.iq, s.sensors.i_abc)
    }
}

/// The node's checks fed, at 1 kHz, the topics a twin publishes for each of
/// its samples, as the twin's node publishes them.
struct Mirror {
    checks: Checks,
    start: Instant,
    ts_ns: i64,
    every: u64,
}

impl Mirror {
    fn new(p: &ModelParams) -> Mirror {
        let ts_ns = (p.sim.ts * 1e9).round() as i64;
        Mirror {
            checks: Checks::new(p, &MonitorNodeParams::default()),
            start: Instant::now(),
            ts_ns,
            every: (PERIOD_NS / ts_ns) as u64,
        }
    }

    /// Feeds sample `s` if it is a publishing sample; returns what the
    /// node confirmed.
    fn feed(&mut self, s: &ema_model::Sample) -> Option<ema_monitor::checks::Detection> {
        if !s.k.is_multiple_of(self.every) {
            return None;
        }
        let ns = s.k as i64 * self.ts_ns;
        let now = self.start + Duration::from_nanos(ns as u64);
        let m = &s.sensors;
        if s.k == 0 {
            self.checks.on_flap_cmd(s.cmd, now).unwrap();
        }
        let js = joints(ns, m.theta_m_com, m.omega_m_com, m.theta_o_com);
        // The twin's order; each period's update completes with the next.
        let d = [
            self.checks.on_joint_states(&js, now),
            self.checks.on_currents(&currents_of(ns, s), now),
            self.checks
                .on_temperature(&temperature(ns, m.temp_com), now),
        ];
        d.into_iter().flatten().find_map(|step| step.confirmed)
    }
}

#[test]
fn hardover_agrees_with_the_twins_mon_lane() {
    let mut p = ModelParams::default();
    p.initial.theta_o = 0.14;
    let mut twin = Twin::new(p.clone()).unwrap();
    let mut node = Mirror::new(&p);
    // Settle 0.2 s, then the worst-case hardover.
    let mut ours = None;
    let mut twin_fd = None;
    let mut armed = false;
    while ours.is_none() || twin_fd.is_none() {
        let s = *twin.step();
        if !armed && s.t >= 0.2 {
            twin.arm_fault(&HardoverRequest {
                kind: HardoverKind::Given,
                vq: -p.inverter.v_dc,
                vd: 0.0,
                seed: 0,
                delay: 0.0,
            })
            .unwrap();
            armed = true;
        }
        if twin_fd.is_none() {
            twin_fd = twin
                .reaction()
                .t_fd
                .map(|t| (t, twin.reaction().first.unwrap()));
        }
        let d = node.feed(&s);
        if ours.is_none() {
            ours = d;
        }
        assert!(
            s.t < 2.0,
            "no detection within 2 s (node {ours:?}, twin {twin_fd:?})"
        );
    }
    let (t_fd, first) = twin_fd.unwrap();
    let d = ours.unwrap();
    let t_node = d.stamp_ns as f64 * 1e-9;
    let persistence = f64::from(twin.monitors().state(first).unwrap().counter_limit) * p.sim.ts;
    println!(
        "twin t_FD {t_fd:.4} s by {first:?}; node {t_node:.4} s by {:?}",
        d.first
    );
    assert_eq!(d.first, first);
    assert!(
        (t_node - t_fd).abs() <= PERIOD_NS as f64 * 1e-9 + persistence,
        "node {t_node} s vs twin {t_fd} s"
    );
}

/// A nominal 1.5 s loaded hold at +0.14 rad with Table 1 sensors drawn from
/// `seed`, the random load part and a +100 N·m load step at 0.5 s, fed to
/// the node's checks as the twin publishes it. `each` sees every sample
/// with the twin, the node and what the node confirmed on it; at the end
/// the twin's MON lane must have confirmed nothing.
fn load_step_hold(
    seed: u64,
    mut each: impl FnMut(&Twin, &Mirror, &ema_model::Sample, Option<ema_monitor::checks::Detection>),
) -> ModelParams {
    let mut p = ModelParams::default();
    p.initial.theta_o = 0.14;
    p.sim.seed = seed;
    p.sensors.profile = ema_model::params::SensorProfile::Table1;
    p.load.random_enabled = true;
    let mut twin = Twin::new(p.clone()).unwrap();
    let mut node = Mirror::new(&p);
    while twin.time() < 1.5 {
        if (twin.time() - 0.5).abs() < 0.5 * p.sim.ts {
            twin.set_load_extra(100.0).unwrap();
        }
        let s = *twin.step();
        let d = node.feed(&s);
        each(&twin, &node, &s, d);
    }
    assert!(
        twin.monitors().confirmed_names().is_empty(),
        "seed {seed}: the twin confirmed {:?}",
        twin.monitors().confirmed_names()
    );
    p
}

/// The load-step hold (speed-loop ringing drives both voltages to the
/// limit): the node's d-axis command residual `[A24]` (its 1 kHz trapezoid
/// of the 10 kHz law, on the applied voltages) stays below half its
/// threshold and never confirms. Prints the peak (`--nocapture`).
#[test]
fn a_load_step_keeps_the_d_axis_residual_low_in_the_node_as_in_the_twin() {
    for seed in 1u64..=4 {
        let mut peak: f64 = 0.0;
        let p = load_step_hold(seed, |_, node, s, _| {
            let st = node
                .checks
                .states()
                .iter()
                .find(|m| m.id == MonitorId::DAxisCommand)
                .copied()
                .expect("in the default set");
            assert!(
                !st.confirmed,
                "seed {seed}: the node confirmed [A24] at {} s",
                s.t
            );
            if !st.stale {
                peak = peak.max(st.value);
            }
        });
        println!("seed {seed}: node [A24] residual peak {peak:.3} V");
        assert!(
            peak > 0.0 && peak < 0.5 * p.monitors.d_command_threshold,
            "seed {seed}: node residual peak {peak} V"
        );
    }
}

/// The same load-step holds, every monitor: what the twin's 10 kHz MON
/// lane does not confirm, the node on the 1 kHz topics does not confirm
/// either. The speed loop's ringing after the step takes the COM lane's
/// `|iq|` above `Iqmax` for fractions of a millisecond; the node sees one
/// sample of it per ms and must count the time the symptom lasted, not a
/// whole period per sample above the limit.
#[test]
fn a_load_step_confirms_nothing_in_the_node_when_the_twin_confirms_nothing() {
    let oc = |m: &[ema_model::mon::MonitorState]| {
        m.iter()
            .find(|m| m.id == MonitorId::OverCurrent)
            .map_or(0, |m| m.counter)
    };
    let mut peaks = Vec::new();
    for seed in 1u64..=8 {
        let (mut twin_peak, mut node_peak) = (0u32, 0u32);
        load_step_hold(seed, |twin, node, s, d| {
            twin_peak = twin_peak.max(oc(twin.monitors().states()));
            node_peak = node_peak.max(oc(node.checks.states()));
            assert!(
                d.is_none(),
                "seed {seed}: the node confirmed {d:?} at {} s (over_current counter: twin peak {twin_peak}, node {node_peak})",
                s.t
            );
        });
        peaks.push((seed, twin_peak, node_peak));
    }
    // The step does drive |iq| past the limit: both counters moved.
    assert!(peaks.iter().any(|&(_, t, n)| t > 0 && n > 0), "{peaks:?}");
    println!("over_current counter peaks (seed, twin, node): {peaks:?}");
}
