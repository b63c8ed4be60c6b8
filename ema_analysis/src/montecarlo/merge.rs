//! Merging shard results into the whole campaign's result.

use super::{summarize, Campaign, McError, McResult, ShardSpec};

fn first_difference(a: &Campaign, b: &Campaign) -> Option<&'static str> {
    let (x, y) = (&a.config, &b.config);
    [
        ("n", x.n == y.n),
        ("seed", x.seed == y.seed),
        ("perturb_pct", x.perturb_pct == y.perturb_pct),
        ("holds", x.holds == y.holds),
        ("hold_time", x.hold_time == y.hold_time),
        ("t_end", x.t_end == y.t_end),
        ("settle", x.settle == y.settle),
        ("sensors", x.sensors == y.sensors),
        ("osm_variants", x.osm_variants == y.osm_variants),
        ("bins", x.bins == y.bins),
        (
            "params_fingerprint",
            a.params_fingerprint == b.params_fingerprint,
        ),
        ("hazard_threshold", a.hazard_threshold == b.hazard_threshold),
    ]
    .into_iter()
    .find(|(_, same)| !same)
    .map(|(f, _)| f)
}

/// Combines named shard results into the whole campaign's result, exactly
/// as the unsharded run would have produced it. Refuses shards of different
/// campaigns, a shard given twice, missing shards and records that do not
/// match their shard.
pub fn merge(parts: Vec<(String, McResult)>) -> Result<McResult, McError> {
    let Some((first_name, first)) = parts.first() else {
        return Err(McError::NoInput);
    };
    let c = first.campaign.clone();
    let n = first.shard.n;
    let mut slots: Vec<Option<usize>> = vec![None; n as usize];
    for (idx, (name, r)) in parts.iter().enumerate() {
        if let Some(field) = first_difference(&c, &r.campaign) {
            return Err(McError::Inconsistent {
                part: name.clone(),
                first: first_name.clone(),
                field,
            });
        }
        if r.shard.n != n {
            return Err(McError::Inconsistent {
                part: name.clone(),
                first: first_name.clone(),
                field: "shard count N",
            });
        }
        if r.shard.k >= n {
            return Err(McError::Shard(format!("{}/{}", r.shard.k, r.shard.n)));
        }
        if let Some(prev) = slots[r.shard.k as usize] {
            return Err(McError::Overlap {
                k: r.shard.k,
                n,
                a: parts[prev].0.clone(),
                b: name.clone(),
            });
        }
        slots[r.shard.k as usize] = Some(idx);
        let corrupt = |reason: String| McError::Corrupt {
            part: name.clone(),
            k: r.shard.k,
            n,
            reason,
        };
        let nv = c.config.osm_variants.len();
        let want_t: Vec<u64> = r.shard.range(c.config.n).collect();
        let got_t: Vec<u64> = r.transients.iter().map(|s| s.index).collect();
        if want_t != got_t {
            return Err(corrupt("transient indices".into()));
        }
        let want_h: Vec<u64> = r.shard.range(c.config.holds).collect();
        let got_h: Vec<u64> = r.holds.iter().map(|s| s.index).collect();
        if want_h != got_h {
            return Err(corrupt("hold indices".into()));
        }
        if r.transients.iter().any(|s| s.outcomes.len() != nv)
            || r.holds.iter().any(|s| s.outcomes.len() != nv)
        {
            return Err(corrupt("outcomes per OSM variant".into()));
        }
    }
    let missing: Vec<u64> = (0..n).filter(|k| slots[*k as usize].is_none()).collect();
    if !missing.is_empty() {
        return Err(McError::Missing { missing, n });
    }
    let mut transients = Vec::new();
    let mut holds = Vec::new();
    for slot in slots.into_iter().flatten() {
        transients.extend(parts[slot].1.transients.iter().cloned());
        holds.extend(parts[slot].1.holds.iter().cloned());
    }
    let summary = summarize(&c, &transients, &holds);
    Ok(McResult {
        campaign: c,
        shard: ShardSpec::WHOLE,
        transients,
        holds,
        summary,
    })
}
