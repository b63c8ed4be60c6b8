//! What the twin publishes, computed from the model without DDS: the one
//! source of the node's messages and of the bags `--record` writes, so a
//! `fast` node run recorded with `ema_twin record` and an offline run
//! recorded with `--record` agree message by message.
//!
//! * [`snapshot`]: [`Snapshot`], everything published about one sample;
//! * [`clock`]: node time and its stamps (`realtime`, `fast`, `scaled`);
//! * [`schedule`]: which samples are published, and how late they went out;
//! * [`messages`]: the state topics' messages of a snapshot;
//! * [`inputs`]: the command inputs' refusal counts;
//! * [`diagnostics`]: when a `diagnostics` array is due, and its content.
//!
//! The node ([`crate::node`]) is the I/O around it: the model thread that
//! paces and publishes, the subscriptions, the services.

pub mod clock;
pub mod diagnostics;
pub mod inputs;
pub mod messages;
pub mod schedule;
pub mod snapshot;

pub use snapshot::Snapshot;
