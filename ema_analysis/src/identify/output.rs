//! Output inertia `Jo`, output friction (`Tsfo`, `ωsfo`, `dvfo`) and the
//! zero `δ0(θo)` of the measured deformation, from test 5, in momentum
//! form.
//!
//! Newton's law on the output shaft, integrated over a window `[a, b]` of
//! [`WINDOW`] samples and divided by its length `Tw`:
//!
//! ```text
//! Jo (ω̃o(b) − ω̃o(a))/Tw + dvfo (θ̃o(b) − θ̃o(a))/Tw + Tsfo ⟨K sat(ω̂o/ωsfo)⟩ = ⟨K Ts⟩
//! T_sh = ks(θo) dz(δ − δ0(θo), εp/2) + ds (ωm/τg − ωo)      (the model's law, [`super::shaft`])
//! ```
//!
//! `K` is one zero-phase triangular filter ([`SMOOTHING`]) applied to every
//! term (linear, so the equation holds for the filtered signals), `θ̃o = K θo`,
//! `ω̃o` its derivative, `⟨·⟩` the window mean (trapezoid). Only the
//! window's two end speeds are differentiated, once, from the filtered
//! angle; the inertia's regressor is a momentum change, not a twice
//! differentiated quantised angle, and the viscous term's regressor is a
//! plain angle difference. The friction's argument `ω̂o` is the derivative
//! of the lightly smoothed angle ([`SAT_SMOOTHING`]): the filter `K` is
//! applied after the nonlinearity, so the output's 0.12 ms friction band
//! is not smeared by the wide kernel.
//!
//! `δ0(θo) = offset + slope θo` ([`DeltaZero`]) is what the encoders' zero
//! errors and the output encoder's nonlinearity over the stroke leave in
//! `δ = θm/τg − θo` (up to 1.7e-3 rad with Table 1 sensors, more than the
//! freeplay's half-width, so the contact mask cannot be taken at `δ0 = 0`).
//! It is found by a search: a grid over the measured deformation's range
//! (the residual has a sharp minimum: a wrong `δ0` puts a constant torque
//! `ks (δ0 − δ0,true)` on both friction plateaus, which the odd friction
//! law cannot absorb, or moves one plateau into the freeplay), then a few
//! Gauss–Newton steps in which, with the contact mask held, `δ0`'s
//! correction is linear: `Ts(δ − δ0 − e0 − e1 θo) = Ts(δ − δ0) − ks e0 − ks e1 θo`.
//! `ωsfo` (the only nonlinear friction parameter) is found by a log-grid +
//! golden-section search on the residual (separable least squares).

use super::friction::{sat, Friction};
use super::inertia::separable_fit;
use super::lsq::Lsq;
use super::output_friction::step_of;
use super::series::{derivative, smooth, Series};
use super::shaft::{DeltaZero, Design};
use super::IdentifyError;
use rayon::prelude::*;

/// Search range of the output's Coulomb velocity [rad/s].
pub const OMEGA_SFO_RANGE: (f64, f64) = (1e-6, 0.1);
/// Half-width `r` of the filter `K` on every term ([`smooth`], ±2r samples).
pub const SMOOTHING: usize = 8;
/// Half-width of the smoothing of the angle whose derivative is the
/// friction's argument `ω̂o`.
pub const SAT_SMOOTHING: usize = 2;
/// In contact the friction's argument is the motor's `ω̂m/τg` corrected by
/// the measured deformation rate `δ̇` only where `|δ̇|` exceeds what this
/// many output-encoder steps (the smallest change between samples) make
/// through the [`SAT_SMOOTHING`] derivative: below it `δ̇` is the encoder's
/// quantisation, not motion.
pub const DEAD_BAND_STEPS: f64 = 2.0;
/// Momentum window [samples] (5 ms at 10 kHz).
pub const WINDOW: usize = 50;
/// Coarse grid step of the `δ0` search over the measured deformation's
/// range, as a fraction of the freeplay `εp`.
pub const DELTA0_COARSE: f64 = 1.0 / 16.0;
/// Fine grid step of the `δ0` search (±2 coarse steps around the coarse
/// minimum), as a fraction of `εp`: finer than the residual's basin
/// (`Tsfo/ks` ≈ εp/36).
pub const DELTA0_STEP: f64 = 1.0 / 128.0;
/// `ωsfo` [rad/s] held during the `δ0` grid (the geometric middle of
/// [`OMEGA_SFO_RANGE`]; the grid only needs the contact mask right).
pub const OMEGA_SFO_GRID: f64 = 3.16e-4;
/// Gauss–Newton steps on `δ0(θo)` after the grid.
pub const DELTA0_STEPS: usize = 4;

/// Output-side result.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSide {
    /// Output inertia `Jo` [kg·m²].
    pub j_o: f64,
    /// Output friction.
    pub friction: Friction,
    /// Zero of the measured deformation `θm/τg − θo`.
    pub delta_zero: DeltaZero,
    /// RMS torque residual [N·m].
    pub rms: f64,
    /// Rows (windows) used.
    pub rows: usize,
}

/// One run's signals that do not depend on `δ0` or `ωsfo`.
struct Run<'a> {
    s: &'a Series,
    /// `ω̂o` for the friction argument out of contact: derivative of the
    /// lightly smoothed output angle [rad/s].
    omega_free: Vec<f64>,
    /// In contact: the motor's `ω̂m/τg` [rad/s].
    omega_contact: Vec<f64>,
    /// `ωm/τg − ωo` (lightly smoothed) [rad/s].
    d_omega: Vec<f64>,
    /// Window starts.
    starts: Vec<usize>,
    /// Fixed regressors per window: momentum change and angle change over `Tw`.
    alpha: Vec<f64>,
    omega: Vec<f64>,
}

impl<'a> Run<'a> {
    fn new(s: &'a Series, d: &Design) -> Self {
        let h = s.dt;
        let tho_k = smooth(&s.theta_o, SMOOTHING);
        let w_k = derivative(&tho_k, h);
        let tho_l = smooth(&s.theta_o, SAT_SMOOTHING);
        let thm_l = smooth(&s.theta_m, SAT_SMOOTHING);
        let omega_free = derivative(&tho_l, h);
        let wm: Vec<f64> = derivative(&thm_l, h).iter().map(|w| w / d.tau_g).collect();
        let d_omega: Vec<f64> = wm.iter().zip(&omega_free).map(|(m, o)| m - o).collect();
        // The output encoder's step: the smallest change between samples.
        let lsb = step_of(&s.theta_o);
        let band = DEAD_BAND_STEPS * lsb / ((2 * SAT_SMOOTHING + 1) as f64 * h);
        let omega_contact = wm
            .iter()
            .zip(&d_omega)
            .map(|(m, dw)| if dw.abs() > band { m - dw } else { *m })
            .collect();
        let n = s.len();
        let margin = 4 * SMOOTHING + 2;
        let win = WINDOW;
        let tw = win as f64 * h;
        let starts: Vec<usize> = (margin..n.saturating_sub(win + margin))
            .filter(|&a| s.inverter_enabled[a..=a + win].iter().all(|&e| e))
            .collect();
        let alpha = starts
            .iter()
            .map(|&a| (w_k[a + win] - w_k[a]) / tw)
            .collect();
        let omega = starts
            .iter()
            .map(|&a| (tho_k[a + win] - tho_k[a]) / tw)
            .collect();
        Self {
            s,
            omega_free,
            omega_contact,
            d_omega,
            starts,
            alpha,
            omega,
        }
    }

    /// Window means `⟨K x⟩` (trapezoid).
    fn window_means(&self, x: &[f64]) -> Vec<f64> {
        let kx = smooth(x, SMOOTHING);
        let win = WINDOW;
        let mut pre = Vec::with_capacity(kx.len() + 1);
        pre.push(0.0);
        for &v in &kx {
            let last = *pre.last().unwrap_or(&0.0);
            pre.push(last + v);
        }
        self.starts
            .iter()
            .map(|&a| {
                let b = a + win;
                (pre[b + 1] - pre[a] - 0.5 * (kx[a] + kx[b])) / win as f64
            })
            .collect()
    }

    /// Per sample: `Ts` at the zero `z`, and the contact mask as `ks`, `ks θo` (0 out of contact).
    fn shaft(&self, d: &Design, z: &DeltaZero) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let s = self.s;
        let n = s.len();
        let (mut ts, mut k1, mut k2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            let tho = s.theta_o[i];
            let delta = d.deformation(s.theta_m[i], tho) - z.at(tho);
            if d.in_contact(delta) {
                let ks = d.stiffness(tho);
                ts[i] = d.shaft_torque_at(delta, tho, self.d_omega[i]);
                k1[i] = ks;
                k2[i] = ks * tho;
            }
        }
        (ts, k1, k2)
    }

    /// `⟨K sat(ω̂o/ωsf)⟩`, `ω̂o` taken from the motor in contact (`mask`).
    fn sat_means(&self, omega_sf: f64, mask: &[bool]) -> Vec<f64> {
        let col: Vec<f64> = (0..self.s.len())
            .map(|i| {
                let w = if mask[i] {
                    self.omega_contact[i]
                } else {
                    self.omega_free[i]
                };
                sat(w / omega_sf)
            })
            .collect();
        self.window_means(&col)
    }
}

/// The fixed columns `[α, ω (, ks, ks θo)]` and `⟨K Ts⟩` of every run at
/// the zero `z`, and each run's contact mask.
fn problem(runs: &[Run], d: &Design, z: &DeltaZero, with_zero: bool) -> (Lsq, Vec<Vec<bool>>) {
    let cols = if with_zero { 4 } else { 2 };
    let mut lsq = Lsq::new(cols);
    let mut masks = Vec::with_capacity(runs.len());
    for r in runs {
        let (ts, k1, k2) = r.shaft(d, z);
        masks.push(k1.iter().map(|&k| k > 0.0).collect());
        let y = r.window_means(&ts);
        let (c1, c2) = if with_zero {
            (r.window_means(&k1), r.window_means(&k2))
        } else {
            (Vec::new(), Vec::new())
        };
        for j in 0..r.starts.len() {
            let mut row = vec![r.alpha[j], r.omega[j]];
            if with_zero {
                row.push(c1[j]);
                row.push(c2[j]);
            }
            lsq.push(&row, y[j]);
        }
    }
    (lsq, masks)
}

fn sat_rows(runs: &[Run], omega_sf: f64, masks: &[Vec<bool>]) -> Vec<f64> {
    runs.iter()
        .zip(masks)
        .flat_map(|(r, m)| r.sat_means(omega_sf, m))
        .collect()
}

/// Fits the output side of test 5 (see the module doc).
pub fn fit_output_side(series: &[&Series], d: &Design) -> Result<OutputSide, IdentifyError> {
    let test = series.first().map(|s| s.test).unwrap_or(5);
    let runs: Vec<Run> = series.iter().map(|s| Run::new(s, d)).collect();
    let not_enough = IdentifyError::NotEnoughData {
        test,
        what: "output inertia and friction",
    };
    if runs.iter().map(|r| r.starts.len()).sum::<usize>() < 100 {
        return Err(not_enough);
    }
    let speed_max = runs
        .iter()
        .flat_map(|r| r.omega.iter())
        .fold(0.0f64, |m, w| m.max(w.abs()));
    if speed_max < 1e-3 {
        return Err(IdentifyError::NotExcited {
            test,
            what: "output friction and inertia (the output never moves faster than 1 mrad/s)",
        });
    }

    // δ0 grid over the measured deformation's range, ωsfo held.
    let (lo, hi) = runs
        .iter()
        .flat_map(|r| {
            let s = r.s;
            (0..s.len()).map(move |i| d.deformation(s.theta_m[i], s.theta_o[i]))
        })
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let cost = |z0: f64| {
        let (lsq, masks) = problem(&runs, d, &DeltaZero::constant(z0), false);
        let sat = sat_rows(&runs, OMEGA_SFO_GRID, &masks);
        lsq.solve_with(&[&sat])
            .map(|f| f.rss)
            .unwrap_or(f64::INFINITY)
    };
    let grid_min = |lo: f64, hi: f64, step: f64| {
        let n = (((hi - lo) / step).ceil() as usize).clamp(1, 4096) + 1;
        let grid: Vec<f64> = (0..n)
            .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
            .collect();
        let costs: Vec<f64> = grid.par_iter().map(|&z| cost(z)).collect();
        let best = costs
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i)
            .unwrap_or(0);
        grid[best]
    };
    let coarse = (DELTA0_COARSE * d.freeplay).max(1e-9);
    let step = (DELTA0_STEP * d.freeplay).max(1e-10);
    let z0 = grid_min(lo, hi, coarse);
    let mut z = DeltaZero::constant(grid_min(z0 - 2.0 * coarse, z0 + 2.0 * coarse, step));

    // Gauss–Newton on δ0(θo) with the contact mask held at each step.
    for _ in 0..DELTA0_STEPS {
        let (lsq, masks) = problem(&runs, d, &z, true);
        let make = |w: f64| sat_rows(&runs, w, &masks);
        let (_, f) = separable_fit(&lsq, make, OMEGA_SFO_RANGE).ok_or(not_enough.clone())?;
        // Never step out of the grid cell the search found.
        z.offset += f.x[2].clamp(-step, step);
        z.slope += f.x[3];
        if f.x[2].abs() < 1e-9 * d.freeplay {
            break;
        }
    }
    let (lsq, masks) = problem(&runs, d, &z, false);
    let make = |w: f64| sat_rows(&runs, w, &masks);
    let (w, f) = separable_fit(&lsq, make, OMEGA_SFO_RANGE).ok_or(not_enough)?;
    Ok(OutputSide {
        j_o: f.x[0],
        friction: Friction {
            t_sf: f.x[2],
            omega_sf: w,
            d_v: f.x[1],
        },
        delta_zero: z,
        rms: f.rms(),
        rows: f.rows,
    })
}
