//! Which control samples the node publishes ([`Schedule`]) and how the
//! publishes kept up with their deadlines ([`TimingStats`], with the
//! lateness histogram the diagnostics take percentiles from). Pure
//! bookkeeping: the model thread of `ema_twin run` fills it, and
//! `--record` bags use the same schedule.

/// Which control samples of a run are published: the `n`-th publish is
/// sample `k_n = round(n / (rate Ts))`, so any `publish_rate <= 1/Ts` works
/// (non-integer ratios alternate between the two nearest spacings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    samples_per_publish: f64,
}

impl Schedule {
    /// Publishing at `rate` [Hz] of node time with control period `ts` [s].
    pub fn new(rate: f64, ts: f64) -> Schedule {
        Schedule {
            samples_per_publish: (1.0 / (rate * ts)).max(1.0),
        }
    }

    /// The sample index of publish `n` of a run.
    pub fn sample_of(&self, n: u64) -> u64 {
        (n as f64 * self.samples_per_publish).round() as u64
    }

    /// The publish period [s of node time].
    pub fn period(&self, ts: f64) -> f64 {
        self.samples_per_publish * ts
    }
}

/// Bins per octave of [`LatenessHistogram`].
const BINS_PER_OCTAVE: usize = 4;
/// Octaves above 1 µs that [`LatenessHistogram`] resolves: up to 2^20 µs ≈ 1 s.
const OCTAVES: usize = 20;
/// Bins of [`LatenessHistogram`]: 1 µs · 2^(i/4) for `i` up to 4 · 20.
pub const LATENESS_BINS: usize = OCTAVES * BINS_PER_OCTAVE + 1;

/// Counts of publish lateness in logarithmic bins (4 per octave, ±9 % of
/// the value): bin 0 holds ≤ 1 µs, bin `i` holds (2^((i−1)/4), 2^(i/4)] µs,
/// the last bin everything above 1 s. Fixed size, no heap: it travels with
/// the snapshots. Cumulative; the difference of two gives a window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatenessHistogram {
    counts: [u32; LATENESS_BINS],
}

impl Default for LatenessHistogram {
    fn default() -> Self {
        LatenessHistogram {
            counts: [0; LATENESS_BINS],
        }
    }
}

impl LatenessHistogram {
    /// Upper edge of bin `i` [s].
    fn edge_s(i: usize) -> f64 {
        1e-6 * (i as f64 / BINS_PER_OCTAVE as f64).exp2()
    }

    /// Counts one lateness `late_s` [s] (negative counts as 0).
    pub fn record(&mut self, late_s: f64) {
        let us = late_s * 1e6;
        let i = if us <= 1.0 {
            0
        } else {
            ((us.log2() * BINS_PER_OCTAVE as f64).ceil() as usize).min(LATENESS_BINS - 1)
        };
        self.counts[i] = self.counts[i].saturating_add(1);
    }

    /// Publishes counted.
    pub fn total(&self) -> u64 {
        self.counts.iter().map(|&c| u64::from(c)).sum()
    }

    /// The counts since `earlier` (a previous value of the same histogram).
    pub fn since(&self, earlier: &LatenessHistogram) -> LatenessHistogram {
        let mut out = *self;
        for (c, e) in out.counts.iter_mut().zip(earlier.counts) {
            *c = c.saturating_sub(e);
        }
        out
    }

    /// The `q`-quantile (0..1) [s], as the upper edge of its bin (so an
    /// upper bound within 19 %); `None` if empty.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        let total = self.total();
        if total == 0 {
            return None;
        }
        let rank = ((q.clamp(0.0, 1.0) * total as f64).ceil() as u64).max(1);
        let mut seen = 0;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += u64::from(c);
            if seen >= rank {
                return Some(Self::edge_s(i));
            }
        }
        Some(Self::edge_s(LATENESS_BINS - 1))
    }
}

/// How the model thread kept up; travels with every snapshot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TimingStats {
    /// Snapshots published (every message handed to DDS).
    pub sent: u64,
    /// Snapshots of which at least one message could not be handed to DDS
    /// (a reliable reader's send window was full): publishes lost.
    pub dropped: u64,
    /// Messages DDS refused, over all topics.
    pub failed_messages: u64,
    /// Publishes that went out more than one publish period after they were due.
    pub late: u64,
    /// Largest lateness seen [s].
    pub max_late_s: f64,
    /// Lateness of the last publish [s] (0 in `fast`).
    pub lag_s: f64,
    /// Lateness of every publish (paced modes).
    pub lateness: LatenessHistogram,
}

impl TimingStats {
    /// Records that a publish went out `late_s` [s] after it was due, with
    /// publish period `period_s` [s of wall time].
    pub fn record_lateness(&mut self, late_s: f64, period_s: f64) {
        self.lag_s = late_s;
        if late_s > self.max_late_s {
            self.max_late_s = late_s;
        }
        if late_s > period_s {
            self.late += 1;
        }
        self.lateness.record(late_s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_spaces_samples_evenly() {
        let s = Schedule::new(1000.0, 1e-4);
        assert_eq!(
            (0..4).map(|n| s.sample_of(n)).collect::<Vec<_>>(),
            [0, 10, 20, 30]
        );
        let odd = Schedule::new(3000.0, 1e-4);
        assert_eq!(
            (0..4).map(|n| odd.sample_of(n)).collect::<Vec<_>>(),
            [0, 3, 7, 10]
        );
        let all = Schedule::new(10_000.0, 1e-4);
        assert_eq!(all.sample_of(7), 7);
        assert!((s.period(1e-4) - 1e-3).abs() < 1e-15);
    }

    #[test]
    fn lateness_is_counted_beyond_one_period() {
        let mut t = TimingStats::default();
        t.record_lateness(0.0002, 0.001);
        t.record_lateness(0.003, 0.001);
        t.record_lateness(0.0001, 0.001);
        assert_eq!(t.late, 1);
        assert_eq!(t.max_late_s, 0.003);
        assert_eq!(t.lag_s, 0.0001);
        assert_eq!(t.lateness.total(), 3);
    }

    #[test]
    fn histogram_quantiles_bound_the_values() {
        let mut h = LatenessHistogram::default();
        assert_eq!(h.quantile(0.5), None);
        // 990 publishes at 10 µs, 10 at 3 ms.
        for _ in 0..990 {
            h.record(10e-6);
        }
        let before = h;
        for _ in 0..10 {
            h.record(3e-3);
        }
        let p50 = h.quantile(0.5).unwrap();
        assert!((10e-6..10e-6 * 1.19).contains(&p50), "{p50}");
        let p99 = h.quantile(0.99).unwrap();
        assert!((10e-6..10e-6 * 1.19).contains(&p99), "{p99}");
        let p999 = h.quantile(0.999).unwrap();
        assert!((3e-3..3e-3 * 1.19).contains(&p999), "{p999}");
        let window = h.since(&before);
        assert_eq!(window.total(), 10);
        assert!(window.quantile(0.5).unwrap() >= 3e-3);
        let mut edge = LatenessHistogram::default();
        edge.record(-1.0);
        edge.record(50.0);
        assert_eq!(edge.quantile(0.0), Some(1e-6));
        assert!(edge.quantile(1.0).unwrap() > 1.0);
    }
}
