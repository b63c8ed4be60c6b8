//! Virtual identification: the paper's tests 1–5 (§2.3), and a test 6 of
//! our own for the output friction, run on the twin's plant and sensors,
//! and the project's own estimators recovering Table 3 from the sampled
//! data.
//!
//! * [`campaign`] — the tests' inputs, run on the [`rig`] (plant,
//!   sensors and the drives of the tests) into [`series::Series`];
//!   [`friction_test`] — test 6's constant-speed profile;
//! * [`electrical`] — `R`, `L` (tests 1, 2); [`bemf`] — `λm` (test 3);
//!   [`output`] — `Jo`, output friction and the deformation's zero, in
//!   momentum form, and [`inertia`] — `Jm`, motor friction, cogging, with
//!   [`friction`], [`cogging`] and [`shaft`] (test 5);
//!   [`output_friction`] — `Tsfo`, `ωsfo`, `dvfo` at constant speed (test 6);
//!   [`brake`] — `kb`, `db` (test 4); [`calibration`] — phase-current
//!   offsets from the inverter-off samples; [`lsq`] — the least-squares
//!   solver; [`comparison`] — the Table 3 comparison; [`result`] — what
//!   `ema_twin identify --json` prints; [`fitted`] — measured vs fitted
//!   for plots.
//!
//! The estimators take plain time series, so recorded data (a bag of a
//! test on real hardware) goes through the same code: [`identify`].
//! Order of the estimation: tests 1, 2 and 3 stand alone; test 5 needs
//! `kt = 1.5 nd λm` from test 3; test 4 needs `kt` and the motor friction
//! and cogging of test 5; test 6 stands alone and, when present, gives
//! the output friction (test 5's is then a cross-check; test 5's `ωsfo`
//! is kept when no level of test 6 lies inside the Coulomb band). A
//! parameter whose test is missing from the data is taken from the
//! configured parameters (and said so).

pub mod bemf;
pub mod brake;
pub mod calibration;
pub mod campaign;
pub mod cogging;
pub mod comparison;
pub mod electrical;
pub mod fitted;
pub mod friction;
pub mod friction_test;
pub mod inertia;
pub mod lsq;
pub mod output;
pub mod output_friction;
pub mod result;
pub mod rig;
pub mod series;
pub mod shaft;

pub use comparison::{spread, table, ParamRow, Spread, PARAMETER_NAMES};
pub use result::{IdentifyResult, SeedsResult};
pub use series::Series;
pub use shaft::{DeltaZero, Design};

use campaign::Run;
use cogging::Harmonic;
use ema_model::params::{ModelParams, ParamError};
use ema_model::plant::pmsm::torque_constant;
use friction::Friction;
use rayon::prelude::*;
use std::sync::Mutex;
use thiserror::Error;

/// Why an identification failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IdentifyError {
    /// The parameters of the virtual test are invalid.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The bench cannot be set up as asked.
    #[error("test bench: {0}")]
    Setup(String),
    /// A series is unusable.
    #[error("test {test} data: {reason}")]
    BadSeries {
        /// Test number.
        test: u8,
        /// What is wrong.
        reason: String,
    },
    /// Too few usable samples for a fit.
    #[error("test {test}: too few usable samples to identify {what}")]
    NotEnoughData {
        /// Test number.
        test: u8,
        /// What was being identified.
        what: &'static str,
    },
    /// The data does not excite what is to be identified.
    #[error("test {test}: the data cannot identify {what}")]
    NotExcited {
        /// Test number.
        test: u8,
        /// What, and why.
        what: &'static str,
    },
    /// No data for any test.
    #[error("no data of any identification test (tests 1-6)")]
    NoData,
}

/// A value and where it came from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Value {
    /// The value (SI).
    pub value: f64,
    /// Test that identified it, `None` when taken from the configured parameters.
    pub test: Option<u8>,
}

impl Value {
    fn identified(value: f64, test: u8) -> Self {
        Self {
            value,
            test: Some(test),
        }
    }
    fn configured(value: f64) -> Self {
        Self { value, test: None }
    }
}

/// A secondary estimate shown next to the table (e.g. `L` from test 2, per rotor angle).
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    /// What, e.g. `L (test 2, test2-b)`.
    pub name: String,
    /// Estimate (SI).
    pub value: f64,
    /// The configured value it compares with.
    pub reference: f64,
}

/// Everything identified.
#[derive(Debug, Clone, PartialEq)]
pub struct Identified {
    /// `L` [H].
    pub l: Value,
    /// `R` [Ω].
    pub r: Value,
    /// `λm` [V·s/rad].
    pub lambda_m: Value,
    /// `Jm` [kg·m²].
    pub j_m: Value,
    /// Motor friction.
    pub t_sfm: Value,
    /// [rad/s].
    pub omega_sfm: Value,
    /// [N·m·s/rad].
    pub d_vfm: Value,
    /// `Jo` [kg·m²].
    pub j_o: Value,
    /// Output friction [N·m].
    pub t_sfo: Value,
    /// [rad/s].
    pub omega_sfo: Value,
    /// [N·m·s/rad].
    pub d_vfo: Value,
    /// `kb` [N·m/rad].
    pub k_b: Value,
    /// `db` [N·m·s/rad].
    pub d_b: Value,
    /// Cogging harmonics (identified by test 5, else configured).
    pub cogging: Vec<Harmonic>,
    /// Whether `cogging` was identified.
    pub cogging_identified: bool,
    /// Zero of the measured deformation `θm/τg − θo` found by test 5 (0 without it).
    pub delta_zero: DeltaZero,
    /// Secondary estimates.
    pub checks: Vec<Check>,
}

/// Identifies from any set of test series; `prior` gives the design data
/// ([`Design`]) and the values of parameters whose test is absent.
pub fn identify(series: &[Series], prior: &ModelParams) -> Result<Identified, IdentifyError> {
    let by = |t: u8| series.iter().filter(|s| s.test == t).collect::<Vec<_>>();
    if (1..=6).all(|t| by(t).is_empty()) {
        return Err(IdentifyError::NoData);
    }
    for s in series {
        s.check()?;
    }
    let d = Design::from_params(prior);
    let nd = d.pole_pairs;
    let m = &prior.motor;
    let dt = &prior.drivetrain;
    let mut checks = Vec::new();

    // Tests 1 and 2: R, L per run; test 1's mean is reported, test 2 confirms.
    let e1 = electrical_means(&by(1), 1, electrical::Axis::D, nd, m, &mut checks)?;
    let e2 = electrical_means(&by(2), 2, electrical::Axis::Q, nd, m, &mut checks)?;
    let (r, l) = match (e1, e2) {
        (Some((r, l)), _) => (Value::identified(r, 1), Value::identified(l, 1)),
        (None, Some((r, l))) => (Value::identified(r, 2), Value::identified(l, 2)),
        (None, None) => (Value::configured(m.r), Value::configured(m.l)),
    };

    // Test 3: λm.
    let t3 = by(3);
    let lambda_m = if t3.is_empty() {
        Value::configured(m.lambda_m)
    } else {
        Value::identified(bemf::fit(&t3, nd)?.lambda_m, 3)
    };
    let kt = torque_constant(nd, lambda_m.value);

    // Phase-current offsets from the inverter-off samples (test 3), removed
    // from the closed-loop tests' currents.
    let offsets = calibration::current_offsets(&t3);
    let corrected: Vec<Series> = series
        .iter()
        .filter(|s| s.test == 4 || s.test == 5)
        .map(|s| match offsets {
            Some(b) => calibration::correct_currents(s, b, nd),
            None => s.clone(),
        })
        .collect();
    let by_c = |t: u8| corrected.iter().filter(|s| s.test == t).collect::<Vec<_>>();

    // Test 5: motor and output sides.
    let t5 = by_c(5);
    let configured_cogging: Vec<Harmonic> = (0..m.cogging_amplitudes.len())
        .map(|i| Harmonic {
            index: m.cogging_indices[i],
            amplitude: m.cogging_amplitudes[i],
            phase: m.cogging_phases[i],
            std_err: 0.0,
        })
        .collect();
    let (ms, os) = if t5.is_empty() {
        (None, None)
    } else {
        let o = output::fit_output_side(&t5, &d)?;
        let m = inertia::fit_motor_side(&t5, &d, kt, &o.delta_zero)?;
        (Some(m), Some(o))
    };
    let v5 = |x: Option<f64>, fallback: f64| match x {
        Some(v) => Value::identified(v, 5),
        None => Value::configured(fallback),
    };
    let motor_friction = ms.as_ref().map(|s| s.friction).unwrap_or(Friction {
        t_sf: m.t_sfm,
        omega_sf: m.omega_sfm,
        d_v: m.d_vfm,
    });
    let cog = ms
        .as_ref()
        .map(|s| s.cogging.clone())
        .unwrap_or(configured_cogging);
    let delta_zero = os.as_ref().map(|o| o.delta_zero).unwrap_or_default();

    // Test 6: the output friction at constant speed; test 5's as a check.
    let t6 = by(6);
    let f6 = if t6.is_empty() {
        None
    } else {
        Some(output_friction::fit(&t6, &d)?)
    };
    let (t_sfo, omega_sfo, d_vfo) =
        output_friction_values(f6.as_ref(), os.as_ref(), dt, &mut checks);

    // Test 4: brakes.
    let t4 = by_c(4);
    let (k_b, d_b) = if t4.is_empty() {
        (
            Value::configured(prior.brakes.k_b),
            Value::configured(prior.brakes.d_b),
        )
    } else {
        let b = brake::fit(&t4, &d, kt, &motor_friction, &cog, &delta_zero)?;
        checks.push(Check {
            name: "J_m (test 4)".into(),
            value: b.j_m,
            reference: m.j_m,
        });
        (Value::identified(b.k_b, 4), Value::identified(b.d_b, 4))
    };

    Ok(Identified {
        l,
        r,
        lambda_m,
        j_m: v5(ms.as_ref().map(|s| s.j_m), m.j_m),
        t_sfm: v5(ms.as_ref().map(|s| s.friction.t_sf), m.t_sfm),
        omega_sfm: v5(ms.as_ref().map(|s| s.friction.omega_sf), m.omega_sfm),
        d_vfm: v5(ms.as_ref().map(|s| s.friction.d_v), m.d_vfm),
        j_o: v5(os.as_ref().map(|s| s.j_o), dt.j_o),
        t_sfo,
        omega_sfo,
        d_vfo,
        k_b,
        d_b,
        cogging_identified: ms.is_some(),
        delta_zero,
        cogging: cog,
        checks,
    })
}

/// Tests 1 or 2 (`test`, on `axis`): `R`, `L` of each run as checks, and
/// their means `(R [Ω], L [H])`; `None` without runs.
fn electrical_means(
    runs: &[&Series],
    test: u8,
    axis: electrical::Axis,
    nd: f64,
    m: &ema_model::params::MotorParams,
    checks: &mut Vec<Check>,
) -> Result<Option<(f64, f64)>, IdentifyError> {
    if runs.is_empty() {
        return Ok(None);
    }
    let fits = runs
        .iter()
        .map(|s| electrical::fit(s, axis, nd).map(|f| (s.label.clone(), f)))
        .collect::<Result<Vec<_>, _>>()?;
    for (label, f) in &fits {
        checks.push(Check {
            name: format!("R (test {test}, {label})"),
            value: f.r,
            reference: m.r,
        });
        checks.push(Check {
            name: format!("L (test {test}, {label})"),
            value: f.l,
            reference: m.l,
        });
    }
    let n = fits.len() as f64;
    Ok(Some((
        fits.iter().map(|f| f.1.r).sum::<f64>() / n,
        fits.iter().map(|f| f.1.l).sum::<f64>() / n,
    )))
}

/// The output friction `(T_sfo, ω_sfo, d_vfo)`: test 6's where it ran
/// (test 5's then become checks; `ω_sfo` from test 5 when test 6 could not
/// resolve it), else test 5's, else the configured values.
fn output_friction_values(
    f6: Option<&output_friction::OutputFriction>,
    os: Option<&output::OutputSide>,
    dt: &ema_model::params::DrivetrainParams,
    checks: &mut Vec<Check>,
) -> (Value, Value, Value) {
    let v5 = |x: Option<f64>, fallback: f64| match x {
        Some(v) => Value::identified(v, 5),
        None => Value::configured(fallback),
    };
    let Some(f6) = f6 else {
        return (
            v5(os.map(|s| s.friction.t_sf), dt.t_sfo),
            v5(os.map(|s| s.friction.omega_sf), dt.omega_sfo),
            v5(os.map(|s| s.friction.d_v), dt.d_vfo),
        );
    };
    if let Some(o) = os {
        let f5 = o.friction;
        for (name, value, reference) in [
            ("T_sfo", f5.t_sf, dt.t_sfo),
            ("omega_sfo", f5.omega_sf, dt.omega_sfo),
            ("d_vfo", f5.d_v, dt.d_vfo),
        ] {
            checks.push(Check {
                name: format!("{name} (test 5)"),
                value,
                reference,
            });
        }
    }
    let omega_sfo = match (f6.omega_sf_identified, os) {
        (true, _) => Value::identified(f6.friction.omega_sf, 6),
        (false, Some(o)) => Value::identified(o.friction.omega_sf, 5),
        (false, None) => Value::configured(dt.omega_sfo),
    };
    (
        Value::identified(f6.friction.t_sf, 6),
        omega_sfo,
        Value::identified(f6.friction.d_v, 6),
    )
}

/// Runs the whole campaign on the bench for `p` (independent runs in
/// parallel); `progress(f)` with the fraction of simulated time done.
pub fn run_campaign(
    p: &ModelParams,
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Vec<Series>, IdentifyError> {
    let runs = Run::all();
    let total: f64 = runs.iter().map(|r| r.duration_for(p)).sum();
    let done = Mutex::new(vec![0.0; runs.len()]);
    runs.par_iter()
        .enumerate()
        .map(|(i, r)| {
            let w = r.duration_for(p) / total;
            let report = |f: f64| {
                let sum = {
                    let mut d = done.lock().unwrap_or_else(|e| e.into_inner());
                    d[i] = f * w;
                    d.iter().sum::<f64>()
                };
                progress(sum);
            };
            r.simulate(p, &report)
        })
        .collect()
}

/// One seed's virtual campaign and its identification.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedRun {
    /// `sim.seed` (the sensors' error draws).
    pub seed: u64,
    /// The identification.
    pub identified: Identified,
    /// Its Table 3 comparison.
    pub rows: Vec<ParamRow>,
}

/// Runs the virtual campaign and the identification for `p` once per seed
/// (`sim.seed` set to each), seeds in parallel; results in `seeds` order.
/// `progress(f)` with the fraction of all seeds' simulated time done.
pub fn identify_seeds(
    p: &ModelParams,
    seeds: &[u64],
    progress: &(dyn Fn(f64) + Sync),
) -> Result<Vec<SeedRun>, IdentifyError> {
    let done = Mutex::new(vec![0.0; seeds.len()]);
    let n = seeds.len().max(1) as f64;
    seeds
        .par_iter()
        .enumerate()
        .map(|(i, &seed)| {
            let mut q = p.clone();
            q.sim.seed = seed;
            let report = |f: f64| {
                let sum = {
                    let mut d = done.lock().unwrap_or_else(|e| e.into_inner());
                    d[i] = f / n;
                    d.iter().sum::<f64>()
                };
                progress(sum);
            };
            let series = run_campaign(&q, &report)?;
            let identified = identify(&series, &q)?;
            let rows = table(&identified, &q);
            Ok(SeedRun {
                seed,
                identified,
                rows,
            })
        })
        .collect()
}
