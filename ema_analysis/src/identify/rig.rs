//! The virtual test bench: the twin's plant and sensors (`ema_model`'s
//! public pieces) with the drives of the paper's §2.3 tests instead of the
//! position loop.
//!
//! Each control period `Ts` (as in [`ema_model::Twin::step`]): sample the
//! sensors at the plant state → compute the drive's dq voltage demands in
//! the COM (measured) frame → voltage limit → rotation by the angle error
//! `θe,COM − θe` → plant over `[t_k, t_k+1)` with the voltages held.
//!
//! Drives ([`Drive`]):
//! * open-loop `(vd, vq)` (tests 1, 2);
//! * the COM lane's dq current PIs on `(id_ref, iq_ref)` (test 4);
//! * the speed PI (+ current PIs) on `ωm,ref`, no position loop (test 5);
//! * an external drive motor imposing `ωm(t)` on the rotor with the phases
//!   open except for a voltmeter (test 3): the inverter is off and each
//!   phase sees the probe's input resistance `R_probe` (the plant's damper
//!   branch with `Rd = R_probe`), so the plant's own dq equations give the
//!   terminal voltage `v = −R_probe i`; the probe reads the line-to-line
//!   voltages `v_ab`, `v_bc`, and the series records their dq components in
//!   the COM frame. The drive's rotor and coupling add `J_drive` to the
//!   motor shaft, so the motor's own friction and cogging do not slow it
//!   within a period.
//!
//! The rig runs unloaded (`Text = 0`) whatever the parameter file says,
//! with at least [`MIN_SUBSTEPS`] plant sub-steps per `Ts`.

use super::series::Series;
use super::IdentifyError;
use ema_model::com::foc::park;
use ema_model::com::pi::Pi;
use ema_model::com::voltage_limit;
use ema_model::params::{ModelParams, PiParams};
use ema_model::plant::{drivetrain, InverterMode, Plant, PlantInput, PlantState};
use ema_model::sensors::{inverse_park, SensorSuite};

/// Input resistance of the test-3 voltmeter, per phase [Ω].
pub const PROBE_RESISTANCE: f64 = 1e4;
/// Inertia of the test-3 drive motor and coupling on the motor shaft [kg·m²].
pub const DRIVE_INERTIA: f64 = 0.1;
/// Fewest plant sub-steps per `Ts` on the bench. The estimators fit the
/// continuous-time equations (as on a real bench); the twin's default
/// `h = Ts` leaves an `O(h²)` integration error that shows as a 3 % bias on
/// `dvfo` (the output friction's 0.12 ms time constant is close to `h`),
/// 0.6 % at `h = Ts/4`. The bench runs with at least this many sub-steps.
pub const MIN_SUBSTEPS: u32 = 4;

/// What drives the actuator during one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Drive {
    /// Open-loop dq voltage demands in the COM frame [V].
    Voltage {
        /// Direct voltage [V].
        vd: f64,
        /// Quadrature voltage [V].
        vq: f64,
    },
    /// Current loop on the references [A].
    Current {
        /// Direct current reference [A].
        id_ref: f64,
        /// Quadrature current reference [A].
        iq_ref: f64,
    },
    /// Speed loop (+ current loop) on the motor speed reference [rad/s].
    Speed {
        /// Motor speed reference [rad/s].
        omega_ref: f64,
    },
    /// External drive at motor speed [rad/s], phases open with the voltmeter.
    Drag {
        /// Imposed motor speed [rad/s].
        omega: f64,
    },
}

/// How the bench is set up.
#[derive(Debug, Clone, PartialEq)]
pub struct RigSetup {
    /// Test number (1–5), copied into the series.
    pub test: u8,
    /// Initial motor angle [rad] (output at `θm/τg`, drivetrain centred in the freeplay).
    pub theta_m0: f64,
    /// Brakes engaged from t = 0.
    pub brakes: bool,
    /// External drive with the voltmeter (test 3).
    pub drag: bool,
    /// Speed-PI gains for a [`Drive::Speed`] (default: the configured `control.speed`).
    pub speed_pi: Option<PiParams>,
}

/// The bench.
#[derive(Debug, Clone)]
pub struct Rig {
    p: ModelParams,
    plant: Plant,
    sensors: SensorSuite,
    pi_d: Pi,
    pi_q: Pi,
    pi_w: Pi,
    iq_max: f64,
    nd: f64,
    drag: bool,
    drag_theta: f64,
    out: Series,
}

impl Rig {
    /// A bench for the parameters `p` (loads switched off).
    pub fn new(p: &ModelParams, setup: RigSetup, label: &str) -> Result<Self, IdentifyError> {
        let mut p = p.clone();
        p.load.static_torque = 0.0;
        p.load.harmonics_enabled = false;
        p.load.random_enabled = false;
        p.sim.substeps = p.sim.substeps.max(MIN_SUBSTEPS);
        if setup.drag {
            p.inverter.damper_fitted = true;
            p.inverter.r_d = PROBE_RESISTANCE;
            p.motor.j_m += DRIVE_INERTIA;
        }
        p.validate()?;
        if !setup.theta_m0.is_finite() || (setup.theta_m0 / p.drivetrain.tau_g).abs() > 0.1 {
            return Err(IdentifyError::Setup(format!(
                "initial motor angle {} rad puts the output beyond ±0.1 rad",
                setup.theta_m0
            )));
        }
        let state = PlantState {
            theta_m: setup.theta_m0,
            theta_o: setup.theta_m0 / p.drivetrain.tau_g,
            temperature: p.thermal.t_init,
            ..PlantState::default()
        };
        let mut plant = Plant::new(&p, state);
        if setup.brakes {
            plant.command_brakes(0.0);
        }
        let sensors = SensorSuite::new(&p, &state, 0.0);
        let c = &p.control;
        let ts = p.sim.ts;
        let out = Series {
            test: setup.test,
            label: label.to_string(),
            t0: 0.0,
            dt: ts,
            ..Series::default()
        };
        Ok(Self {
            pi_d: Pi::new(&c.current, ts),
            pi_q: Pi::new(&c.current, ts),
            pi_w: Pi::new(setup.speed_pi.as_ref().unwrap_or(&c.speed), ts),
            iq_max: c.iq_max,
            nd: p.motor.pole_pairs as f64,
            drag: setup.drag,
            drag_theta: setup.theta_m0,
            plant,
            sensors,
            out,
            p,
        })
    }

    /// The bench's parameters (loads off; test 3's probe and drive inertia).
    pub fn params(&self) -> &ModelParams {
        &self.p
    }

    /// One control period with `drive`; records the sample at its start.
    pub fn step(&mut self, drive: Drive) {
        if let Drive::Drag { omega } = drive {
            assert!(self.drag, "a Drag drive needs a rig set up with drag");
            let x = &mut self.plant.state;
            x.theta_m = self.drag_theta;
            x.omega_m = omega;
        }
        let x = self.plant.state;
        let (se, ce) = (self.nd * x.theta_m).sin_cos();
        let s = self.sensors.sample(&x, ce, se);
        let (sc, cc) = (self.nd * s.theta_m_com).sin_cos();
        let (id, iq) = park(&s.i_abc, cc, sc);
        let ts = self.p.sim.ts;
        let (mut id_ref, mut iq_ref) = (0.0, 0.0);
        let (vd_c, vq_c, mode) = match drive {
            Drive::Voltage { vd, vq } => (vd, vq, InverterMode::Enabled),
            Drive::Current {
                id_ref: a,
                iq_ref: b,
            } => {
                id_ref = a;
                iq_ref = b;
                (
                    self.pi_d.step(a - id),
                    self.pi_q.step(b - iq),
                    InverterMode::Enabled,
                )
            }
            Drive::Speed { omega_ref } => {
                iq_ref = self
                    .pi_w
                    .step(omega_ref - s.omega_m_com)
                    .clamp(-self.iq_max, self.iq_max);
                (
                    self.pi_d.step(-id),
                    self.pi_q.step(iq_ref - iq),
                    InverterMode::Enabled,
                )
            }
            Drive::Drag { omega } => {
                self.drag_theta += ts * omega;
                (0.0, 0.0, InverterMode::Damper)
            }
        };
        let (vd, vq) = if mode == InverterMode::Enabled {
            let inv = &self.p.inverter;
            let (vd_l, vq_l) = voltage_limit::limit(inv.voltage_limit, inv.v_dc, vd_c, vq_c);
            // Rot(θe,COM − θe).
            let (sd, cd) = (self.nd * (s.theta_m_com - x.theta_m)).sin_cos();
            (cd * vd_l - sd * vq_l, sd * vd_l + cd * vq_l)
        } else {
            // Voltmeter: terminal voltages −R_probe i in the true frame,
            // line-to-line readings, back to dq with the COM angle.
            let r = self.p.inverter.r_d;
            let [va, vb, vc] = inverse_park(-r * x.i.id, -r * x.i.iq, ce, se);
            let (vab, vbc) = (va - vb, vb - vc);
            let a = (2.0 * vab + vbc) / 3.0;
            let b = a - vab;
            let c = b - vbc;
            park(&[a, b, c], cc, sc)
        };
        let d = &self.p.drivetrain;
        let t_shaft = drivetrain::shaft_torque(
            x.theta_m / d.tau_g - x.theta_o,
            x.omega_m / d.tau_g - x.omega_o,
            self.p.k_s(x.theta_o),
            d.d_s,
            0.5 * d.freeplay,
        );
        let o = &mut self.out;
        o.theta_m.push(s.theta_m_com);
        o.theta_o.push(s.theta_o_com);
        o.omega_m.push(s.omega_m_com);
        o.omega_o.push(s.omega_o_com);
        o.i_abc.push(s.i_abc);
        o.id.push(id);
        o.iq.push(iq);
        o.id_ref.push(id_ref);
        o.iq_ref.push(iq_ref);
        o.vd.push(vd);
        o.vq.push(vq);
        o.inverter_enabled.push(mode == InverterMode::Enabled);
        o.t_m.push(self.p.kt() * x.i.iq);
        o.t_shaft.push(t_shaft);
        let (vd_in, vq_in) = if mode == InverterMode::Enabled {
            (vd, vq)
        } else {
            (0.0, 0.0)
        };
        self.plant.advance(&PlantInput {
            vd: vd_in,
            vq: vq_in,
            mode,
            t_extra: 0.0,
        });
    }

    /// The recorded series.
    pub fn finish(self) -> Series {
        self.out
    }
}
