//! The continuous plant: PMSM dq electrics, 2-DOF drivetrain, brakes,
//! end stops, loads and stator temperature, integrated with a fixed step
//! `h = Ts/N`.
//!
//! # Integrator
//! Each sub-step is a symmetric (Strang) splitting:
//! 1. half a step of the dq currents with `ωm` frozen (trapezoid, [`pmsm::cayley_step`]);
//! 2. a full mechanical step with the torque of the mid-step current:
//!    position-Verlet drift/kick/drift for both shafts, the elastic and
//!    conservative torques (shaft spring, cogging, brake spring, end-stop
//!    spring, load) at the mid positions, and every dissipative torque that
//!    depends on the shaft's own speed (viscous, sliding friction `[A4]`,
//!    brake and end-stop damping) trapezoidal and solved exactly
//!    ([`SlidingFriction::solve_dissipative`]) — stable through the 0.12 ms output
//!    friction time constant; the contact damping `ds` couples the shafts and
//!    is taken at the start-of-step speeds (its `h ds/Jo` is 4e-3);
//! 3. the second half step of the currents with the new `ωm`.
//!
//! Second order in `h` for the smooth parts; no allocation and one
//! `sin_cos` per control period (cogging by phasor rotation). See `ema_twin converge` for the step
//! study that sets the default `N`.
//!
//! # Voltage hold `[A19]`
//! `inverter.voltage_hold: rotor` applies the period's `(vd, vq)` unchanged
//! in the rotor frame. `stationary` holds the stationary-frame vector: each
//! half step applies `e^{−j nd (θm,mid − θm(t_k))} (vd + j vq)` with `θm,mid`
//! the rotor angle at the middle of that half step (the drift is linear in
//! time there), the phasor carried from half step to half step by small
//! rotations ([`crate::trig::small_rotation`], no `sin_cos`).

pub mod brakes;
pub mod cogging;
pub mod drivetrain;
pub mod friction;
pub mod loads;
pub mod pmsm;
pub mod thermal;

use crate::params::{ModelParams, VoltageHold};
use crate::trig::{small_rotation, Phasor};
pub use brakes::Brakes;
use cogging::Cogging;
use friction::SlidingFriction;
pub use loads::Loads;
pub use pmsm::Currents;

/// What the inverter does to the phases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InverterMode {
    /// Applies the demanded `(vd, vq)`.
    Enabled,
    /// Disabled, phases shorted through the damper `Rd` `[A1]`: `v = −Rd i`.
    Damper,
    /// Disabled, phases open `[A2]`: `id = iq = 0`.
    Open,
}

/// Continuous state of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    /// dq currents [A].
    pub i: Currents,
    /// Motor angle `θm` (unwrapped, mechanical) [rad].
    pub theta_m: f64,
    /// Motor speed `ωm` [rad/s].
    pub omega_m: f64,
    /// Output angle `θo` [rad].
    pub theta_o: f64,
    /// Output speed `ωo` [rad/s].
    pub omega_o: f64,
    /// Stator temperature `T` [°C].
    pub temperature: f64,
}

/// Constants of the plant, precomputed from the parameters.
#[derive(Debug, Clone)]
struct Consts {
    h: f64,
    substeps: u32,
    l: f64,
    r20: f64,
    r_temp_coeff: f64,
    r_d: f64,
    /// `inverter.voltage_hold == stationary` `[A19]`.
    stationary_hold: bool,
    nd: f64,
    lambda_m: f64,
    kt: f64,
    friction_m: SlidingFriction,
    d_vfm: f64,
    inv_tau: f64,
    theta_o_max2: f64,
    k_s_min: f64,
    gamma_k: f64,
    d_s: f64,
    half_fp: f64,
    eta: f64,
    friction_o: SlidingFriction,
    d_vfo: f64,
    theta_stop: f64,
    k_stop: f64,
    d_stop: f64,
    k_b: f64,
    d_b: f64,
    r_th: f64,
    t_amb: f64,
    thermal_decay: f64,
    /// Quotients of the constants above that the sub-step needs, divided
    /// once here (the same divisions of the same values, so the same
    /// results): `L/(h/2)` [Ω], `(h/2)/Jm`, `h/Jm`, `(h/2)/Jo`, `h/Jo`
    /// [s/(kg·m²)].
    l_hh: f64,
    hh_jm: f64,
    h_jm: f64,
    hh_jo: f64,
    h_jo: f64,
    /// Cogging harmonics.
    cogging: Cogging,
}

/// Per-control-period input of the plant (zero-order hold in the frame
/// `inverter.voltage_hold` selects `[A19]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantInput {
    /// Voltages in the true rotor frame at `t_k` [V] (used when enabled).
    pub vd: f64,
    /// Quadrature voltage [V].
    pub vq: f64,
    /// Inverter state.
    pub mode: InverterMode,
    /// Extra external torque on the output (e.g. `/ema/load_cmd`) [N·m].
    pub t_extra: f64,
}

/// Torques seen during the last sub-step (for outputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantTorques {
    /// Electromagnetic torque `Tm` [N·m].
    pub t_m: f64,
    /// Transmitted shaft torque `T_sh` [N·m] (output side).
    pub t_shaft: f64,
    /// External load `Text` [N·m].
    pub t_ext: f64,
}

/// The plant.
#[derive(Debug, Clone)]
pub struct Plant {
    c: Consts,
    /// State now.
    pub state: PlantState,
    /// Brakes.
    pub brakes: Brakes,
    loads: Loads,
    /// Torques of the last sub-step.
    pub torques: PlantTorques,
    /// Sub-steps since t = 0.
    substep: u64,
    /// Sub-step index at which the brakes engage (if commanded).
    brake_at: Option<u64>,
    /// Copper loss integral `∫ 1.5 R |i|² dt` [J] (energy bookkeeping).
    pub copper_energy: f64,
    /// Cache of `(θm, e^{jθm})`.
    z_m: (f64, Phasor),
    /// Rotor-frame voltages of the last half step [V] (`[A19]`).
    pub v_applied: (f64, f64),
}

impl Plant {
    /// A plant at `state` for the parameters `p`.
    pub fn new(p: &ModelParams, state: PlantState) -> Self {
        let m = &p.motor;
        let d = &p.drivetrain;
        let h = p.h();
        let hh = 0.5 * h;
        let c = Consts {
            h,
            substeps: p.sim.substeps,
            l: m.l,
            r20: m.r,
            r_temp_coeff: m.r_temp_coeff,
            r_d: p.inverter.r_d,
            stationary_hold: p.inverter.voltage_hold == VoltageHold::Stationary,
            nd: m.pole_pairs as f64,
            lambda_m: m.lambda_m,
            kt: p.kt(),
            friction_m: SlidingFriction::new(m.t_sfm, m.omega_sfm),
            d_vfm: m.d_vfm,
            inv_tau: 1.0 / d.tau_g,
            theta_o_max2: d.theta_o_max * d.theta_o_max,
            k_s_min: d.k_s_min,
            gamma_k: d.gamma_k,
            d_s: d.d_s,
            half_fp: 0.5 * d.freeplay,
            eta: d.gear_efficiency,
            friction_o: SlidingFriction::new(d.t_sfo, d.omega_sfo),
            d_vfo: d.d_vfo,
            theta_stop: d.theta_stop,
            k_stop: d.k_stop,
            d_stop: d.d_stop,
            k_b: p.brakes.k_b,
            d_b: p.brakes.d_b,
            r_th: p.thermal.r_th,
            t_amb: p.thermal.t_amb,
            thermal_decay: (-p.sim.ts / (p.thermal.r_th * p.thermal.c_th)).exp(),
            cogging: Cogging::new(m),
            l_hh: m.l / hh,
            hh_jm: hh / m.j_m,
            h_jm: h / m.j_m,
            hh_jo: hh / d.j_o,
            h_jo: h / d.j_o,
        };
        Self {
            c,
            state,
            brakes: Brakes::default(),
            loads: Loads::new(p),
            torques: PlantTorques::default(),
            substep: 0,
            brake_at: None,
            copper_energy: 0.0,
            z_m: (f64::NAN, Phasor { c: 1.0, s: 0.0 }),
            v_applied: (0.0, 0.0),
        }
    }

    /// Back to `state` at t = 0, brakes released, load phases restarted.
    pub fn reset(&mut self, state: PlantState) {
        self.state = state;
        self.brakes = Brakes::default();
        self.loads.reset();
        self.torques = PlantTorques::default();
        self.substep = 0;
        self.brake_at = None;
        self.copper_energy = 0.0;
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.substep as f64 * self.c.h
    }

    /// Plant step `h` [s].
    pub fn h(&self) -> f64 {
        self.c.h
    }

    /// Commands the brakes to engage `delay` [s] from now (rounded up to
    /// the next sub-step boundary). A second command keeps the first time.
    pub fn command_brakes(&mut self, delay: f64) {
        if self.brake_at.is_none() {
            let n = (delay / self.c.h - 1e-9).ceil().max(0.0) as u64;
            self.brake_at = Some(self.substep + n);
        }
    }

    /// Whether the brakes are commanded.
    pub fn brakes_commanded(&self) -> bool {
        self.brake_at.is_some()
    }

    /// `e^{jθm}` of the current motor angle (cached: one `sin_cos` per
    /// control period serves the cogging and the twin's electrical angle).
    #[inline]
    pub fn motor_phasor(&mut self) -> Phasor {
        let th = self.state.theta_m;
        if self.z_m.0.to_bits() != th.to_bits() {
            self.z_m = (th, Phasor::new(th));
        }
        self.z_m.1
    }

    /// Phase resistance at the current temperature `R(T)` [Ω] `[A9]`.
    #[inline]
    pub fn resistance(&self) -> f64 {
        thermal::resistance(self.c.r20, self.c.r_temp_coeff, self.state.temperature)
    }

    /// Cogging torque `Σ Thd_i sin(nhd_i θm + φ_i)` [N·m] `[A3]`, from one
    /// `sin_cos` and integer powers of `e^{jθm}`.
    #[inline]
    pub fn cogging_torque(&self, theta_m: f64) -> f64 {
        self.c.cogging.torque(Phasor::new(theta_m))
    }

    /// Advances one control period `Ts` (N sub-steps) with the input held.
    pub fn advance(&mut self, input: &PlantInput) {
        let t_const = self.loads.begin_period() + input.t_extra;
        let r = self.resistance();
        let i0 = self.state.i;
        let theta_m0 = self.state.theta_m;
        let z_m0 = self.motor_phasor();
        // e^{−j nd (θm − θm(t_k))} at the sub-step's start (stationary hold).
        let mut z_hold = Phasor { c: 1.0, s: 0.0 };
        for _ in 0..self.c.substeps {
            if self.brake_at == Some(self.substep) {
                self.brakes.engage(self.state.theta_m);
            }
            z_hold = self.substep_once(input, r, t_const, theta_m0, z_m0, z_hold);
            self.substep += 1;
        }
        // Thermal: exact first-order update with the period's mean loss.
        let i1 = self.state.i;
        let i2 = 0.5 * (i0.id * i0.id + i0.iq * i0.iq + i1.id * i1.id + i1.iq * i1.iq);
        let p_cu = 1.5 * r * i2;
        self.copper_energy += p_cu * self.c.h * self.c.substeps as f64;
        self.state.temperature = thermal::step(
            self.state.temperature,
            p_cu,
            self.c.t_amb,
            self.c.r_th,
            self.c.thermal_decay,
        );
    }

    /// Half a step `h/2` of the currents; `z` is `e^{−j nd (θm,mid − θm(t_k))}`,
    /// the rotation of the held vector into the rotor frame at this half
    /// step's middle (used with the stationary hold).
    #[inline(always)]
    fn electrical(&mut self, input: &PlantInput, r: f64, z: Phasor) {
        let c = &self.c;
        let s = &mut self.state;
        s.i = match input.mode {
            InverterMode::Enabled => {
                let (vd, vq) = if c.stationary_hold {
                    (
                        z.c * input.vd - z.s * input.vq,
                        z.s * input.vd + z.c * input.vq,
                    )
                } else {
                    (input.vd, input.vq)
                };
                self.v_applied = (vd, vq);
                pmsm::cayley_step(s.i, vd, vq, s.omega_m, r, c.l, c.nd, c.lambda_m, c.l_hh)
            }
            InverterMode::Damper => pmsm::cayley_step(
                s.i,
                0.0,
                0.0,
                s.omega_m,
                r + c.r_d,
                c.l,
                c.nd,
                c.lambda_m,
                c.l_hh,
            ),
            InverterMode::Open => Currents::default(),
        };
    }

    /// One sub-step; `z_hold` is the hold rotation at its start, the
    /// return value the one at its end (see the module doc, `[A19]`).
    #[inline]
    fn substep_once(
        &mut self,
        input: &PlantInput,
        r: f64,
        t_const: f64,
        theta_m0: f64,
        z_m0: Phasor,
        z_hold: Phasor,
    ) -> Phasor {
        let h = self.c.h;
        let hh = 0.5 * h;
        let nd = self.c.nd;
        let stationary = self.c.stationary_hold && input.mode == InverterMode::Enabled;
        let theta_s = self.state.theta_m;
        let z1 = if stationary {
            z_hold * small_rotation(-nd * (0.5 * hh * self.state.omega_m))
        } else {
            z_hold
        };
        self.electrical(input, r, z1);
        let t_harm = self.loads.next_harmonics();
        let c = &self.c;
        let s = &mut self.state;
        let t_m = c.kt * s.i.iq;

        // Drift to mid positions.
        let thm = s.theta_m + hh * s.omega_m;
        let tho = s.theta_o + hh * s.omega_o;

        // Shaft torque at mid positions, contact damping at start speeds.
        let delta = thm * c.inv_tau - tho;
        let k_s = drivetrain::stiffness_sq(tho, c.k_s_min, c.gamma_k, c.theta_o_max2);
        let t_shaft = drivetrain::shaft_torque(
            delta,
            s.omega_m * c.inv_tau - s.omega_o,
            k_s,
            c.d_s,
            c.half_fp,
        );
        // Gear efficiency [A5]: more torque at the motor when it drives.
        let t_shaft_m = drivetrain::torque_at_motor(t_shaft, s.omega_m, c.inv_tau, c.eta);

        // Motor shaft kick.
        let t_cog = if c.cogging.is_empty() {
            0.0
        } else {
            c.cogging.torque(z_m0.rotated(thm - theta_m0))
        };
        let (brake_spring, c_brake) = if self.brakes.engaged {
            (c.k_b * (thm - self.brakes.theta_lock), c.d_b)
        } else {
            (0.0, 0.0)
        };
        let f_m = t_m - t_cog - t_shaft_m - brake_spring;
        let cm = c.d_vfm + c_brake;
        let km = c.hh_jm;
        let bm = s.omega_m + c.h_jm * f_m - km * (cm * s.omega_m + c.friction_m.torque(s.omega_m));
        let omega_m1 = c.friction_m.solve_dissipative(bm, km, cm);

        // Output shaft kick.
        let t_ext = t_const + t_harm;
        let (stop_spring, beyond) = drivetrain::end_stop_spring(tho, c.theta_stop, c.k_stop);
        let co = c.d_vfo + if beyond { c.d_stop } else { 0.0 };
        let f_o = t_shaft + t_ext + stop_spring;
        let ko = c.hh_jo;
        let bo = s.omega_o + c.h_jo * f_o - ko * (co * s.omega_o + c.friction_o.torque(s.omega_o));
        let omega_o1 = c.friction_o.solve_dissipative(bo, ko, co);

        // Drift to the end positions.
        s.omega_m = omega_m1;
        s.omega_o = omega_o1;
        s.theta_m = thm + hh * omega_m1;
        s.theta_o = tho + hh * omega_o1;
        self.torques = PlantTorques {
            t_m,
            t_shaft,
            t_ext,
        };
        if !stationary {
            self.electrical(input, r, z_hold);
            return z_hold;
        }
        // Middle of the second half: θm,mid − θs = (thm − θs) + hh ω1 / 2.
        let z2 = z_hold * small_rotation(-nd * ((thm - theta_s) + 0.5 * hh * omega_m1));
        self.electrical(input, r, z2);
        z_hold * small_rotation(-nd * (self.state.theta_m - theta_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cogging_matches_direct_sines() {
        let p = ModelParams::default();
        let plant = Plant::new(&p, PlantState::default());
        for k in 0..1000 {
            let th = -80.0 + 0.173 * k as f64;
            let direct: f64 = (0..3)
                .map(|i| {
                    p.motor.cogging_amplitudes[i] * (p.motor.cogging_indices[i] as f64 * th).sin()
                })
                .sum();
            assert!((plant.cogging_torque(th) - direct).abs() < 1e-13);
        }
    }
}
