//! Dynamic compliance on the nonlinear twin against the linearised closed
//! loop computed from the Table 3/4 parameters alone.
//!
//! Linear model (perturbation about the hold, `s = jω`, Coulomb friction and
//! freeplay dropped, current `id = 0`): position PI `ωdem = −P_pos θo`, speed
//! PI `iq,spd = P_spd (ωdem − s θm)`, SES `iq,SES = H (θm/τg − θo)`, current PI
//! `vq = P_cur (iq,dem − iq)`, `(L s + R) iq = vq − nd λm s θm`,
//! `Jm s² θm = kt iq − Ts/τg − dvfm s θm`, `Jo s² θo = Ts − dvfo s θo + Text`,
//! `Ts = (ks + ds s)(θm/τg − θo)`.

use ema_analysis::compliance::{dwell, run_compliance, ComplianceConfig};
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
/// amplification `1/(1 − (f/fn)²)`, `fn = sqrt(ks/Jo)/2π`; allowed: 15 %
/// below (the loop's residual rejection) to 10 % above that amplification
/// (the speed and current loops' phase lag near 20 Hz).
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
        let b = dwell(&p, f, &cfg).unwrap();
        let x = b.mag * ks;
        let amp = 1.0 / (1.0 - (f / fn_).powi(2));
        assert!(
            x > 0.85 && x < 1.10 * amp,
            "{f} Hz: |C| ks = {x}, amplification {amp}"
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
