//! Dynamic compliance on the nonlinear twin against the linearised closed
//! loop computed from the Table 3/4 parameters alone.
//!
//! Linear model (perturbation about the hold, `s = jω`, Coulomb friction and
//! freeplay dropped, current `id = 0`): position PI `ωdem = −P_pos θo`, speed
//! PI `iq,spd = P_spd (ωdem − s θm)`, SES `iq,SES = H (θm/τg − θo)`, current PI
//! `vq = P_cur (iq,dem − iq)`, `(L s + R) iq = vq − nd λm s θm`,
//! `Jm s² θm = kt iq − Ts/τg − dvfm s θm`, `Jo s² θo = Ts − dvfo s θo + Text`,
//! `Ts = (ks + ds s)(θm/τg − θo)`.

use ema_analysis::compliance::{dwell, run_compliance, ComplianceConfig, ComplianceResult};
use ema_model::params::SesDeltaUnits;
use ema_model::ModelParams;
use nalgebra::{Complex, Matrix3, Vector3};

type C = Complex<f64>;

fn linear_compliance(p: &ModelParams, f: f64) -> C {
    let s = C::new(0.0, 2.0 * std::f64::consts::PI * f);
    let (m, d, c) = (&p.motor, &p.drivetrain, &p.control);
    let tau = d.tau_g;
    let pi = |g: &ema_model::params::PiParams| C::from(g.kp) + C::from(g.ki) / s;
    let (ppos, pspd, pcur) = (pi(&c.position), pi(&c.speed), pi(&c.current));
    let h = if p.ses.enabled {
        let scale = match p.ses.delta_units {
            SesDeltaUnits::OutputRad => 1.0,
            SesDeltaUnits::MotorRad => tau,
        };
        -p.ses.k_ses * scale * s / (s * s + p.ses.a_ses * s + p.ses.b_ses)
    } else {
        C::from(0.0)
    };
    let k = C::from(p.k_s(p.scenario.theta_o)) + d.d_s * s;
    let nd = m.pole_pairs as f64;
    // Unknowns [θm, θo, iq].
    let a = Matrix3::new(
        -pcur * (pspd * (-s) + h / tau) + nd * m.lambda_m * s,
        -pcur * (pspd * (-ppos) - h),
        m.l * s + m.r + pcur,
        m.j_m * s * s + m.d_vfm * s + k / (tau * tau),
        -k / tau,
        C::from(-p.kt()),
        -k / tau,
        d.j_o * s * s + d.d_vfo * s + k,
        C::from(0.0),
    );
    let b = Vector3::new(C::from(0.0), C::from(0.0), C::from(1.0));
    a.lu().solve(&b).expect("non-singular")[1]
}

/// Between 1 and 30 Hz, at an amplitude where the Coulomb friction
/// (Tsfo = 0.5 N·m on the output) is ~1 % of the excitation, the twin's
/// compliance is the linear closed loop's within 10 % (the remaining
/// nonlinearity: motor-side friction inside the loop, cogging).
#[test]
fn low_frequency_compliance_matches_the_linearised_loop() {
    let p = ModelParams::default();
    let cfg = ComplianceConfig {
        amplitude: 40.0,
        ..ComplianceConfig::default()
    };
    for f in [1.0, 2.0, 5.0, 10.0, 20.0, 30.0] {
        let b = dwell(&p, f, &cfg).unwrap();
        let lin = linear_compliance(&p, f);
        let ratio = b.mag / lin.norm();
        assert!(
            (ratio - 1.0).abs() < 0.10,
            "{f} Hz: twin {:.4e}, linear {:.4e}",
            b.mag,
            lin.norm()
        );
        let dphi = (b.phase_deg - lin.arg().to_degrees() + 540.0) % 360.0 - 180.0;
        assert!(
            dphi.abs() < 10.0,
            "{f} Hz: phase twin {} linear {}",
            b.phase_deg,
            lin.arg().to_degrees()
        );
    }
}

/// Between the position-loop bandwidth (Kp/τg = 32 rad/s) and the resonance
/// the loop cannot follow: the compliance is the drivetrain's own,
/// `1/ks(θo)` (the static stiffness), raised by the resonance's
/// amplification `1/(1 − (f/fn)²)`, `fn = sqrt(ks/Jo)/2π`, plus what the
/// loops still contribute. That contribution is computed, not allowed for:
/// the linearised closed loop's `|C| ks (1 − (f/fn)²) − 1` (about +5 % at
/// 12 Hz to +9 % at 20 Hz: the motor side, held by the speed loop's finite
/// damping, still moves a little). It must stay below 10 % (the plateau is
/// the drivetrain's, not the loop's), and the twin must give
/// `(1/ks) · amplification · (1 + contribution)` within ±5 %, the twin's
/// nonlinearity at 40 N·m (output Coulomb friction Tsfo/A ≈ 1.25 % of the
/// excitation, motor-side friction and cogging inside the loop). Without
/// the resonance's amplification (9 % at 20 Hz) or the loops' part, the
/// expected value moves out of that band.
#[test]
fn mid_band_compliance_is_the_drivetrain_stiffness() {
    let p = ModelParams::default();
    let cfg = ComplianceConfig {
        amplitude: 40.0,
        ..ComplianceConfig::default()
    };
    let ks = p.k_s(p.scenario.theta_o);
    let fn_ = (ks / p.drivetrain.j_o).sqrt() / (2.0 * std::f64::consts::PI);
    for f in [12.0, 16.0, 20.0] {
        let amplification = 1.0 / (1.0 - (f / fn_).powi(2));
        let loops = linear_compliance(&p, f).norm() * ks / amplification - 1.0;
        assert!(
            loops > 0.0 && loops < 0.10,
            "{f} Hz: the loops' part of |C| ks is {loops}"
        );
        let expected = amplification * (1.0 + loops) / ks;
        let b = dwell(&p, f, &cfg).unwrap();
        assert!(
            (b.mag / expected - 1.0).abs() < 0.05,
            "{f} Hz: |C| ks = {}, expected {} (amplification {amplification}, loops {loops})",
            b.mag * ks,
            expected * ks
        );
    }
}

/// `|C|` with SES on over `|C|` with SES off at `f` [Hz]: the twin's
/// (sine dwell at `cfg`) and the linearised closed loop's.
fn ses_ratio(p: &ModelParams, f: f64, cfg: &ComplianceConfig) -> (f64, f64) {
    let (mut on, mut off) = (p.clone(), p.clone());
    on.ses.enabled = true;
    off.ses.enabled = false;
    let twin = dwell(&on, f, cfg).unwrap().mag / dwell(&off, f, cfg).unwrap().mag;
    let lin = linear_compliance(&on, f).norm() / linear_compliance(&off, f).norm();
    (twin, lin)
}

/// docs/model-spec.md §4.4: what switching SES on does to the compliance
/// over 70–90 Hz, for both units of Δ `[A13]`, at 5 N·m (small enough that
/// the resonant shaft torque stays within the 100 N·m preload: no
/// freeplay crossing).
///
/// * Δ in output radians (the default reading): SES adds ~1 % of `ks` at
///   its centre, and the motor side it acts on is nearly a fixed point
///   (`Jm τg² ω²` ≈ 170 `ks` at 70 Hz): the linear loop predicts a change
///   below 0.1 %, and the twin's must be below 0.5 % at every frequency.
/// * Δ in motor radians (τg = 500 times the gain): the closed current loop
///   (poles at 83 Hz, ζ 0.25) delays the SES current by ~57° at the
///   centre, so SES does not stiffen the output there: the linear loop
///   predicts a *rise* of `|C|` by 6–7 % from 75 to 90 Hz, and the twin's
///   ratio must be the linear one within 0.03 (about half the predicted
///   change, so a test that tells a rise from no change and from a fall).
///   70 Hz is left out of this comparison: the peak sits there, and its
///   frequency moves with the amplitude (friction, freeplay), so the ratio
///   at 70 Hz measures that shift rather than the SES.
#[test]
fn ses_change_of_the_compliance_over_70_to_90_hz() {
    let cfg = ComplianceConfig {
        amplitude: 5.0,
        ..ComplianceConfig::default()
    };
    let mut p = ModelParams::default();
    assert_eq!(p.ses.delta_units, SesDeltaUnits::OutputRad);
    for f in [70.0, 75.0, 80.0, 85.0, 90.0] {
        let (twin, lin) = ses_ratio(&p, f, &cfg);
        assert!((lin - 1.0).abs() < 1e-3, "{f} Hz: linear ratio {lin}");
        assert!((twin - 1.0).abs() < 5e-3, "{f} Hz: twin ratio {twin}");
    }
    p.ses.delta_units = SesDeltaUnits::MotorRad;
    for f in [75.0, 80.0, 85.0, 90.0] {
        let (twin, lin) = ses_ratio(&p, f, &cfg);
        assert!(lin > 1.03, "{f} Hz: linear ratio {lin}");
        assert!(
            (twin - lin).abs() < 0.03,
            "{f} Hz: twin ratio {twin}, linear {lin}"
        );
    }
}

/// The resonance lies inside 1–200 Hz, at the drivetrain mode sqrt(ks/Jo)
/// within 10 % (the motor side, reflected inertia Jm τg² = 10 kg·m² ≫ Jo,
/// is nearly a fixed point), for SES on and off; the compliance rolls off
/// as 1/(Jo ω²) far above it.
#[test]
fn resonance_is_the_drivetrain_mode() {
    let p = ModelParams::default();
    let cfg = ComplianceConfig {
        points: 24,
        rejection_time: 0.2,
        ..ComplianceConfig::default()
    };
    let r = run_compliance(&p, &cfg, &|_, _| {}).unwrap();
    assert_eq!(r.curves.len(), 2);
    for c in &r.curves {
        assert!(c.resonance_hz > 1.0 && c.resonance_hz < 200.0);
        let rel = c.resonance_hz / r.drivetrain_mode_hz - 1.0;
        assert!(
            rel.abs() < 0.10,
            "SES {}: {} Hz vs {} Hz",
            c.ses,
            c.resonance_hz,
            r.drivetrain_mode_hz
        );
        assert!(
            c.resonance_mag > 2.0 * r.drivetrain_compliance,
            "a resonance, not a plateau"
        );
        let last = c.points.last().unwrap();
        let inertia = 1.0 / (p.drivetrain.j_o * (2.0 * std::f64::consts::PI * last.f).powi(2));
        assert!(
            (last.mag / inertia - 1.0).abs() < 0.2,
            "{} vs {}",
            last.mag,
            inertia
        );
        for w in c.points.windows(2) {
            assert!(w[0].f < w[1].f);
        }
    }
    for l in &r.rejection {
        assert!(
            l.confirmed.is_empty(),
            "no monitor in a nominal Table 2 hold: {:?}",
            l.confirmed
        );
        assert!(l.rms_error > 0.0 && l.max_error < p.monitors.position_threshold);
    }
    // The JSON reads back to the same result, without the time histories.
    let mut want = r.clone();
    for l in &mut want.rejection {
        (l.t, l.error, l.iq) = Default::default();
    }
    let js = serde_json::to_value(&r).unwrap();
    assert_eq!(
        serde_json::from_value::<ComplianceResult>(js).unwrap(),
        want
    );
}

#[test]
fn bad_settings_are_refused() {
    let p = ModelParams::default();
    for cfg in [
        ComplianceConfig {
            amplitude: 0.0,
            ..ComplianceConfig::default()
        },
        ComplianceConfig {
            amplitude: f64::NAN,
            ..ComplianceConfig::default()
        },
        ComplianceConfig {
            f_min: 0.0,
            ..ComplianceConfig::default()
        },
        ComplianceConfig {
            f_max: 0.5,
            ..ComplianceConfig::default()
        },
        ComplianceConfig {
            points: 1,
            ..ComplianceConfig::default()
        },
        ComplianceConfig {
            amplitude: 1e6,
            ..ComplianceConfig::default()
        },
    ] {
        assert!(run_compliance(&p, &cfg, &|_, _| {}).is_err(), "{cfg:?}");
    }
}
