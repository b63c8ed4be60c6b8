//! Output friction (`Tsfo`, `ωsfo`, `dvfo`) from test 6: the mean shaft
//! torque at constant speed, forward against back over the same stroke
//! ([`super::friction_test`]).
//!
//! At a constant output speed `v` the output's equation reduces to
//! `Ts = Tfo(v)`. With the drivetrain in contact on the side of the motion
//! (`sign v`), the shaft torque from the measured angles is
//!
//! ```text
//! T_sh = ks(θo) (δ − δ0(θo) − sign(v) εp/2) + ds δ̇,    δ = θm/τg − θo
//! ```
//!
//! The zero `δ0(θo)` (encoder zero errors, the output encoder's
//! nonlinearity) is unknown, but at the same output angle it is the same
//! both ways, so the half-difference of the mean torques of a forward and
//! a backward plateau over their common stroke,
//!
//! ```text
//! D(v) = (⟨Ts⟩₊ − ⟨Ts⟩₋)/2 = Tsfo sat(v/ωsfo) + dvfo v
//! ```
//!
//! does not depend on it (nor on the encoders' biases). `D(v)` over the
//! levels is fitted by separable least squares (`ωsfo` by a log-grid +
//! golden-section search, as for test 5). The quantisation averages out
//! over the many encoder steps of each plateau.
//!
//! Plateaus are found from the motor angle alone (recorded data of any
//! bench go through the same code): the speed over windows of
//! [`SPEED_WINDOW`] steady to [`SPEED_TOLERANCE`] for at least
//! [`MIN_PLATEAU`]; the first [`SETTLE_FRACTION`] of each is left out
//! (contact, the drivetrain mode's ringing). `ωsfo` is identified only
//! when a level lies inside the band; otherwise it is reported as not
//! excited and the caller keeps test 5's.

use super::friction::{sat, Friction};
use super::inertia::separable_fit;
use super::lsq::Lsq;
use super::output::OMEGA_SFO_RANGE;
use super::series::{derivative, Series};
use super::shaft::Design;
use super::IdentifyError;

/// Window of the plateau detector's speed estimate [s].
pub const SPEED_WINDOW: f64 = 0.05;
/// Relative change of the windowed speed between two consecutive
/// windows that still counts as constant.
pub const SPEED_TOLERANCE: f64 = 0.02;
/// Shortest plateau [s].
pub const MIN_PLATEAU: f64 = 0.3;
/// Part of each plateau left out at its start.
pub const SETTLE_FRACTION: f64 = 1.0 / 3.0;
/// Largest relative difference of the speeds of a forward and a backward
/// plateau that are paired.
pub const PAIR_TOLERANCE: f64 = 0.05;
/// Shortest common stroke of a pair, as a fraction of the shorter of the two.
pub const MIN_COMMON_STROKE: f64 = 0.25;
/// Fewest motor-angle steps per speed window for a plateau to count as moving.
pub const MIN_STEPS: f64 = 20.0;

/// One settled constant-speed stretch of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plateau {
    /// First sample (after the settling) and one past the last.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
    /// Output-referred speed `Δθm/(τg Δt)` [rad/s] (signed).
    pub speed: f64,
}

/// One speed level: the half-difference `D(v)` of a forward/back pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrictionLevel {
    /// Output speed `v` [rad/s] (mean of the pair's magnitudes).
    pub speed: f64,
    /// `D(v)` [N·m].
    pub torque: f64,
    /// Samples of the common stroke (forward + back).
    pub samples: usize,
}

/// Test 6's result.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputFriction {
    /// The output friction (`omega_sf` meaningful only when `omega_sf_identified`).
    pub friction: Friction,
    /// Whether a level lay inside the Coulomb band, so that `ωsfo` is identified.
    pub omega_sf_identified: bool,
    /// The levels fitted, slowest first.
    pub levels: Vec<FrictionLevel>,
    /// RMS residual of the fit [N·m].
    pub rms: f64,
}

/// The smallest nonzero change between samples (an encoder's step), 0 if none.
pub(crate) fn step_of(x: &[f64]) -> f64 {
    let q = x
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|&d| d > 0.0)
        .fold(f64::INFINITY, f64::min);
    if q.is_finite() {
        q
    } else {
        0.0
    }
}

/// The settled constant-speed plateaus of a run, in time order.
pub fn plateaus(s: &Series, d: &Design) -> Vec<Plateau> {
    let n = s.len();
    let w = ((SPEED_WINDOW / s.dt).round() as usize).max(2);
    if n < 2 * w + 1 {
        return Vec::new();
    }
    let scale = 1.0 / (w as f64 * s.dt * d.tau_g);
    let speed: Vec<f64> = (0..=n - 1 - w)
        .map(|k| (s.theta_m[k + w] - s.theta_m[k]) * scale)
        .collect();
    let floor = step_of(&s.theta_m) * scale;
    let stable: Vec<bool> = (0..speed.len())
        .map(|k| {
            let (a, b) = (speed[k], *speed.get(k + w).unwrap_or(&f64::NAN));
            a.abs() > MIN_STEPS * floor
                && a.signum() == b.signum()
                && (b - a).abs() <= SPEED_TOLERANCE * a.abs() + 2.0 * floor
        })
        .collect();
    let min_len = (MIN_PLATEAU / s.dt).round() as usize;
    let mut out = Vec::new();
    let mut k = 0;
    while k < stable.len() {
        if !stable[k] {
            k += 1;
            continue;
        }
        let k0 = k;
        while k < stable.len() && stable[k] {
            k += 1;
        }
        let (a, b) = (k0, (k - 1 + 2 * w).min(n));
        if b - a < min_len {
            continue;
        }
        let a = a + ((b - a) as f64 * SETTLE_FRACTION).round() as usize;
        let speed = (s.theta_m[b - 1] - s.theta_m[a]) / ((b - 1 - a) as f64 * s.dt * d.tau_g);
        out.push(Plateau {
            start: a,
            end: b,
            speed,
        });
    }
    out
}

/// The output-angle range `(min, max)` of a plateau [rad].
fn stroke(s: &Series, p: &Plateau) -> (f64, f64) {
    s.theta_o[p.start..p.end]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        })
}

/// Mean of `ks(θo)(δ − sign εp/2) + ds δ̇` over the samples of `p` with
/// `θo` in `[lo, hi]` (the zero `δ0` left out: it cancels in the pair),
/// and their number.
fn mean_torque(
    s: &Series,
    d: &Design,
    rate: &[f64],
    p: &Plateau,
    lo: f64,
    hi: f64,
) -> (f64, usize) {
    let side = p.speed.signum() * 0.5 * d.freeplay;
    let (mut sum, mut n) = (0.0, 0usize);
    let r = p.start..p.end;
    for ((&thm, &tho), &dd) in s.theta_m[r.clone()]
        .iter()
        .zip(&s.theta_o[r.clone()])
        .zip(&rate[r])
    {
        if tho < lo || tho > hi {
            continue;
        }
        let delta = d.deformation(thm, tho);
        sum += d.stiffness(tho) * (delta - side) + d.d_s * dd;
        n += 1;
    }
    (sum / n.max(1) as f64, n)
}

/// The forward/back pairs of one run as levels.
fn levels_of(s: &Series, d: &Design) -> Vec<FrictionLevel> {
    let plats = plateaus(s, d);
    let delta: Vec<f64> = (0..s.len())
        .map(|i| d.deformation(s.theta_m[i], s.theta_o[i]))
        .collect();
    let rate = derivative(&delta, s.dt);
    let mut used = vec![false; plats.len()];
    let mut out = Vec::new();
    for (i, p) in plats.iter().enumerate() {
        if used[i] || p.speed <= 0.0 {
            continue;
        }
        // The nearest later or earlier backward plateau of the same speed.
        let partner = (0..plats.len())
            .filter(|&j| !used[j] && plats[j].speed < 0.0)
            .filter(|&j| (plats[j].speed.abs() / p.speed - 1.0).abs() <= PAIR_TOLERANCE)
            .min_by_key(|&j| j.abs_diff(i));
        let Some(j) = partner else { continue };
        let q = &plats[j];
        let ((a0, a1), (b0, b1)) = (stroke(s, p), stroke(s, q));
        let (lo, hi) = (a0.max(b0), a1.min(b1));
        if hi - lo < MIN_COMMON_STROKE * (a1 - a0).min(b1 - b0) || hi <= lo {
            continue;
        }
        let (tf, nf) = mean_torque(s, d, &rate, p, lo, hi);
        let (tb, nb) = mean_torque(s, d, &rate, q, lo, hi);
        if nf == 0 || nb == 0 {
            continue;
        }
        used[i] = true;
        used[j] = true;
        out.push(FrictionLevel {
            speed: 0.5 * (p.speed - q.speed),
            torque: 0.5 * (tf - tb),
            samples: nf + nb,
        });
    }
    out
}

/// Fits the output friction to test 6's runs (see the module doc).
pub fn fit(series: &[&Series], d: &Design) -> Result<OutputFriction, IdentifyError> {
    let test = series.first().map(|s| s.test).unwrap_or(6);
    let mut levels: Vec<FrictionLevel> = series.iter().flat_map(|s| levels_of(s, d)).collect();
    levels.sort_by(|a, b| a.speed.total_cmp(&b.speed));
    if levels.len() < 3 {
        return Err(IdentifyError::NotExcited {
            test,
            what: "output friction (fewer than 3 constant-speed levels run forward and back over a common stroke)",
        });
    }
    let mut lsq = Lsq::new(1);
    for l in &levels {
        lsq.push(&[l.speed], l.torque);
    }
    let make = |w: f64| levels.iter().map(|l| sat(l.speed / w)).collect::<Vec<_>>();
    let (w, f) =
        separable_fit(&lsq, make, OMEGA_SFO_RANGE).ok_or(IdentifyError::NotEnoughData {
            test,
            what: "output friction",
        })?;
    // ωsf is seen only through a level inside the band, and Tsf, dv need
    // two levels beyond it.
    let inside = levels.iter().filter(|l| l.speed < w).count();
    let beyond = levels.len() - inside;
    if beyond < 2 {
        return Err(IdentifyError::NotExcited {
            test,
            what: "output sliding and viscous friction (fewer than 2 levels beyond the Coulomb velocity)",
        });
    }
    Ok(OutputFriction {
        friction: Friction {
            t_sf: f.x[1],
            omega_sf: w,
            d_v: f.x[0],
        },
        omega_sf_identified: inside > 0,
        levels,
        rms: f.rms(),
    })
}
