//! Stability of the COM lane's loops, computed: the discrete linearisation
//! of the closed loops at `Ts` (`ema_twin stability [--json]`).
//!
//! The linear model uses the parameter structs and the discretisations the
//! lane and the plant use: exact zero-order hold of the linearised plant
//! ([`plant`], rotor-frame voltage hold), forward-Euler PIs, backward
//! difference + first-order low-pass speed estimate `[A11]`, the SES
//! section's own Tustin coefficients ([`closed_loop`]). Sensors are ideal
//! (no quantisation), nothing saturates.
//!
//! Cases:
//! * `speed_loop`: the speed-loop rig of identification test 5 (speed PI +
//!   current PIs, no position loop, no SES, no load) at `ωm = ω0`. Turning,
//!   the motor drags the unloaded output through the shaft (in contact,
//!   `Ts0` = the output friction at `ω0/τg`); at `ω0 = 0` the shaft is in
//!   its freeplay and the motor is alone. Friction [`FrictionTreatment::Sliding`]:
//!   the Coulomb part is a constant torque (its tangent is 0 beyond the
//!   Coulomb velocities anyway, 0.1 rad/s motor, 1e-3 rad/s output; at
//!   `ω0 = 0` the loop's own ~600 rad/s oscillation sweeps through the stick
//!   band, so its tangent `Tsf/ωsf` would not describe it).
//! * `hold`: the twin's full COM lane holding `θo = +0.14 rad` under
//!   `Tstatic = −100 N·m`, from the static equilibrium (cogging tangent at
//!   `θm0` included), once with each [`FrictionTreatment`]: `tangent` (the
//!   shafts stay within their stick bands: the output friction's tangent
//!   `Tsf/ωsf = 500 N·m·s/rad` clamps the output) and `sliding` (the
//!   Coulomb friction contributes no slope).

pub mod closed_loop;
pub mod margins;
pub mod names;
pub mod plant;

use closed_loop::{assemble, Break, Loops};
use ema_model::equilibrium::static_equilibrium;
use ema_model::params::{ModelParams, ParamError};
use ema_model::plant::{friction, thermal};
pub use margins::Margins;
use nalgebra::Complex;
pub use plant::FrictionTreatment;
use plant::OperatingPoint;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Speeds of the `speed_loop` points [rad/s].
pub const SPEED_LOOP_SPEEDS: [f64; 7] = [0.0, 5.0, 10.0, 20.0, 40.0, 60.0, 100.0];
/// Output angle of the `hold` case [rad].
pub const HOLD_THETA_O: f64 = 0.14;
/// Static load of the `hold` case [N·m].
pub const HOLD_LOAD: f64 = -100.0;

/// Why the analysis could not run.
#[derive(Debug, Error)]
pub enum StabilityError {
    /// The parameters are invalid.
    #[error(transparent)]
    Params(#[from] ParamError),
    /// A speed that is not finite.
    #[error("speed {0} rad/s is not finite")]
    Speed(f64),
}

/// One linearisation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Point {
    /// `speed_loop` or `hold` ([`names::CASE_NAMES`]).
    #[serde(deserialize_with = "names::case")]
    pub case: names::CaseName,
    /// Operating motor speed `ω0` [rad/s].
    pub omega_m: f64,
    /// Friction treatment (`tangent` | `sliding`).
    #[serde(deserialize_with = "names::friction")]
    pub friction: names::FrictionName,
    /// Continuous-equivalent poles `ln(z)/Ts` `[re, im]` [rad/s].
    pub poles: Vec<[f64; 2]>,
    /// Largest real part [1/s].
    pub max_real: f64,
    /// All `|z| < 1`.
    pub stable: bool,
    /// Each loop's margins, broken at its regulator's output.
    pub margins: Vec<Margins>,
}

impl Point {
    /// The pole with `im > 0` nearest `omega` [rad/s] in frequency.
    pub fn pole_near(&self, omega: f64) -> Option<[f64; 2]> {
        self.poles
            .iter()
            .filter(|p| p[1] > 0.0)
            .min_by(|a, b| (a[1] - omega).abs().total_cmp(&(b[1] - omega).abs()))
            .copied()
    }
}

/// The closed q-current loop with the rotor locked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentLoop {
    /// Continuous-equivalent poles [rad/s].
    pub poles: Vec<[f64; 2]>,
    /// Natural frequency of the pole pair [Hz].
    pub natural_hz: f64,
    /// Its damping ratio [-].
    pub damping: f64,
    /// Frequency of the figures below: the SES centre `√bSES/2π` [Hz].
    pub at_hz: f64,
    /// `|iq/iq,ref|` there [-].
    pub gain: f64,
    /// `∠ iq/iq,ref` there [deg].
    pub phase_deg: f64,
}

/// The SES section around the drivetrain mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SesFigures {
    /// Units of Δ (`output_rad` | `motor_rad`).
    #[serde(deserialize_with = "names::delta_units")]
    pub delta_units: names::UnitsName,
    /// Drivetrain mode `√(ks(θo)/Jo)/2π` at θo = 0.14 and at θo = 0 [Hz].
    pub mode_hz: [f64; 2],
    /// Centre `√bSES/2π` [Hz].
    pub centre_hz: f64,
    /// `|iq,SES/Δ|` of the discrete section at the centre [A per unit of Δ].
    pub gain_at_centre: f64,
    /// Its phase at the centre [deg].
    pub phase_at_centre_deg: f64,
    /// Phase of `Δ → iq` (SES then the closed current loop) at the centre [deg].
    pub phase_with_current_loop_deg: f64,
    /// Output-referred stiffness SES adds at the centre through an ideal
    /// current loop, `τg kt |H| (× τg for motor radians)` [N·m/rad].
    pub stiffness_at_centre: f64,
}

/// The whole analysis (`ema_twin stability --json`; the report reads it
/// back whole).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StabilityReport {
    /// Control period [s].
    pub ts: f64,
    /// The linearisations.
    pub points: Vec<Point>,
    /// The current loop alone.
    pub current_loop: CurrentLoop,
    /// SES figures.
    pub ses: SesFigures,
}

/// Operating point of the speed-loop rig at `omega0` [rad/s].
fn speed_operating_point(p: &ModelParams, omega0: f64) -> OperatingPoint {
    let m = &p.motor;
    let d = &p.drivetrain;
    if omega0 == 0.0 {
        return OperatingPoint {
            omega_m: 0.0,
            theta_m: 0.0,
            theta_o: 0.0,
            iq: 0.0,
            t_shaft: 0.0,
            delta: 0.0,
            contact: false,
        };
    }
    let omega_o = omega0 / d.tau_g;
    let t_shaft = friction::sliding(omega_o, d.t_sfo, d.omega_sfo) + d.d_vfo * omega_o;
    let delta = t_shaft / p.k_s(0.0) + 0.5 * d.freeplay * t_shaft.signum();
    let g = 1.0 / (d.tau_g * d.gear_efficiency);
    let t_m = m.d_vfm * omega0 + friction::sliding(omega0, m.t_sfm, m.omega_sfm) + g * t_shaft;
    OperatingPoint {
        omega_m: omega0,
        theta_m: 0.0,
        theta_o: 0.0,
        iq: t_m / p.kt(),
        t_shaft,
        delta,
        contact: true,
    }
}

/// Operating point of the hold at `theta_o` under `t_static`.
fn hold_operating_point(p: &ModelParams, theta_o: f64, t_static: f64) -> OperatingPoint {
    let eq = static_equilibrium(p, theta_o, t_static);
    OperatingPoint {
        omega_m: 0.0,
        theta_m: eq.state.theta_m,
        theta_o,
        iq: eq.iq,
        t_shaft: eq.t_shaft,
        delta: eq.delta,
        contact: eq.t_shaft != 0.0,
    }
}

fn point(
    p: &ModelParams,
    case: &'static str,
    op: &OperatingPoint,
    fr: FrictionTreatment,
    loops: Loops,
    breaks: &[Break],
) -> Point {
    let ts = p.sim.ts;
    let plant = plant::discrete(p, op, fr);
    let closed = assemble(p, &plant, loops, None);
    let poles = margins::poles(&closed, ts);
    let max_real = poles.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max);
    let margins = breaks
        .iter()
        .map(|&b| margins::margins(&assemble(p, &plant, loops, Some(b)), ts, b.name()))
        .collect();
    Point {
        case,
        omega_m: op.omega_m,
        friction: fr.name(),
        poles,
        max_real,
        stable: max_real < 0.0,
        margins,
    }
}

/// The `speed_loop` point at `omega0` [rad/s].
pub fn speed_loop(p: &ModelParams, omega0: f64) -> Result<Point, StabilityError> {
    p.validate()?;
    if !omega0.is_finite() {
        return Err(StabilityError::Speed(omega0));
    }
    let op = speed_operating_point(p, omega0);
    Ok(point(
        p,
        names::CASE_NAMES[0],
        &op,
        FrictionTreatment::Sliding,
        Loops::Speed,
        &[Break::Speed, Break::CurrentQ],
    ))
}

/// The `hold` point with the friction treatment `fr`.
pub fn hold(p: &ModelParams, fr: FrictionTreatment) -> Result<Point, StabilityError> {
    p.validate()?;
    let op = hold_operating_point(p, HOLD_THETA_O, HOLD_LOAD);
    let breaks: &[Break] = if p.ses.enabled {
        &Break::ALL
    } else {
        &[Break::Position, Break::Speed, Break::CurrentQ]
    };
    Ok(point(p, names::CASE_NAMES[1], &op, fr, Loops::Hold, breaks))
}

/// Closed q-current loop `iq/iq,ref` with the rotor locked: poles, and the
/// response at `f` [Hz].
pub fn current_loop(p: &ModelParams, f: f64) -> CurrentLoop {
    let ts = p.sim.ts;
    let m = &p.motor;
    let r = thermal::resistance(m.r, m.r_temp_coeff, p.thermal.t_init);
    let phi = (-r * ts / m.l).exp();
    let gam = (1.0 - phi) / r;
    let (kp, ki) = (p.control.current.kp, p.control.current.ki);
    // X = [iq, z]: iq' = Φ iq + Γ (Kp (r − iq) + Ki z), z' = z + Ts (r − iq).
    let a = nalgebra::DMatrix::from_row_slice(2, 2, &[phi - gam * kp, gam * ki, -ts, 1.0]);
    let b = nalgebra::DVector::from_row_slice(&[gam * kp, ts]);
    let ss = closed_loop::StateSpace {
        a,
        b,
        c: nalgebra::DVector::from_row_slice(&[1.0, 0.0]),
        d: 0.0,
        b_load: nalgebra::DVector::zeros(2),
        rigid_mode: None,
    };
    let poles = margins::poles(&ss, ts);
    let top = poles
        .iter()
        .find(|x| x[1] > 0.0)
        .copied()
        .unwrap_or(poles[0]);
    let wn = (top[0] * top[0] + top[1] * top[1]).sqrt();
    // loop_gain returns −(transfer); the closed loop is its negative.
    let t = -margins::loop_gain(&ss, ts, f);
    CurrentLoop {
        natural_hz: wn / (2.0 * std::f64::consts::PI),
        damping: -top[0] / wn,
        poles,
        at_hz: f,
        gain: t.norm(),
        phase_deg: t.im.atan2(t.re).to_degrees(),
    }
}

/// Frequency response of the lane's SES section `Δ → iq,SES` (its own
/// Tustin coefficients) at `f` [Hz]: `(gain [A per unit of Δ], phase [deg])`.
pub fn ses_response(p: &ModelParams, f: f64) -> (f64, f64) {
    let h = ses_h(p, f);
    (h.norm(), h.im.atan2(h.re).to_degrees())
}

fn ses_h(p: &ModelParams, f: f64) -> Complex<f64> {
    let ses = ema_model::com::ses::Ses::new(&p.ses, p.drivetrain.tau_g, p.sim.ts);
    let [b0, b1, b2, a1, a2] = ses.filter().coefficients();
    let w = 2.0 * std::f64::consts::PI * f * p.sim.ts;
    let zi = Complex::new(w.cos(), -w.sin()); // z⁻¹
    (Complex::new(b0, 0.0) + zi * b1 + zi * zi * b2)
        / (Complex::new(1.0, 0.0) + zi * a1 + zi * zi * a2)
}

/// SES figures around the drivetrain mode.
pub fn ses_figures(p: &ModelParams) -> SesFigures {
    use ema_model::params::SesDeltaUnits;
    let tau = p.drivetrain.tau_g;
    let two_pi = 2.0 * std::f64::consts::PI;
    let centre = p.ses.b_ses.sqrt() / two_pi;
    let h = ses_h(p, centre);
    let cl = current_loop(p, centre);
    let t_cl = Complex::from_polar(cl.gain, cl.phase_deg.to_radians());
    let chain = h * t_cl;
    let mode = |th: f64| (p.k_s(th) / p.drivetrain.j_o).sqrt() / two_pi;
    let scale = match p.ses.delta_units {
        SesDeltaUnits::OutputRad => 1.0,
        SesDeltaUnits::MotorRad => tau,
    };
    SesFigures {
        delta_units: names::delta_units_name(p.ses.delta_units),
        mode_hz: [mode(HOLD_THETA_O), mode(0.0)],
        centre_hz: centre,
        gain_at_centre: h.norm(),
        phase_at_centre_deg: h.im.atan2(h.re).to_degrees(),
        phase_with_current_loop_deg: chain.im.atan2(chain.re).to_degrees(),
        stiffness_at_centre: tau * p.kt() * h.norm() * scale,
    }
}

/// Every point: the speed loop at [`SPEED_LOOP_SPEEDS`], the hold with
/// each friction treatment; the current loop and SES figures.
pub fn analyse(p: &ModelParams) -> Result<StabilityReport, StabilityError> {
    let mut points = Vec::new();
    for &w in &SPEED_LOOP_SPEEDS {
        points.push(speed_loop(p, w)?);
    }
    for fr in FrictionTreatment::ALL {
        points.push(hold(p, fr)?);
    }
    let ses = ses_figures(p);
    Ok(StabilityReport {
        ts: p.sim.ts,
        points,
        current_loop: current_loop(p, ses.centre_hz),
        ses,
    })
}
