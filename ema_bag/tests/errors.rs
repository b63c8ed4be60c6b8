//! Files that are not rosbag2 MCAP bags, and bag directories that are broken,
//! give typed errors that name the problem.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::*;
use ema_bag::{BagError, BagReader, WriterOptions};

/// Writes an MCAP file with the `mcap` crate: one message on one channel.
fn foreign_mcap(path: &Path, profile: &str, schema_encoding: &str, message_encoding: &str) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile(profile)
        .create(file)
        .unwrap();
    let schema = w
        .add_schema("pkg/msg/T", schema_encoding, b"float64 data\n")
        .unwrap();
    let ch = w
        .add_channel(schema, "/t", message_encoding, &BTreeMap::new())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: ch,
            sequence: 1,
            log_time: 5,
            publish_time: 5,
        },
        &float64_cdr(1.0),
    )
    .unwrap();
    w.finish().unwrap();
}

#[test]
fn foreign_profile() {
    let tmp = TempDir::new("foreign");
    let p = tmp.join("ros1.mcap");
    foreign_mcap(&p, "ros1", "ros1msg", "ros1");
    for r in [BagReader::open(&p), BagReader::recover(&p)] {
        match r {
            Err(e @ BagError::ForeignProfile { .. }) => {
                let text = e.to_string();
                assert!(
                    text.contains("\"ros1\"") && text.contains("ros1.mcap"),
                    "{text}"
                );
            }
            other => panic!("expected ForeignProfile, got {:?}", other.err()),
        }
    }
}

#[test]
fn foreign_encodings() {
    let tmp = TempDir::new("enc");
    let p = tmp.join("json.mcap");
    foreign_mcap(&p, "ros2", "ros2msg", "json");
    match BagReader::open(&p) {
        Err(BagError::ForeignEncoding {
            topic, what, found, ..
        }) => assert_eq!(
            (topic.as_str(), what, found.as_str()),
            ("/t", "message", "json")
        ),
        other => panic!("expected ForeignEncoding, got {:?}", other.err()),
    }
    let p = tmp.join("jsonschema.mcap");
    foreign_mcap(&p, "ros2", "jsonschema", "cdr");
    match BagReader::open(&p) {
        Err(e @ BagError::ForeignEncoding { what: "schema", .. }) => {
            assert!(e.to_string().contains("jsonschema"), "{e}")
        }
        other => panic!("expected ForeignEncoding, got {:?}", other.err()),
    }
    // The same file with rosbag2's encodings reads fine: the checks are what fails above.
    let p = tmp.join("ok.mcap");
    foreign_mcap(&p, "ros2", "ros2msg", "cdr");
    let r = BagReader::open(&p).unwrap();
    assert_eq!(read_all(&r).len(), 1);
    assert_eq!(r.topic("/t").unwrap().offered_qos_profiles, "");
}

#[test]
fn not_an_mcap_file() {
    let tmp = TempDir::new("notmcap");
    for (name, bytes) in [
        (
            "text.mcap",
            b"rosbag2_bagfile_information:\n  version: 9\n".to_vec(),
        ),
        ("png.mcap", b"\x89PNG\r\n\x1a\n0000000000000000".to_vec()),
        ("short.mcap", b"abc".to_vec()),
    ] {
        let p = tmp.join(name);
        std::fs::write(&p, &bytes).unwrap();
        for r in [BagReader::open(&p), BagReader::recover(&p)] {
            match r {
                Err(e @ BagError::NotMcap { .. }) => {
                    assert!(e.to_string().contains("not an MCAP file"), "{e}")
                }
                other => panic!("{name}: expected NotMcap, got {:?}", other.err()),
            }
        }
    }
    // A prefix of the magic is a truncated MCAP, not a foreign file.
    let p = tmp.join("prefix.mcap");
    std::fs::write(&p, &mcap::MAGIC[..5]).unwrap();
    assert!(matches!(
        BagReader::open(&p),
        Err(BagError::Truncated { .. })
    ));
}

#[test]
fn broken_bag_directories() {
    let tmp = TempDir::new("dirs");
    assert!(matches!(
        BagReader::open(tmp.join("missing")),
        Err(BagError::InvalidPath { .. })
    ));
    let empty = tmp.join("empty");
    std::fs::create_dir(&empty).unwrap();
    match BagReader::open(&empty) {
        Err(e @ BagError::InvalidPath { .. }) => assert!(e.to_string().contains("metadata.yaml")),
        other => panic!("expected InvalidPath, got {:?}", other.err()),
    }

    let dir = tmp.join("bag");
    let (w, expected, _) = write_three_topics(&dir, WriterOptions::default(), 5, 1_000);
    w.finish().unwrap();
    let meta = dir.join("metadata.yaml");
    let good = std::fs::read_to_string(&meta).unwrap();

    std::fs::write(
        &meta,
        good.replace("storage_identifier: mcap", "storage_identifier: sqlite3"),
    )
    .unwrap();
    match BagReader::open(&dir) {
        Err(e @ BagError::Unsupported { .. }) => assert!(e.to_string().contains("sqlite3")),
        other => panic!("expected Unsupported, got {:?}", other.err()),
    }

    std::fs::write(&meta, good.replace("- bag_0.mcap", "- gone_0.mcap")).unwrap();
    match BagReader::open(&dir) {
        Err(e @ BagError::InvalidPath { .. }) => assert!(e.to_string().contains("gone_0.mcap")),
        other => panic!("expected InvalidPath, got {:?}", other.err()),
    }

    std::fs::write(&meta, "rosbag2_bagfile_information: [1, 2").unwrap();
    assert!(matches!(
        BagReader::open(&dir),
        Err(BagError::Metadata { .. })
    ));
    // Recover mode does not need metadata.yaml: it falls back to the .mcap files.
    let r = BagReader::recover(&dir).unwrap();
    assert_eq!(read_all(&r), expected);
}

#[test]
fn error_messages_name_the_problem() {
    let tmp = TempDir::new("msgs");
    let p = tmp.join("t.mcap");
    let dir = tmp.join("b");
    let (w, _, _) = write_three_topics(&dir, WriterOptions::default(), 200, 10_000_000);
    let s = w.finish().unwrap();
    let full = std::fs::read(&s.mcap_path).unwrap();
    std::fs::write(&p, &full[..full.len() / 2]).unwrap();
    let text = BagReader::open(&p).err().unwrap().to_string();
    assert!(text.contains("t.mcap is truncated"), "{text}");
    assert!(
        text.contains(&format!("file is {} bytes", full.len() / 2)),
        "{text}"
    );
    assert!(text.contains("incomplete Chunk record"), "{text}");
    assert!(text.contains("complete chunk(s)"), "{text}");
    assert!(text.contains("recover"), "{text}");
}
