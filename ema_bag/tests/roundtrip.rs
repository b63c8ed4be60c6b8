//! Write a bag on three topics, read it back: messages, order, counts, topics,
//! metadata.yaml, and the MCAP structure rosbag2 expects.

mod common;

use common::*;
use ema_bag::{
    BagError, BagMetadata, BagReader, BagWriter, ChunkCompression, QosProfile, WriterOptions,
};

fn opts(compression: ChunkCompression) -> WriterOptions {
    WriterOptions {
        compression,
        ..WriterOptions::default()
    }
}

#[test]
fn round_trip_zstd_and_uncompressed() {
    for compression in [ChunkCompression::Zstd, ChunkCompression::None] {
        let tmp = TempDir::new("rt");
        let dir = tmp.join("flight_1");
        let (w, expected, _) = write_three_topics(&dir, opts(compression), 700, 5_000_000);
        let summary = w.finish().unwrap();
        assert_eq!(summary.message_count, 2100);
        assert_eq!(summary.mcap_path, dir.join("flight_1_0.mcap"));
        assert_eq!(summary.metadata_path, dir.join("metadata.yaml"));
        assert_eq!(summary.start_time_ns, Some(T0));
        assert_eq!(summary.end_time_ns, Some(T0 + 699 * 5_000_000 + 2_500_000));
        assert!(
            summary.chunk_count >= 4,
            "3.5 s of log time: {}",
            summary.chunk_count
        );

        let r = BagReader::open(&dir).unwrap();
        let got = read_all(&r);
        assert_eq!(got.len(), expected.len());
        assert_eq!(
            got, expected,
            "{compression:?}: same messages in log-time order"
        );
        assert_eq!(r.message_count(), 2100);
        assert_eq!(r.start_time_ns(), summary.start_time_ns);
        assert_eq!(r.end_time_ns(), summary.end_time_ns);
        assert!(r.library().starts_with("ema_bag "));

        let names: Vec<&str> = r.topics().iter().map(|t| t.name.as_str()).collect();
        assert_eq!(names, ["/a", "/b", "/c"]);
        for t in r.topics() {
            assert_eq!(t.message_count, 700);
            assert_eq!(t.schema_encoding, "ros2msg");
        }
        let b = r.topic("/b").unwrap();
        assert_eq!(b.type_name, "std_msgs/msg/Float64");
        assert_eq!(b.schema_text, "float64 data\n");
        assert_eq!(b.type_hash, FLOAT64_HASH);
        assert_eq!(b.qos_profiles().unwrap(), vec![QosProfile::best_effort(3)]);
        assert_eq!(
            r.topic("/c").unwrap().qos_profiles().unwrap(),
            vec![QosProfile::best_effort(1).transient_local()]
        );
        assert_eq!(r.topic("/c").unwrap().type_hash, "");
    }
}

#[test]
fn metadata_yaml_describes_the_bag() {
    let tmp = TempDir::new("meta");
    let dir = tmp.join("run");
    let mut o = opts(ChunkCompression::Zstd);
    o.custom_data.insert("twin".into(), "ema 1".into());
    let (w, _, _) = write_three_topics(&dir, o, 10, 1_000_000);
    w.finish().unwrap();
    let m = BagMetadata::read(&dir.join("metadata.yaml")).unwrap();
    assert_eq!(m.version, 9);
    assert_eq!(m.storage_identifier, "mcap");
    assert_eq!(m.message_count, 30);
    assert_eq!(m.starting_time_ns, T0);
    assert_eq!(m.duration_ns, 9_000_000 + 500_000);
    assert_eq!(m.relative_file_paths, vec!["run_0.mcap".to_string()]);
    assert_eq!(m.files.len(), 1);
    assert_eq!(m.files[0].path, "run_0.mcap");
    assert_eq!(m.files[0].message_count, 30);
    assert_eq!(m.files[0].duration_ns, m.duration_ns);
    assert_eq!(m.compression_format, "");
    assert_eq!(m.compression_mode, "");
    assert_eq!(m.ros_distro, "jazzy");
    assert_eq!(m.custom_data.get("twin").map(String::as_str), Some("ema 1"));
    let a = &m.topics[0];
    assert_eq!(
        (a.name.as_str(), a.type_name.as_str(), a.message_count),
        ("/a", "std_msgs/msg/Float64", 10)
    );
    assert_eq!(a.serialization_format, "cdr");
    assert_eq!(a.type_description_hash, FLOAT64_HASH);
    assert_eq!(a.offered_qos_profiles, vec![QosProfile::reliable(10)]);
    let text = std::fs::read_to_string(dir.join("metadata.yaml")).unwrap();
    assert!(text.starts_with("rosbag2_bagfile_information:\n  version: 9\n"));
    assert!(text.contains("          - history: keep_last\n            depth: 10\n"));
}

#[test]
fn mcap_structure_is_rosbag2s() {
    let tmp = TempDir::new("struct");
    let dir = tmp.join("s");
    let (w, _, _) = write_three_topics(&dir, opts(ChunkCompression::Zstd), 300, 10_000_000);
    let summary = w.finish().unwrap();
    let bytes = std::fs::read(&summary.mcap_path).unwrap();
    // Header: profile ros2.
    let header = mcap::read::LinearReader::new(&bytes)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    match header {
        mcap::records::Record::Header(h) => assert_eq!(h.profile, "ros2"),
        other => panic!("first record {other:?}"),
    }
    let s = mcap::read::Summary::read(&bytes).unwrap().unwrap();
    let stats = s.stats.clone().unwrap();
    assert_eq!(stats.message_count, 900);
    assert_eq!(stats.channel_count, 3);
    assert_eq!(stats.schema_count, 2, "one schema per type");
    assert_eq!(stats.chunk_count as usize, s.chunk_indexes.len());
    assert_eq!(stats.metadata_count, 1);
    assert_eq!(s.metadata_indexes[0].name, "rosbag2");
    for ci in &s.chunk_indexes {
        assert_eq!(ci.compression, "zstd");
        assert!(!ci.message_index_offsets.is_empty(), "message indexes");
    }
    for ch in s.channels.values() {
        assert_eq!(ch.message_encoding, "cdr");
        let schema = ch.schema.as_ref().unwrap();
        assert_eq!(schema.encoding, "ros2msg");
        assert!(ch.metadata["offered_qos_profiles"].starts_with("- history: "));
        assert!(ch.metadata.contains_key("topic_type_hash"));
    }
    // The rosbag2 metadata record parses as bag metadata.
    let rec = mcap::read::metadata(&bytes, &s.metadata_indexes[0]).unwrap();
    let m = BagMetadata::parse(&rec.metadata["serialized_metadata"]).unwrap();
    assert_eq!(m.message_count, 900);
    // Per-channel sequence numbers 1, 2, 3, ...
    let mut seqs: std::collections::BTreeMap<String, Vec<u32>> = Default::default();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        seqs.entry(m.channel.topic.clone())
            .or_default()
            .push(m.sequence);
    }
    for (topic, s) in seqs {
        assert_eq!(s, (1..=300).collect::<Vec<u32>>(), "{topic}");
    }
}

#[test]
fn out_of_order_writes_are_read_in_log_time_order() {
    let tmp = TempDir::new("ooo");
    let dir = tmp.join("o");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    // Times jump back and forth, across chunk boundaries (0.9 s apart).
    let times: Vec<u64> = (0..40u64)
        .map(|i| T0 + (i * 7919 % 40) * 300_000_000)
        .collect();
    for (i, t) in times.iter().enumerate() {
        w.write(a, *t, *t, &float64_cdr(i as f64)).unwrap();
    }
    w.finish().unwrap();
    let r = BagReader::open(&dir).unwrap();
    let got: Vec<u64> = read_all(&r).iter().map(|m| m.log_time_ns).collect();
    let mut sorted = times.clone();
    sorted.sort();
    assert_eq!(got, sorted);
}

#[test]
fn topic_filter_and_missing_topic() {
    let tmp = TempDir::new("filter");
    let dir = tmp.join("f");
    let (w, expected, _) = write_three_topics(&dir, WriterOptions::default(), 50, 30_000_000);
    w.finish().unwrap();
    let r = BagReader::open(&dir).unwrap();
    let only_c: Vec<Expected> = r
        .messages_on(&["/c"])
        .unwrap()
        .map(|m| Expected::of(&m.unwrap()))
        .collect();
    let want: Vec<Expected> = expected.into_iter().filter(|m| m.topic == "/c").collect();
    assert_eq!(only_c, want);
    match r.messages_on(&["/c", "/nope"]) {
        Err(BagError::MissingTopic { name, available }) => {
            assert_eq!(name, "/nope");
            assert_eq!(available, ["/a", "/b", "/c"]);
        }
        other => panic!("expected MissingTopic, got {:?}", other.err()),
    }
}

#[test]
fn opens_by_dir_file_or_metadata_path_and_without_metadata_yaml() {
    let tmp = TempDir::new("paths");
    let dir = tmp.join("p");
    let (w, expected, _) = write_three_topics(&dir, WriterOptions::default(), 20, 1_000_000);
    let s = w.finish().unwrap();
    for path in [dir.clone(), s.mcap_path.clone(), s.metadata_path.clone()] {
        let r = BagReader::open(&path).unwrap();
        assert_eq!(read_all(&r), expected, "{}", path.display());
    }
    assert!(BagReader::open(&dir).unwrap().metadata().is_some());
    std::fs::remove_file(&s.metadata_path).unwrap();
    let r = BagReader::open(&dir).unwrap();
    assert!(r.metadata().is_none());
    assert_eq!(read_all(&r), expected);
}

#[test]
fn empty_bag_is_valid() {
    let tmp = TempDir::new("empty");
    let dir = tmp.join("e");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    w.add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    let s = w.finish().unwrap();
    assert_eq!((s.message_count, s.start_time_ns), (0, None));
    let r = BagReader::open(&dir).unwrap();
    assert_eq!(r.message_count(), 0);
    assert_eq!(r.topics().len(), 1);
    assert_eq!(r.messages().count(), 0);
    let m = r.metadata().unwrap();
    assert_eq!(m.starting_time_ns, ema_bag::EMPTY_BAG_START_NS);
}

#[test]
fn writer_rejects_bad_input() {
    let tmp = TempDir::new("bad");
    let dir = tmp.join("x");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    assert!(matches!(
        w.add_topic(float64_topic("/a", QosProfile::default())),
        Err(BagError::DuplicateTopic { .. })
    ));
    for bad in ["a", "/", "/a b"] {
        assert!(matches!(
            w.add_topic(float64_topic(bad, QosProfile::default())),
            Err(BagError::InvalidTopic { .. })
        ));
    }
    let mut t = float64_topic("/h", QosProfile::default());
    t.type_hash = "RIHS01_xyz".into();
    assert!(matches!(w.add_topic(t), Err(BagError::InvalidTopic { .. })));
    let mut t = float64_topic("/t", QosProfile::default());
    t.type_name = "Float64".into();
    assert!(matches!(w.add_topic(t), Err(BagError::InvalidTopic { .. })));
    let mut t = float64_topic("/s", QosProfile::default());
    t.schema_text = "float32 data\n".into();
    assert!(
        matches!(w.add_topic(t), Err(BagError::InvalidTopic { .. })),
        "same type, other schema"
    );
    assert!(matches!(
        w.write(a, 1, 1, &[0, 1, 0]),
        Err(BagError::InvalidMessage { len: 3, .. })
    ));
    w.finish().unwrap();
    assert!(matches!(
        BagWriter::create(&dir, WriterOptions::default()),
        Err(BagError::AlreadyExists { .. })
    ));
    for o in [
        WriterOptions {
            chunk_max_duration_ns: 0,
            ..WriterOptions::default()
        },
        WriterOptions {
            chunk_max_duration_ns: 1_000_000_001,
            ..WriterOptions::default()
        },
        WriterOptions {
            chunk_max_bytes: 0,
            ..WriterOptions::default()
        },
    ] {
        assert!(matches!(
            BagWriter::create(&tmp.join("y"), o),
            Err(BagError::InvalidOptions(_))
        ));
    }
}
