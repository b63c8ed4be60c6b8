//! [`repair`]: turns what recover mode salvages from an unfinished bag into a new,
//! finished bag (summary, indexes, `metadata.yaml`) that any rosbag2 tool reads.

use std::collections::HashMap;
use std::path::Path;

use crate::error::BagError;
use crate::reader::{BagReader, RecoveryReport};
use crate::writer::{BagSummary, BagWriter, WriterOptions};

/// Reads `src` (a bag directory or `.mcap` file, finished or not) with
/// [`BagReader::recover`] and writes every recovered message, in log-time order with
/// its log and publish times, into the new bag directory `dst`. Topics keep their
/// type, schema, type hash and first offered QoS profile; sequence numbers restart at 1.
pub fn repair(
    src: impl AsRef<Path>,
    dst: impl AsRef<Path>,
    opts: WriterOptions,
) -> Result<(BagSummary, RecoveryReport), BagError> {
    let reader = BagReader::recover(src)?;
    let mut writer = BagWriter::create(dst.as_ref(), opts)?;
    let mut ids = HashMap::new();
    for t in reader.topics() {
        ids.insert(t.name.clone(), writer.add_topic(t.to_topic_info())?);
    }
    for m in reader.messages() {
        let m = m?;
        let id = ids
            .get(&*m.topic)
            .copied()
            .ok_or_else(|| BagError::MissingTopic {
                name: m.topic.to_string(),
                available: ids.keys().cloned().collect(),
            })?;
        writer.write(id, m.log_time_ns, m.publish_time_ns, &m.data)?;
    }
    let summary = writer.finish()?;
    let report = reader
        .recovery()
        .cloned()
        .unwrap_or(RecoveryReport { files: Vec::new() });
    Ok((summary, report))
}
