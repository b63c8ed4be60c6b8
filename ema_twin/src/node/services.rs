//! The services `ema/inject_fault` (`ema_msgs/srv/InjectFault`) and
//! `ema/reset` (`std_srvs/srv/Trigger`), Enhanced mapping (via `ema_ros`).
//!
//! Both are answered by the model thread after it applied the request,
//! before its next control sample:
//!
//! * `inject_fault`: `accepted`, the model's text, and `fault_stamp`, the
//!   stamp (same time base as the headers) of the sample from which the
//!   hardover acts: node time of the next sample + `delay` rounded up to a
//!   whole `Ts`. A bad request (unknown `kind`, non-finite or `|v| > Vmax`,
//!   negative or non-finite `delay`, one already armed) gets
//!   `accepted = false` with the model's reason and changes nothing.
//! * `reset`: back to the initial equilibrium (command and extra load too),
//!   faults and monitors cleared, brakes released; model time restarts at 0
//!   while node time runs on (see [`super::model`]).

use ema_msgs::topics::{INJECT_FAULT, RESET};
use std::time::Duration;

use ema_msgs::srv::{InjectFault, InjectFaultResponse};
use ema_msgs::std_types::{Trigger, TriggerResponse};
use ema_ros::service::ServiceServer;
use ema_ros::{qos, RosError, RosNode};

use super::model::{ModelHandle, Request};
use ema_ros::log::{Logger, Throttle};

/// The two servers.
pub struct Services {
    inject: ServiceServer<InjectFault>,
    reset: ServiceServer<Trigger>,
}

impl Services {
    /// Creates both servers.
    pub fn new(ros: &mut RosNode) -> Result<Services, RosError> {
        Ok(Services {
            inject: ros.server::<InjectFault>(INJECT_FAULT.name, &qos::service())?,
            reset: ros.server::<Trigger>(RESET.name, &qos::service())?,
        })
    }

    /// Serves both until the end.
    pub async fn run(&self, model: &ModelHandle, logger: &Logger) {
        smol::future::zip(
            self.serve_inject(model, logger),
            self.serve_reset(model, logger),
        )
        .await;
    }

    async fn serve_inject(&self, model: &ModelHandle, logger: &Logger) {
        let mut errors = Throttle::new(Duration::from_secs(10));
        loop {
            let (id, request) = match self.inject.receive().await {
                Ok(r) => r,
                Err(e) => {
                    if let Some(n) = errors.allow() {
                        logger.warn(&format!("{e} ({n} more suppressed)"));
                    }
                    continue;
                }
            };
            let response = match model
                .call(|r| Request::InjectFault(request.clone(), r))
                .await
            {
                Ok(response) => response,
                Err(e) => InjectFaultResponse {
                    accepted: false,
                    message: e.to_string(),
                    fault_stamp: Default::default(),
                },
            };
            if response.accepted {
                logger.warn(&format!("{}: {}", self.inject.name(), response.message));
            } else {
                logger.warn(&format!(
                    "{}: refused {request:?}: {}",
                    self.inject.name(),
                    response.message
                ));
            }
            if let Err(e) = self.inject.respond(id, response).await {
                logger.warn(&e.to_string());
            }
        }
    }

    async fn serve_reset(&self, model: &ModelHandle, logger: &Logger) {
        let mut errors = Throttle::new(Duration::from_secs(10));
        loop {
            let (id, _request) = match self.reset.receive().await {
                Ok(r) => r,
                Err(e) => {
                    if let Some(n) = errors.allow() {
                        logger.warn(&format!("{e} ({n} more suppressed)"));
                    }
                    continue;
                }
            };
            let response = match model.call(Request::Reset).await {
                Ok(response) => response,
                Err(e) => TriggerResponse {
                    success: false,
                    message: e.to_string(),
                },
            };
            logger.info(&format!("{}: {}", self.reset.name(), response.message));
            if let Err(e) = self.reset.respond(id, response).await {
                logger.warn(&e.to_string());
            }
        }
    }
}
