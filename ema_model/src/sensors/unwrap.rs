//! Turn counting of a single-turn motor angle and homing (§3).

use std::f64::consts::{PI, TAU};

/// Unwraps a single-turn angle in [−π, π) into a multi-turn angle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Unwrapper {
    prev: f64,
    turns: i64,
}

impl Unwrapper {
    /// Homing: sets the turn count so that the unwrapped value of the
    /// reading `wrapped` is the one nearest `expected` [rad].
    pub fn home(wrapped: f64, expected: f64) -> Self {
        let turns = ((expected - wrapped) / TAU).round() as i64;
        Self {
            prev: wrapped,
            turns,
        }
    }

    /// Next reading → unwrapped angle [rad]. Assumes less than half a turn
    /// between readings.
    #[inline]
    pub fn update(&mut self, wrapped: f64) -> f64 {
        let d = wrapped - self.prev;
        if d > PI {
            self.turns -= 1;
        } else if d < -PI {
            self.turns += 1;
        }
        self.prev = wrapped;
        wrapped + TAU * self.turns as f64
    }

    /// The current unwrapped value.
    pub fn value(&self) -> f64 {
        self.prev + TAU * self.turns as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensors::channel::wrap_pi;

    #[test]
    fn follows_many_turns_both_ways() {
        let mut u = Unwrapper::home(wrap_pi(75.0), 75.1);
        assert!((u.value() - 75.0).abs() < 1e-12);
        let mut x: f64 = 75.0;
        for k in 0..20_000 {
            x += if k < 10_000 { 0.3 } else { -0.45 };
            let y = u.update(wrap_pi(x));
            assert!((y - x).abs() < 1e-9, "{y} {x}");
        }
    }
}
