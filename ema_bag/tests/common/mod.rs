//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use ema_bag::{BagMessage, BagWriter, QosProfile, TopicId, TopicInfo, WriterOptions};

/// A fresh directory under the system temp dir, removed on drop.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        static N: AtomicU64 = AtomicU64::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let p = std::env::temp_dir().join(format!("ema_bag_test_{}_{tag}_{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }

    pub fn join(&self, p: &str) -> PathBuf {
        self.0.join(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

pub const FLOAT64_HASH: &str =
    "RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a";

pub fn float64_topic(name: &str, qos: QosProfile) -> TopicInfo {
    TopicInfo {
        name: name.into(),
        type_name: "std_msgs/msg/Float64".into(),
        schema_text: "float64 data\n".into(),
        type_hash: FLOAT64_HASH.into(),
        qos,
    }
}

pub fn string_topic(name: &str) -> TopicInfo {
    TopicInfo {
        name: name.into(),
        type_name: "std_msgs/msg/String".into(),
        schema_text: "string data\n".into(),
        type_hash: String::new(),
        qos: QosProfile::best_effort(1).transient_local(),
    }
}

/// CDR of a std_msgs/msg/Float64.
pub fn float64_cdr(v: f64) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend_from_slice(&v.to_le_bytes());
    b
}

/// CDR of a std_msgs/msg/String.
pub fn string_cdr(s: &str) -> Vec<u8> {
    let mut b = vec![0, 1, 0, 0];
    b.extend_from_slice(&(s.len() as u32 + 1).to_le_bytes());
    b.extend_from_slice(s.as_bytes());
    b.push(0);
    b
}

/// A message as the tests expect to read it back.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expected {
    pub topic: String,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    pub data: Vec<u8>,
}

impl Expected {
    pub fn of(m: &BagMessage) -> Self {
        Expected {
            topic: m.topic.to_string(),
            log_time_ns: m.log_time_ns,
            publish_time_ns: m.publish_time_ns,
            data: m.data.clone(),
        }
    }
}

pub const T0: u64 = 1_700_000_000_000_000_000;

/// Writes `n` messages per topic on /a (Float64), /b (Float64) and /c (String),
/// `period_ns` apart, into `dir`; returns the writer (not finished) and what it wrote.
pub fn write_three_topics(
    dir: &Path,
    opts: WriterOptions,
    n: u64,
    period_ns: u64,
) -> (BagWriter, Vec<Expected>, [TopicId; 3]) {
    let mut w = BagWriter::create(dir, opts).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::reliable(10)))
        .unwrap();
    let b = w
        .add_topic(float64_topic("/b", QosProfile::best_effort(3)))
        .unwrap();
    let c = w.add_topic(string_topic("/c")).unwrap();
    let mut expected = Vec::new();
    for i in 0..n {
        let t = T0 + i * period_ns;
        let items = [
            ("/a", a, t, float64_cdr(i as f64 * 0.25)),
            ("/b", b, t, float64_cdr(-(i as f64))),
            ("/c", c, t + period_ns / 2, string_cdr(&format!("msg {i}"))),
        ];
        for (name, id, time, data) in items {
            w.write(id, time, time - 7, &data).unwrap();
            expected.push(Expected {
                topic: name.into(),
                log_time_ns: time,
                publish_time_ns: time - 7,
                data,
            });
        }
    }
    (w, expected, [a, b, c])
}

/// Reads every message of a reader, panicking on an error.
pub fn read_all(r: &ema_bag::BagReader) -> Vec<Expected> {
    r.messages().map(|m| Expected::of(&m.unwrap())).collect()
}

/// Chunk indexes of a finished MCAP file, by the `mcap` crate.
pub fn chunk_indexes(bytes: &[u8]) -> Vec<mcap::records::ChunkIndex> {
    mcap::read::Summary::read(bytes)
        .unwrap()
        .expect("a summary")
        .chunk_indexes
}
