//! Time-ordered iteration over the messages of a [`BagReader`].
//!
//! Blocks (chunks) are visited by their earliest log time; a block is
//! decoded only when its start time is not after the earliest pending
//! message, so at most a few chunks are held in memory at once while the
//! output stays in log-time order even when chunks overlap in time.

use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::sync::Arc;

use mcap::records::op;

use crate::error::BagError;
use crate::mcap_file::{chunk_error, BlockSource};
use crate::reader::BagReader;
use crate::scan::{decode_chunk, RawMsg, RECORD_PREFIX};

/// One message read from a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagMessage {
    /// Topic name.
    pub topic: Arc<str>,
    /// Receive time [ns].
    pub log_time_ns: u64,
    /// Send time [ns].
    pub publish_time_ns: u64,
    /// Sequence number the writer gave it (0 when the writer gives none).
    pub sequence: u32,
    /// Serialized CDR message, including the 4-byte encapsulation header.
    pub data: Vec<u8>,
}

struct Pending {
    log_time: u64,
    order: u64,
    topic: usize,
    publish_time: u64,
    sequence: u32,
    data: Vec<u8>,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> Ordering {
        (self.log_time, self.order).cmp(&(other.log_time, other.order))
    }
}

/// Iterator over a bag's messages in log-time order; see [`BagReader::messages`].
///
/// Yields `Err` once (then ends) when a chunk turns out to be corrupt; no message of
/// a corrupt chunk is ever yielded.
pub struct Messages<'a> {
    reader: &'a BagReader,
    selected: Option<Vec<bool>>,
    next_block: usize,
    heap: BinaryHeap<Reverse<Pending>>,
    order: u64,
    done: bool,
}

impl<'a> Messages<'a> {
    pub(crate) fn new(reader: &'a BagReader, selected: Option<Vec<bool>>) -> Self {
        Messages {
            reader,
            selected,
            next_block: 0,
            heap: BinaryHeap::new(),
            order: 0,
            done: false,
        }
    }

    fn wanted(&self, topic: usize) -> bool {
        self.selected
            .as_ref()
            .is_none_or(|s| s.get(topic).copied().unwrap_or(false))
    }

    fn push(&mut self, topic: usize, m: &RawMsg, data: Vec<u8>) {
        self.order += 1;
        self.heap.push(Reverse(Pending {
            log_time: m.log_time,
            order: self.order,
            topic,
            publish_time: m.publish_time,
            sequence: m.sequence,
            data,
        }));
    }

    fn load(&mut self, index: usize) -> Result<(), BagError> {
        let reader: &'a BagReader = self.reader;
        let r = reader.order[index];
        let file = &reader.files[r.file];
        let block = &file.blocks[r.block];
        if let (Some(sel), Some(chs)) = (&self.selected, &block.channels) {
            let any = chs.iter().any(|c| {
                file.channel_topic
                    .get(c)
                    .is_some_and(|t| sel.get(*t).copied().unwrap_or(false))
            });
            if !any {
                return Ok(());
            }
        }
        let unknown_channel = |id: u16, offset: usize| BagError::Corrupt {
            path: file.path.clone(),
            offset: offset as u64,
            reason: format!("a message refers to channel {id}, which the file does not define"),
        };
        match reader.block_source(r) {
            BlockSource::Chunk { start, end } => {
                let (start, end) = (*start, *end);
                let record = file.data.get(start..end).filter(|d| d[0] == op::CHUNK);
                let Some(record) = record else {
                    return Err(BagError::CorruptChunk {
                        path: file.path.clone(),
                        offset: start as u64,
                        reason: "the chunk index does not point at a chunk".into(),
                    });
                };
                let chunk = decode_chunk(&record[RECORD_PREFIX..])
                    .map_err(|f| chunk_error(&file.path, start as u64, f))?;
                for mut m in chunk.messages {
                    let topic = *file
                        .channel_topic
                        .get(&m.channel_id)
                        .ok_or_else(|| unknown_channel(m.channel_id, start))?;
                    if self.wanted(topic) {
                        let data = std::mem::take(&mut m.data);
                        self.push(topic, &m, data);
                    }
                }
            }
            BlockSource::Loaded(block) => {
                for m in &block.messages {
                    let topic = *file
                        .channel_topic
                        .get(&m.channel_id)
                        .ok_or_else(|| unknown_channel(m.channel_id, 0))?;
                    if self.wanted(topic) {
                        self.push(topic, m, m.data.clone());
                    }
                }
            }
        }
        Ok(())
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        loop {
            let load = match (self.heap.peek(), self.reader.order.get(self.next_block)) {
                (_, None) => false,
                (None, Some(_)) => true,
                (Some(Reverse(top)), Some(b)) => b.start_time <= top.log_time,
            };
            if !load {
                break;
            }
            let index = self.next_block;
            self.next_block += 1;
            if let Err(e) = self.load(index) {
                self.done = true;
                self.heap.clear();
                return Some(Err(e));
            }
        }
        let Reverse(p) = self.heap.pop()?;
        Some(Ok(BagMessage {
            topic: self.reader.topic_names[p.topic].clone(),
            log_time_ns: p.log_time,
            publish_time_ns: p.publish_time,
            sequence: p.sequence,
            data: p.data,
        }))
    }
}
