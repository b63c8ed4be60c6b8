//! The twin: plant, sensors, COM lane, MON lane and fault, stepped once per
//! control period `Ts`. This is what the ROS node and the offline commands
//! drive.
//!
//! Order within sample `k` (time `t_k = k Ts`): sample the sensors at the
//! plant state → COM lane → hardover substitution (the transmitted command)
//! → MON lane, on the sensors and the transmitted command (a confirmation
//! disables the inverter, switches the damper on and commands the brakes in
//! this same sample) → inverter (limit, rotation by the angle error
//! `θe,COM − θe`) → plant over `[t_k, t_k+1)` with the voltages held. The
//! COM lane does not depend on the MON lane's verdict, so the two lanes'
//! order within the sample changes nothing but what the MON lane can see.

use crate::com::{voltage_limit, ComLane, ComOutput};
use crate::equilibrium::{static_equilibrium, Equilibrium};
use crate::fault::{FaultError, Hardover, HardoverRequest};
use crate::mon::{InverterCommand, MonLane, MonitorBank, Reaction};
use crate::params::{ModelParams, ParamError};
use crate::plant::{drivetrain, InverterMode, Plant, PlantInput, PlantState};
use crate::sensors::{SensorReadings, SensorSuite};
use thiserror::Error;

/// A refused input (command or load): nothing was changed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    /// Not a finite number.
    #[error("{what} = {value} is not finite")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// Beyond its range.
    #[error("{what} = {value} is outside ±{limit} {unit}")]
    OutOfRange {
        /// Which input.
        what: &'static str,
        /// The value.
        value: f64,
        /// The limit.
        limit: f64,
        /// Its unit.
        unit: &'static str,
    },
}

/// Everything observable at one sample `t_k` (true plant state, sensors,
/// lanes, fault reaction). Plain data, `Copy`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Sample index `k`.
    pub k: u64,
    /// Time `t_k` [s].
    pub t: f64,
    /// True plant state at `t_k`.
    pub x: PlantState,
    /// Electromagnetic torque `Tm = kt iq` [N·m].
    pub t_m: f64,
    /// Shaft torque `T_sh` [N·m].
    pub t_shaft: f64,
    /// Sensor readings.
    pub sensors: SensorReadings,
    /// COM-lane signals.
    pub com: ComOutput,
    /// Voltages applied in the true rotor frame [V] (0 when disabled).
    pub vd: f64,
    /// Applied quadrature voltage [V].
    pub vq: f64,
    /// Raw flap command [rad].
    pub cmd: f64,
    /// Hardover acting.
    pub hardover_active: bool,
    /// Inverter enabled.
    pub inverter_enabled: bool,
    /// BEMF damper active.
    pub damper_active: bool,
    /// Brakes commanded.
    pub brake_commanded: bool,
    /// Brakes mechanically engaged.
    pub brake_engaged: bool,
    /// Fault detected (latched).
    pub fault_detected: bool,
}

/// Armed or acting hardover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmedFault {
    /// Voltages.
    pub hardover: Hardover,
    /// First sample at which it acts.
    pub k_fi: u64,
    /// `t_FI` [s].
    pub t_fi: f64,
}

/// The digital twin.
#[derive(Debug, Clone)]
pub struct Twin {
    p: ModelParams,
    theta0: f64,
    eq: Equilibrium,
    plant: Plant,
    sensors: SensorSuite,
    com: ComLane,
    mon: MonLane,
    reaction: Reaction,
    fault: Option<ArmedFault>,
    k: u64,
    cmd: f64,
    t_extra: f64,
    nd: f64,
    reaction_inhibited: bool,
    last: Sample,
}

impl Twin {
    /// A twin at the static equilibrium at `p.initial.theta_o`.
    pub fn new(p: ModelParams) -> Result<Self, ParamError> {
        let th = p.initial.theta_o;
        Self::at(p, th)
    }

    /// A twin at the static equilibrium at `theta_o` [rad] under the static
    /// load, commanded to stay there.
    pub fn at(p: ModelParams, theta_o: f64) -> Result<Self, ParamError> {
        p.validate()?;
        if !(theta_o.is_finite() && theta_o.abs() <= p.drivetrain.theta_stop) {
            return Err(ParamError::OutOfRange {
                key: "initial.theta_o".into(),
                value: theta_o.to_string(),
                expected: "must be finite with |θo| <= drivetrain.theta_stop".into(),
            });
        }
        let eq = static_equilibrium(&p, theta_o, p.load.static_torque);
        let plant = Plant::new(&p, eq.state);
        let sensors = SensorSuite::new(&p, &eq.state, eq.delta);
        let mut com = ComLane::new(&p, theta_o);
        com.preset_steady(eq.iq, eq.vd, eq.vq, sensors.last());
        let mon = MonLane::new(&p, theta_o);
        let nd = p.motor.pole_pairs as f64;
        let mut t = Self {
            theta0: theta_o,
            eq,
            plant,
            sensors,
            com,
            mon,
            reaction: Reaction::default(),
            fault: None,
            k: 0,
            cmd: theta_o,
            t_extra: 0.0,
            nd,
            reaction_inhibited: false,
            last: Sample {
                k: 0,
                t: 0.0,
                x: eq.state,
                t_m: 0.0,
                t_shaft: eq.t_shaft,
                sensors: SensorReadings::default(),
                com: ComOutput::default(),
                vd: eq.vd,
                vq: eq.vq,
                cmd: theta_o,
                hardover_active: false,
                inverter_enabled: true,
                damper_active: false,
                brake_commanded: false,
                brake_engaged: false,
                fault_detected: false,
            },
            p,
        };
        t.last.sensors = *t.sensors.last();
        t.last.t_m = t.p.kt() * eq.iq;
        Ok(t)
    }

    /// Back to the initial state: equilibrium, faults cleared, brakes
    /// released, t = 0 (rebuilt from the same parameters and seed, so a
    /// reset run repeats the first run bit for bit).
    pub fn reset(&mut self) {
        let p = self.p.clone();
        *self = Self::at(p, self.theta0).expect("parameters were valid at construction");
    }

    /// Parameters.
    pub fn params(&self) -> &ModelParams {
        &self.p
    }

    /// The equilibrium the run started from.
    pub fn equilibrium(&self) -> &Equilibrium {
        &self.eq
    }

    /// Time of the next sample `t_k` [s].
    pub fn time(&self) -> f64 {
        self.k as f64 * self.p.sim.ts
    }

    /// Index of the next sample.
    pub fn k(&self) -> u64 {
        self.k
    }

    /// The last completed sample.
    pub fn sample(&self) -> &Sample {
        &self.last
    }

    /// The MON lane's monitors.
    pub fn monitors(&self) -> &MonitorBank {
        &self.mon.bank
    }

    /// Clears the monitors' persistence counters and latches (the MON lane
    /// re-armed, e.g. to observe a settled hold from a fault instant on).
    /// Refused (returns false, nothing changes) once a fault was detected:
    /// the reaction is latched.
    pub fn rearm_monitors(&mut self) -> bool {
        if self.reaction.detected() {
            return false;
        }
        self.mon.bank.reset();
        true
    }

    /// The fault reaction (t_FD, first monitor, t_FC).
    pub fn reaction(&self) -> &Reaction {
        &self.reaction
    }

    /// The armed or acting hardover.
    pub fn fault(&self) -> Option<&ArmedFault> {
        self.fault.as_ref()
    }

    /// True plant state now (at `time()`).
    pub fn state(&self) -> &PlantState {
        &self.plant.state
    }

    /// The plant (brakes, torques, copper-loss integral).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// Current raw flap command [rad].
    pub fn flap_cmd(&self) -> f64 {
        self.cmd
    }

    /// Sets the raw flap command [rad]: finite and within the end stops
    /// `±drivetrain.theta_stop`; the shaper then saturates it to
    /// `±control.theta_cmd_max` and rate-limits it. Refused input changes
    /// nothing.
    pub fn set_flap_cmd(&mut self, theta: f64) -> Result<(), InputError> {
        self.cmd = crate::command::accept_flap_cmd(&self.p, theta)?;
        Ok(())
    }

    /// Extra external torque on the output [N·m], added to the load profile:
    /// finite and within `±load.extra_max`.
    pub fn set_load_extra(&mut self, torque: f64) -> Result<(), InputError> {
        if !torque.is_finite() {
            return Err(InputError::NonFinite {
                what: "load_cmd",
                value: torque,
            });
        }
        let lim = self.p.load.extra_max;
        if torque.abs() > lim {
            return Err(InputError::OutOfRange {
                what: "load_cmd",
                value: torque,
                limit: lim,
                unit: "N·m",
            });
        }
        self.t_extra = torque;
        Ok(())
    }

    /// Current extra load [N·m].
    pub fn load_extra(&self) -> f64 {
        self.t_extra
    }

    /// Arms a hardover `req.delay` [s] from now (rounded up to a sample).
    /// Returns the fault time `t_FI` [s]. Nothing changes on error.
    pub fn arm_fault(&mut self, req: &HardoverRequest) -> Result<f64, FaultError> {
        let hv = req.resolve(self.p.inverter.v_dc)?;
        if self.fault.is_some() {
            return Err(FaultError::AlreadyArmed);
        }
        let ts = self.p.sim.ts;
        let n = (req.delay / ts - 1e-9).ceil().max(0.0) as u64;
        let k_fi = self.k + n;
        let t_fi = k_fi as f64 * ts;
        self.fault = Some(ArmedFault {
            hardover: hv,
            k_fi,
            t_fi,
        });
        Ok(t_fi)
    }

    /// One control period. Returns the sample at its start `t_k`.
    #[inline]
    pub fn step(&mut self) -> &Sample {
        let k = self.k;
        let t = k as f64 * self.p.sim.ts;
        let x = self.plant.state;
        // One sin_cos per period: e^{jθe} = (e^{jθm})^nd; the lanes' own
        // angles are rotations of it by their (small) angle errors.
        let z_e = self.plant.motor_phasor().pow(self.p.motor.pole_pairs);
        let (ce, se) = (z_e.c, z_e.s);
        let s = self.sensors.sample(&x, ce, se);
        let z_com = z_e.rotated(self.nd * (s.theta_m_com - x.theta_m));
        let z_mon = z_e.rotated(self.nd * (s.theta_m_mon - x.theta_m));

        let com = self.com.step(self.cmd, &s, z_com);
        let hardover = self.fault.filter(|f| k >= f.k_fi);
        let (vd_c, vq_c) = match hardover {
            Some(f) => (f.hardover.vd, f.hardover.vq),
            None => (com.vd_c, com.vq_c),
        };
        let transmitted = InverterCommand {
            vd: vd_c,
            vq: vq_c,
            enabled: !self.reaction.detected(),
        };
        if let Some(first) = self.mon.step(self.cmd, &s, z_mon, transmitted) {
            if !self.reaction.detected() && !self.reaction_inhibited {
                let delay = self.p.brakes.engage_delay;
                self.reaction.detect(k, t, delay, first);
                self.plant.command_brakes(delay);
            }
        }
        let detected = self.reaction.detected();
        let mode = if !detected {
            InverterMode::Enabled
        } else if self.p.inverter.damper_fitted {
            InverterMode::Damper
        } else {
            InverterMode::Open
        };
        let (vd, vq) = if mode == InverterMode::Enabled {
            let (vd_l, vq_l) = voltage_limit::limit(
                self.p.inverter.voltage_limit,
                self.p.inverter.v_dc,
                vd_c,
                vq_c,
            );
            // Rot(θe,COM − θe): cos/sin of the difference from both angles.
            let cd = com.cos_e * ce + com.sin_e * se;
            let sd = com.sin_e * ce - com.cos_e * se;
            (cd * vd_l - sd * vq_l, sd * vd_l + cd * vq_l)
        } else {
            (0.0, 0.0)
        };

        let d = &self.p.drivetrain;
        let delta = x.theta_m / d.tau_g - x.theta_o;
        let t_shaft = drivetrain::shaft_torque(
            delta,
            x.omega_m / d.tau_g - x.omega_o,
            self.p.k_s(x.theta_o),
            d.d_s,
            0.5 * d.freeplay,
        );
        self.last = Sample {
            k,
            t,
            x,
            t_m: self.p.kt() * x.i.iq,
            t_shaft,
            sensors: s,
            com,
            vd,
            vq,
            cmd: self.cmd,
            hardover_active: hardover.is_some(),
            inverter_enabled: mode == InverterMode::Enabled,
            damper_active: mode == InverterMode::Damper,
            brake_commanded: self.plant.brakes_commanded(),
            brake_engaged: self.plant.brakes.engaged,
            fault_detected: detected,
        };
        self.plant.advance(&PlantInput {
            vd,
            vq,
            mode,
            t_extra: self.t_extra,
        });
        self.k += 1;
        &self.last
    }

    /// While `inhibited`, the MON lane's monitors run but a confirmation
    /// triggers no reaction (the settling pre-roll of `transient --settle`).
    pub fn set_reaction_inhibited(&mut self, inhibited: bool) {
        self.reaction_inhibited = inhibited;
    }

    /// Clears the MON lane's persistence counters and latches; its filters
    /// keep the state they have in service.
    pub fn clear_monitor_latches(&mut self) {
        self.mon.bank.clear_latches();
    }
}
