//! Linear scanning of an MCAP file record by record, without its summary.
//!
//! Used to read finished files that have no usable summary, to salvage the
//! complete chunks of a file that was never finished (recover mode), and to
//! say where a truncated file ends.

use std::borrow::Cow;
use std::collections::BTreeMap;

use mcap::records::{op, Channel, ChunkHeader, Record};

/// The MCAP magic bytes (start and end of a file).
pub(crate) const MAGIC: &[u8] = mcap::MAGIC;

/// Largest decompressed chunk this reader accepts [bytes]; a larger claim is corruption.
const MAX_CHUNK_UNCOMPRESSED: u64 = 1 << 31;

/// Opcode (1 byte) plus record length (8 bytes).
pub(crate) const RECORD_PREFIX: usize = 9;

/// A complete top-level record.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    pub op: u8,
    pub start: usize,
    pub body_start: usize,
    pub end: usize,
}

/// What is at a given offset of the file.
pub(crate) enum FrameAt {
    Frame(Frame),
    End,
    /// An incomplete record starting at `start`, described by `desc`.
    Incomplete {
        start: usize,
        desc: String,
    },
}

/// Reads the record framing at `pos`.
pub(crate) fn frame_at(data: &[u8], pos: usize) -> FrameAt {
    if pos >= data.len() {
        return FrameAt::End;
    }
    let avail = data.len() - pos;
    if avail < RECORD_PREFIX {
        let desc = if MAGIC.starts_with(&data[pos..]) {
            format!("the end magic, cut after {avail} of 8 bytes")
        } else {
            format!("a record whose opcode and length are cut after {avail} of 9 bytes")
        };
        return FrameAt::Incomplete { start: pos, desc };
    }
    let op = data[pos];
    let mut len_bytes = [0u8; 8];
    len_bytes.copy_from_slice(&data[pos + 1..pos + RECORD_PREFIX]);
    let len = u64::from_le_bytes(len_bytes);
    let body_start = pos + RECORD_PREFIX;
    let present = (data.len() - body_start) as u64;
    if len > present {
        let desc = format!(
            "an incomplete {} record (claims {len} bytes, {present} present)",
            op_name(op)
        );
        return FrameAt::Incomplete { start: pos, desc };
    }
    FrameAt::Frame(Frame {
        op,
        start: pos,
        body_start,
        end: body_start + len as usize,
    })
}

/// A readable name for an MCAP opcode.
pub(crate) fn op_name(opcode: u8) -> String {
    let name = match opcode {
        op::HEADER => "Header",
        op::FOOTER => "Footer",
        op::SCHEMA => "Schema",
        op::CHANNEL => "Channel",
        op::MESSAGE => "Message",
        op::CHUNK => "Chunk",
        op::MESSAGE_INDEX => "MessageIndex",
        op::CHUNK_INDEX => "ChunkIndex",
        op::ATTACHMENT => "Attachment",
        op::ATTACHMENT_INDEX => "AttachmentIndex",
        op::STATISTICS => "Statistics",
        op::METADATA => "Metadata",
        op::METADATA_INDEX => "MetadataIndex",
        op::SUMMARY_OFFSET => "SummaryOffset",
        op::DATA_END => "DataEnd",
        other => return format!("opcode-0x{other:02x}"),
    };
    name.to_string()
}

/// A message as stored: the channel it belongs to, its header fields and CDR payload.
#[derive(Debug, Clone)]
pub(crate) struct RawMsg {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

/// A schema record.
#[derive(Debug, Clone)]
pub(crate) struct SchemaRec {
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// The content of a chunk.
#[derive(Debug, Default)]
pub(crate) struct DecodedChunk {
    pub schemas: Vec<(u16, SchemaRec)>,
    pub channels: Vec<Channel>,
    pub messages: Vec<RawMsg>,
}

/// Why a chunk could not be decoded.
#[derive(Debug)]
pub(crate) enum ChunkFault {
    /// A compression this build cannot decode.
    Unsupported(String),
    /// Bad CRC, bad sizes, undecodable or unparsable content.
    Corrupt(String),
}

/// Decodes a Chunk record's body: checks its sizes, decompresses it, verifies its CRC
/// (when the writer stored one) and parses every record in it. Nothing is returned
/// unless the whole chunk is good.
///
/// Decompression and record framing are done here rather than by the `mcap` crate's
/// chunk reader, whose buffers follow the lengths claimed by the data: a corrupt
/// length inside a chunk made it try to allocate petabytes (an abort, not an error).
pub(crate) fn decode_chunk(body: &[u8]) -> Result<DecodedChunk, ChunkFault> {
    let (header, data) = match mcap::read::parse_record(op::CHUNK, body) {
        Ok(Record::Chunk { header, data }) => (header, data),
        Ok(_) => return Err(ChunkFault::Corrupt("not a chunk record".into())),
        Err(e) => return Err(ChunkFault::Corrupt(format!("unparsable chunk header: {e}"))),
    };
    check_chunk_header(&header, data.len())?;
    let size = header.uncompressed_size as usize;
    let records: Cow<'_, [u8]> = if header.compression.is_empty() {
        data
    } else {
        let out = zstd::bulk::decompress(&data, size)
            .map_err(|e| ChunkFault::Corrupt(format!("zstd decompression failed: {e}")))?;
        if out.len() != size {
            return Err(ChunkFault::Corrupt(format!(
                "chunk decompresses to {} bytes, its header says {size}",
                out.len()
            )));
        }
        Cow::Owned(out)
    };
    if header.uncompressed_crc != 0 {
        let crc = crc32fast::hash(&records);
        if crc != header.uncompressed_crc {
            return Err(ChunkFault::Corrupt(format!(
                "CRC mismatch: stored {:08x}, computed {crc:08x}",
                header.uncompressed_crc
            )));
        }
    }
    let mut out = DecodedChunk::default();
    let mut pos = 0;
    while pos < records.len() {
        let frame = match frame_at(&records, pos) {
            FrameAt::Frame(f) => f,
            FrameAt::End => break,
            FrameAt::Incomplete { start, desc } => {
                return Err(ChunkFault::Corrupt(format!(
                    "{desc} at byte {start} of the decompressed chunk"
                )))
            }
        };
        pos = frame.end;
        if !matches!(frame.op, op::SCHEMA | op::CHANNEL | op::MESSAGE) {
            continue;
        }
        let record = mcap::read::parse_record(frame.op, &records[frame.body_start..frame.end])
            .map_err(|e| {
                ChunkFault::Corrupt(format!("unparsable {} record: {e}", op_name(frame.op)))
            })?;
        match record {
            Record::Schema { header, data } => out.schemas.push((
                header.id,
                SchemaRec {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
            )),
            Record::Channel(c) => out.channels.push(c),
            Record::Message { header, data } => out.messages.push(RawMsg {
                channel_id: header.channel_id,
                sequence: header.sequence,
                log_time: header.log_time,
                publish_time: header.publish_time,
                data: data.into_owned(),
            }),
            _ => {}
        }
    }
    Ok(out)
}

fn check_chunk_header(h: &ChunkHeader, data_len: usize) -> Result<(), ChunkFault> {
    match h.compression.as_str() {
        "" | "zstd" => {}
        other => {
            return Err(ChunkFault::Unsupported(format!(
                "chunk compression {other:?} is not supported (only none and zstd)"
            )))
        }
    }
    if h.compressed_size != data_len as u64 {
        return Err(ChunkFault::Corrupt(format!(
            "chunk claims {} compressed bytes but holds {data_len}",
            h.compressed_size
        )));
    }
    if h.uncompressed_size > MAX_CHUNK_UNCOMPRESSED {
        return Err(ChunkFault::Corrupt(format!(
            "chunk claims an implausible {} uncompressed bytes",
            h.uncompressed_size
        )));
    }
    if h.compression.is_empty() && h.uncompressed_size != h.compressed_size {
        return Err(ChunkFault::Corrupt(format!(
            "uncompressed chunk claims {} bytes but holds {}",
            h.uncompressed_size, h.compressed_size
        )));
    }
    Ok(())
}

/// How strictly [`scan`] treats problems.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ScanMode {
    /// Only walk the framing (to describe a truncated file); decode nothing.
    Framing,
    /// A finished file: any problem is an error.
    Strict,
    /// Salvage: stop at the first incomplete record, skip chunks that fail to decode.
    Recover,
}

/// A group of messages that are pushed into the time-ordered merge together.
#[derive(Debug, Default)]
pub(crate) struct LoadedBlock {
    pub messages: Vec<RawMsg>,
}

/// A problem that ends a strict scan.
#[derive(Debug)]
pub(crate) enum ScanError {
    Chunk { offset: u64, fault: ChunkFault },
    Structure { offset: u64, reason: String },
}

/// What a linear scan found.
#[derive(Debug, Default)]
pub(crate) struct ScanOutcome {
    pub schemas: BTreeMap<u16, SchemaRec>,
    pub channels: BTreeMap<u16, Channel>,
    pub blocks: Vec<LoadedBlock>,
    /// `serialized_metadata` of the last `rosbag2` metadata record.
    pub rosbag2_metadata: Option<String>,
    /// Offset just past the last complete top-level record.
    pub valid_until: usize,
    /// Description of what follows `valid_until` (or how the file ends).
    pub tail: String,
    /// Whether the data section ended with a DataEnd record.
    pub data_end_seen: bool,
    pub complete_chunks: u64,
    pub corrupt_chunks: Vec<(u64, String)>,
    /// Messages on a channel that no Channel record defined before them.
    pub orphan_messages: u64,
}

/// Walks the top-level records from just after the magic and header.
pub(crate) fn scan(data: &[u8], start: usize, mode: ScanMode) -> Result<ScanOutcome, ScanError> {
    let mut out = ScanOutcome {
        valid_until: start,
        ..ScanOutcome::default()
    };
    let mut loose = LoadedBlock::default();
    let mut pos = start;
    loop {
        let frame = match frame_at(data, pos) {
            FrameAt::Frame(f) => f,
            FrameAt::End => {
                out.tail = if out.data_end_seen {
                    "the file ends after its summary, without the footer and end magic".into()
                } else {
                    "the file ends there, at a record boundary, with no DataEnd, summary or footer"
                        .into()
                };
                break;
            }
            FrameAt::Incomplete { start, desc } => {
                if mode == ScanMode::Strict && !out.data_end_seen {
                    return Err(ScanError::Structure {
                        offset: start as u64,
                        reason: desc,
                    });
                }
                out.tail = desc;
                break;
            }
        };
        pos = frame.end;
        out.valid_until = frame.end;
        if out.data_end_seen || mode == ScanMode::Framing {
            match frame.op {
                op::CHUNK if !out.data_end_seen => out.complete_chunks += 1,
                op::DATA_END => out.data_end_seen = true,
                _ => {}
            }
            if frame.op == op::FOOTER && mode != ScanMode::Framing {
                out.tail = "the footer".into();
                break;
            }
            continue;
        }
        let body = &data[frame.body_start..frame.end];
        let offset = frame.start as u64;
        match frame.op {
            op::DATA_END => out.data_end_seen = true,
            op::FOOTER => {
                out.tail = "the footer".into();
                break;
            }
            op::CHUNK => match decode_chunk(body) {
                Ok(chunk) => {
                    out.complete_chunks += 1;
                    for (id, s) in chunk.schemas {
                        out.schemas.insert(id, s);
                    }
                    for c in chunk.channels {
                        out.channels.insert(c.id, c);
                    }
                    let (known, orphans): (Vec<RawMsg>, Vec<RawMsg>) = chunk
                        .messages
                        .into_iter()
                        .partition(|m| out.channels.contains_key(&m.channel_id));
                    out.orphan_messages += orphans.len() as u64;
                    out.blocks.push(LoadedBlock { messages: known });
                }
                Err(fault) => match mode {
                    ScanMode::Recover => {
                        let reason = match fault {
                            ChunkFault::Unsupported(r) | ChunkFault::Corrupt(r) => r,
                        };
                        out.corrupt_chunks.push((offset, reason));
                    }
                    _ => return Err(ScanError::Chunk { offset, fault }),
                },
            },
            op::SCHEMA | op::CHANNEL | op::MESSAGE | op::METADATA => {
                match (mcap::read::parse_record(frame.op, body), mode) {
                    (Ok(record), _) => absorb(record, &mut out, &mut loose),
                    (Err(_), ScanMode::Recover) => {}
                    (Err(e), _) => {
                        return Err(ScanError::Structure {
                            offset,
                            reason: format!("unparsable {} record: {e}", op_name(frame.op)),
                        })
                    }
                }
            }
            _ => {}
        }
    }
    if !loose.messages.is_empty() {
        out.blocks.push(loose);
    }
    Ok(out)
}

fn absorb(record: Record<'_>, out: &mut ScanOutcome, loose: &mut LoadedBlock) {
    match record {
        Record::Schema { header, data } => {
            out.schemas.insert(
                header.id,
                SchemaRec {
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
            );
        }
        Record::Channel(c) => {
            out.channels.insert(c.id, c);
        }
        Record::Message { header, data } => {
            if out.channels.contains_key(&header.channel_id) {
                loose.messages.push(RawMsg {
                    channel_id: header.channel_id,
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data: data.into_owned(),
                });
            } else {
                out.orphan_messages += 1;
            }
        }
        Record::Metadata(m) if m.name == "rosbag2" => {
            if let Some(text) = m.metadata.get("serialized_metadata") {
                out.rosbag2_metadata = Some(text.clone());
            }
        }
        _ => {}
    }
}
