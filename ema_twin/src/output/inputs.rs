//! The command inputs' bookkeeping: which input ([`CommandInput`]: topic, key,
//! unit), why a value was refused ([`Refusal`](crate::node::commands::Refusal)) and the counts the
//! diagnostics show ([`CommandStats`]), with the burst logic of the refusal
//! log (see [`crate::node::commands`]).

use std::time::{Duration, Instant};

use ema_ros::log::Logger;

/// Quiet time after which the next refusal starts a new burst.
pub const BURST_GAP: Duration = Duration::from_secs(2);

/// Which input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandInput {
    /// `ema/flap_cmd` [rad].
    Flap,
    /// `ema/load_cmd` [N·m].
    Load,
}

impl CommandInput {
    /// The topic name (relative).
    pub fn topic(self) -> &'static str {
        match self {
            CommandInput::Flap => ema_msgs::topics::FLAP_CMD.name,
            CommandInput::Load => ema_msgs::topics::LOAD_CMD.name,
        }
    }

    /// Short name for diagnostics keys.
    pub fn key(self) -> &'static str {
        match self {
            CommandInput::Flap => "flap_cmd",
            CommandInput::Load => "load_cmd",
        }
    }

    /// Unit of the value.
    pub fn unit(self) -> &'static str {
        match self {
            CommandInput::Flap => "rad",
            CommandInput::Load => "N·m",
        }
    }
}

/// Counters of one input.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandStats {
    /// Which input.
    pub input: CommandInput,
    /// Values accepted.
    pub accepted: u64,
    /// Values refused.
    pub refused: u64,
    /// The value in force (last accepted, or the initial one).
    pub value: f64,
    /// The last refusal's reason (the model's text).
    pub last_refusal: Option<String>,
    /// Whether the last value received was refused.
    pub last_refused: bool,
    burst: u64,
    last_refusal_at: Option<Instant>,
}

impl CommandStats {
    /// Counters of `input`, whose value in force is `initial`.
    pub fn new(input: CommandInput, initial: f64) -> CommandStats {
        CommandStats {
            input,
            accepted: 0,
            refused: 0,
            value: initial,
            last_refusal: None,
            last_refused: false,
            burst: 0,
            last_refusal_at: None,
        }
    }

    fn end_burst(&mut self, logger: &Logger, why: &str) {
        if self.burst > 1 {
            logger.info(&format!(
                "{}: {} values refused in a row ({why}); {} = {} {} in force",
                self.input.topic(),
                self.burst,
                self.input.key(),
                self.value,
                self.input.unit()
            ));
        }
        self.burst = 0;
    }

    /// Records the model's answer to value `v`; logs per burst.
    ///
    /// `answer` is `Ok` for an accepted value, or why it was refused.
    pub fn record<E: std::fmt::Display>(
        &mut self,
        v: f64,
        answer: &Result<(), E>,
        logger: &Logger,
    ) {
        let now = Instant::now();
        match answer {
            Ok(()) => {
                if self.burst > 0 {
                    self.end_burst(logger, "ended by a valid value");
                }
                self.accepted += 1;
                self.value = v;
                self.last_refused = false;
            }
            Err(reason) => {
                let quiet = self
                    .last_refusal_at
                    .is_none_or(|t| now.duration_since(t) > BURST_GAP);
                if self.burst > 0 && quiet {
                    self.end_burst(logger, "then quiet");
                }
                if self.burst == 0 {
                    logger.warn(&format!(
                        "{}: refused {v}: {reason}; keeping {} = {} {} (further refusals in this \
                         burst are counted, not logged)",
                        self.input.topic(),
                        self.input.key(),
                        self.value,
                        self.input.unit()
                    ));
                }
                self.burst += 1;
                self.refused += 1;
                self.last_refused = true;
                self.last_refusal_at = Some(now);
                let reason = reason.to_string();
                if self.last_refusal.as_deref() != Some(reason.as_str()) {
                    self.last_refusal = Some(reason.clone());
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_model::InputError;
    use ema_ros::log::Level;

    #[test]
    fn refusals_are_counted_and_the_last_valid_value_kept() {
        let logger = Logger::new("t", Level::Fatal);
        let mut s = CommandStats::new(CommandInput::Flap, 0.0);
        s.record(0.01, &Ok::<(), InputError>(()), &logger);
        for _ in 0..5 {
            s.record(
                f64::NAN,
                &Err(InputError::NonFinite {
                    what: "flap_cmd",
                    value: f64::NAN,
                }),
                &logger,
            );
        }
        assert_eq!((s.accepted, s.refused, s.burst), (1, 5, 5));
        assert!(s.last_refused);
        assert_eq!(s.value, 0.01);
        s.record(0.02, &Ok::<(), InputError>(()), &logger);
        assert_eq!((s.burst, s.last_refused, s.value), (0, false, 0.02));
        assert_eq!(
            s.last_refusal.as_deref(),
            Some("flap_cmd = NaN is not finite")
        );
    }
}
