//! Analyses on the EMA model (`ema_model`): pure computation, no ROS, no I/O.
//!
//! * [`identify`]: the paper's identification tests 1–5 (§2.3) run on
//!   the twin, and estimators that recover Table 3 from sensor data;
//! * [`compliance`]: dynamic compliance θo/Text and load rejection;
//! * [`sweep`]: failure transients over the values of one parameter;
//! * [`montecarlo`]: monitor-robustness Monte Carlo, sharded and mergeable;
//! * [`stability`]: the discrete linearisation of the closed loops (poles, margins).

pub mod compliance;
pub mod identify;
pub mod montecarlo;
pub mod stability;
pub mod sweep;
