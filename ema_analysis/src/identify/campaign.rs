//! The paper's identification tests 1–5 (§2.3) as input profiles on the
//! virtual bench ([`super::rig`]). Every run starts unloaded, at rest, with
//! the drivetrain centred in its freeplay.
//!
//! | test | bench | input |
//! |---|---|---|
//! | 1 | brakes engaged, open loop | chirp on `vd` (4 V, 1 → 300 Hz in 1 s), `vq = 0`, at two rotor angles |
//! | 2 | brakes engaged, open loop | steps on `vq` (1, −2, 3, −1.5, 2 V, 40 ms each, back to 0 between), `vd = 0`, at two rotor angles |
//! | 3 | drive motor, phases open | `ωm` = 20, −40, 60, −80, 100, −100 rad/s (50 ms each, 10 ms raised-cosine ramps), line-to-line voltages measured |
//! | 4 | brakes engaged, current loop | `iq,ref` square waves ±1, ±2, ±3 A (30 ms half-periods), `id,ref = 0` |
//! | 5 | brakes released, speed loop | `ωm,ref` square waves ±100, ±40, ±10, ±2 rad/s (0.1 s half-periods), then slow staircases 1, 0.25, 0.05 rad/s each way (0.4 s steps) |
//! | 6 | brakes released, drive motor, phases open | output friction at constant speed: the drive motor turns the motor shaft at [`friction_test::RUN_LEVELS`] (output-referred), each level forward then back ([`super::friction_test`]); two runs, `test6-a` (the slow levels) and `test6-b` |
//!
//! Test 6 is not one of the paper's tests: test 5's speed loop cannot hold
//! the output at a steady speed below the output's Coulomb velocity, nor
//! reach output speeds where the viscous term stands out of the sliding
//! friction (see docs/identify.md).

use super::friction_test;
use super::rig::{Drive, Rig, RigSetup};
use super::series::Series;
use super::IdentifyError;
use ema_model::params::{ModelParams, PiParams};
use std::f64::consts::PI;

/// Rotor angles of the two runs of tests 1 and 2 [rad] (mechanical; the
/// second is 0.31 electrical turns away from the first).
pub const ROTOR_ANGLES: [f64; 2] = [0.0, 0.195];

/// One run of the campaign: which test, where, and its profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    /// Test number 1–5.
    pub test: u8,
    /// Index of the rotor angle ([`ROTOR_ANGLES`]) for tests 1 and 2; of
    /// the group of speed levels ([`friction_test::RUN_LEVELS`]) for test 6.
    pub position: usize,
}

impl Run {
    /// Every run of the campaign, in order.
    pub fn all() -> Vec<Run> {
        let mut v = Vec::new();
        for test in [1, 2] {
            for position in 0..ROTOR_ANGLES.len() {
                v.push(Run { test, position });
            }
        }
        for test in [3, 4, 5] {
            v.push(Run { test, position: 0 });
        }
        for position in 0..friction_test::RUN_LEVELS.len() {
            v.push(Run { test: 6, position });
        }
        v
    }

    /// A short name, e.g. `test1-a`.
    pub fn name(&self) -> String {
        if self.test <= 2 || self.test == 6 {
            format!("test{}-{}", self.test, (b'a' + self.position as u8) as char)
        } else {
            format!("test{}", self.test)
        }
    }

    /// Simulated duration [s] for the parameters `p` (test 6's take-ups
    /// depend on `τg` and `εp`).
    pub fn duration_for(&self, p: &ModelParams) -> f64 {
        match self.test {
            1 => SETTLE + CHIRP_T,
            2 => SETTLE + VQ_STEPS.len() as f64 * 2.0 * STEP_T,
            3 => drag_duration(),
            4 => SETTLE + IQ_SQUARE.len() as f64 * 2.0 * SQUARE_T,
            6 => self.friction_profile(p).duration(),
            _ => speed_profile_duration(),
        }
    }

    /// Runs it on a bench for `p`; `progress(f)` with the fraction done.
    pub fn simulate(
        &self,
        p: &ModelParams,
        progress: &dyn Fn(f64),
    ) -> Result<Series, IdentifyError> {
        let setup = RigSetup {
            test: self.test,
            theta_m0: if self.test <= 2 {
                ROTOR_ANGLES[self.position]
            } else {
                0.0
            },
            brakes: matches!(self.test, 1 | 2 | 4),
            drag: matches!(self.test, 3 | 6),
            speed_pi: (self.test == 5).then_some(TEST5_SPEED_PI),
        };
        let mut rig = Rig::new(p, setup, &self.name())?;
        let ts = p.sim.ts;
        let profile = (self.test == 6).then(|| self.friction_profile(p));
        let n = (self.duration_for(p) / ts).round() as usize;
        let every = (n / 50).max(1);
        for k in 0..n {
            let t = k as f64 * ts;
            let drive = match &profile {
                Some(f) => Drive::Drag {
                    omega: f.motor_speed(t),
                },
                None => self.drive(t),
            };
            rig.step(drive);
            if k % every == 0 {
                progress(k as f64 / n as f64);
            }
        }
        progress(1.0);
        Ok(rig.finish())
    }

    /// Test 6's speed profile for the parameters `p` (its take-ups depend
    /// on `τg` and `εp`).
    pub fn friction_profile(&self, p: &ModelParams) -> friction_test::Profile {
        let levels = friction_test::RUN_LEVELS
            .get(self.position)
            .copied()
            .unwrap_or(&[]);
        friction_test::Profile::new(levels, p.drivetrain.tau_g, p.drivetrain.freeplay)
    }

    /// The input of tests 1–5 at time `t` [s] (test 6: [`Run::friction_profile`]).
    fn drive(&self, t: f64) -> Drive {
        match self.test {
            1 => Drive::Voltage {
                vd: chirp(t - SETTLE),
                vq: 0.0,
            },
            2 => Drive::Voltage {
                vd: 0.0,
                vq: steps(t - SETTLE),
            },
            3 => Drive::Drag {
                omega: drag_speed(t),
            },
            4 => Drive::Current {
                id_ref: 0.0,
                iq_ref: square(t - SETTLE),
            },
            _ => Drive::Speed {
                omega_ref: speed_ref(t),
            },
        }
    }
}

/// Speed-PI gains of the test-5 speed loop.
///
/// Table 4's speed PI (Kp 0.07 A·s/rad, Ki 2 A/rad) is not stable on its
/// own around the unloaded motor at every speed: with Table 4's current loop
/// (closed-loop poles at 83.6 Hz, ζ 0.25) and the speed estimate's lag
/// (backward difference at Ts + the 1 kHz low-pass `[A11]`) the discrete
/// linearisation (`ema_analysis::stability`, `ema_twin stability`) has the
/// speed-loop pair at +13.4 ± 605j 1/s at ωm = 0, stable only from about 8
/// to 50 rad/s; the bench oscillates at ~97 Hz at 2 rad/s demand, decays
/// at 10 rad/s and oscillates widely at 100 rad/s. (Within the twin the position
/// loop encloses it.) The bench therefore uses a slower speed PI for the
/// speed-tracking test, `Kp = 0.02 A·s/rad`, `Ki = 0.3 A/rad` (crossover
/// ≈ 105 rad/s, slowest oscillatory pole ζ ≈ 0.17), with Table 4's
/// anti-windup gain and limit. The estimators do not use the gains.
pub const TEST5_SPEED_PI: PiParams = PiParams {
    kp: 0.02,
    ki: 0.3,
    kaw: 0.28,
    limit: 4.0,
};

/// Rest before the input starts [s].
pub const SETTLE: f64 = 0.02;
/// Chirp of test 1: amplitude [V], start and end frequency [Hz], length [s].
pub const CHIRP: (f64, f64, f64) = (4.0, 1.0, 300.0);
/// Length of the test-1 chirp [s].
pub const CHIRP_T: f64 = 1.0;
/// Levels of the test-2 `vq` steps [V], each followed by as long at 0 V.
pub const VQ_STEPS: [f64; 5] = [1.0, -2.0, 3.0, -1.5, 2.0];
/// Duration of each test-2 level [s] (about four `L/R`).
pub const STEP_T: f64 = 0.04;
/// Amplitudes of the test-4 `iq,ref` square waves [A].
pub const IQ_SQUARE: [f64; 3] = [1.0, 2.0, 3.0];
/// Half-period of the test-4 square waves [s].
pub const SQUARE_T: f64 = 0.03;
/// Test-3 drive speeds [rad/s], hold and ramp times [s].
pub const DRAG_SPEEDS: [f64; 6] = [20.0, -40.0, 60.0, -80.0, 100.0, -100.0];
const DRAG_HOLD: f64 = 0.05;
const DRAG_RAMP: f64 = 0.01;
/// Test-5 square-wave amplitudes [rad/s] and half-period [s].
pub const SPEED_SQUARE: [f64; 4] = [100.0, 40.0, 10.0, 2.0];
const SPEED_HALF: f64 = 0.1;
/// Test-5 slow staircase [rad/s], run positive then negative, and its step [s].
pub const SPEED_STAIRS: [f64; 5] = [1.0, 0.25, 0.05, 0.25, 1.0];
const STAIR_T: f64 = 0.4;

fn chirp(t: f64) -> f64 {
    let (a, f0, f1) = CHIRP;
    if !(0.0..CHIRP_T).contains(&t) {
        return 0.0;
    }
    let phase = 2.0 * PI * (f0 * t + 0.5 * (f1 - f0) / CHIRP_T * t * t);
    a * phase.sin()
}

fn steps(t: f64) -> f64 {
    if t < 0.0 {
        return 0.0;
    }
    let i = (t / STEP_T).floor() as usize;
    if i.is_multiple_of(2) {
        VQ_STEPS.get(i / 2).copied().unwrap_or(0.0)
    } else {
        0.0
    }
}

fn square(t: f64) -> f64 {
    if t < 0.0 {
        return 0.0;
    }
    let i = (t / SQUARE_T).floor() as usize;
    let a = IQ_SQUARE.get(i / 2).copied().unwrap_or(0.0);
    if i.is_multiple_of(2) {
        a
    } else {
        -a
    }
}

fn drag_duration() -> f64 {
    DRAG_SPEEDS.len() as f64 * (DRAG_RAMP + DRAG_HOLD) + DRAG_RAMP
}

fn drag_speed(t: f64) -> f64 {
    let seg = DRAG_RAMP + DRAG_HOLD;
    let i = (t / seg).floor() as usize;
    let tau = t - i as f64 * seg;
    let prev = if i == 0 {
        0.0
    } else {
        DRAG_SPEEDS.get(i - 1).copied().unwrap_or(0.0)
    };
    let next = DRAG_SPEEDS.get(i).copied().unwrap_or(0.0);
    if tau < DRAG_RAMP {
        let s = 0.5 - 0.5 * (PI * tau / DRAG_RAMP).cos();
        prev + (next - prev) * s
    } else {
        next
    }
}

/// The test-5 speed reference as a list of (level, duration).
fn speed_segments() -> Vec<(f64, f64)> {
    let mut v = vec![(0.0, SETTLE)];
    for a in SPEED_SQUARE {
        v.push((a, SPEED_HALF));
        v.push((-a, SPEED_HALF));
    }
    // Into positive contact, then the slow staircase; same on the negative side.
    for sign in [1.0, -1.0] {
        v.push((10.0 * sign, SPEED_HALF));
        for w in SPEED_STAIRS {
            v.push((w * sign, STAIR_T));
        }
    }
    v
}

fn speed_profile_duration() -> f64 {
    speed_segments().iter().map(|s| s.1).sum()
}

fn speed_ref(t: f64) -> f64 {
    let mut t0 = 0.0;
    for (w, d) in speed_segments() {
        if t < t0 + d {
            return w;
        }
        t0 += d;
    }
    0.0
}
