//! Truncated and corrupted files: typed errors, and recover mode returning
//! exactly the messages of the complete, intact chunks (never a bogus one).

mod common;

use std::path::Path;

use common::*;
use ema_bag::{BagError, BagReader, ChunkCompression, WriterOptions};

/// A finished single-file bag's MCAP bytes and what was written, in log-time order.
fn finished_bag(tmp: &TempDir, compression: ChunkCompression) -> (Vec<u8>, Vec<Expected>) {
    let dir = tmp.join("full");
    let opts = WriterOptions {
        compression,
        ..WriterOptions::default()
    };
    let (w, expected, _) = write_three_topics(&dir, opts, 450, 10_000_000);
    let s = w.finish().unwrap();
    (std::fs::read(s.mcap_path).unwrap(), expected)
}

/// The messages of every chunk that lies wholly within `data[..cut]`.
fn messages_of_complete_chunks(full: &[u8], cut: usize) -> Vec<Expected> {
    let summary = mcap::read::Summary::read(full).unwrap().unwrap();
    let mut out = Vec::new();
    for ci in &summary.chunk_indexes {
        if (ci.chunk_start_offset + ci.chunk_length) as usize <= cut {
            for m in summary.stream_chunk(full, ci).unwrap() {
                let m = m.unwrap();
                out.push(Expected {
                    topic: m.channel.topic.clone(),
                    log_time_ns: m.log_time,
                    publish_time_ns: m.publish_time,
                    data: m.data.into_owned(),
                });
            }
        }
    }
    out.sort_by_key(|m| m.log_time_ns);
    out
}

fn write_file(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn truncated_files_give_a_typed_error_and_recover_their_complete_chunks() {
    let tmp = TempDir::new("trunc");
    let (full, expected) = finished_bag(&tmp, ChunkCompression::Zstd);
    let chunks = chunk_indexes(&full);
    assert!(chunks.len() >= 4);
    let mut cuts = vec![
        0,
        3,
        8,
        12,
        20,
        full.len() - 1,
        full.len() - 8,
        full.len() - 40,
    ];
    for c in &chunks {
        let (s, e) = (
            c.chunk_start_offset as usize,
            (c.chunk_start_offset + c.chunk_length) as usize,
        );
        cuts.extend([s, s + 5, s + 9, (s + e) / 2, e - 1, e, e + 3]);
    }
    cuts.extend((0..full.len()).step_by(997));
    let path = tmp.join("cut.mcap");
    for cut in cuts {
        write_file(&path, &full[..cut]);
        match BagReader::open(&path) {
            Err(BagError::Truncated { path: p, info }) => {
                assert_eq!(p, path);
                assert_eq!(info.file_len, cut as u64);
                assert!(info.valid_until <= info.file_len);
                assert_eq!(info.tail_bytes, info.file_len - info.valid_until);
                let text = BagError::Truncated { path: p, info }.to_string();
                assert!(
                    text.contains("truncated") && text.contains("cut.mcap"),
                    "{text}"
                );
            }
            Err(e) => panic!("cut at {cut}: expected Truncated, got {e}"),
            Ok(_) => panic!("cut at {cut}: opened a truncated file"),
        }
        let r = BagReader::recover(&path).unwrap_or_else(|e| panic!("recover at cut {cut}: {e}"));
        let got = read_all(&r);
        let want = messages_of_complete_chunks(&full, cut);
        assert_eq!(got.len(), want.len(), "cut at {cut}");
        assert_eq!(got, want, "cut at {cut}");
        let rep = &r.recovery().unwrap().files[0];
        assert!(!rep.finished);
        assert_eq!(rep.file_len, cut as u64);
        assert_eq!(rep.tail_bytes, rep.file_len - rep.valid_until);
        assert_eq!(rep.messages, want.len() as u64);
        assert!(rep.corrupt_chunks.is_empty());
    }
    // And the untouched file: everything, with no tail.
    write_file(&path, &full);
    let r = BagReader::recover(&path).unwrap();
    assert_eq!(read_all(&r), expected);
    assert!(r.recovery().unwrap().all_finished());
    assert_eq!(r.recovery().unwrap().tail_bytes(), 0);
}

/// Flips one byte in the middle of chunk `k` of a finished file.
fn corrupt_chunk(full: &[u8], k: usize) -> Vec<u8> {
    let c = &chunk_indexes(full)[k];
    let mid = (c.chunk_start_offset + c.chunk_length - 20) as usize;
    let mut bad = full.to_vec();
    bad[mid] ^= 0x5a;
    bad
}

#[test]
fn a_corrupt_chunk_is_an_error_and_recover_skips_it() {
    for compression in [ChunkCompression::None, ChunkCompression::Zstd] {
        let tmp = TempDir::new("corrupt");
        let (full, _) = finished_bag(&tmp, compression);
        let chunks = chunk_indexes(&full);
        let bad = corrupt_chunk(&full, 1);
        let path = tmp.join("bad.mcap");
        write_file(&path, &bad);
        let first_chunk_end = chunks[0].message_end_time;
        // Indexed open works (the summary is intact); iterating hits the bad chunk.
        let r = BagReader::open(&path).unwrap();
        let mut good = 0;
        let mut error = None;
        for m in r.messages() {
            match m {
                Ok(m) => {
                    assert!(
                        m.log_time_ns <= first_chunk_end,
                        "a message past the bad chunk"
                    );
                    good += 1;
                }
                Err(e) => error = Some(e),
            }
        }
        match error {
            Some(BagError::CorruptChunk { offset, .. }) => {
                assert_eq!(offset, chunks[1].chunk_start_offset)
            }
            other => panic!("{compression:?}: expected CorruptChunk, got {other:?}"),
        }
        assert!(good > 0);
        // Recover keeps every other chunk, and reports the bad one.
        let r = BagReader::recover(&path).unwrap();
        let mut want = messages_of_complete_chunks(&full, full.len());
        let lo = chunks[1].message_start_time;
        let hi = chunks[1].message_end_time;
        want.retain(|m| m.log_time_ns < lo || m.log_time_ns > hi);
        assert_eq!(read_all(&r), want, "{compression:?}");
        let rep = &r.recovery().unwrap().files[0];
        assert_eq!(rep.corrupt_chunks.len(), 1);
        assert_eq!(rep.corrupt_chunks[0].0, chunks[1].chunk_start_offset);
    }
}

#[test]
fn damaged_files_never_panic() {
    let tmp = TempDir::new("fuzz");
    let bags: Vec<Vec<u8>> = [ChunkCompression::Zstd, ChunkCompression::None]
        .into_iter()
        .enumerate()
        .map(|(i, compression)| {
            let opts = WriterOptions {
                chunk_max_duration_ns: 50_000_000,
                compression,
                ..WriterOptions::default()
            };
            let dir = tmp.join(&format!("small{i}"));
            let (w, _, _) = write_three_topics(&dir, opts, 40, 5_000_000);
            std::fs::read(w.finish().unwrap().mcap_path).unwrap()
        })
        .collect();
    let path = tmp.join("f.mcap");
    let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut exercised = 0;
    // EMA_BAG_FUZZ_ITERS raises the count for a longer local run.
    let iters: usize = std::env::var("EMA_BAG_FUZZ_ITERS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1500);
    for _ in 0..iters {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut bad = bags[(seed >> 7) as usize % 2].clone();
        let pos = (seed >> 33) as usize % bad.len();
        bad[pos] = (seed >> 13) as u8;
        if seed.is_multiple_of(3) {
            bad.truncate(pos.max(1));
        }
        write_file(&path, &bad);
        for r in [BagReader::open(&path), BagReader::recover(&path)]
            .into_iter()
            .flatten()
        {
            exercised += 1;
            let _ = r.messages().count();
            let _ = r.topics().len();
        }
    }
    assert!(exercised > 1000);
}
