//! Reference scenarios of docs/model-spec.md §7–§8 as pure functions returning result
//! structs (the `ema_twin` subcommands print them as JSON, and the report
//! reads that JSON back into them, see [`names`]).

pub mod converge;
pub mod hold;
pub mod names;
pub mod schedule;
pub mod trace;
pub mod transient;

pub use converge::{run_converge, ConvergeResult};
pub use hold::{run_hold, run_hold_with, HoldLoads, HoldResult, LoadStep};
pub use schedule::{
    CommandSchedule, NoHook, SampleHook, ScheduleError, ScheduleReport, Scheduled, ScheduledInput,
    TimedCommand,
};
pub use trace::TraceRow;
pub use transient::{run_transient, run_transient_with, TransientResult};

/// A progress callback: fraction done in [0, 1].
pub type Progress<'a> = &'a mut dyn FnMut(f64);

/// No progress reporting.
pub fn no_progress(_: f64) {}
