//! Persistence counter of a health monitor `[A14]`, kept in time so that
//! the same code serves the 10 kHz MON lane (every sample adds `Ts`) and
//! the topic-rate monitor node (each update adds the real interval):
//! the counter in samples is `elapsed / Ts`.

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
        }
    }

    /// One update over `dt_ns` [ns]: up while the symptom holds, down (floor
    /// 0) or reset otherwise. Returns true when this update confirms.
    /// Once confirmed the fault stays latched.
    #[inline]
    pub fn update(&mut self, symptom: bool, dt_ns: u64) -> bool {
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

    /// Clears counter and latch.
    pub fn reset(&mut self) {
        self.acc_ns = 0;
        self.confirmed = false;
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
    fn reset_rule_restarts() {
        let mut p = Persistence::new(PersistenceRule::Reset, 3, 100);
        p.update(true, 100);
        p.update(true, 100);
        p.update(false, 100);
        assert_eq!(p.counter(), 0);
    }
}
