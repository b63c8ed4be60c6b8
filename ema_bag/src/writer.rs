//! [`BagWriter`]: writes a rosbag2 (Jazzy) bag directory with one MCAP file.
//!
//! Chunks are closed by this writer, not by the MCAP library's size rule: a
//! chunk is written to the file and flushed to the OS as soon as it spans
//! `chunk_max_duration_ns` of log time or holds `chunk_max_bytes`, and on
//! [`BagWriter::flush_if_due`] / [`BagWriter::flush_if_stale`] when no
//! message arrives. Open chunks are kept in memory, so a process killed
//! with SIGKILL leaves a file whose complete chunks a reader can recover
//! ([`crate::BagReader::recover`]); only the open chunk is lost.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use mcap::records::{MessageHeader, Metadata};

use crate::error::BagError;
use crate::metadata::{BagMetadata, FileEntry, TopicEntry, EMPTY_BAG_START_NS, METADATA_VERSION};
use crate::qos::{qos_list_to_yaml, QosProfile};

/// One second [ns]: the default and the largest allowed chunk duration.
pub const MAX_CHUNK_DURATION_NS: u64 = 1_000_000_000;

/// Bytes a message record adds to its payload inside a chunk (opcode, length, header).
const MESSAGE_RECORD_OVERHEAD: u64 = 1 + 8 + 2 + 4 + 8 + 8;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ChunkCompression {
    /// Chunks stored as they are (rosbag2's default).
    None,
    /// Zstandard, default level.
    #[default]
    Zstd,
}

/// Options of [`BagWriter::create`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterOptions {
    /// Chunk compression (default zstd).
    pub compression: ChunkCompression,
    /// A chunk is closed once it spans this much log time [ns]; 1 ..= 1e9, default 1e9.
    pub chunk_max_duration_ns: u64,
    /// A chunk is closed once its messages reach this size [bytes, uncompressed];
    /// default 1 MiB.
    pub chunk_max_bytes: u64,
    /// `ros_distro` written to `metadata.yaml` (default `jazzy`).
    pub ros_distro: String,
    /// `custom_data` written to `metadata.yaml`.
    pub custom_data: BTreeMap<String, String>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: ChunkCompression::Zstd,
            chunk_max_duration_ns: MAX_CHUNK_DURATION_NS,
            chunk_max_bytes: 1024 * 1024,
            ros_distro: "jazzy".to_string(),
            custom_data: BTreeMap::new(),
        }
    }
}

/// A topic to record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Fully qualified topic name, e.g. `/ema/flap_cmd`.
    pub name: String,
    /// ROS 2 type name, e.g. `std_msgs/msg/Float64`.
    pub type_name: String,
    /// Full message definition with its dependencies (rosbag2's `ros2msg` text, or a
    /// `ros2idl` text starting with a line of 80 `=` and `IDL: `).
    pub schema_text: String,
    /// `RIHS01_<64 lowercase hex>` type description hash, or empty if unknown.
    pub type_hash: String,
    /// QoS offered by the topic's publisher.
    pub qos: QosProfile,
}

/// Handle of a topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TopicId(usize);

/// What [`BagWriter::finish`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagSummary {
    /// The bag directory.
    pub dir: PathBuf,
    /// The MCAP file, `DIR/<dirname>_0.mcap`.
    pub mcap_path: PathBuf,
    /// `DIR/metadata.yaml`.
    pub metadata_path: PathBuf,
    /// Messages written.
    pub message_count: u64,
    /// Log time of the earliest message [ns], `None` if no message.
    pub start_time_ns: Option<u64>,
    /// Log time of the latest message [ns], `None` if no message.
    pub end_time_ns: Option<u64>,
    /// Chunks in the file.
    pub chunk_count: u64,
    /// Topic names with their message counts, in the order they were added.
    pub topics: Vec<(String, u64)>,
}

struct TopicState {
    info: TopicInfo,
    channel_id: u16,
    count: u64,
    sequence: u32,
}

/// The open chunk, as this writer tracks it.
#[derive(Default)]
struct OpenChunk {
    /// Log-time bounds of its messages [ns].
    bounds: Option<(u64, u64)>,
    /// When its first message was written (monotonic clock).
    first_message_at: Option<Instant>,
    /// Bytes of records in it (uncompressed).
    bytes: u64,
    /// Whether any record went into it.
    used: bool,
}

/// Writes a rosbag2 bag: `DIR/<dirname>_0.mcap` plus `DIR/metadata.yaml`.
///
/// Dropping a writer that was not finished finishes it (errors are ignored; no panic).
pub struct BagWriter {
    dir: PathBuf,
    mcap_path: PathBuf,
    file_name: String,
    opts: WriterOptions,
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    topics: Vec<TopicState>,
    schemas: BTreeMap<String, (u16, String)>,
    chunk: OpenChunk,
    bounds: Option<(u64, u64)>,
    message_count: u64,
    summary: Option<BagSummary>,
}

impl BagWriter {
    /// Creates the bag directory `dir` (it must not exist; missing parents are created)
    /// and its MCAP file, and writes the MCAP header (profile `ros2`).
    pub fn create(dir: &Path, opts: WriterOptions) -> Result<Self, BagError> {
        if opts.chunk_max_duration_ns == 0 || opts.chunk_max_duration_ns > MAX_CHUNK_DURATION_NS {
            return Err(BagError::InvalidOptions(format!(
                "chunk_max_duration_ns must be in 1..={MAX_CHUNK_DURATION_NS}, got {}",
                opts.chunk_max_duration_ns
            )));
        }
        if opts.chunk_max_bytes == 0 {
            return Err(BagError::InvalidOptions(
                "chunk_max_bytes must be at least 1".into(),
            ));
        }
        let dir_name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .filter(|n| !n.is_empty() && *n != "." && *n != "..")
            .ok_or_else(|| BagError::InvalidPath {
                path: dir.to_path_buf(),
                reason: "a bag directory needs a UTF-8 final name component".into(),
            })?
            .to_string();
        if dir.exists() {
            return Err(BagError::AlreadyExists {
                path: dir.to_path_buf(),
            });
        }
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).map_err(|e| BagError::io(parent, e))?;
        }
        std::fs::create_dir(dir).map_err(|e| match e.kind() {
            std::io::ErrorKind::AlreadyExists => BagError::AlreadyExists {
                path: dir.to_path_buf(),
            },
            _ => BagError::io(dir, e),
        })?;
        let file_name = format!("{dir_name}_0.mcap");
        let mcap_path = dir.join(&file_name);
        let file = File::create_new(&mcap_path).map_err(|e| BagError::io(&mcap_path, e))?;
        let compression = match opts.compression {
            ChunkCompression::None => None,
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
        };
        let mut mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!(
                "ema_bag {}; {}",
                env!("CARGO_PKG_VERSION"),
                mcap::LIBRARY_IDENTIFIER
            ))
            .compression(compression)
            // This writer decides when a chunk ends; the library must not.
            .chunk_size(None)
            // Buffer the open chunk in memory: the file then only ever holds complete
            // chunks (plus, after a kill mid-write, a partial one at the very end).
            .disable_seeking(true)
            .compression_threads(0)
            .create(BufWriter::new(file))
            .map_err(|source| BagError::McapWrite {
                path: mcap_path.clone(),
                context: "writing the header",
                source,
            })?;
        // Put the magic and header on disk now: even a recorder killed before its first
        // chunk closes leaves a file that is recognisably an MCAP.
        mcap.flush().map_err(|source| BagError::McapWrite {
            path: mcap_path.clone(),
            context: "writing the header",
            source,
        })?;
        Ok(BagWriter {
            dir: dir.to_path_buf(),
            mcap_path,
            file_name,
            opts,
            mcap: Some(mcap),
            topics: Vec::new(),
            schemas: BTreeMap::new(),
            chunk: OpenChunk::default(),
            bounds: None,
            message_count: 0,
            summary: None,
        })
    }

    /// Adds a topic: its schema (once per type) and its channel, with the channel
    /// metadata rosbag2 writes (`offered_qos_profiles`, `topic_type_hash`).
    pub fn add_topic(&mut self, topic: TopicInfo) -> Result<TopicId, BagError> {
        validate_topic(&topic)?;
        if self.topics.iter().any(|t| t.info.name == topic.name) {
            return Err(BagError::DuplicateTopic { name: topic.name });
        }
        let path = self.mcap_path.clone();
        let mcap = self.mcap.as_mut().ok_or(BagError::Finished)?;
        let schema_id = match self.schemas.get(&topic.type_name) {
            Some((id, text)) if *text == topic.schema_text => *id,
            Some(_) => {
                return Err(BagError::InvalidTopic {
                    name: topic.name,
                    reason: format!(
                        "type {} was already added with a different schema text",
                        topic.type_name
                    ),
                })
            }
            None => {
                let encoding = if topic.schema_text.starts_with(IDL_PREFIX) {
                    "ros2idl"
                } else {
                    "ros2msg"
                };
                let id = mcap
                    .add_schema(&topic.type_name, encoding, topic.schema_text.as_bytes())
                    .map_err(|source| BagError::McapWrite {
                        path: path.clone(),
                        context: "adding a schema",
                        source,
                    })?;
                self.schemas
                    .insert(topic.type_name.clone(), (id, topic.schema_text.clone()));
                id
            }
        };
        let metadata = BTreeMap::from([
            (
                "offered_qos_profiles".to_string(),
                qos_list_to_yaml(&[topic.qos]),
            ),
            ("topic_type_hash".to_string(), topic.type_hash.clone()),
        ]);
        let channel_id = mcap
            .add_channel(schema_id, &topic.name, "cdr", &metadata)
            .map_err(|source| BagError::McapWrite {
                path,
                context: "adding a channel",
                source,
            })?;
        self.chunk.used = true;
        self.topics.push(TopicState {
            info: topic,
            channel_id,
            count: 0,
            sequence: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// Writes one message: `cdr` is the serialized message including its 4-byte CDR
    /// encapsulation header, as rosbag2 stores it. `log_time_ns` is the receive time and
    /// `publish_time_ns` the send time [ns since epoch, or of the recording's clock].
    /// Each topic's messages get sequence numbers 1, 2, 3, ...
    ///
    /// Before writing, the open chunk is closed if this message would make it span
    /// `chunk_max_duration_ns` or more; after writing, if it reached `chunk_max_bytes`.
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        if self.mcap.is_none() {
            return Err(BagError::Finished);
        }
        let state = self
            .topics
            .get(topic.0)
            .ok_or(BagError::UnknownTopicId(topic.0))?;
        if cdr.len() < 4 {
            return Err(BagError::InvalidMessage {
                topic: state.info.name.clone(),
                len: cdr.len(),
            });
        }
        if let Some((lo, hi)) = self.chunk.bounds {
            let span = hi.max(log_time_ns) - lo.min(log_time_ns);
            if span >= self.opts.chunk_max_duration_ns {
                self.flush()?;
            }
        }
        let state = &mut self.topics[topic.0];
        state.sequence = state.sequence.wrapping_add(1);
        let header = MessageHeader {
            channel_id: state.channel_id,
            sequence: state.sequence,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        let mcap = self.mcap.as_mut().ok_or(BagError::Finished)?;
        mcap.write_to_known_channel(&header, cdr)
            .map_err(|source| BagError::McapWrite {
                path: self.mcap_path.clone(),
                context: "writing a message",
                source,
            })?;
        state.count += 1;
        self.message_count += 1;
        self.bounds = Some(widen(self.bounds, log_time_ns));
        self.chunk.bounds = Some(widen(self.chunk.bounds, log_time_ns));
        self.chunk.first_message_at.get_or_insert_with(Instant::now);
        self.chunk.bytes += cdr.len() as u64 + MESSAGE_RECORD_OVERHEAD;
        self.chunk.used = true;
        if self.chunk.bytes >= self.opts.chunk_max_bytes {
            self.flush()?;
        }
        Ok(())
    }

    /// Closes the open chunk if its first message is `chunk_max_duration_ns` or more
    /// older than `now_ns` (same clock as the log times). Returns whether it closed one.
    /// A recorder calls this periodically so that chunks close even when no message
    /// arrives.
    pub fn flush_if_due(&mut self, now_ns: u64) -> Result<bool, BagError> {
        match self.chunk.bounds {
            Some((lo, _)) if now_ns.saturating_sub(lo) >= self.opts.chunk_max_duration_ns => {
                self.flush()?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    /// Like [`BagWriter::flush_if_due`], measured on the monotonic clock since the open
    /// chunk's first message was written (for recordings whose log times are not wall
    /// time, e.g. simulated time).
    pub fn flush_if_stale(&mut self) -> Result<bool, BagError> {
        let max = std::time::Duration::from_nanos(self.opts.chunk_max_duration_ns);
        match self.chunk.first_message_at {
            Some(t) if t.elapsed() >= max => {
                self.flush()?;
                Ok(true)
            }
            _ => Ok(false),
        }
    }

    /// Closes the open chunk now (if any): writes it with its message indexes and
    /// flushes the file to the OS.
    pub fn flush(&mut self) -> Result<(), BagError> {
        let mcap = self.mcap.as_mut().ok_or(BagError::Finished)?;
        if self.chunk.used {
            mcap.flush().map_err(|source| BagError::McapWrite {
                path: self.mcap_path.clone(),
                context: "closing a chunk",
                source,
            })?;
        }
        self.chunk = OpenChunk::default();
        Ok(())
    }

    /// Messages written so far.
    pub fn message_count(&self) -> u64 {
        self.message_count
    }

    /// The MCAP file being written.
    pub fn mcap_path(&self) -> &Path {
        &self.mcap_path
    }

    /// Finishes the bag: closes the open chunk, writes the `rosbag2` metadata record,
    /// the summary section (schemas, channels, statistics, chunk and metadata indexes)
    /// and footer, syncs the file, then writes `metadata.yaml`. Takes milliseconds;
    /// safe to call from a Ctrl-C path.
    pub fn finish(mut self) -> Result<BagSummary, BagError> {
        self.close()
    }

    /// [`BagWriter::finish`] through a `&mut` (e.g. a writer behind a mutex that a signal
    /// handler finishes). Later writes return [`BagError::Finished`]; calling it again
    /// returns the same summary.
    pub fn close(&mut self) -> Result<BagSummary, BagError> {
        if let Some(summary) = &self.summary {
            return Ok(summary.clone());
        }
        let mut mcap = self.mcap.take().ok_or(BagError::Finished)?;
        let path = self.mcap_path.clone();
        let err = |context: &'static str| {
            let path = path.clone();
            move |source| BagError::McapWrite {
                path,
                context,
                source,
            }
        };
        let metadata = self.metadata();
        mcap.write_metadata(&Metadata {
            name: "rosbag2".to_string(),
            metadata: BTreeMap::from([(
                "serialized_metadata".to_string(),
                metadata.to_serialized_metadata(),
            )]),
        })
        .map_err(err("writing the rosbag2 metadata record"))?;
        let mcap_summary = mcap.finish().map_err(err("writing the summary"))?;
        let file = mcap
            .into_inner()
            .into_inner()
            .map_err(|e| BagError::io(&self.mcap_path, e.into_error()))?;
        file.sync_all()
            .map_err(|e| BagError::io(&self.mcap_path, e))?;
        let metadata_path = self.dir.join("metadata.yaml");
        write_atomically(&metadata_path, metadata.to_yaml().as_bytes())?;
        let summary = BagSummary {
            dir: self.dir.clone(),
            mcap_path: self.mcap_path.clone(),
            metadata_path,
            message_count: self.message_count,
            start_time_ns: self.bounds.map(|b| b.0),
            end_time_ns: self.bounds.map(|b| b.1),
            chunk_count: mcap_summary
                .stats
                .map(|s| u64::from(s.chunk_count))
                .unwrap_or(0),
            topics: self
                .topics
                .iter()
                .map(|t| (t.info.name.clone(), t.count))
                .collect(),
        };
        self.summary = Some(summary.clone());
        Ok(summary)
    }

    fn metadata(&self) -> BagMetadata {
        let (start, duration) = match self.bounds {
            Some((lo, hi)) => (lo, hi - lo),
            None => (EMPTY_BAG_START_NS, 0),
        };
        BagMetadata {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration_ns: duration,
            starting_time_ns: start,
            message_count: self.message_count,
            topics: self
                .topics
                .iter()
                .map(|t| TopicEntry {
                    name: t.info.name.clone(),
                    type_name: t.info.type_name.clone(),
                    serialization_format: "cdr".into(),
                    offered_qos_profiles: vec![t.info.qos],
                    type_description_hash: t.info.type_hash.clone(),
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![self.file_name.clone()],
            files: vec![FileEntry {
                path: self.file_name.clone(),
                starting_time_ns: start,
                duration_ns: duration,
                message_count: self.message_count,
            }],
            custom_data: self.opts.custom_data.clone(),
            ros_distro: self.opts.ros_distro.clone(),
        }
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if self.summary.is_none() && self.mcap.is_some() {
            let _ = self.close();
        }
    }
}

const IDL_PREFIX: &str =
    "================================================================================\nIDL: ";

fn widen(bounds: Option<(u64, u64)>, t: u64) -> (u64, u64) {
    match bounds {
        None => (t, t),
        Some((lo, hi)) => (lo.min(t), hi.max(t)),
    }
}

fn validate_topic(t: &TopicInfo) -> Result<(), BagError> {
    let bad = |reason: String| BagError::InvalidTopic {
        name: t.name.clone(),
        reason,
    };
    if !t.name.starts_with('/') || t.name.len() < 2 || t.name.chars().any(char::is_whitespace) {
        return Err(bad(
            "a recorded topic name is fully qualified: '/' then a name, no spaces".into(),
        ));
    }
    let parts: Vec<&str> = t.type_name.split('/').collect();
    if parts.len() != 3 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad(format!(
            "type name {:?} is not of the form package/msg/Type",
            t.type_name
        )));
    }
    if t.schema_text.trim().is_empty() {
        return Err(bad("the schema text (message definition) is empty".into()));
    }
    let hash_ok = t.type_hash.is_empty()
        || (t.type_hash.len() == 7 + 64
            && t.type_hash.starts_with("RIHS01_")
            && t.type_hash[7..]
                .chars()
                .all(|c| c.is_ascii_digit() || ('a'..='f').contains(&c)));
    if !hash_ok {
        return Err(bad(format!(
            "type hash {:?} is not RIHS01_ followed by 64 lowercase hex digits",
            t.type_hash
        )));
    }
    Ok(())
}

fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    let tmp = path.with_extension("yaml.tmp");
    let mut f = File::create(&tmp).map_err(|e| BagError::io(&tmp, e))?;
    f.write_all(bytes).map_err(|e| BagError::io(&tmp, e))?;
    f.sync_all().map_err(|e| BagError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| BagError::io(path, e))
}
