//! Pacing of the model thread: when (wall clock) each published sample is
//! due and how the thread waits for it (which samples are published and how
//! late they went out: [`crate::output::schedule`]).
//!
//! Waiting for a deadline ([`Pacer::wait_until`]): the thread sleeps until
//! `due - spin` (absolute deadline, so wake-up errors never accumulate) and
//! spins on the monotonic clock for the last `spin` seconds
//! (`node.spin_before_deadline`). A sleeping thread pays the wake-up latency
//! of the scheduler (tens of µs on a busy core with SCHED_FIFO, up to
//! milliseconds for an idle virtual CPU or under CFS load); the spin hides
//! the part of it shorter than `spin`, at the cost of `spin × rate` of a
//! core (20 % at 1 kHz with the default 0.2 ms).

use std::time::{Duration, Instant};

use crate::config::TimeMode;

/// Maps node time to the wall-clock instant at which it is due.
#[derive(Debug, Clone, Copy)]
pub struct Pacer {
    start: Instant,
    /// Wall seconds per node second; `None`: as fast as possible.
    wall_per_node: Option<f64>,
    /// The final stretch spun instead of slept.
    spin: Duration,
}

/// How [`Pacer::wait_until`] ended.
#[derive(Debug, PartialEq, Eq)]
pub enum Wait<T> {
    /// The deadline has passed.
    Due,
    /// `interrupt` returned this during the sleep.
    Interrupted(T),
}

impl Pacer {
    /// The pacer of `mode` (`scale`: node seconds per wall second) whose
    /// node time 0 is `start`; it spins for the last `spin` before each
    /// deadline.
    pub fn new(mode: TimeMode, scale: f64, start: Instant, spin: Duration) -> Pacer {
        let wall_per_node = match mode {
            TimeMode::Realtime => Some(1.0),
            TimeMode::Scaled => Some(1.0 / scale),
            TimeMode::Fast => None,
        };
        Pacer {
            start,
            wall_per_node,
            spin,
        }
    }

    /// Whether the twin is paced (not `fast`).
    pub fn paced(&self) -> bool {
        self.wall_per_node.is_some()
    }

    /// The instant node time `node_ns` [ns] is due, if paced.
    pub fn due(&self, node_ns: i64) -> Option<Instant> {
        let f = self.wall_per_node?;
        let wall = Duration::from_secs_f64((node_ns.max(0) as f64 * 1e-9 * f).min(1e12));
        Some(self.start + wall)
    }

    /// Waits until `due`: `sleep(timeout)` (which may return early with a
    /// value, e.g. a request that arrived) until `due - spin`, then spins.
    /// The spin is not interrupted: what arrives then waits for the next
    /// iteration (at most `spin`).
    pub fn wait_until<T>(
        &self,
        due: Instant,
        mut sleep: impl FnMut(Duration) -> Option<T>,
    ) -> Wait<T> {
        let wake = due.checked_sub(self.spin).unwrap_or(due);
        loop {
            let now = Instant::now();
            if now >= wake {
                break;
            }
            if let Some(v) = sleep(wake - now) {
                return Wait::Interrupted(v);
            }
        }
        while Instant::now() < due {
            std::hint::spin_loop();
        }
        Wait::Due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pacer_scales_node_time() {
        let now = Instant::now();
        let p = Pacer::new(TimeMode::Scaled, 2.0, now, Duration::ZERO);
        let d = p.due(1_000_000_000).unwrap() - p.due(0).unwrap();
        assert!((d.as_secs_f64() - 0.5).abs() < 1e-9);
        assert!(Pacer::new(TimeMode::Fast, 1.0, now, Duration::ZERO)
            .due(5)
            .is_none());
    }

    #[test]
    fn wait_sleeps_then_spins_to_the_deadline() {
        let spin = Duration::from_millis(2);
        let p = Pacer::new(TimeMode::Realtime, 1.0, Instant::now(), spin);
        let due = Instant::now() + Duration::from_millis(5);
        let mut slept_until = None;
        let r: Wait<()> = p.wait_until(due, |d| {
            std::thread::sleep(d);
            slept_until = Some(Instant::now());
            None
        });
        assert_eq!(r, Wait::Due);
        assert!(Instant::now() >= due);
        // The sleep aimed at due - spin (it may overshoot, never undershoot).
        assert!(slept_until.unwrap() + spin >= due);
        let early = p.wait_until(Instant::now() + Duration::from_secs(5), |_| Some(7));
        assert_eq!(early, Wait::Interrupted(7));
    }
}
