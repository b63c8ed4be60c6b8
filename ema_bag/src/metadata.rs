//! `metadata.yaml` of a rosbag2 bag directory (`rosbag2_bagfile_information`).
//!
//! The text is emitted by hand in the layout yaml-cpp gives rosbag2 (Jazzy,
//! metadata version 9): block style, two-space indents, sequences indented
//! under their key, `""` for empty strings and `~` for an empty
//! `custom_data`. Reading accepts versions 5 to 9 (older `offered_qos_profiles`
//! texts included).

use std::collections::BTreeMap;
use std::path::Path;

use serde_yaml::Value;

use crate::error::{BagError, MetadataError};
use crate::qos::{qos_list_from_value, QosProfile};

/// The metadata version this crate writes (rosbag2 Jazzy).
pub const METADATA_VERSION: u32 = 9;

/// Start time rosbag2 records for a bag without messages (`INT64_MAX` [ns]).
pub const EMPTY_BAG_START_NS: u64 = i64::MAX as u64;

/// One entry of `topics_with_message_count`.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicEntry {
    /// Topic name, e.g. `/ema/flap_cmd`.
    pub name: String,
    /// Message type, e.g. `std_msgs/msg/Float64`.
    pub type_name: String,
    /// `cdr` for every rosbag2 bag.
    pub serialization_format: String,
    /// Offered QoS profiles of the topic's publishers.
    pub offered_qos_profiles: Vec<QosProfile>,
    /// `RIHS01_<64 hex>` type description hash, or empty.
    pub type_description_hash: String,
    /// Messages recorded on the topic.
    pub message_count: u64,
}

/// One entry of `files`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileEntry {
    /// File name relative to the bag directory.
    pub path: String,
    /// Log time of the file's first message [ns since epoch].
    pub starting_time_ns: u64,
    /// Last minus first log time [ns].
    pub duration_ns: u64,
    /// Messages in the file.
    pub message_count: u64,
}

/// The content of `metadata.yaml`.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMetadata {
    /// Metadata format version (9 for Jazzy).
    pub version: u32,
    /// Storage plugin, `mcap` for the bags this crate reads.
    pub storage_identifier: String,
    /// Last minus first log time [ns].
    pub duration_ns: u64,
    /// Log time of the first message [ns since epoch].
    pub starting_time_ns: u64,
    /// Messages in the bag.
    pub message_count: u64,
    /// Topics with their message counts.
    pub topics: Vec<TopicEntry>,
    /// `""` unless the whole file or each message is compressed.
    pub compression_format: String,
    /// `""`, `file` or `message`.
    pub compression_mode: String,
    /// Storage files relative to the bag directory.
    pub relative_file_paths: Vec<String>,
    /// Per-file statistics.
    pub files: Vec<FileEntry>,
    /// Free key/value pairs.
    pub custom_data: BTreeMap<String, String>,
    /// ROS distribution that wrote the bag, e.g. `jazzy`.
    pub ros_distro: String,
}

impl BagMetadata {
    /// The full `metadata.yaml` text, ending with a newline.
    pub fn to_yaml(&self) -> String {
        let mut out = String::from("rosbag2_bagfile_information:\n");
        self.write_body(&mut out, "  ");
        out
    }

    /// The body without the `rosbag2_bagfile_information` key, as rosbag2 stores it in
    /// the MCAP metadata record `rosbag2` / `serialized_metadata` (no trailing newline).
    pub fn to_serialized_metadata(&self) -> String {
        let mut out = String::new();
        self.write_body(&mut out, "");
        out.truncate(out.trim_end().len());
        out
    }

    fn write_body(&self, out: &mut String, ind: &str) {
        let line = |out: &mut String, text: String| {
            out.push_str(ind);
            out.push_str(&text);
            out.push('\n');
        };
        line(out, format!("version: {}", self.version));
        line(
            out,
            format!("storage_identifier: {}", scalar(&self.storage_identifier)),
        );
        line(out, "duration:".into());
        line(out, format!("  nanoseconds: {}", self.duration_ns));
        line(out, "starting_time:".into());
        line(
            out,
            format!("  nanoseconds_since_epoch: {}", self.starting_time_ns),
        );
        line(out, format!("message_count: {}", self.message_count));
        line(out, "topics_with_message_count:".into());
        if self.topics.is_empty() {
            line(out, "  []".into());
        }
        for t in &self.topics {
            line(out, "  - topic_metadata:".into());
            line(out, format!("      name: {}", scalar(&t.name)));
            line(out, format!("      type: {}", scalar(&t.type_name)));
            line(
                out,
                format!(
                    "      serialization_format: {}",
                    scalar(&t.serialization_format)
                ),
            );
            line(out, "      offered_qos_profiles:".into());
            if t.offered_qos_profiles.is_empty() {
                line(out, "        []".into());
            }
            let item_indent = format!("{ind}        ");
            for q in &t.offered_qos_profiles {
                q.write_yaml_item(out, &item_indent);
            }
            line(
                out,
                format!(
                    "      type_description_hash: {}",
                    scalar(&t.type_description_hash)
                ),
            );
            line(out, format!("    message_count: {}", t.message_count));
        }
        line(
            out,
            format!("compression_format: {}", scalar(&self.compression_format)),
        );
        line(
            out,
            format!("compression_mode: {}", scalar(&self.compression_mode)),
        );
        line(out, "relative_file_paths:".into());
        if self.relative_file_paths.is_empty() {
            line(out, "  []".into());
        }
        for p in &self.relative_file_paths {
            line(out, format!("  - {}", scalar(p)));
        }
        line(out, "files:".into());
        if self.files.is_empty() {
            line(out, "  []".into());
        }
        for f in &self.files {
            line(out, format!("  - path: {}", scalar(&f.path)));
            line(out, "    starting_time:".into());
            line(
                out,
                format!("      nanoseconds_since_epoch: {}", f.starting_time_ns),
            );
            line(out, "    duration:".into());
            line(out, format!("      nanoseconds: {}", f.duration_ns));
            line(out, format!("    message_count: {}", f.message_count));
        }
        if self.custom_data.is_empty() {
            line(out, "custom_data: ~".into());
        } else {
            line(out, "custom_data:".into());
            for (k, v) in &self.custom_data {
                line(out, format!("  {}: {}", scalar(k), scalar(v)));
            }
        }
        line(out, format!("ros_distro: {}", scalar(&self.ros_distro)));
    }

    /// Parses a `metadata.yaml` text (with the `rosbag2_bagfile_information` key) or a
    /// `serialized_metadata` body (without it).
    pub fn parse(text: &str) -> Result<Self, MetadataError> {
        let root: Value =
            serde_yaml::from_str(text).map_err(|e| MetadataError::Yaml(e.to_string()))?;
        let body = root.get("rosbag2_bagfile_information").unwrap_or(&root);
        if !body.is_mapping() {
            return Err(MetadataError::NoInformation);
        }
        let version =
            u32::try_from(req_u64(body, "version")?).map_err(|_| MetadataError::VersionRange)?;
        let topics = match body.get("topics_with_message_count") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Sequence(items)) => items
                .iter()
                .map(parse_topic)
                .collect::<Result<Vec<_>, _>>()?,
            Some(_) => {
                return Err(MetadataError::NotList {
                    key: "topics_with_message_count",
                })
            }
        };
        let files = match body.get("files") {
            None | Some(Value::Null) => Vec::new(),
            Some(Value::Sequence(items)) => items
                .iter()
                .map(parse_file)
                .collect::<Result<Vec<_>, _>>()?,
            Some(_) => return Err(MetadataError::NotList { key: "files" }),
        };
        let relative_file_paths = match body.get("relative_file_paths") {
            Some(Value::Sequence(items)) => items
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .ok_or(MetadataError::FilePathNotString)
                })
                .collect::<Result<Vec<_>, _>>()?,
            _ => return Err(MetadataError::NoFilePaths),
        };
        let mut custom_data = BTreeMap::new();
        if let Some(Value::Mapping(m)) = body.get("custom_data") {
            for (k, v) in m {
                if let (Some(k), Some(v)) = (yaml_string(k), yaml_string(v)) {
                    custom_data.insert(k, v);
                }
            }
        }
        Ok(BagMetadata {
            version,
            storage_identifier: req_str(body, "storage_identifier")?,
            duration_ns: nested_u64(body, "duration", "nanoseconds").unwrap_or(0),
            starting_time_ns: nested_u64(body, "starting_time", "nanoseconds_since_epoch")
                .unwrap_or(0),
            message_count: body
                .get("message_count")
                .and_then(Value::as_u64)
                .unwrap_or(0),
            topics,
            compression_format: opt_str(body, "compression_format"),
            compression_mode: opt_str(body, "compression_mode"),
            relative_file_paths,
            files,
            custom_data,
            ros_distro: opt_str(body, "ros_distro"),
        })
    }

    /// Reads and parses `path` (a `metadata.yaml` file).
    pub fn read(path: &Path) -> Result<Self, BagError> {
        let text = std::fs::read_to_string(path).map_err(|e| BagError::io(path, e))?;
        BagMetadata::parse(&text).map_err(|source| BagError::Metadata {
            path: path.to_path_buf(),
            source,
        })
    }
}

fn parse_topic(v: &Value) -> Result<TopicEntry, MetadataError> {
    let tm = v
        .get("topic_metadata")
        .ok_or(MetadataError::NoTopicMetadata)?;
    let name = req_str(tm, "name")?;
    let offered_qos_profiles = match tm.get("offered_qos_profiles") {
        None => Vec::new(),
        Some(q) => qos_list_from_value(q).map_err(|source| MetadataError::Qos {
            topic: name.clone(),
            source,
        })?,
    };
    Ok(TopicEntry {
        type_name: req_str(tm, "type")?,
        serialization_format: opt_str(tm, "serialization_format"),
        offered_qos_profiles,
        type_description_hash: opt_str(tm, "type_description_hash"),
        message_count: v.get("message_count").and_then(Value::as_u64).unwrap_or(0),
        name,
    })
}

fn parse_file(v: &Value) -> Result<FileEntry, MetadataError> {
    Ok(FileEntry {
        path: req_str(v, "path")?,
        starting_time_ns: nested_u64(v, "starting_time", "nanoseconds_since_epoch").unwrap_or(0),
        duration_ns: nested_u64(v, "duration", "nanoseconds").unwrap_or(0),
        message_count: v.get("message_count").and_then(Value::as_u64).unwrap_or(0),
    })
}

fn yaml_string(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Number(n) => Some(n.to_string()),
        Value::Bool(b) => Some(b.to_string()),
        _ => None,
    }
}

fn req_str(v: &Value, key: &str) -> Result<String, MetadataError> {
    v.get(key)
        .and_then(yaml_string)
        .ok_or_else(|| MetadataError::NotString { key: key.into() })
}

fn opt_str(v: &Value, key: &str) -> String {
    v.get(key).and_then(yaml_string).unwrap_or_default()
}

fn req_u64(v: &Value, key: &str) -> Result<u64, MetadataError> {
    v.get(key)
        .and_then(Value::as_u64)
        .ok_or_else(|| MetadataError::NotUnsigned { key: key.into() })
}

fn nested_u64(v: &Value, outer: &str, inner: &str) -> Option<u64> {
    v.get(outer)?.get(inner)?.as_u64()
}

/// A YAML scalar: plain when unambiguous, else double-quoted with escapes.
fn scalar(s: &str) -> String {
    let plain_chars = s
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || matches!(c, '/' | '_' | '-' | '.'));
    let first_ok = s
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '/' || c == '_');
    let keyword = matches!(
        s.to_ascii_lowercase().as_str(),
        "true" | "false" | "null" | "yes" | "no" | "on" | "off" | "y" | "n"
    );
    if plain_chars && first_ok && !keyword {
        return s.to_string();
    }
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                out.push_str(&format!("\\x{:02x}", c as u32))
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::QosError;

    fn sample() -> BagMetadata {
        BagMetadata {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration_ns: 1_500,
            starting_time_ns: 1_700_000_000_000_000_000,
            message_count: 3,
            topics: vec![TopicEntry {
                name: "/ema/flap_cmd".into(),
                type_name: "std_msgs/msg/Float64".into(),
                serialization_format: "cdr".into(),
                offered_qos_profiles: vec![QosProfile::reliable(10)],
                type_description_hash: "RIHS01_ab".into(),
                message_count: 3,
            }],
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec!["b_0.mcap".into()],
            files: vec![FileEntry {
                path: "b_0.mcap".into(),
                starting_time_ns: 1_700_000_000_000_000_000,
                duration_ns: 1_500,
                message_count: 3,
            }],
            custom_data: BTreeMap::from([("note".to_string(), "a: b \"c\"".to_string())]),
            ros_distro: "jazzy".into(),
        }
    }

    #[test]
    fn yaml_round_trip() {
        let m = sample();
        assert_eq!(BagMetadata::parse(&m.to_yaml()).unwrap(), m);
        assert_eq!(BagMetadata::parse(&m.to_serialized_metadata()).unwrap(), m);
        let empty = BagMetadata {
            topics: vec![],
            files: vec![],
            custom_data: BTreeMap::new(),
            ..sample()
        };
        assert!(empty.to_yaml().contains("custom_data: ~\n"));
        assert_eq!(BagMetadata::parse(&empty.to_yaml()).unwrap(), empty);
    }

    #[test]
    fn layout_is_rosbag2s() {
        let text = sample().to_yaml();
        assert!(text.starts_with("rosbag2_bagfile_information:\n  version: 9\n"));
        assert!(text.contains(
            "\n  topics_with_message_count:\n    - topic_metadata:\n        name: /ema/flap_cmd\n"
        ));
        assert!(text.contains(
            "\n        offered_qos_profiles:\n          - history: keep_last\n            depth: 10\n"
        ));
        assert!(text.contains("\n  compression_format: \"\"\n"));
        assert!(text.contains("\n  relative_file_paths:\n    - b_0.mcap\n"));
        assert!(text.ends_with("\n  ros_distro: jazzy\n"));
    }

    #[test]
    fn bad_metadata_is_an_error() {
        assert!(matches!(
            BagMetadata::parse("::: ["),
            Err(MetadataError::Yaml(_))
        ));
        assert_eq!(
            BagMetadata::parse("rosbag2_bagfile_information: 3"),
            Err(MetadataError::NoInformation)
        );
        assert_eq!(
            BagMetadata::parse("rosbag2_bagfile_information:\n  version: 9\n"),
            Err(MetadataError::NoFilePaths)
        );
        let bad_qos = "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  \
                       relative_file_paths: [a.mcap]\n  topics_with_message_count:\n    - \
                       topic_metadata:\n        name: /x\n        type: std_msgs/msg/Float64\n        \
                       offered_qos_profiles: 42\n";
        let e = BagMetadata::parse(bad_qos).unwrap_err();
        assert!(
            matches!(&e, MetadataError::Qos { topic, source: QosError::NotAList(_) } if topic == "/x"),
            "{e:?}"
        );
    }
}
