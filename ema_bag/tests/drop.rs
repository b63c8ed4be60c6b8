//! A writer dropped without `finish()` still leaves a finished, valid bag;
//! `close()` through `&mut` (a Ctrl-C path) is idempotent and stops writes.

mod common;

use std::sync::{Arc, Mutex};

use common::*;
use ema_bag::{BagError, BagMetadata, BagReader, BagWriter, QosProfile, WriterOptions};

#[test]
fn drop_without_finish_leaves_a_valid_bag() {
    let tmp = TempDir::new("drop");
    let dir = tmp.join("d");
    let (w, expected, _) = write_three_topics(&dir, WriterOptions::default(), 1200, 1_000_000);
    drop(w);
    let r = BagReader::open(&dir).expect("a dropped writer's bag opens normally");
    assert_eq!(read_all(&r), expected);
    let m = BagMetadata::read(&dir.join("metadata.yaml")).unwrap();
    assert_eq!(m.message_count, expected.len() as u64);
    // And it is indexed: a summary with chunk indexes.
    let bytes = std::fs::read(dir.join("d_0.mcap")).unwrap();
    assert!(chunk_indexes(&bytes).len() >= 2);
}

#[test]
fn close_is_idempotent_and_stops_writes() {
    let tmp = TempDir::new("close");
    let dir = tmp.join("c");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    w.write(a, T0, T0, &float64_cdr(3.0)).unwrap();
    let first = w.close().unwrap();
    assert_eq!(first.message_count, 1);
    assert!(matches!(
        w.write(a, T0 + 1, T0 + 1, &float64_cdr(4.0)),
        Err(BagError::Finished)
    ));
    assert!(matches!(
        w.add_topic(float64_topic("/b", QosProfile::default())),
        Err(BagError::Finished)
    ));
    assert_eq!(w.close().unwrap(), first);
    assert_eq!(w.finish().unwrap(), first);
    assert_eq!(BagReader::open(&dir).unwrap().message_count(), 1);
}

#[test]
fn another_thread_can_finish_the_bag() {
    // The shape of a Ctrl-C handler: the writer behind a mutex, finished from elsewhere.
    let tmp = TempDir::new("thread");
    let dir = tmp.join("t");
    let mut w = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let a = w
        .add_topic(float64_topic("/a", QosProfile::default()))
        .unwrap();
    let shared = Arc::new(Mutex::new(w));
    let producer = {
        let shared = shared.clone();
        std::thread::spawn(move || {
            let mut written = 0u64;
            for i in 0..100_000u64 {
                let mut w = shared.lock().unwrap();
                match w.write(a, T0 + i * 1_000, T0, &float64_cdr(i as f64)) {
                    Ok(()) => written += 1,
                    Err(BagError::Finished) => break,
                    Err(e) => panic!("{e}"),
                }
            }
            written
        })
    };
    std::thread::sleep(std::time::Duration::from_millis(20));
    let summary = shared.lock().unwrap().close().unwrap();
    let written = producer.join().unwrap();
    assert_eq!(summary.message_count, written);
    let r = BagReader::open(&dir).unwrap();
    assert_eq!(r.message_count(), written);
    assert_eq!(r.messages().count() as u64, written);
}
