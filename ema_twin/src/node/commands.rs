//! The command inputs `ema/flap_cmd` [rad] and `ema/load_cmd` [N·m]
//! (`std_msgs/msg/Float64`, reliable keep-last 10).
//!
//! Each value goes to the model thread and is applied before the next
//! control sample; the model refuses a non-finite value, a flap command
//! beyond `±drivetrain.theta_stop` and a load beyond `±load.extra_max`, and
//! then keeps the last valid one. Refusals are counted ([`InputStats`],
//! shown in `/diagnostics`) and logged once per *burst*: the first refusal
//! of a burst is a warning; the burst ends with the next accepted value, or
//! after [`BURST_GAP`] without refusals, and its end is logged with the
//! count.

use std::cell::RefCell;
use std::time::{Duration, Instant};

use ema_model::InputError;
use ema_msgs::std_types::Float64;
use ema_ros::ros2_client::Subscription;
use ema_ros::{qos, RosError, RosNode};
use smol::stream::StreamExt as _;

use super::model::{ModelHandle, Request};
use ema_ros::log::{Logger, Throttle};

/// Quiet time after which the next refusal starts a new burst.
pub const BURST_GAP: Duration = Duration::from_secs(2);

/// Which input.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// `ema/flap_cmd` [rad].
    Flap,
    /// `ema/load_cmd` [N·m].
    Load,
}

impl Input {
    /// The topic name (relative).
    pub fn topic(self) -> &'static str {
        match self {
            Input::Flap => ema_msgs::topics::FLAP_CMD.name,
            Input::Load => ema_msgs::topics::LOAD_CMD.name,
        }
    }

    /// Short name for diagnostics keys.
    pub fn key(self) -> &'static str {
        match self {
            Input::Flap => "flap_cmd",
            Input::Load => "load_cmd",
        }
    }

    /// Unit of the value.
    pub fn unit(self) -> &'static str {
        match self {
            Input::Flap => "rad",
            Input::Load => "N·m",
        }
    }
}

/// Why a command value was not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    /// The model refused the value (nothing changed).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The model thread did not answer.
    #[error(transparent)]
    Unanswered(#[from] super::model::Unanswered),
}

/// Counters of one input.
#[derive(Debug, Clone, PartialEq)]
pub struct InputStats {
    /// Which input.
    pub input: Input,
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

impl InputStats {
    /// Counters of `input`, whose value in force is `initial`.
    pub fn new(input: Input, initial: f64) -> InputStats {
        InputStats {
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
    pub fn record(&mut self, v: f64, answer: &Result<(), Refusal>, logger: &Logger) {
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

/// The command subscriptions.
pub struct Commands {
    flap: Subscription<Float64>,
    load: Subscription<Float64>,
}

impl Commands {
    /// Subscribes to both inputs.
    pub fn new(ros: &mut RosNode) -> Result<Commands, RosError> {
        let q = qos::reliable(qos::DEFAULT_DEPTH);
        Ok(Commands {
            flap: ros.subscription::<Float64>(Input::Flap.topic(), &q)?,
            load: ros.subscription::<Float64>(Input::Load.topic(), &q)?,
        })
    }

    /// Forwards both inputs to the model until the model stops.
    pub async fn run(
        &self,
        model: &ModelHandle,
        stats: &[RefCell<InputStats>; 2],
        logger: &Logger,
    ) {
        let flap = forward(&self.flap, Input::Flap, model, &stats[0], logger);
        let load = forward(&self.load, Input::Load, model, &stats[1], logger);
        smol::future::zip(flap, load).await;
    }
}

async fn forward(
    sub: &Subscription<Float64>,
    input: Input,
    model: &ModelHandle,
    stats: &RefCell<InputStats>,
    logger: &Logger,
) {
    let mut stream = std::pin::pin!(sub.async_stream());
    let mut read_errors = Throttle::new(Duration::from_secs(10));
    while let Some(received) = stream.next().await {
        let v = match received {
            Ok((msg, _info)) => msg.data,
            Err(e) => {
                if let Some(n) = read_errors.allow() {
                    logger.warn(&format!(
                        "{}: bad message ({e}); {n} more suppressed",
                        input.topic()
                    ));
                }
                continue;
            }
        };
        let answer = match input {
            Input::Flap => model.call(|r| Request::FlapCmd(v, r)).await,
            Input::Load => model.call(|r| Request::LoadCmd(v, r)).await,
        };
        match answer {
            Ok(answer) => stats
                .borrow_mut()
                .record(v, &answer.map_err(Refusal::Input), logger),
            Err(e) => {
                stats
                    .borrow_mut()
                    .record(v, &Err(Refusal::Unanswered(e)), logger);
                if e == super::model::Unanswered::Stopped {
                    return;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_ros::log::Level;

    #[test]
    fn refusals_are_counted_and_the_last_valid_value_kept() {
        let logger = Logger::new("t", Level::Fatal);
        let mut s = InputStats::new(Input::Flap, 0.0);
        s.record(0.01, &Ok(()), &logger);
        for _ in 0..5 {
            s.record(
                f64::NAN,
                &Err(Refusal::Input(InputError::NonFinite {
                    what: "flap_cmd",
                    value: f64::NAN,
                })),
                &logger,
            );
        }
        assert_eq!((s.accepted, s.refused, s.burst), (1, 5, 5));
        assert!(s.last_refused);
        assert_eq!(s.value, 0.01);
        s.record(0.02, &Ok(()), &logger);
        assert_eq!((s.burst, s.last_refused, s.value), (0, false, 0.02));
        assert_eq!(
            s.last_refusal.as_deref(),
            Some("flap_cmd = NaN is not finite")
        );
    }
}
