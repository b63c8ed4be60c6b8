//! Persistence counter of a health monitor `[A14]`, kept in time so that
//! the same code serves the 10 kHz MON lane (every sample adds `Ts`) and
//! the topic-rate monitor node (each update adds the real interval):
//! the counter in samples is `elapsed / Ts`.
//!
//! An update that spans more than one `Ts` (the monitor node at topic rate)
//! counts the symptom time *within* the interval: the monitored value is
//! taken as linear between the interval's two samples `v0`, `v1`, so the
//! symptom `v > L` holds for
//!
//! ```text
//! t_up = dt                                  if v0 > L and v1 > L
//!      = 0                                   if v0 ≤ L and v1 ≤ L
//!      = dt · (max(v0, v1) − L) / |v1 − v0|   otherwise
//! ```
//!
//! and lapses for `dt − t_up`, in the order the crossing gives (a rising
//! value lapses first, a falling one holds first). A short excursion seen in
//! one 1 ms sample then counts for the part of the period it lasted, as the
//! 10 kHz MON lane counts it, rather than for the whole period. Within one
//! `Ts` (the MON lane itself) every sample counts for its interval as before.

use crate::params::PersistenceRule;

/// Persistence state: symptom time accumulated [ns].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Persistence {
    rule: PersistenceRule,
    ts_ns: u64,
    inv_ts_ns: f64,
    limit_ns: u64,
    acc_ns: u64,
    confirmed: bool,
    /// The previous sample's value (NaN: none since the start, a reset or
    /// a stale input) [the monitor's unit].
    last: f64,
}

impl Persistence {
    /// Confirms after `count` samples of `ts_ns` [ns] with the symptom.
    pub fn new(rule: PersistenceRule, count: u32, ts_ns: u64) -> Self {
        Self {
            rule,
            ts_ns: ts_ns.max(1),
            inv_ts_ns: 1.0 / ts_ns.max(1) as f64,
            limit_ns: count as u64 * ts_ns.max(1),
            acc_ns: 0,
            confirmed: false,
            last: f64::NAN,
        }
    }

    /// One update over `dt_ns` [ns]: up while the symptom holds, down (floor
    /// 0) or reset otherwise. Returns true when this update confirms.
    /// Once confirmed the fault stays latched.
    #[inline]
    pub fn update(&mut self, symptom: bool, dt_ns: u64) -> bool {
        if !symptom && self.acc_ns == 0 && self.limit_ns > 0 {
            // The usual state: nothing accumulated and no symptom. Both
            // rules keep 0, and 0 confirms only with a zero limit.
            return false;
        }
        if symptom {
            self.acc_ns = self.acc_ns.saturating_add(dt_ns);
        } else {
            match self.rule {
                PersistenceRule::UpDown => self.acc_ns = self.acc_ns.saturating_sub(dt_ns),
                PersistenceRule::Reset => self.acc_ns = 0,
            }
        }
        if !self.confirmed && self.acc_ns >= self.limit_ns {
            self.confirmed = true;
            return true;
        }
        false
    }

    /// One update over `dt_ns` [ns] ending with the value `v1`, symptom
    /// `v1 > limit`; over an interval longer than `Ts` that follows a
    /// sample, the symptom time is interpolated from that sample's value
    /// to `v1` (module doc). Returns true when this update confirms.
    #[inline]
    pub fn update_value(&mut self, v1: f64, limit: f64, dt_ns: u64) -> bool {
        if dt_ns <= self.ts_ns {
            // Within one Ts (the MON lane, every sample): the plain rule;
            // the previous value only matters to a longer interval.
            self.last = v1;
            return self.update(v1 > limit, dt_ns);
        }
        let v0 = std::mem::replace(&mut self.last, v1);
        if !v0.is_finite() {
            return self.update(v1 > limit, dt_ns);
        }
        let (a0, a1) = (v0 > limit, v1 > limit);
        if a0 == a1 {
            return self.update(a1, dt_ns);
        }
        let frac = ((v0.max(v1) - limit) / (v1 - v0).abs()).clamp(0.0, 1.0);
        let up_ns = ((dt_ns as f64) * frac).round() as u64;
        let down_ns = dt_ns - up_ns.min(dt_ns);
        if a1 {
            // Rising: below the limit first, then above it.
            self.update(false, down_ns) | self.update(true, up_ns)
        } else {
            // Falling: above first (a confirmation there counts), then below.
            self.update(true, up_ns) | self.update(false, down_ns)
        }
    }

    /// Counter in samples of `Ts`: `⌊elapsed / Ts⌋` (by a float product:
    /// the +0.5 ns keeps exact multiples exact; no 64-bit division in the
    /// 10 kHz loop).
    #[inline]
    pub fn counter(&self) -> u32 {
        if self.acc_ns == 0 {
            return 0;
        }
        ((self.acc_ns as f64 + 0.5) * self.inv_ts_ns).min(u32::MAX as f64) as u32
    }

    /// Count at which the fault is confirmed.
    pub fn counter_limit(&self) -> u32 {
        (self.limit_ns / self.ts_ns) as u32
    }

    /// Latched.
    pub fn confirmed(&self) -> bool {
        self.confirmed
    }

    /// Forgets the previous sample (its input went stale): the next
    /// interval is not interpolated.
    pub fn forget(&mut self) {
        self.last = f64::NAN;
    }

    /// Clears counter and latch.
    pub fn reset(&mut self) {
        self.acc_ns = 0;
        self.confirmed = false;
        self.last = f64::NAN;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn up_down_confirms_after_count_net_samples() {
        let mut p = Persistence::new(PersistenceRule::UpDown, 5, 100);
        for _ in 0..4 {
            assert!(!p.update(true, 100));
        }
        assert!(!p.update(false, 100)); // 3
        assert!(!p.update(true, 100)); // 4
        assert!(p.update(true, 100)); // 5 → confirmed
        assert!(p.confirmed());
        assert!(!p.update(false, 100));
        assert!(p.confirmed(), "latched");
    }

    #[test]
    fn an_interval_longer_than_ts_counts_the_interpolated_symptom_time() {
        // Ts = 100 ns, 10 samples to confirm; updates of 1000 ns.
        let mut p = Persistence::new(PersistenceRule::UpDown, 10, 100);
        assert!(!p.update_value(1.0, 4.4, 1000), "no previous sample");
        // 1 → 6 across the limit 4.4: above for (6 − 4.4)/5 of the interval.
        assert!(!p.update_value(6.0, 4.4, 1000));
        assert_eq!(p.counter(), 3, "320 ns of symptom");
        // Falling 6 → 1: 320 ns up (640), then 680 ns down (0).
        assert!(!p.update_value(1.0, 4.4, 1000));
        assert_eq!(p.counter(), 0);
        // Wholly above: the whole interval, and a confirmation.
        p.update_value(6.0, 4.4, 1000);
        assert!(p.update_value(6.0, 4.4, 1000));
        // After a stale input, or over one Ts: the plain rule.
        let mut q = Persistence::new(PersistenceRule::UpDown, 10, 100);
        q.update_value(1.0, 4.4, 1000);
        q.forget();
        q.update_value(6.0, 4.4, 1000);
        assert_eq!(q.counter(), 10);
        let mut r = Persistence::new(PersistenceRule::UpDown, 10, 100);
        r.update_value(1.0, 4.4, 100);
        r.update_value(6.0, 4.4, 100);
        assert_eq!(r.counter(), 1);
    }

    #[test]
    fn a_falling_interval_confirms_on_its_symptom_part() {
        let mut p = Persistence::new(PersistenceRule::Reset, 10, 100);
        for _ in 0..9 {
            p.update_value(6.0, 4.4, 100);
        }
        // 900 ns accumulated; 6 → 1 holds 320 ns first: confirmed, latched.
        assert!(p.update_value(1.0, 4.4, 1000));
        assert!(p.confirmed());
    }

    #[test]
    fn reset_rule_restarts() {
        let mut p = Persistence::new(PersistenceRule::Reset, 3, 100);
        p.update(true, 100);
        p.update(true, 100);
        p.update(false, 100);
        assert_eq!(p.counter(), 0);
    }
}
