//! # ema_model — the EMA digital twin's physics and lanes
//!
//! A pure library (no ROS, no async, no I/O) implementing `docs/model-spec.md`: the
//! PMSM with field-oriented control, the nested position / speed / current
//! loops with the stiffness-enhancement system, the two-DOF drivetrain with
//! freeplay and position-dependent stiffness, brakes, BEMF damper, sensors,
//! the MON-lane health monitors and the control-hardover fault.
//!
//! * [`params`] — every parameter and assumption, from a ROS 2 params YAML.
//! * [`plant`] — the continuous plant and its integrator.
//! * [`sensors`], [`com`], [`mon`] — the 10 kHz digital parts.
//! * [`twin::Twin`] — everything stepped together, once per `Ts`.
//! * [`scenarios`] — the reference analyses as pure functions.

pub mod com;
pub mod command;
pub mod equilibrium;
pub mod fault;
pub mod filters;
pub mod mon;
pub mod params;
pub mod plant;
pub mod rng;
pub mod scenarios;
pub mod sensors;
pub mod trig;
pub mod twin;

pub use params::{ModelParams, ParamError};
pub use twin::{InputError, Sample, Twin};
