//! Opening one MCAP file: magic, header and profile checks, then either its
//! summary (finished files) or a linear scan (files without a usable summary,
//! and recover mode).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use mcap::records::{op, Channel, Record};

use crate::error::{BagError, TruncationInfo};
use crate::metadata::BagMetadata;
use crate::scan::{
    frame_at, scan, ChunkFault, FrameAt, LoadedBlock, ScanError, ScanMode, ScanOutcome, SchemaRec,
    MAGIC, RECORD_PREFIX,
};

/// What a reader got out of one file in recover mode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileRecovery {
    /// The file.
    pub path: PathBuf,
    /// Its size [bytes].
    pub file_len: u64,
    /// Whether it was finished (footer and end magic present).
    pub finished: bool,
    /// Offset just past the last complete record [bytes].
    pub valid_until: u64,
    /// Bytes after the last complete record (0 for a finished file) [bytes].
    pub tail_bytes: u64,
    /// What the tail is (or how the file ends).
    pub tail: String,
    /// Chunks read whole and intact.
    pub complete_chunks: u64,
    /// Complete chunks that failed their CRC or did not decode: (offset [bytes], reason).
    pub corrupt_chunks: Vec<(u64, String)>,
    /// Messages recovered.
    pub messages: u64,
    /// Messages dropped because no Channel record preceded them.
    pub orphan_messages: u64,
}

/// Where the messages of a block are.
pub(crate) enum BlockSource {
    /// A chunk record of the file, decoded on demand: offsets of the record [bytes].
    Chunk { start: usize, end: usize },
    /// Already decoded.
    Loaded(LoadedBlock),
}

/// A group of messages (a chunk, usually) with the earliest log time in it [ns].
pub(crate) struct FileBlock {
    pub start_time: u64,
    /// Channels with messages in it, when the index says so.
    pub channels: Option<Vec<u16>>,
    pub source: BlockSource,
}

/// One opened MCAP file.
pub(crate) struct OpenedFile {
    pub path: PathBuf,
    /// The file's bytes (kept only when chunks are decoded on demand).
    pub data: Vec<u8>,
    pub library: String,
    pub schemas: BTreeMap<u16, SchemaRec>,
    pub channels: BTreeMap<u16, Channel>,
    pub counts: BTreeMap<u16, u64>,
    pub bounds: Option<(u64, u64)>,
    pub blocks: Vec<FileBlock>,
    pub rosbag2_metadata: Option<BagMetadata>,
    pub recovery: Option<FileRecovery>,
}

/// Opens `path`; in `recover` mode by a lenient linear scan that accepts unfinished files.
pub(crate) fn open_file(path: &Path, recover: bool) -> Result<OpenedFile, BagError> {
    let data = std::fs::read(path).map_err(|e| BagError::io(path, e))?;
    if data.len() < MAGIC.len() || !data.starts_with(MAGIC) {
        if MAGIC.starts_with(&data) {
            return cut_before_header(path, &data, recover);
        }
        return Err(BagError::NotMcap {
            path: path.to_path_buf(),
            found: data.iter().take(8).copied().collect(),
        });
    }
    let header = match frame_at(&data, MAGIC.len()) {
        FrameAt::Frame(f) if f.op == op::HEADER => f,
        FrameAt::Frame(f) => {
            return Err(corrupt(
                path,
                f.start,
                format!(
                    "the first record is a {}, not a Header",
                    crate::scan::op_name(f.op)
                ),
            ))
        }
        FrameAt::End | FrameAt::Incomplete { .. } => {
            return cut_before_header(path, &data, recover)
        }
    };
    let library = match mcap::read::parse_record(op::HEADER, &data[header.body_start..header.end]) {
        Ok(Record::Header(h)) if h.profile == "ros2" => h.library,
        Ok(Record::Header(h)) => {
            return Err(BagError::ForeignProfile {
                path: path.to_path_buf(),
                profile: h.profile,
            })
        }
        _ => {
            return Err(corrupt(
                path,
                header.start,
                "unparsable Header record".into(),
            ))
        }
    };
    let finished = has_footer(&data, header.end);
    if recover {
        let outcome =
            scan(&data, header.end, ScanMode::Recover).map_err(|e| scan_error(path, e))?;
        let file_len = data.len() as u64;
        let mut file = from_scan(path, library, outcome, finished, file_len);
        if let Some(r) = file.recovery.as_mut() {
            r.messages = file.counts.values().sum();
        }
        return Ok(file);
    }
    if !finished {
        return Err(truncated(path, &data));
    }
    let summary = mcap::read::Summary::read(&data)
        .map_err(|e| corrupt(path, 0, format!("unreadable summary section: {e}")))?;
    match summary {
        Some(s) if summary_is_usable(&s) => from_summary(path, library, data, s),
        _ => {
            let outcome =
                scan(&data, header.end, ScanMode::Strict).map_err(|e| scan_error(path, e))?;
            Ok(from_scan(path, library, outcome, true, data.len() as u64))
        }
    }
}

/// Whether the file ends with a Footer record and the end magic.
fn has_footer(data: &[u8], header_end: usize) -> bool {
    const FOOTER_BODY: usize = 8 + 8 + 4;
    let footer_len = RECORD_PREFIX + FOOTER_BODY;
    if data.len() < header_end + footer_len + MAGIC.len() || !data.ends_with(MAGIC) {
        return false;
    }
    let at = data.len() - MAGIC.len() - footer_len;
    let mut len = [0u8; 8];
    len.copy_from_slice(&data[at + 1..at + RECORD_PREFIX]);
    data[at] == op::FOOTER && u64::from_le_bytes(len) == FOOTER_BODY as u64
}

/// A summary is used when it lists the channels and indexes every chunk.
fn summary_is_usable(s: &mcap::read::Summary) -> bool {
    let Some(stats) = &s.stats else {
        return false;
    };
    s.channels.len() as u64 >= u64::from(stats.channel_count)
        && s.chunk_indexes.len() as u64 == u64::from(stats.chunk_count)
        && (stats.message_count == 0 || !s.chunk_indexes.is_empty())
}

fn from_summary(
    path: &Path,
    library: String,
    data: Vec<u8>,
    s: mcap::read::Summary,
) -> Result<OpenedFile, BagError> {
    let schemas = s
        .schemas
        .iter()
        .map(|(id, sc)| {
            let rec = SchemaRec {
                name: sc.name.clone(),
                encoding: sc.encoding.clone(),
                data: sc.data.to_vec(),
            };
            (*id, rec)
        })
        .collect();
    let channels = s
        .channels
        .iter()
        .map(|(id, c)| {
            let rec = Channel {
                id: *id,
                schema_id: c.schema.as_ref().map(|sc| sc.id).unwrap_or(0),
                topic: c.topic.clone(),
                message_encoding: c.message_encoding.clone(),
                metadata: c.metadata.clone(),
            };
            (*id, rec)
        })
        .collect();
    let stats = s.stats.clone().unwrap_or_default();
    let bounds =
        (stats.message_count > 0).then_some((stats.message_start_time, stats.message_end_time));
    let mut blocks = Vec::with_capacity(s.chunk_indexes.len());
    for ci in &s.chunk_indexes {
        let start = usize::try_from(ci.chunk_start_offset).unwrap_or(usize::MAX);
        let end = start.saturating_add(usize::try_from(ci.chunk_length).unwrap_or(usize::MAX));
        if end > data.len() || end < start + RECORD_PREFIX || data[start] != op::CHUNK {
            return Err(corrupt(
                path,
                start,
                "a chunk index points outside the file or not at a chunk".into(),
            ));
        }
        blocks.push(FileBlock {
            start_time: ci.message_start_time,
            channels: (!ci.message_index_offsets.is_empty())
                .then(|| ci.message_index_offsets.keys().copied().collect()),
            source: BlockSource::Chunk { start, end },
        });
    }
    let rosbag2_metadata = s
        .metadata_indexes
        .iter()
        .rev()
        .filter(|m| m.name == "rosbag2")
        .filter_map(|m| mcap::read::metadata(&data, m).ok())
        .filter_map(|m| m.metadata.get("serialized_metadata").cloned())
        .find_map(|text| BagMetadata::parse(&text).ok());
    Ok(OpenedFile {
        path: path.to_path_buf(),
        data,
        library,
        schemas,
        channels,
        counts: stats.channel_message_counts,
        bounds,
        blocks,
        rosbag2_metadata,
        recovery: None,
    })
}

fn from_scan(
    path: &Path,
    library: String,
    outcome: ScanOutcome,
    finished: bool,
    file_len: u64,
) -> OpenedFile {
    let mut counts: BTreeMap<u16, u64> = BTreeMap::new();
    let mut bounds: Option<(u64, u64)> = None;
    let mut blocks = Vec::with_capacity(outcome.blocks.len());
    for block in outcome.blocks {
        let Some(start_time) = block.messages.iter().map(|m| m.log_time).min() else {
            continue;
        };
        for m in &block.messages {
            *counts.entry(m.channel_id).or_default() += 1;
            bounds = Some(match bounds {
                None => (m.log_time, m.log_time),
                Some((lo, hi)) => (lo.min(m.log_time), hi.max(m.log_time)),
            });
        }
        blocks.push(FileBlock {
            start_time,
            channels: None,
            source: BlockSource::Loaded(block),
        });
    }
    let recovery = FileRecovery {
        path: path.to_path_buf(),
        file_len,
        finished,
        valid_until: outcome.valid_until as u64,
        tail_bytes: if finished {
            0
        } else {
            file_len - outcome.valid_until as u64
        },
        tail: outcome.tail,
        complete_chunks: outcome.complete_chunks,
        corrupt_chunks: outcome.corrupt_chunks,
        messages: 0,
        orphan_messages: outcome.orphan_messages,
    };
    OpenedFile {
        path: path.to_path_buf(),
        data: Vec::new(),
        library,
        schemas: outcome.schemas,
        channels: outcome.channels,
        counts,
        bounds,
        blocks,
        rosbag2_metadata: outcome
            .rosbag2_metadata
            .and_then(|t| BagMetadata::parse(&t).ok()),
        recovery: Some(recovery),
    }
}

/// A file cut before the end of its header: a truncation error, or in recover mode an
/// empty file (nothing to recover).
fn cut_before_header(path: &Path, data: &[u8], recover: bool) -> Result<OpenedFile, BagError> {
    let err = truncated(path, data);
    if !recover {
        return Err(err);
    }
    let BagError::Truncated { info, .. } = err else {
        return Err(err);
    };
    Ok(OpenedFile {
        path: path.to_path_buf(),
        data: Vec::new(),
        library: String::new(),
        schemas: BTreeMap::new(),
        channels: BTreeMap::new(),
        counts: BTreeMap::new(),
        bounds: None,
        blocks: Vec::new(),
        rosbag2_metadata: None,
        recovery: Some(FileRecovery {
            path: path.to_path_buf(),
            file_len: info.file_len,
            finished: false,
            valid_until: info.valid_until,
            tail_bytes: info.tail_bytes,
            tail: info.tail,
            complete_chunks: 0,
            corrupt_chunks: Vec::new(),
            messages: 0,
            orphan_messages: 0,
        }),
    })
}

/// The error for a file that was never finished, saying where it ends.
fn truncated(path: &Path, data: &[u8]) -> BagError {
    let file_len = data.len() as u64;
    let info = if data.len() < MAGIC.len() {
        TruncationInfo {
            file_len,
            valid_until: 0,
            tail_bytes: file_len,
            tail: if data.is_empty() {
                "nothing: the file is empty".into()
            } else {
                format!("the start magic, cut after {} of 8 bytes", data.len())
            },
            complete_chunks: 0,
        }
    } else {
        match scan(data, MAGIC.len(), ScanMode::Framing) {
            Ok(o) => TruncationInfo {
                file_len,
                valid_until: o.valid_until as u64,
                tail_bytes: file_len - o.valid_until as u64,
                tail: o.tail,
                complete_chunks: o.complete_chunks,
            },
            Err(_) => TruncationInfo {
                file_len,
                valid_until: MAGIC.len() as u64,
                tail_bytes: file_len - MAGIC.len() as u64,
                tail: "unreadable records".into(),
                complete_chunks: 0,
            },
        }
    };
    BagError::Truncated {
        path: path.to_path_buf(),
        info,
    }
}

fn corrupt(path: &Path, offset: usize, reason: String) -> BagError {
    BagError::Corrupt {
        path: path.to_path_buf(),
        offset: offset as u64,
        reason,
    }
}

/// Maps a chunk decoding problem to the reader's error.
pub(crate) fn chunk_error(path: &Path, offset: u64, fault: ChunkFault) -> BagError {
    match fault {
        ChunkFault::Unsupported(reason) => BagError::Unsupported {
            path: path.to_path_buf(),
            reason,
        },
        ChunkFault::Corrupt(reason) => BagError::CorruptChunk {
            path: path.to_path_buf(),
            offset,
            reason,
        },
    }
}

fn scan_error(path: &Path, e: ScanError) -> BagError {
    match e {
        ScanError::Chunk { offset, fault } => chunk_error(path, offset, fault),
        ScanError::Structure { offset, reason } => BagError::Corrupt {
            path: path.to_path_buf(),
            offset,
            reason,
        },
    }
}
