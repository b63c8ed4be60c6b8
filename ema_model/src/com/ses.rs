//! Stiffness-enhancement system (§4.4):
//! `iq,SES(s) = −kSES · s / (s² + aSES s + bSES) · Δ(s)`, by Tustin at `Ts`.

use crate::filters::Biquad;
use crate::params::{SesDeltaUnits, SesParams};

/// The SES band-pass on the measured deformation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ses {
    enabled: bool,
    filter: Biquad,
    units: SesDeltaUnits,
    tau_g: f64,
}

impl Ses {
    /// From the parameters, gear ratio `tau_g` and sample time `ts` [s].
    pub fn new(p: &SesParams, tau_g: f64, ts: f64) -> Self {
        Self {
            enabled: p.enabled,
            filter: Biquad::tustin(0.0, -p.k_ses, 0.0, p.a_ses, p.b_ses, ts),
            units: p.delta_units,
            tau_g,
        }
    }

    /// The band-pass section `Δ → iq,SES` (Tustin at `Ts`).
    pub fn filter(&self) -> &Biquad {
        &self.filter
    }

    /// Whether SES is on.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// `Δ` in the configured units `[A13]` from the COM motor angle `θm` and
    /// output angle `θo` [rad].
    #[inline]
    pub fn delta(&self, theta_m: f64, theta_o: f64) -> f64 {
        match self.units {
            SesDeltaUnits::OutputRad => theta_m / self.tau_g - theta_o,
            SesDeltaUnits::MotorRad => theta_m - self.tau_g * theta_o,
        }
    }

    /// One sample → `iq,SES` [A] (0 when disabled).
    #[inline]
    pub fn step(&mut self, theta_m: f64, theta_o: f64) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let d = self.delta(theta_m, theta_o);
        self.filter.step(d)
    }

    /// Steady state for a constant deformation (start at equilibrium).
    pub fn settle(&mut self, theta_m: f64, theta_o: f64) {
        let d = self.delta(theta_m, theta_o);
        self.filter.settle(d);
    }
}
