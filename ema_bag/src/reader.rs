//! [`BagReader`]: opens a rosbag2 MCAP bag, checks that it is one, lists its
//! topics and iterates its messages in log-time order.
//!
//! Files are read into memory whole (the bags of this project are small);
//! chunks are decompressed one at a time while iterating.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{BagError, QosError};
use crate::iter::Messages;
use crate::layout::resolve;
use crate::mcap_file::{open_file, BlockSource, FileRecovery, OpenedFile};
use crate::metadata::BagMetadata;
use crate::qos::{parse_qos_list, qos_list_to_yaml, QosProfile};
use crate::writer::TopicInfo;

/// A topic of a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicSummary {
    /// Topic name.
    pub name: String,
    /// ROS 2 type name, e.g. `sensor_msgs/msg/JointState`.
    pub type_name: String,
    /// `ros2msg` or `ros2idl`.
    pub schema_encoding: String,
    /// Full message definition with dependencies, as stored in the bag.
    pub schema_text: String,
    /// `offered_qos_profiles` text as stored (YAML list; may be empty).
    pub offered_qos_profiles: String,
    /// `RIHS01_...` type hash, or empty when the bag has none.
    pub type_hash: String,
    /// Messages on the topic.
    pub message_count: u64,
}

impl TopicSummary {
    /// Parses [`TopicSummary::offered_qos_profiles`].
    pub fn qos_profiles(&self) -> Result<Vec<QosProfile>, QosError> {
        parse_qos_list(&self.offered_qos_profiles)
    }

    /// A [`TopicInfo`] to record this topic again (first offered profile, else the default).
    pub fn to_topic_info(&self) -> TopicInfo {
        let qos = self
            .qos_profiles()
            .ok()
            .and_then(|p| p.first().copied())
            .unwrap_or_default();
        TopicInfo {
            name: self.name.clone(),
            type_name: self.type_name.clone(),
            schema_text: self.schema_text.clone(),
            type_hash: self.type_hash.clone(),
            qos,
        }
    }
}

/// What recover mode salvaged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoveryReport {
    /// One entry per MCAP file of the bag.
    pub files: Vec<FileRecovery>,
}

impl RecoveryReport {
    /// Messages recovered over all files.
    pub fn messages(&self) -> u64 {
        self.files.iter().map(|f| f.messages).sum()
    }

    /// Bytes after the last complete record, over all files [bytes].
    pub fn tail_bytes(&self) -> u64 {
        self.files.iter().map(|f| f.tail_bytes).sum()
    }

    /// Whether every file was finished (nothing needed recovering).
    pub fn all_finished(&self) -> bool {
        self.files.iter().all(|f| f.finished)
    }
}

/// One file's data as the message iterator needs it.
pub(crate) struct FileData {
    pub path: PathBuf,
    pub data: Vec<u8>,
    pub blocks: Vec<crate::mcap_file::FileBlock>,
    /// Channel id → index into [`BagReader::topics`].
    pub channel_topic: HashMap<u16, usize>,
}

/// A block of messages, by file and index into that file's blocks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BlockRef {
    pub file: usize,
    pub block: usize,
    pub start_time: u64,
}

/// Reader of a rosbag2 MCAP bag (directory, `metadata.yaml` or `.mcap` file).
pub struct BagReader {
    pub(crate) files: Vec<FileData>,
    pub(crate) topics: Vec<TopicSummary>,
    pub(crate) topic_names: Vec<Arc<str>>,
    /// All blocks of all files, by earliest log time.
    pub(crate) order: Vec<BlockRef>,
    metadata: Option<BagMetadata>,
    recovery: Option<RecoveryReport>,
    bounds: Option<(u64, u64)>,
    library: String,
}

impl BagReader {
    /// Opens a finished bag. Fails with a typed error naming the problem: not an MCAP
    /// file, truncated (never finished), foreign profile or encoding, corrupt structure.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        BagReader::open_mode(path.as_ref(), false)
    }

    /// Opens a bag that may never have been finished (e.g. its recorder was killed):
    /// reads every file linearly and keeps the messages of every complete, intact chunk.
    /// See [`BagReader::recovery`] for what was found.
    pub fn recover(path: impl AsRef<Path>) -> Result<Self, BagError> {
        BagReader::open_mode(path.as_ref(), true)
    }

    fn open_mode(path: &Path, recover: bool) -> Result<Self, BagError> {
        let layout = resolve(path, recover)?;
        let mut opened = Vec::with_capacity(layout.files.len());
        for file in &layout.files {
            opened.push(open_file(file, recover)?);
        }
        BagReader::build(opened, layout.metadata, recover)
    }

    fn build(
        opened: Vec<OpenedFile>,
        metadata: Option<BagMetadata>,
        recover: bool,
    ) -> Result<Self, BagError> {
        let mut topics: Vec<TopicSummary> = Vec::new();
        let mut files = Vec::with_capacity(opened.len());
        let mut bounds: Option<(u64, u64)> = None;
        let mut recoveries = Vec::new();
        let library = opened
            .first()
            .map(|f| f.library.clone())
            .unwrap_or_default();
        for f in opened {
            let mut channel_topic = HashMap::new();
            for (id, ch) in &f.channels {
                let entry = topic_of(&f, ch, metadata.as_ref())?;
                let count = f.counts.get(id).copied().unwrap_or(0);
                let index = match topics.iter().position(|t| t.name == entry.name) {
                    Some(i) if topics[i].type_name != entry.type_name => {
                        return Err(BagError::Corrupt {
                            path: f.path.clone(),
                            offset: 0,
                            reason: format!(
                                "topic {} has two types, {} and {}",
                                entry.name, topics[i].type_name, entry.type_name
                            ),
                        })
                    }
                    Some(i) => i,
                    None => {
                        topics.push(TopicSummary {
                            message_count: 0,
                            ..entry
                        });
                        topics.len() - 1
                    }
                };
                topics[index].message_count += count;
                channel_topic.insert(*id, index);
            }
            if let Some((lo, hi)) = f.bounds {
                bounds = Some(match bounds {
                    None => (lo, hi),
                    Some((a, b)) => (a.min(lo), b.max(hi)),
                });
            }
            if let Some(r) = f.recovery {
                recoveries.push(r);
            }
            files.push(FileData {
                path: f.path,
                data: f.data,
                blocks: f.blocks,
                channel_topic,
            });
        }
        let mut order: Vec<BlockRef> = files
            .iter()
            .enumerate()
            .flat_map(|(fi, f)| {
                f.blocks.iter().enumerate().map(move |(bi, b)| BlockRef {
                    file: fi,
                    block: bi,
                    start_time: b.start_time,
                })
            })
            .collect();
        order.sort_by_key(|b| b.start_time);
        let topic_names = topics.iter().map(|t| Arc::from(t.name.as_str())).collect();
        Ok(BagReader {
            files,
            topics,
            topic_names,
            order,
            metadata,
            recovery: recover.then_some(RecoveryReport { files: recoveries }),
            bounds,
            library,
        })
    }

    /// The topics, in the order their channels appear.
    pub fn topics(&self) -> &[TopicSummary] {
        &self.topics
    }

    /// The topic named `name`.
    pub fn topic(&self, name: &str) -> Option<&TopicSummary> {
        self.topics.iter().find(|t| t.name == name)
    }

    /// Messages in the bag (in recover mode: those recovered).
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.message_count).sum()
    }

    /// Log time of the earliest message [ns], `None` for an empty bag.
    pub fn start_time_ns(&self) -> Option<u64> {
        self.bounds.map(|b| b.0)
    }

    /// Log time of the latest message [ns], `None` for an empty bag.
    pub fn end_time_ns(&self) -> Option<u64> {
        self.bounds.map(|b| b.1)
    }

    /// The MCAP files read.
    pub fn files(&self) -> Vec<&Path> {
        self.files.iter().map(|f| f.path.as_path()).collect()
    }

    /// The MCAP header's library string of the first file (who wrote it).
    pub fn library(&self) -> &str {
        &self.library
    }

    /// The bag directory's `metadata.yaml`, when it had one.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// In recover mode, what was recovered from each file.
    pub fn recovery(&self) -> Option<&RecoveryReport> {
        self.recovery.as_ref()
    }

    /// Every message, in log-time order (ties in file order).
    pub fn messages(&self) -> Messages<'_> {
        Messages::new(self, None)
    }

    /// The messages of the named topics, in log-time order; a name the bag does not
    /// have is a [`BagError::MissingTopic`].
    pub fn messages_on<S: AsRef<str>>(&self, topics: &[S]) -> Result<Messages<'_>, BagError> {
        let mut selected = vec![false; self.topics.len()];
        for name in topics {
            let name = name.as_ref();
            let i = self
                .topics
                .iter()
                .position(|t| t.name == name)
                .ok_or_else(|| BagError::MissingTopic {
                    name: name.to_string(),
                    available: self.topics.iter().map(|t| t.name.clone()).collect(),
                })?;
            selected[i] = true;
        }
        Ok(Messages::new(self, Some(selected)))
    }

    pub(crate) fn block_source(&self, r: BlockRef) -> &BlockSource {
        &self.files[r.file].blocks[r.block].source
    }
}

/// Validates one channel as rosbag2's and describes its topic.
fn topic_of(
    f: &OpenedFile,
    ch: &mcap::records::Channel,
    dir_metadata: Option<&BagMetadata>,
) -> Result<TopicSummary, BagError> {
    let foreign =
        |what: &'static str, found: String, expected: &'static str| BagError::ForeignEncoding {
            path: f.path.clone(),
            topic: ch.topic.clone(),
            what,
            found,
            expected,
        };
    if ch.message_encoding != "cdr" {
        return Err(foreign("message", ch.message_encoding.clone(), "\"cdr\""));
    }
    let schema = f
        .schemas
        .get(&ch.schema_id)
        .filter(|_| ch.schema_id != 0)
        .ok_or_else(|| foreign("schema", "(no schema)".into(), "\"ros2msg\" or \"ros2idl\""))?;
    if schema.encoding != "ros2msg" && schema.encoding != "ros2idl" {
        return Err(foreign(
            "schema",
            schema.encoding.clone(),
            "\"ros2msg\" or \"ros2idl\"",
        ));
    }
    let fallback = dir_metadata
        .into_iter()
        .chain(f.rosbag2_metadata.as_ref())
        .flat_map(|m| m.topics.iter())
        .find(|t| t.name == ch.topic);
    let qos = match ch.metadata.get("offered_qos_profiles") {
        Some(q) => q.clone(),
        None => fallback
            .map(|t| qos_list_to_yaml(&t.offered_qos_profiles))
            .unwrap_or_default(),
    };
    let type_hash = match ch.metadata.get("topic_type_hash").filter(|h| !h.is_empty()) {
        Some(h) => h.clone(),
        None => fallback
            .map(|t| t.type_description_hash.clone())
            .unwrap_or_default(),
    };
    Ok(TopicSummary {
        name: ch.topic.clone(),
        type_name: schema.name.clone(),
        schema_encoding: schema.encoding.clone(),
        schema_text: String::from_utf8_lossy(&schema.data).into_owned(),
        offered_qos_profiles: qos,
        type_hash,
        message_count: 0,
    })
}
