//! Model parameters: every value of the paper's Tables 1–4 and every
//! assumption `[A#]` of `docs/model-spec.md`, as named, documented fields.
//!
//! The defaults are the `Default` impls of the groups, the single source:
//! the parameter files the nodes ship (`ema_twin/config/default.yaml`) are
//! tested equal to them. Every source of values (parameter-file sections,
//! `-p name:=value`) arrives as flat `(dotted name, value)` pairs that
//! [`ModelParams::from_flat`] lays over the defaults (see `params/flat.rs`), with
//! serde and `deny_unknown_fields`, so an unknown name or a wrong type fails
//! with the dotted name; [`ModelParams::validate`] then checks every range.
//! SI units throughout (rad, rad/s, N·m, A, V, s, °C).

mod flat;
mod groups;
mod monitors;
mod osm_choice;
mod validate;

pub use flat::{apply_flat, apply_override, parse_scalar};
pub use groups::*;
pub use monitors::*;
pub use osm_choice::{OsmFilterChoice, OsmFilterChoiceError};
pub use validate::ParamError;

use serde::{Deserialize, Serialize};

/// The sources that define the parameters: each field's doc comment is the
/// parameter's description (`describe_parameters` of the nodes reads them).
pub const DOC_SOURCES: &[&str] = &[
    include_str!("mod.rs"),
    include_str!("groups.rs"),
    include_str!("monitors.rs"),
];

/// All parameters of the model, grouped as in the parameter file.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ModelParams {
    /// Time step and RNG seed.
    pub sim: SimParams,
    /// PMSM (Table 3) and its losses.
    pub motor: MotorParams,
    /// Differential ball-screw drivetrain (Table 3) and end stops.
    pub drivetrain: DrivetrainParams,
    /// Power-off brakes on the motor shaft.
    pub brakes: BrakeParams,
    /// Inverter, voltage limit and BEMF damper.
    pub inverter: InverterParams,
    /// Stator thermal model `[A9]`.
    pub thermal: ThermalParams,
    /// External load on the output (Table 2).
    pub load: LoadParams,
    /// Sensors (Table 1).
    pub sensors: SensorParams,
    /// COM-lane regulators and command shaping (Table 4).
    pub control: ControlParams,
    /// Stiffness-enhancement system (Table 4, `[A13]`).
    pub ses: SesParams,
    /// MON-lane health monitors (§6).
    pub monitors: MonitorParams,
    /// Initial condition of a run.
    pub initial: InitialParams,
    /// The reference failure scenario of docs/model-spec.md §7.3.
    pub scenario: ScenarioParams,
}

impl ModelParams {
    /// Plant integration step `h = Ts / N` [s].
    pub fn h(&self) -> f64 {
        self.sim.ts / self.sim.substeps as f64
    }

    /// Motor torque constant `kt = 1.5 nd λm` [N·m/A].
    pub fn kt(&self) -> f64 {
        crate::plant::pmsm::torque_constant(self.motor.pole_pairs as f64, self.motor.lambda_m)
    }

    /// Drivetrain stiffness `ks(θo) = ksmin + γk (θomax² − θo²)` [N·m/rad],
    /// `ksmin` beyond the working stroke `|θo| > θomax`.
    #[inline]
    pub fn k_s(&self, theta_o: f64) -> f64 {
        let d = &self.drivetrain;
        crate::plant::drivetrain::stiffness(theta_o, d.k_s_min, d.gamma_k, d.theta_o_max)
    }
}
