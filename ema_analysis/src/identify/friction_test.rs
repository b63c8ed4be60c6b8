//! Test 6 (beyond the paper's §2.3 list): the output friction at constant
//! speed, the speed imposed by the bench's drive motor.
//!
//! Why: test 5 drives the output through the soft test-5 speed loop. Below
//! the output's Coulomb velocity (`ωsfo` = 1e-3 rad/s, 0.5 rad/s at the
//! motor) the loop lets the output move unevenly, so the friction law's
//! argument is not what either encoder resolves; and at the speeds test 5
//! reaches, `dvfo ωo` is a few hundredths of a N·m against `Tsfo`. Test 6
//! serves `Tsfo`, `ωsfo` and `dvfo` (estimator: [`super::output_friction`]).
//!
//! What it does: the drive motor of test 3 (phases open with the
//! voltmeter, brakes released) turns the motor shaft at a stiff,
//! piecewise-constant speed, so the output, pushed through the drivetrain,
//! settles at exactly `ωm/τg`. Each level `v` (output-referred, rad/s) is
//! run forward, then back over the same stroke:
//!
//! * the reversal takes up the freeplay at [`TAKEUP_SPEED`], for
//!   [`TAKEUP_FRACTION`] of `εp` of motor travel (so a slow level makes
//!   its contact gently, at its own speed);
//! * then the level is held for `HOLD_TRAVEL/v`, within
//!   [`HOLD_MIN`]…[`HOLD_MAX`];
//! * speed changes are raised-cosine ramps, no faster than
//!   [`RAMP_ACCEL`] at the output (below the deceleration the output's own
//!   friction gives, so the drivetrain stays in contact).
//!
//! The levels are split into two runs ([`RUN_LEVELS`]), simulated in
//! parallel: the slow ones, inside the Coulomb band, and the fast ones.

/// Output speed levels [rad/s] of the two runs of test 6 (`test6-a`,
/// `test6-b`): two inside the default Coulomb band (`ωsfo` = 1e-3 rad/s),
/// then up to 0.2 rad/s (100 rad/s at the motor, what the actuator itself
/// reaches).
pub const RUN_LEVELS: [&[f64]; 2] = [&[3e-4, 6e-4], &[3e-3, 0.02, 0.07, 0.2]];
/// Output speed of the freeplay take-up at each reversal [rad/s].
pub const TAKEUP_SPEED: f64 = 0.01;
/// Motor travel of the take-up, as a fraction of the freeplay `εp`
/// (output-referred; the rest of the gap is closed at the level's speed).
pub const TAKEUP_FRACTION: f64 = 0.95;
/// Output travel each hold aims for [rad] (the hold is `HOLD_TRAVEL/v`).
pub const HOLD_TRAVEL: f64 = 7.2e-4;
/// Shortest hold of a level [s].
pub const HOLD_MIN: f64 = 0.4;
/// Longest hold of a level [s].
pub const HOLD_MAX: f64 = 1.2;
/// Shortest speed ramp [s].
pub const RAMP_MIN: f64 = 0.02;
/// Largest mean output acceleration of a ramp [rad/s²] (`Tsfo/Jo` is
/// about 8 rad/s² by default).
pub const RAMP_ACCEL: f64 = 2.0;
/// Rest at the start and at the end [s].
pub const REST: f64 = 0.02;

/// One piece of the profile: output speed from `from` to `to` [rad/s]
/// over `duration` [s] (raised cosine; constant when equal).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Piece {
    from: f64,
    to: f64,
    duration: f64,
}

/// Test 6's speed profile.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    tau_g: f64,
    pieces: Vec<Piece>,
    /// Start time of each piece [s].
    starts: Vec<f64>,
}

fn ramp_time(a: f64, b: f64) -> f64 {
    ((b - a).abs() / RAMP_ACCEL).max(RAMP_MIN)
}

/// Appends a ramp from `now` to `to` and a hold of `hold` [s] at `to`.
fn go(pieces: &mut Vec<Piece>, now: &mut f64, to: f64, hold: f64) {
    pieces.push(Piece {
        from: *now,
        to,
        duration: ramp_time(*now, to),
    });
    if hold > 0.0 {
        pieces.push(Piece {
            from: to,
            to,
            duration: hold,
        });
    }
    *now = to;
}

impl Profile {
    /// The profile of the output speed `levels` [rad/s] for gear ratio
    /// `tau_g` and freeplay `freeplay` [rad].
    pub fn new(levels: &[f64], tau_g: f64, freeplay: f64) -> Self {
        let u = TAKEUP_SPEED;
        let mut pieces = vec![Piece {
            from: 0.0,
            to: 0.0,
            duration: REST,
        }];
        let mut now = 0.0;
        for &v in levels {
            let v = v.abs();
            for s in [1.0, -1.0] {
                if now != 0.0 {
                    go(&mut pieces, &mut now, 0.0, 0.0);
                }
                // Travel after the reversal: ramp up to u, hold, and (slow
                // levels) the ramp down to v, together TAKEUP_FRACTION εp.
                let mut travel = TAKEUP_FRACTION * freeplay - 0.5 * u * ramp_time(0.0, u);
                if v < u {
                    travel -= 0.5 * (u + v) * ramp_time(u, v);
                }
                go(&mut pieces, &mut now, s * u, (travel / u).max(0.0));
                let hold = (HOLD_TRAVEL / v).clamp(HOLD_MIN, HOLD_MAX);
                go(&mut pieces, &mut now, s * v, hold);
            }
        }
        if now != 0.0 {
            go(&mut pieces, &mut now, 0.0, REST);
        }
        let mut starts = Vec::with_capacity(pieces.len());
        let mut t = 0.0;
        for p in &pieces {
            starts.push(t);
            t += p.duration;
        }
        Self {
            tau_g,
            pieces,
            starts,
        }
    }

    /// Duration [s].
    pub fn duration(&self) -> f64 {
        self.pieces.iter().map(|p| p.duration).sum()
    }

    /// Output-referred speed at time `t` [rad/s] (0 outside the profile).
    pub fn output_speed(&self, t: f64) -> f64 {
        let i = self.starts.partition_point(|&s| s <= t);
        if i == 0 || t >= self.duration() {
            return 0.0;
        }
        let p = self.pieces[i - 1];
        let x = ((t - self.starts[i - 1]) / p.duration).clamp(0.0, 1.0);
        let s = 0.5 - 0.5 * (std::f64::consts::PI * x).cos();
        p.from + (p.to - p.from) * s
    }

    /// The drive motor's speed at time `t` [rad/s].
    pub fn motor_speed(&self, t: f64) -> f64 {
        self.tau_g * self.output_speed(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each level is held forward and back, the take-up covers the
    /// configured part of the freeplay, and the profile ends at rest.
    #[test]
    fn profile_holds_each_level_both_ways_and_takes_up_the_freeplay() {
        let (tau_g, eps) = (500.0, 1.3e-3);
        let p = Profile::new(&[6e-4, 0.07], tau_g, eps);
        let holds: Vec<f64> = p
            .pieces
            .iter()
            .filter(|q| q.from == q.to && q.from.abs() > TAKEUP_SPEED)
            .map(|q| q.from)
            .collect();
        assert_eq!(holds, vec![0.07, -0.07]);
        let slow: Vec<&Piece> = p
            .pieces
            .iter()
            .filter(|q| q.from == q.to && (q.from.abs() - 6e-4).abs() < 1e-12)
            .collect();
        assert_eq!(slow.len(), 2);
        assert!((slow[0].duration - HOLD_MAX.min(HOLD_TRAVEL / 6e-4)).abs() < 1e-12);
        // Pieces: rest, 0→u, u, u→v, v, v→0, 0→−u, −u, −u→−v, −v, …: the
        // travel from the reversal (speed 0, piece 6) to the backward hold.
        assert_eq!(p.pieces[9], *slow[1]);
        let (t0, t1) = (p.starts[6], p.starts[9]);
        let n = 100_000;
        let h = (t1 - t0) / n as f64;
        let travel: f64 = (0..n)
            .map(|k| p.output_speed(t0 + (k as f64 + 0.5) * h) * h)
            .sum();
        assert!(
            (travel.abs() / (TAKEUP_FRACTION * eps) - 1.0).abs() < 1e-3,
            "{travel}"
        );
        assert_eq!(p.motor_speed(p.duration() + 1.0), 0.0);
        assert!((p.motor_speed(p.starts[4] + 0.1) - tau_g * 6e-4).abs() < 1e-9);
    }
}
