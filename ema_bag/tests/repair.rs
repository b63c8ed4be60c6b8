//! `repair` turns a killed recording into a finished bag holding what recover finds.

mod common;

use common::*;
use ema_bag::{repair, BagError, BagReader, WriterOptions};

#[test]
fn repair_finishes_a_killed_bag() {
    let tmp = TempDir::new("repair");
    let src = tmp.join("killed");
    let (w, expected, _) = write_three_topics(&src, WriterOptions::default(), 1800, 1_000_000);
    std::mem::forget(w); // as after SIGKILL
    assert!(matches!(
        BagReader::open(&src),
        Err(BagError::Truncated { .. })
    ));

    let dst = tmp.join("fixed");
    let (summary, report) = repair(&src, &dst, WriterOptions::default()).unwrap();
    let want: Vec<Expected> = expected
        .into_iter()
        .filter(|m| m.log_time_ns < T0 + 1_000_000_000)
        .collect();
    assert_eq!(report.messages(), want.len() as u64);
    assert_eq!(summary.message_count, want.len() as u64);
    let r = BagReader::open(&dst).unwrap();
    assert_eq!(read_all(&r), want);
    let src_topics = BagReader::recover(&src).unwrap().topics().to_vec();
    for (a, b) in r.topics().iter().zip(&src_topics) {
        assert_eq!(
            (&a.name, &a.type_name, &a.schema_text, &a.type_hash),
            (&b.name, &b.type_name, &b.schema_text, &b.type_hash)
        );
        assert_eq!(a.qos_profiles().unwrap(), b.qos_profiles().unwrap());
    }
    assert!(r.metadata().is_some());
}
