//! Typed service servers and clients over `ros2-client`, always with
//! [`ServiceMapping::Enhanced`] (the mapping `rmw_fastrtps_cpp` on Jazzy
//! speaks; with `Basic` every rclpy request fails to decode).
//!
//! `ros2-client` wants its own `Message` trait on request and response
//! types; `ema_msgs` stays free of middleware crates, so the types travel in
//! [`Wire`], a transparent newtype with the same CDR encoding.

use ros2_client::{Client, Message, RmwRequestId, Server, ServiceMapping};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use ema_msgs::RosService;

/// The service mapping the suite uses.
pub const SERVICE_MAPPING: ServiceMapping = ServiceMapping::Enhanced;

/// A message as `ros2-client` sees it; serialises exactly as the inner value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Wire<T>(pub T);

impl<T: Serialize + DeserializeOwned> Message for Wire<T> {}

/// A failed service operation.
#[derive(Debug, thiserror::Error)]
pub enum ServiceCallError {
    /// Receiving failed (e.g. a request that does not decode).
    #[error("service {service}: receiving failed: {reason}")]
    Read {
        /// Resolved service name.
        service: String,
        /// Cause.
        reason: String,
    },
    /// Sending failed.
    #[error("service {service}: sending failed: {reason}")]
    Write {
        /// Resolved service name.
        service: String,
        /// Cause.
        reason: String,
    },
}

/// A server of service `S` (create it with [`crate::RosNode::server`]).
pub struct ServiceServer<S: RosService> {
    pub(crate) inner: Server<Wire<S::Request>, Wire<S::Response>>,
    pub(crate) name: String,
}

impl<S: RosService> ServiceServer<S> {
    /// The resolved service name.
    pub fn name(&self) -> &str {
        &self.name
    }

    fn read_error(&self, e: impl std::fmt::Display) -> ServiceCallError {
        ServiceCallError::Read {
            service: self.name.clone(),
            reason: e.to_string(),
        }
    }

    fn write_error(&self, e: impl std::fmt::Display) -> ServiceCallError {
        ServiceCallError::Write {
            service: self.name.clone(),
            reason: e.to_string(),
        }
    }

    /// Waits for the next request.
    pub async fn receive(&self) -> Result<(RmwRequestId, S::Request), ServiceCallError> {
        let (id, Wire(request)) = self
            .inner
            .async_receive_request()
            .await
            .map_err(|e| self.read_error(e))?;
        Ok((id, request))
    }

    /// The next request if one is waiting, without blocking.
    pub fn try_receive(&self) -> Result<Option<(RmwRequestId, S::Request)>, ServiceCallError> {
        let next = self
            .inner
            .receive_request()
            .map_err(|e| self.read_error(e))?;
        Ok(next.map(|(id, Wire(request))| (id, request)))
    }

    /// Sends the response to request `id`.
    pub async fn respond(
        &self,
        id: RmwRequestId,
        response: S::Response,
    ) -> Result<(), ServiceCallError> {
        self.inner
            .async_send_response(id, Wire(response))
            .await
            .map_err(|e| self.write_error(e))
    }
}

/// A client of service `S` (create it with [`crate::RosNode::client`]).
pub struct ServiceClient<S: RosService> {
    pub(crate) inner: Client<Wire<S::Request>, Wire<S::Response>>,
    pub(crate) name: String,
}

impl<S: RosService> ServiceClient<S> {
    /// The resolved service name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sends a request and waits for its response (no timeout: race it
    /// with a timer if needed).
    pub async fn call(&self, request: S::Request) -> Result<S::Response, ServiceCallError> {
        let id = self
            .inner
            .async_send_request(Wire(request))
            .await
            .map_err(|e| ServiceCallError::Write {
                service: self.name.clone(),
                reason: e.to_string(),
            })?;
        let Wire(response) =
            self.inner
                .async_receive_response(id)
                .await
                .map_err(|e| ServiceCallError::Read {
                    service: self.name.clone(),
                    reason: e.to_string(),
                })?;
        Ok(response)
    }
}
