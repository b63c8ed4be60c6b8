//! `ema_bag`: rosbag2-compatible (ROS 2 Jazzy) MCAP bags, as pure file I/O.
//!
//! * [`BagWriter`] writes a bag directory `DIR/` holding `DIR/<dirname>_0.mcap`
//!   (MCAP profile `ros2`, `ros2msg` schemas, `cdr` channels with the
//!   `offered_qos_profiles` and `topic_type_hash` metadata rosbag2 writes,
//!   chunked and fully indexed) and `DIR/metadata.yaml` (version 9).
//!   Chunks close after at most 1 s of log time, so a recorder killed with
//!   SIGKILL loses at most its open chunk.
//! * [`BagReader`] opens such bags (or any rosbag2 MCAP bag), validates them
//!   with typed errors ([`BagError`]), lists topics and iterates messages in
//!   log-time order; [`BagReader::recover`] salvages unfinished files and
//!   [`repair`] rewrites what it salvages as a new, finished bag.
//!
//! Messages are serialized CDR including the 4-byte encapsulation header;
//! this crate neither serializes nor deserializes them. All times are
//! nanoseconds (`_ns`).

#![warn(missing_docs)]

mod error;
mod iter;
mod layout;
mod mcap_file;
mod metadata;
mod qos;
mod reader;
mod repair;
mod scan;
mod writer;

pub use error::{BagError, MetadataError, QosError, TruncationInfo};
pub use iter::{BagMessage, Messages};
pub use mcap_file::FileRecovery;
pub use metadata::{BagMetadata, FileEntry, TopicEntry, EMPTY_BAG_START_NS, METADATA_VERSION};
pub use qos::{
    parse_qos_list, qos_list_to_yaml, Durability, History, Liveliness, QosProfile, Reliability,
    RmwDuration,
};
pub use reader::{BagReader, RecoveryReport, TopicSummary};
pub use repair::repair;
pub use writer::{
    BagSummary, BagWriter, ChunkCompression, TopicId, TopicInfo, WriterOptions,
    MAX_CHUNK_DURATION_NS,
};
