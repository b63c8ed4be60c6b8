//! COM lane (§4): command shaping → position PI → speed PI (+ SES) →
//! dq current PIs → `(vd_c, vq_c)`, once per `Ts`.

pub mod foc;
pub mod pi;
pub mod ses;
pub mod shaping;
pub mod voltage_limit;

use crate::params::{ModelParams, VoltageLimit};
use crate::sensors::SensorReadings;
use crate::trig::{clamp_sym, Phasor};
use pi::Pi;
use ses::Ses;
use shaping::CommandShaper;

/// What the COM lane computed in one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ComOutput {
    /// Shaped position demand `θdem` [rad].
    pub theta_dem: f64,
    /// Motor speed demand `ωm,dem` [rad/s].
    pub omega_dem: f64,
    /// Speed-loop current demand `iq,spd` [A].
    pub iq_spd: f64,
    /// SES current demand `iq,SES` [A].
    pub iq_ses: f64,
    /// Current references `id,ref`, `iq,ref` [A].
    pub id_ref: f64,
    /// Quadrature current reference [A].
    pub iq_ref: f64,
    /// dq currents from Clarke–Park with the COM angle [A].
    pub id: f64,
    /// Quadrature current as the COM lane computes it [A].
    pub iq: f64,
    /// Voltage demands in the COM (measured) frame [V].
    pub vd_c: f64,
    /// Quadrature voltage demand [V].
    pub vq_c: f64,
    /// cos and sin of the COM electrical angle `nd θm,COM`.
    pub cos_e: f64,
    /// sin of the COM electrical angle.
    pub sin_e: f64,
}

/// The control lane.
#[derive(Debug, Clone)]
pub struct ComLane {
    shaper: CommandShaper,
    pos: Pi,
    spd: Pi,
    cur_d: Pi,
    cur_q: Pi,
    ses: Ses,
    iq_max: f64,
    v_limit: VoltageLimit,
    v_dc: f64,
}

impl ComLane {
    /// A lane at rest with demand `theta0` [rad].
    pub fn new(p: &ModelParams, theta0: f64) -> Self {
        let c = &p.control;
        let ts = p.sim.ts;
        Self {
            shaper: CommandShaper::new(c.theta_cmd_max, c.theta_rate_max, ts, theta0),
            pos: Pi::new(&c.position, ts),
            spd: Pi::new(&c.speed, ts),
            cur_d: Pi::new(&c.current, ts),
            cur_q: Pi::new(&c.current, ts),
            ses: Ses::new(&p.ses, p.drivetrain.tau_g, ts),
            iq_max: c.iq_max,
            v_limit: p.inverter.voltage_limit,
            v_dc: p.inverter.v_dc,
        }
    }

    /// Presets the integrators for a steady hold: speed-loop output `iq0`
    /// [A], current-loop outputs `(vd0, vq0)` [V], SES at the deformation of
    /// the sensor reading `s`.
    pub fn preset_steady(&mut self, iq0: f64, vd0: f64, vq0: f64, s: &SensorReadings) {
        self.pos.preset_output(0.0);
        self.spd.preset_output(iq0);
        self.cur_d.preset_output(vd0);
        self.cur_q.preset_output(vq0);
        self.ses.settle(s.theta_m_com, s.theta_o_com);
    }

    /// Shaped demand now [rad].
    pub fn theta_dem(&self) -> f64 {
        self.shaper.theta_dem
    }

    /// One sample with raw command `cmd` [rad] and the COM sensors.
    /// `z_e = e^{j nd θm,COM}` is the COM electrical-angle phasor (computed
    /// by the caller, see [`crate::trig`]).
    #[inline]
    pub fn step(&mut self, cmd: f64, s: &SensorReadings, z_e: Phasor) -> ComOutput {
        let theta_dem = self.shaper.step(cmd);
        let omega_dem = self.pos.step(theta_dem - s.theta_o_com);
        let iq_spd = self.spd.step(omega_dem - s.omega_m_com);
        let iq_ses = self.ses.step(s.theta_m_com, s.theta_o_com);
        let iq_ref = clamp_sym(iq_spd + iq_ses, self.iq_max);
        let id_ref = 0.0;
        let (sin_e, cos_e) = (z_e.s, z_e.c);
        let (id, iq) = foc::park(&s.i_abc, cos_e, sin_e);
        let (ed, eq) = (id_ref - id, iq_ref - iq);
        let (ud, uq) = (self.cur_d.raw(ed), self.cur_q.raw(eq));
        let lim = self.cur_q.limit();
        let (yd, yq) = match self.v_limit {
            VoltageLimit::PerAxis => (clamp_sym(ud, lim), clamp_sym(uq, lim)),
            VoltageLimit::Vector => voltage_limit::limit(
                VoltageLimit::Vector,
                self.v_dc,
                clamp_sym(ud, lim),
                clamp_sym(uq, lim),
            ),
        };
        self.cur_d.integrate(ed, ud, yd);
        self.cur_q.integrate(eq, uq, yq);
        ComOutput {
            theta_dem,
            omega_dem,
            iq_spd,
            iq_ses,
            id_ref,
            iq_ref,
            id,
            iq,
            vd_c: yd,
            vq_c: yq,
            cos_e,
            sin_e,
        }
    }
}
