//! Statistics of a campaign's records: percentiles, histograms, missed
//! detections and false alarms, per OSM variant. Computed from the records
//! in index order only, so a merged campaign's summary is bit-identical to
//! the unsharded run's.

use super::{Campaign, HoldSample, TransientSample};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Order statistics of a set of values (percentiles by linear
/// interpolation between closest ranks, `h = (n − 1) q`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Stats {
    /// Number of values.
    pub count: usize,
    /// Minimum.
    pub min: f64,
    /// 5th percentile.
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum.
    pub max: f64,
    /// Mean (summed in index order).
    pub mean: f64,
}

/// Percentile `q` in [0, 1] of ascending `sorted` (non-empty).
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * q;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

impl Stats {
    /// The statistics of `values` (in index order); None when empty.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        let mut s = values.to_vec();
        s.sort_by(f64::total_cmp);
        Some(Self {
            count: s.len(),
            min: s[0],
            p05: percentile(&s, 0.05),
            p50: percentile(&s, 0.50),
            p95: percentile(&s, 0.95),
            p99: percentile(&s, 0.99),
            max: s[s.len() - 1],
            mean,
        })
    }
}

/// Counts in equal bins over `[lo, hi]` (the last bin includes `hi`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Histogram {
    /// Lower edge.
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Counts per bin.
    pub counts: Vec<u64>,
}

impl Histogram {
    /// Bins `values` over `[lo, hi]` in `bins` bins.
    pub fn of(values: &[f64], lo: f64, hi: f64, bins: usize) -> Self {
        let mut counts = vec![0u64; bins];
        let w = (hi - lo) / bins as f64;
        for &v in values {
            let i = (((v - lo) / w).floor().max(0.0) as usize).min(bins - 1);
            counts[i] += 1;
        }
        Self { lo, hi, counts }
    }

    /// Bin edges (`counts.len() + 1` values).
    pub fn edges(&self) -> Vec<f64> {
        let n = self.counts.len();
        (0..=n)
            .map(|i| self.lo + (self.hi - self.lo) * i as f64 / n as f64)
            .collect()
    }
}

/// The figures of one OSM variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariantSummary {
    /// The OSM setting (`none`, `default` or a cut-off in Hz).
    pub osm: String,
    /// Transients run.
    pub transients: u64,
    /// Transients with a confirmed monitor by `t_end`.
    pub detected: u64,
    /// Transients without (missed detections).
    pub missed: u64,
    /// Missed detections whose deviation exceeded the hazard threshold.
    pub missed_hazardous: u64,
    /// How often each monitor confirmed first.
    pub first_monitor: BTreeMap<String, u64>,
    /// `t_FD` of the detected transients [s].
    pub t_fd: Option<Stats>,
    /// Largest deviation of every transient [rad].
    pub dev_max: Option<Stats>,
    /// Deviation at `t_FC` of the detected transients [rad].
    pub dev_at_fc: Option<Stats>,
    /// Histogram of `t_FD` [s].
    pub hist_t_fd: Histogram,
    /// Histogram of the largest deviation [rad].
    pub hist_dev_max: Histogram,
    /// Nominal holds run.
    pub holds: u64,
    /// Holds with any confirmed monitor (false alarms).
    pub false_alarms: u64,
    /// How often each monitor was confirmed in a hold.
    pub false_alarm_monitors: BTreeMap<String, u64>,
    /// Time of the first confirmation in the false-alarming holds [s].
    pub t_first_alarm: Option<Stats>,
    /// Simulated nominal time in all holds [s].
    pub hold_time_total: f64,
}

fn max_of(values: impl Iterator<Item = f64>) -> f64 {
    let m = values.fold(0.0f64, f64::max);
    if m > 0.0 {
        m
    } else {
        1.0
    }
}

/// Summarises the records (in index order) for every variant.
pub fn summarize(
    c: &Campaign,
    tr: &[TransientSample],
    holds: &[HoldSample],
) -> Vec<VariantSummary> {
    let nv = c.config.osm_variants.len();
    let bins = c.config.bins;
    let hi_tfd = max_of(
        tr.iter()
            .flat_map(|s| s.outcomes.iter().filter_map(|o| o.t_fd)),
    );
    let hi_dev = max_of(tr.iter().flat_map(|s| s.outcomes.iter().map(|o| o.dev_max)));
    (0..nv)
        .map(|v| {
            let outs: Vec<_> = tr.iter().map(|s| &s.outcomes[v]).collect();
            let t_fd: Vec<f64> = outs.iter().filter_map(|o| o.t_fd).collect();
            let dev: Vec<f64> = outs.iter().map(|o| o.dev_max).collect();
            let dev_fc: Vec<f64> = outs.iter().filter_map(|o| o.dev_at_fc).collect();
            let mut first = BTreeMap::new();
            for o in &outs {
                if let Some(m) = &o.first_monitor {
                    *first.entry(m.clone()).or_insert(0) += 1;
                }
            }
            let missed: Vec<_> = outs.iter().filter(|o| o.t_fd.is_none()).collect();
            let hold_outs: Vec<_> = holds.iter().map(|h| &h.outcomes[v]).collect();
            let mut fam = BTreeMap::new();
            for h in &hold_outs {
                for m in &h.confirmed {
                    *fam.entry(m.clone()).or_insert(0) += 1;
                }
            }
            let t_first: Vec<f64> = hold_outs.iter().filter_map(|h| h.t_first).collect();
            VariantSummary {
                osm: c.config.osm_variants[v].clone(),
                transients: outs.len() as u64,
                detected: t_fd.len() as u64,
                missed: missed.len() as u64,
                missed_hazardous: missed
                    .iter()
                    .filter(|o| o.dev_max > c.hazard_threshold)
                    .count() as u64,
                first_monitor: first,
                t_fd: Stats::of(&t_fd),
                dev_max: Stats::of(&dev),
                dev_at_fc: Stats::of(&dev_fc),
                hist_t_fd: Histogram::of(&t_fd, 0.0, hi_tfd, bins),
                hist_dev_max: Histogram::of(&dev, 0.0, hi_dev, bins),
                holds: hold_outs.len() as u64,
                false_alarms: hold_outs.iter().filter(|h| !h.confirmed.is_empty()).count() as u64,
                false_alarm_monitors: fam,
                t_first_alarm: Stats::of(&t_first),
                hold_time_total: hold_outs.len() as f64 * c.config.hold_time,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate() {
        let s = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(percentile(&s, 0.5), 3.0);
        assert_eq!(percentile(&s, 0.0), 1.0);
        assert_eq!(percentile(&s, 1.0), 5.0);
        assert!((percentile(&s, 0.05) - 1.2).abs() < 1e-12);
        assert!(Stats::of(&[]).is_none());
    }

    #[test]
    fn histogram_counts_every_value() {
        let h = Histogram::of(&[0.0, 0.5, 1.0, 0.99], 0.0, 1.0, 2);
        assert_eq!(h.counts, vec![1, 3]);
        assert_eq!(h.edges(), vec![0.0, 0.5, 1.0]);
    }
}
