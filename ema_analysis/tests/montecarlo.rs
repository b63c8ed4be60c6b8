//! The Monte Carlo campaign: shards + merge are bit-identical to the whole
//! run (through JSON, as the CLI does), runs are deterministic, the seed
//! matters, and bad input is refused.

use ema_analysis::montecarlo::{merge, run_campaign, McConfig, McError, McResult, ShardSpec};
use ema_model::ModelParams;

fn small() -> McConfig {
    McConfig {
        n: 7,
        seed: 11,
        holds: 2,
        hold_time: 0.3,
        t_end: 0.15,
        ..McConfig::default()
    }
}

fn run(cfg: &McConfig, shard: ShardSpec) -> McResult {
    run_campaign(&ModelParams::default(), cfg, shard, &|_, _| {}).unwrap()
}

fn roundtrip(r: &McResult) -> McResult {
    McResult::from_json(&r.to_json()).unwrap()
}

#[test]
fn shards_merge_to_the_whole_run_bit_for_bit() {
    let cfg = small();
    let whole = run(&cfg, ShardSpec::WHOLE);
    assert_eq!(whole.transients.len(), 7);
    assert_eq!(whole.holds.len(), 2);
    // 3 shards of 2 holds: one shard has no hold at all.
    for n in [2u64, 3] {
        let mut parts: Vec<(String, McResult)> = (0..n)
            .map(|k| (format!("s{k}"), roundtrip(&run(&cfg, ShardSpec { k, n }))))
            .collect();
        parts.reverse();
        let merged = merge(parts).unwrap();
        assert_eq!(merged.to_json(), whole.to_json(), "{n} shards");
    }
}

#[test]
fn deterministic_and_seeded() {
    let cfg = small();
    let a = run(&cfg, ShardSpec::WHOLE);
    let b = run(&cfg, ShardSpec::WHOLE);
    assert_eq!(a.to_json(), b.to_json());
    let other = run(
        &McConfig {
            seed: 12,
            ..small()
        },
        ShardSpec::WHOLE,
    );
    assert_ne!(a.transients, other.transients);
    assert_ne!(a.campaign, other.campaign);
    // Samples differ from each other (hardover voltages drawn per index).
    assert_ne!(a.transients[0].vq, a.transients[1].vq);
    for s in &a.transients {
        assert!(s.vq.abs() <= 28.0 && s.vd.abs() <= 28.0);
        assert_eq!(s.outcomes.len(), 2);
    }
}

/// The paired variants: the literal OSM false-alarms in the Table 2 hold
/// (docs/model.md §8) and detects no later than the 0.3 Hz low-pass one.
#[test]
fn literal_osm_is_faster_and_false_alarms() {
    let cfg = McConfig {
        n: 4,
        holds: 1,
        hold_time: 1.0,
        t_end: 0.3,
        osm_variants: vec!["none".into(), "0.3".into()],
        ..small()
    };
    let r = run(&cfg, ShardSpec::WHOLE);
    assert_eq!(r.summary[0].osm, "none");
    assert_eq!(
        r.summary[0].false_alarms, 1,
        "literal OSM in a Table 2 hold"
    );
    for s in &r.transients {
        if let (Some(a), Some(b)) = (s.outcomes[0].t_fd, s.outcomes[1].t_fd) {
            assert!(
                a <= b + 1e-12,
                "sample {}: literal {a} default {b}",
                s.index
            );
        }
    }
    let v = &r.summary[1];
    assert_eq!(v.detected + v.missed, v.transients);
    assert_eq!(v.hist_t_fd.counts.iter().sum::<u64>(), v.detected);
}

#[test]
fn bad_merges_are_refused() {
    let cfg = small();
    let s0 = run(&cfg, ShardSpec { k: 0, n: 2 });
    let s1 = run(&cfg, ShardSpec { k: 1, n: 2 });
    let missing = merge(vec![("a".into(), s0.clone())]);
    assert!(matches!(missing, Err(McError::Missing { .. })));
    let twice = merge(vec![
        ("a".into(), s0.clone()),
        ("b".into(), s0.clone()),
        ("c".into(), s1.clone()),
    ]);
    assert!(matches!(twice, Err(McError::Overlap { .. })));
    let other = run(
        &McConfig {
            seed: 99,
            ..small()
        },
        ShardSpec { k: 1, n: 2 },
    );
    let mixed = merge(vec![("a".into(), s0.clone()), ("b".into(), other)]);
    assert!(matches!(
        mixed,
        Err(McError::Inconsistent { field: "seed", .. })
    ));
    let s1of3 = run(&cfg, ShardSpec { k: 1, n: 3 });
    let counts = merge(vec![("a".into(), s0.clone()), ("b".into(), s1of3)]);
    assert!(matches!(counts, Err(McError::Inconsistent { .. })));
    let mut bad = s1.clone();
    bad.transients.pop();
    assert!(matches!(
        merge(vec![("a".into(), s0), ("b".into(), bad)]),
        Err(McError::Corrupt { .. })
    ));
    assert!(matches!(merge(vec![]), Err(McError::NoInput)));
}

#[test]
fn bad_campaigns_are_refused() {
    let p = ModelParams::default();
    let none = |_: u64, _: u64| {};
    for cfg in [
        McConfig { n: 0, ..small() },
        McConfig {
            perturb_pct: 100.0,
            ..small()
        },
        McConfig {
            perturb_pct: f64::NAN,
            ..small()
        },
        McConfig {
            hold_time: 0.0,
            ..small()
        },
        McConfig {
            osm_variants: vec![],
            ..small()
        },
        McConfig {
            osm_variants: vec!["none".into(), "none".into()],
            ..small()
        },
        McConfig {
            osm_variants: vec!["fast".into()],
            ..small()
        },
    ] {
        assert!(
            run_campaign(&p, &cfg, ShardSpec::WHOLE, &none).is_err(),
            "{cfg:?}"
        );
    }
    assert!(run_campaign(&p, &small(), ShardSpec { k: 2, n: 2 }, &none).is_err());
    assert!(run_campaign(&p, &small(), ShardSpec { k: 0, n: 0 }, &none).is_err());
}
