//! [`Cadence`]: when a node's `diagnostics` array is due.
//!
//! Both nodes of the suite publish `diagnostic_msgs/DiagnosticArray` the way
//! `diagnostic_updater` users expect: one array every period, and one soon
//! after anything a reader acts on changes, without flooding the topic
//! while it changes on every sample. With `t` the time of the call and
//! `t_sent` that of the last array sent:
//!
//! ```text
//! due  ⇔  no array sent yet
//!      ∨  t − t_sent ≥ period
//!      ∨  (a change is pending  ∧  t − t_sent ≥ holdoff)
//! ```
//!
//! "A change" is a new value of the caller's signature `S` (levels, flags,
//! counters: whatever the array reports that a reader acts on). Times are
//! nanoseconds on whichever clock the node runs its diagnostics on (node
//! time for the twin, the wall clock for the monitor); a clock that steps
//! back makes the next array due at once.

/// The suite's hold-off between two arrays sent on a change (20 ms): a
/// symptom flickering at the 10 kHz model rate adds at most 50 arrays/s.
pub const HOLDOFF: std::time::Duration = std::time::Duration::from_millis(20);

/// [`HOLDOFF`] in nanoseconds, as [`Cadence::new`] takes it.
pub const HOLDOFF_NS: i64 = HOLDOFF.as_nanos() as i64;

/// The publish decision of one `diagnostics` stream (see the module doc).
#[derive(Debug, Clone)]
pub struct Cadence<S> {
    period_ns: i64,
    holdoff_ns: i64,
    last_sent_ns: Option<i64>,
    last: Option<S>,
    pending: bool,
}

impl<S: Copy + PartialEq> Cadence<S> {
    /// Arrays every `period_s` [s], and `holdoff_ns` [ns] after the last
    /// one when a change is pending.
    pub fn new(period_s: f64, holdoff_ns: i64) -> Cadence<S> {
        Cadence {
            period_ns: (period_s * 1e9).round() as i64,
            holdoff_ns,
            last_sent_ns: None,
            last: None,
            pending: false,
        }
    }

    /// Notes the current signature: a value other than the last one noted
    /// (or `changed`, for changes the signature does not hold) makes a
    /// change pending.
    pub fn observe(&mut self, signature: S, changed: bool) {
        if self.last != Some(signature) || changed {
            self.last = Some(signature);
            self.pending = true;
        }
    }

    /// Whether an array is due at `now_ns` [ns].
    pub fn due(&self, now_ns: i64) -> bool {
        match self.last_sent_ns {
            None => true,
            Some(t) => {
                let since = now_ns.saturating_sub(t);
                since < 0 || since >= self.period_ns || (self.pending && since >= self.holdoff_ns)
            }
        }
    }

    /// Records that an array was sent at `now_ns` [ns]: no change is
    /// pending any more.
    pub fn sent(&mut self, now_ns: i64) {
        self.last_sent_ns = Some(now_ns);
        self.pending = false;
    }

    /// [`observe`](Self::observe), then [`due`](Self::due), then, when due,
    /// [`sent`](Self::sent): for a filter that forwards what it lets through.
    pub fn pass(&mut self, signature: S, changed: bool, now_ns: i64) -> bool {
        self.observe(signature, changed);
        let due = self.due(now_ns);
        if due {
            self.sent(now_ns);
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    #[test]
    fn first_then_periods_then_changes_after_the_holdoff() {
        let mut c = Cadence::<u8>::new(1.0, 20 * MS);
        assert!(c.pass(0, false, 0), "the first array is due at once");
        assert!(
            !c.pass(0, false, 999 * MS),
            "nothing changed, within the period"
        );
        assert!(c.pass(0, false, 1000 * MS), "the period");
        assert!(
            !c.pass(1, false, 1010 * MS),
            "a change within the hold-off waits"
        );
        assert!(c.pass(1, false, 1020 * MS), "then goes out at the hold-off");
        assert!(!c.pass(1, false, 1025 * MS), "once");
        assert!(
            !c.pass(1, true, 1030 * MS),
            "a flagged change waits for the hold-off too"
        );
        assert!(
            c.pass(1, false, 1040 * MS),
            "then goes out although the signature is the same"
        );
        assert!(
            c.pass(2, false, 1100 * MS),
            "a change long after the last array goes out at once"
        );
    }

    #[test]
    fn observe_and_due_do_not_send() {
        let mut c = Cadence::<u8>::new(1.0, 20 * MS);
        c.sent(0);
        c.observe(3, false);
        assert!(c.due(20 * MS));
        assert!(c.due(20 * MS), "due stays due until sent");
        c.sent(20 * MS);
        assert!(!c.due(40 * MS));
    }

    #[test]
    fn a_clock_that_steps_back_makes_it_due() {
        let mut c = Cadence::<u8>::new(1.0, 20 * MS);
        c.sent(5000 * MS);
        assert!(c.due(4000 * MS));
    }
}
