//! Typed errors of the bag writer and reader.
//!
//! Every variant names the file (or topic) it is about and what is wrong with
//! it, so that the `Display` text alone is a useful message for a user.

use std::path::PathBuf;

/// Where a truncated (never finished) MCAP file ends, found by a linear scan.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TruncationInfo {
    /// Size of the file [bytes].
    pub file_len: u64,
    /// Offset just past the last complete top-level record [bytes].
    pub valid_until: u64,
    /// Bytes after `valid_until` (part of an incomplete record, or 0).
    pub tail_bytes: u64,
    /// What the tail is, e.g. `incomplete Chunk record (claims 4100 bytes, 812 present)`.
    pub tail: String,
    /// Complete chunk records before the tail.
    pub complete_chunks: u64,
}

impl std::fmt::Display for TruncationInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "file is {} bytes; the last complete record ends at byte {}",
            self.file_len, self.valid_until
        )?;
        if self.tail_bytes > 0 {
            write!(
                f,
                ", followed by {} bytes of {}",
                self.tail_bytes, self.tail
            )?;
        } else {
            write!(f, " ({})", self.tail)?;
        }
        write!(
            f,
            "; {} complete chunk(s) before that point",
            self.complete_chunks
        )
    }
}

/// Errors of [`crate::BagWriter`] and [`crate::BagReader`].
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// An operating-system I/O error on a file or directory.
    #[error("I/O error on {path}: {source}")]
    Io {
        /// File or directory concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The writer refuses to overwrite an existing bag directory.
    #[error("{path} already exists; a bag is only ever written into a new directory")]
    AlreadyExists {
        /// The existing path.
        path: PathBuf,
    },
    /// A path that cannot be used (no directory name, not found, no MCAP inside, ...).
    #[error("{path}: {reason}")]
    InvalidPath {
        /// The path concerned.
        path: PathBuf,
        /// Why it cannot be used.
        reason: String,
    },
    /// Bad writer options.
    #[error("invalid writer options: {0}")]
    InvalidOptions(String),
    /// Bad topic description passed to [`crate::BagWriter::add_topic`].
    #[error("invalid topic {name:?}: {reason}")]
    InvalidTopic {
        /// Topic name as given.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A topic of this name was already added to the writer.
    #[error("topic {name:?} was already added to this bag")]
    DuplicateTopic {
        /// Topic name.
        name: String,
    },
    /// A [`crate::TopicId`] that this writer did not hand out.
    #[error("unknown topic id {0}")]
    UnknownTopicId(usize),
    /// A serialized message that cannot be CDR (shorter than its 4-byte encapsulation header).
    #[error("message on {topic:?} is {len} bytes; serialized CDR has at least a 4-byte encapsulation header")]
    InvalidMessage {
        /// Topic name.
        topic: String,
        /// Length of the rejected payload [bytes].
        len: usize,
    },
    /// The writer was already finished (or finishing failed before).
    #[error("the bag writer is already finished")]
    Finished,
    /// An error reported by the MCAP library while writing.
    #[error("MCAP write error on {path} while {context}: {source}")]
    McapWrite {
        /// The MCAP file.
        path: PathBuf,
        /// What the writer was doing.
        context: &'static str,
        /// The underlying error.
        #[source]
        source: mcap::McapError,
    },
    /// The file does not start with the MCAP magic bytes.
    #[error("{path} is not an MCAP file: it starts with {found:02x?}, not the MCAP magic 89 4d 43 41 50 30 0d 0a")]
    NotMcap {
        /// The file.
        path: PathBuf,
        /// Its first (up to 8) bytes.
        found: Vec<u8>,
    },
    /// The file was never finished: no end magic, footer or summary.
    #[error("{path} is truncated (never finished: no footer/summary): {info}; open it with recover mode to read the complete chunks")]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Where it ends.
        info: TruncationInfo,
    },
    /// The MCAP header names a profile other than `ros2`.
    #[error(
        "{path} is an MCAP file with profile {profile:?}, not a rosbag2 bag (profile \"ros2\")"
    )]
    ForeignProfile {
        /// The file.
        path: PathBuf,
        /// The profile found.
        profile: String,
    },
    /// A schema or message encoding that rosbag2 does not write.
    #[error("{path}: topic {topic:?} has {what} encoding {found:?}, expected {expected}")]
    ForeignEncoding {
        /// The file.
        path: PathBuf,
        /// The topic concerned.
        topic: String,
        /// `"schema"` or `"message"`.
        what: &'static str,
        /// The encoding found.
        found: String,
        /// What a rosbag2 bag has.
        expected: &'static str,
    },
    /// The bag's `metadata.yaml` names another storage plugin or a compression this reader lacks.
    #[error("{path}: {reason}")]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is unsupported.
        reason: String,
    },
    /// A `metadata.yaml` that cannot be parsed or is inconsistent.
    #[error("{path}: bad rosbag2 metadata: {source}")]
    Metadata {
        /// The metadata file.
        path: PathBuf,
        /// What is wrong.
        #[source]
        source: MetadataError,
    },
    /// A topic asked for is not in the bag.
    #[error("topic {name:?} is not in the bag (topics: {available:?})")]
    MissingTopic {
        /// The topic asked for.
        name: String,
        /// The topics the bag has.
        available: Vec<String>,
    },
    /// A chunk whose CRC does not match, or that does not decompress or parse.
    #[error("{path}: corrupt chunk at byte {offset}: {reason}")]
    CorruptChunk {
        /// The file.
        path: PathBuf,
        /// Offset of the chunk record [bytes].
        offset: u64,
        /// What failed.
        reason: String,
    },
    /// Any other malformed MCAP structure.
    #[error("{path}: malformed MCAP at byte {offset}: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Offset of the offending record [bytes] (0 if unknown).
        offset: u64,
        /// What is wrong.
        reason: String,
    },
}

/// Why a rosbag2 `metadata.yaml` text (or the `serialized_metadata` of an
/// MCAP file) is refused. Each variant names the key concerned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetadataError {
    /// The text is not YAML.
    #[error("not valid YAML: {0}")]
    Yaml(String),
    /// Neither `rosbag2_bagfile_information:` nor a bare body mapping.
    #[error("no rosbag2_bagfile_information mapping")]
    NoInformation,
    /// A required key missing or not a scalar.
    #[error("{key} is missing or not a string")]
    NotString {
        /// The key.
        key: String,
    },
    /// A required key missing or not an unsigned integer.
    #[error("{key} is missing or not an unsigned integer")]
    NotUnsigned {
        /// The key.
        key: String,
    },
    /// `version` beyond `u32`.
    #[error("version out of range")]
    VersionRange,
    /// A key that must hold a list holds something else.
    #[error("{key} is not a list")]
    NotList {
        /// The key.
        key: &'static str,
    },
    /// `relative_file_paths` missing or not a list.
    #[error("relative_file_paths is missing or not a list")]
    NoFilePaths,
    /// `relative_file_paths` empty: the bag names no storage file.
    #[error("relative_file_paths is empty")]
    NoFiles,
    /// An item of `relative_file_paths` that is not a string.
    #[error("relative_file_paths holds a non-string")]
    FilePathNotString,
    /// An item of `topics_with_message_count` without `topic_metadata`.
    #[error("a topic entry lacks topic_metadata")]
    NoTopicMetadata,
    /// A topic's `offered_qos_profiles` refused.
    #[error("topic {topic}: {source}")]
    Qos {
        /// The topic.
        topic: String,
        /// Why.
        #[source]
        source: QosError,
    },
}

/// Why an `offered_qos_profiles` text or list is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QosError {
    /// The text is not YAML.
    #[error("offered_qos_profiles is not YAML: {0}")]
    Yaml(String),
    /// Neither a list of profiles nor a text holding one.
    #[error("offered_qos_profiles is neither a list nor a text: {0}")]
    NotAList(String),
    /// A profile that is not a mapping.
    #[error("a QoS profile is not a mapping")]
    NotMapping,
    /// A profile without one of its keys.
    #[error("QoS profile lacks {key:?}")]
    Missing {
        /// The key.
        key: String,
    },
    /// A profile key with a value rosbag2 does not write.
    #[error("QoS profile has a bad {key:?}: {value}")]
    Bad {
        /// The key.
        key: String,
        /// The value found (debug form; `None` when absent).
        value: String,
    },
}

impl BagError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        BagError::Io {
            path: path.into(),
            source,
        }
    }
}
