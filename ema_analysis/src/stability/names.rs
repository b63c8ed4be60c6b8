//! The names a [`StabilityReport`](super::StabilityReport) holds (`case`,
//! `friction`, `loop`, `delta_units`), read back from its JSON: each is
//! looked up in the analysis's own tables, so the struct keeps its
//! `&'static str` names and an unknown name is refused, not carried along
//! (as `ema_model::scenarios::names` does for monitors). The aliases are
//! named types on purpose: serde's derive would borrow a field spelled
//! `&'static str` from its input, which JSON read at run time cannot give.

use super::closed_loop::Break;
use super::plant::FrictionTreatment;
use ema_model::params::SesDeltaUnits;
use ema_model::scenarios::names::static_name;
use serde::{Deserialize, Deserializer};

/// A case's name ([`CASE_NAMES`]).
pub type CaseName = &'static str;
/// A friction treatment's name ([`FrictionTreatment::name`]).
pub type FrictionName = &'static str;
/// A loop's name ([`Break::name`]).
pub type LoopName = &'static str;
/// The name of the units of Δ ([`delta_units_name`]).
pub type UnitsName = &'static str;

/// The cases of the analysis (`Point::case`).
pub const CASE_NAMES: [CaseName; 2] = ["speed_loop", "hold"];

/// The JSON name of the units of Δ (`output_rad` | `motor_rad`).
pub fn delta_units_name(u: SesDeltaUnits) -> UnitsName {
    match u {
        SesDeltaUnits::OutputRad => "output_rad",
        SesDeltaUnits::MotorRad => "motor_rad",
    }
}

fn one_of<'de, D: Deserializer<'de>>(
    d: D,
    what: &str,
    names: impl IntoIterator<Item = &'static str>,
) -> Result<&'static str, D::Error> {
    static_name(what, &String::deserialize(d)?, names)
}

/// Reads a case name (one of [`CASE_NAMES`]).
pub fn case<'de, D: Deserializer<'de>>(d: D) -> Result<CaseName, D::Error> {
    one_of(d, "case", CASE_NAMES)
}

/// Reads a friction treatment's name ([`FrictionTreatment::name`]).
pub fn friction<'de, D: Deserializer<'de>>(d: D) -> Result<FrictionName, D::Error> {
    one_of(
        d,
        "friction treatment",
        FrictionTreatment::ALL.map(FrictionTreatment::name),
    )
}

/// Reads a loop's name ([`Break::name`]).
pub fn loop_name<'de, D: Deserializer<'de>>(d: D) -> Result<LoopName, D::Error> {
    one_of(d, "loop", Break::ALL.map(Break::name))
}

/// Reads the units of Δ ([`delta_units_name`]).
pub fn delta_units<'de, D: Deserializer<'de>>(d: D) -> Result<UnitsName, D::Error> {
    one_of(
        d,
        "units of Δ",
        [SesDeltaUnits::OutputRad, SesDeltaUnits::MotorRad].map(delta_units_name),
    )
}
