//! Time-tagged inputs and per-sample observers for the scenario runners.
//!
//! A [`CommandSchedule`] holds flap commands [rad] and extra loads [N·m],
//! each with the scenario time [s] it takes effect at; the runners apply
//! every entry with `t <= k Ts` just before control sample `k` is computed,
//! the way the node applies a received command before its next sample. A
//! value the twin refuses (non-finite, beyond the end stops or
//! `load.extra_max`) changes nothing and is counted, as in the node.
//!
//! A [`SampleHook`] sees the twin before and after each sample (e.g. to
//! record the published topics at `node.publish_rate`).

use crate::twin::{InputError, Twin};

/// Which input a scheduled command sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScheduledInput {
    /// Raw flap command θcmd [rad] ([`Twin::set_flap_cmd`]).
    Flap,
    /// Extra output load [N·m] ([`Twin::set_load_extra`]).
    Load,
}

/// One time-tagged command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimedCommand {
    /// Scenario time it takes effect at [s] (finite, >= 0).
    pub t: f64,
    /// Which input.
    pub input: ScheduledInput,
    /// The value [rad or N·m].
    pub value: f64,
}

/// What a schedule did to a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScheduleReport {
    /// Commands applied and accepted by the twin.
    pub accepted: u64,
    /// Commands the twin refused, with its reason (first 16 kept).
    pub refused: Vec<(TimedCommand, String)>,
    /// Commands refused in all.
    pub refused_count: u64,
    /// Commands later than the end of the run (never applied).
    pub after_end: u64,
}

/// Commands sorted by time (stable: equal times keep their order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CommandSchedule {
    entries: Vec<TimedCommand>,
    next: usize,
    report: ScheduleReport,
}

/// Why a schedule was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("command {index} ({input:?} = {value} at t = {t} s): {reason}")]
pub struct ScheduleError {
    /// Index of the command in the given order.
    pub index: usize,
    /// Its input.
    pub input: ScheduledInput,
    /// Its value.
    pub value: f64,
    /// Its time [s].
    pub t: f64,
    /// What is wrong.
    pub reason: &'static str,
}

impl CommandSchedule {
    /// A schedule of `commands`; times must be finite and >= 0 (values are
    /// checked by the twin when applied).
    pub fn new(mut commands: Vec<TimedCommand>) -> Result<Self, ScheduleError> {
        for (index, c) in commands.iter().enumerate() {
            if !(c.t.is_finite() && c.t >= 0.0) {
                return Err(ScheduleError {
                    index,
                    input: c.input,
                    value: c.value,
                    t: c.t,
                    reason: "its time must be finite and >= 0",
                });
            }
        }
        commands.sort_by(|a, b| a.t.total_cmp(&b.t));
        Ok(CommandSchedule {
            entries: commands,
            next: 0,
            report: ScheduleReport::default(),
        })
    }

    /// The commands, by time.
    pub fn commands(&self) -> &[TimedCommand] {
        &self.entries
    }

    /// Applies every command due at or before `t` [s] to `twin`.
    pub fn apply_due(&mut self, twin: &mut Twin, t: f64) {
        self.apply_due_with(twin, t, &mut |_, _| {});
    }

    /// [`Self::apply_due`], telling `seen` each command applied and the
    /// twin's answer (its refusal).
    pub fn apply_due_with(
        &mut self,
        twin: &mut Twin,
        t: f64,
        seen: &mut dyn FnMut(&TimedCommand, Result<(), InputError>),
    ) {
        // Half a nanosecond of slack: times come from integer-ns bag stamps.
        while let Some(c) = self.entries.get(self.next).copied() {
            if c.t > t + 0.5e-9 {
                break;
            }
            self.next += 1;
            let answer = match c.input {
                ScheduledInput::Flap => twin.set_flap_cmd(c.value),
                ScheduledInput::Load => twin.set_load_extra(c.value),
            };
            match answer {
                Ok(()) => {
                    self.report.accepted += 1;
                    seen(&c, Ok(()));
                }
                Err(e) => {
                    self.report.refused_count += 1;
                    if self.report.refused.len() < 16 {
                        self.report.refused.push((c, e.to_string()));
                    }
                    seen(&c, Err(e));
                }
            }
        }
    }

    /// What was applied; commands not reached count as after the end.
    pub fn finish(mut self) -> ScheduleReport {
        self.report.after_end = (self.entries.len() - self.next) as u64;
        self.report
    }
}

/// Sees every sample of a scenario run.
pub trait SampleHook {
    /// Before the sample `twin.k()` is computed: may set the twin's inputs.
    fn before_sample(&mut self, _twin: &mut Twin) {}
    /// After a sample was computed (`twin.sample()`).
    fn after_sample(&mut self, _twin: &Twin) {}
}

/// A hook that does nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoHook;

impl SampleHook for NoHook {}

/// A schedule plus another hook: the schedule is applied first.
pub struct Scheduled<'a> {
    /// The commands.
    pub schedule: CommandSchedule,
    /// Called after the schedule before each sample, and after each sample.
    pub inner: &'a mut dyn SampleHook,
}

impl SampleHook for Scheduled<'_> {
    fn before_sample(&mut self, twin: &mut Twin) {
        let t = twin.time();
        self.schedule.apply_due(twin, t);
        self.inner.before_sample(twin);
    }
    fn after_sample(&mut self, twin: &Twin) {
        self.inner.after_sample(twin);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ModelParams;

    #[test]
    fn commands_apply_at_their_sample_and_refusals_are_counted() {
        let p = ModelParams::default();
        let ts = p.sim.ts;
        let mut twin = Twin::new(p).unwrap();
        let cmds = vec![
            TimedCommand {
                t: 3.0 * ts,
                input: ScheduledInput::Flap,
                value: 0.05,
            },
            TimedCommand {
                t: ts,
                input: ScheduledInput::Flap,
                value: 0.01,
            },
            TimedCommand {
                t: 2.0 * ts,
                input: ScheduledInput::Flap,
                value: f64::NAN,
            },
            TimedCommand {
                t: 1.0,
                input: ScheduledInput::Load,
                value: 1.0,
            },
        ];
        let mut s = CommandSchedule::new(cmds).unwrap();
        assert_eq!(s.commands()[0].value, 0.01);
        let mut seen = Vec::new();
        for _ in 0..5 {
            let t = twin.time();
            s.apply_due(&mut twin, t);
            seen.push(twin.flap_cmd());
            twin.step();
        }
        assert_eq!(seen, [0.0, 0.01, 0.01, 0.05, 0.05]);
        let r = s.finish();
        assert_eq!((r.accepted, r.refused_count, r.after_end), (2, 1, 1));
        assert!(r.refused[0].1.contains("not finite"), "{:?}", r.refused);
    }

    #[test]
    fn bad_times_are_refused() {
        let e = CommandSchedule::new(vec![TimedCommand {
            t: -1.0,
            input: ScheduledInput::Load,
            value: 0.0,
        }])
        .unwrap_err();
        assert_eq!(e.index, 0);
    }
}
