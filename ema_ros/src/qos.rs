//! QoS profiles of the suite (docs/interface.md), always fully explicit: the
//! crate's defaults differ from rclpy's (its subscription default is best
//! effort, keep-last 1).
//!
//! | use | profile |
//! |---|---|
//! | commands (`ema/flap_cmd`, `ema/load_cmd`), state topics, diagnostics | [`reliable`]`(10)`: reliable, volatile, keep-last 10, like rclpy's default |
//! | `/clock` | [`best_effort`]`(1)` |
//! | services | [`service`]: reliable, volatile, keep-last 10 (rmw's services default); a reply waits up to [`SERVICE_REPLY_WAIT`] for a fresh client's reply reader |
//!
//! A reliable publisher's `publish` waits up to 100 ms when its send window
//! is full ([`WhenFull::DEFAULT`]); in async code use `async_publish`, or
//! [`reliable_no_wait`] to drop instead of waiting.

use std::time::Duration;

pub use ros2_client::qos::{Durability, History, Reliability, WhenFull};
pub use ros2_client::QosProfile;

fn base(depth: usize) -> QosProfile {
    QosProfile {
        reliability: Reliability::Reliable {
            when_full: WhenFull::DEFAULT,
        },
        durability: Durability::Volatile,
        history: History::KeepLast {
            depth: depth.max(1),
        },
        deadline: None,
        lifespan: None,
        liveliness: ros2_client::qos::Liveliness::Automatic,
        liveliness_lease: None,
    }
}

/// Reliable, volatile, keep-last `depth` (at least 1); waits up to 100 ms
/// for send-window space.
pub fn reliable(depth: usize) -> QosProfile {
    base(depth)
}

/// Reliable, volatile, keep-last `depth`, with a publish that fails at once
/// ([`WhenFull::Fail`]) rather than wait when the send window is full.
pub fn reliable_no_wait(depth: usize) -> QosProfile {
    base(depth).reliability(Reliability::Reliable {
        when_full: WhenFull::Fail,
    })
}

/// Reliable, transient-local ("latched"), keep-last `depth`.
pub fn latched(depth: usize) -> QosProfile {
    base(depth).durability(Durability::TransientLocal)
}

/// Best effort, volatile, keep-last `depth`.
pub fn best_effort(depth: usize) -> QosProfile {
    base(depth).reliability(Reliability::BestEffort)
}

/// Services (both directions): reliable, volatile, keep-last 10. The
/// reliability wait is [`SERVICE_REPLY_WAIT`]: the patched `ros2-client`
/// server holds a reply to a fresh client until its reply writer has matched
/// the client's reply reader, for up to that long (a reply sent before the
/// match is lost).
pub fn service() -> QosProfile {
    base(10).reliability(Reliability::Reliable {
        when_full: WhenFull::Wait(SERVICE_REPLY_WAIT),
    })
}

/// How long a service reply may wait for the requesting client's reply
/// reader to be matched (rmw_fastrtps waits its 100 ms default; longer here
/// so that a slow, loaded machine still answers a fresh client's first call).
pub const SERVICE_REPLY_WAIT: Duration = Duration::from_secs(1);

/// The suite's default depth for reliable topics.
pub const DEFAULT_DEPTH: usize = 10;

/// How long a reliable publish may wait with [`reliable`].
pub const PUBLISH_WAIT: Duration = Duration::from_millis(100);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profiles_are_explicit() {
        let r = reliable(10);
        assert!(matches!(r.reliability, Reliability::Reliable { .. }));
        assert_eq!(r.durability, Durability::Volatile);
        assert_eq!(r.history, History::KeepLast { depth: 10 });
        assert_eq!(best_effort(0).history, History::KeepLast { depth: 1 });
        assert_eq!(best_effort(1).reliability, Reliability::BestEffort);
        assert_eq!(latched(1).durability, Durability::TransientLocal);
        assert_eq!(
            reliable_no_wait(5).reliability,
            Reliability::Reliable {
                when_full: WhenFull::Fail
            }
        );
        assert_eq!(WhenFull::DEFAULT, WhenFull::Wait(PUBLISH_WAIT));
        assert_eq!(
            service().reliability,
            Reliability::Reliable {
                when_full: WhenFull::Wait(SERVICE_REPLY_WAIT)
            }
        );
    }
}
