//! The command inputs `ema/flap_cmd` [rad] and `ema/load_cmd` [N·m]
//! (`std_msgs/msg/Float64`, reliable keep-last 10).
//!
//! Each value goes to the model thread and is applied before the next
//! control sample; the model refuses a non-finite value, a flap command
//! beyond `±drivetrain.theta_stop` and a load beyond `±load.extra_max`, and
//! then keeps the last valid one. Refusals are counted ([`CommandStats`],
//! shown in `/diagnostics`) and logged once per *burst*: the first refusal
//! of a burst is a warning; the burst ends with the next accepted value, or
//! after [`BURST_GAP`](crate::output::inputs::BURST_GAP) without refusals, and its end is logged with the
//! count.

use std::cell::RefCell;
use std::time::Duration;

use ema_model::InputError;
use ema_msgs::std_types::Float64;
use ema_ros::ros2_client::Subscription;
use ema_ros::{qos, RosError, RosNode};
use smol::stream::StreamExt as _;

use super::model::{ModelHandle, Request};
use crate::output::inputs::{CommandInput, CommandStats};
use ema_ros::log::{Logger, Throttle};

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
            flap: ros.subscription::<Float64>(CommandInput::Flap.topic(), &q)?,
            load: ros.subscription::<Float64>(CommandInput::Load.topic(), &q)?,
        })
    }

    /// Forwards both inputs to the model until the model stops.
    pub async fn run(
        &self,
        model: &ModelHandle,
        stats: &[RefCell<CommandStats>; 2],
        logger: &Logger,
    ) {
        let flap = forward(&self.flap, CommandInput::Flap, model, &stats[0], logger);
        let load = forward(&self.load, CommandInput::Load, model, &stats[1], logger);
        smol::future::zip(flap, load).await;
    }
}

async fn forward(
    sub: &Subscription<Float64>,
    input: CommandInput,
    model: &ModelHandle,
    stats: &RefCell<CommandStats>,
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
            CommandInput::Flap => model.call(|r| Request::FlapCmd(v, r)).await,
            CommandInput::Load => model.call(|r| Request::LoadCmd(v, r)).await,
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
