//! Chunks close by log time (≤ 1 s each), by size, and on demand by wall time,
//! and a closed chunk is on disk at once (readable by recover mode while the
//! writer is still open).

mod common;

use common::*;
use ema_bag::{BagReader, BagWriter, QosProfile, WriterOptions};

#[test]
fn chunks_close_every_second_of_log_time() {
    let tmp = TempDir::new("chunk_time");
    let dir = tmp.join("c");
    // 1 kHz for 3.5 s on /a, /b and /c (a little over 10 000 messages).
    let (w, _, _) = write_three_topics(&dir, WriterOptions::default(), 3500, 1_000_000);
    let s = w.finish().unwrap();
    let bytes = std::fs::read(&s.mcap_path).unwrap();
    let chunks = chunk_indexes(&bytes);
    assert!(chunks.len() >= 4, "{} chunks for 3.5 s", chunks.len());
    assert_eq!(chunks.len() as u64, s.chunk_count);
    for c in &chunks {
        let span = c.message_end_time - c.message_start_time;
        assert!(span < 1_000_000_000, "a chunk spans {span} ns");
    }
    // Consecutive chunks do not overlap in time.
    for pair in chunks.windows(2) {
        assert!(pair[0].message_end_time < pair[1].message_start_time);
    }
}

#[test]
fn shorter_chunk_duration_is_honoured() {
    let tmp = TempDir::new("chunk_short");
    let dir = tmp.join("c");
    let opts = WriterOptions {
        chunk_max_duration_ns: 100_000_000,
        ..WriterOptions::default()
    };
    let (w, _, _) = write_three_topics(&dir, opts, 1000, 1_000_000);
    w.finish().unwrap();
    let bytes = std::fs::read(dir.join("c_0.mcap")).unwrap();
    let chunks = chunk_indexes(&bytes);
    assert!(chunks.len() >= 10, "{} chunks", chunks.len());
    for c in &chunks {
        assert!(c.message_end_time - c.message_start_time < 100_000_000);
    }
}

#[test]
fn chunks_close_by_size() {
    let tmp = TempDir::new("chunk_size");
    let dir = tmp.join("c");
    let opts = WriterOptions {
        chunk_max_bytes: 4096,
        ..WriterOptions::default()
    };
    let mut w = BagWriter::create(&dir, opts).unwrap();
    let c = w.add_topic(string_topic("/big")).unwrap();
    let payload = "x".repeat(1000);
    for i in 0..40u64 {
        w.write(c, T0 + i, T0 + i, &string_cdr(&payload)).unwrap();
    }
    w.finish().unwrap();
    let bytes = std::fs::read(dir.join("c_0.mcap")).unwrap();
    let chunks = chunk_indexes(&bytes);
    assert!(chunks.len() >= 10, "{} chunks", chunks.len());
    for ch in &chunks {
        // At most 4 messages of ~1 KiB, plus the schema and channel in the first one.
        assert!(
            ch.uncompressed_size <= 4096 + 1100 + 1024,
            "{}",
            ch.uncompressed_size
        );
    }
}

#[test]
fn flush_if_due_closes_by_wall_time_and_the_chunk_is_on_disk() {
    let tmp = TempDir::new("flush_due");
    let dir = tmp.join("c");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    w.write(a, T0, T0, &float64_cdr(1.5)).unwrap();
    // Nothing closed yet: the recovered file holds no message.
    let r = BagReader::recover(w.mcap_path()).unwrap();
    assert_eq!(r.message_count(), 0);
    assert!(!w.flush_if_due(T0 + 999_999_999).unwrap());
    assert!(!w.flush_if_due(T0 - 5).unwrap(), "a clock behind the chunk");
    assert!(w.flush_if_due(T0 + 1_000_000_000).unwrap());
    assert!(
        !w.flush_if_due(T0 + 5_000_000_000).unwrap(),
        "no open chunk"
    );
    // The closed chunk is in the file while the writer is still open.
    let r = BagReader::recover(w.mcap_path()).unwrap();
    let got = read_all(&r);
    assert_eq!(got.len(), 1);
    assert_eq!(got[0].data, float64_cdr(1.5));
    assert_eq!(r.topic("/a").unwrap().type_hash, FLOAT64_HASH);
    let report = r.recovery().unwrap();
    assert!(!report.files[0].finished);
    assert_eq!(report.files[0].complete_chunks, 1);
    assert_eq!(report.tail_bytes(), 0);
    w.write(a, T0 + 2, T0 + 2, &float64_cdr(2.5)).unwrap();
    w.finish().unwrap();
    assert_eq!(BagReader::open(&dir).unwrap().message_count(), 2);
}

#[test]
fn flush_if_stale_uses_the_monotonic_clock() {
    let tmp = TempDir::new("flush_stale");
    let dir = tmp.join("c");
    let opts = WriterOptions {
        chunk_max_duration_ns: 20_000_000,
        ..WriterOptions::default()
    };
    let mut w = BagWriter::create(&dir, opts).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    assert!(!w.flush_if_stale().unwrap(), "no message yet");
    w.write(a, 5, 5, &float64_cdr(0.0)).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(40));
    assert!(w.flush_if_stale().unwrap());
    assert_eq!(
        BagReader::recover(w.mcap_path()).unwrap().message_count(),
        1
    );
}

#[test]
fn a_killed_writer_loses_at_most_the_open_chunk() {
    let tmp = TempDir::new("killed");
    let dir = tmp.join("k");
    let (w, expected, _) = write_three_topics(&dir, WriterOptions::default(), 2500, 1_000_000);
    // Simulate SIGKILL: no Drop, no finish; whatever reached the OS stays.
    std::mem::forget(w);
    assert!(matches!(
        BagReader::open(&dir),
        Err(ema_bag::BagError::Truncated { .. })
    ));
    let r = BagReader::recover(&dir).unwrap();
    let got = read_all(&r);
    // Chunks [0,1) s and [1,2) s were closed; the open chunk [2, 2.5) s is lost.
    let cut = T0 + 2_000_000_000;
    let want: Vec<Expected> = expected
        .into_iter()
        .filter(|m| m.log_time_ns < cut)
        .collect();
    assert_eq!(got, want);
    let rep = r.recovery().unwrap();
    assert_eq!(rep.files[0].complete_chunks, 2);
    assert_eq!(rep.messages(), want.len() as u64);
}
