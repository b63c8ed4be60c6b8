//! What `ema_twin identify --json` prints, as structs: [`IdentifyResult`]
//! for one identification, [`SeedsResult`] for `--seeds`. The command
//! serialises them, the report reads [`IdentifyResult`] back whole (a
//! renamed or missing field fails there instead of printing "—").

use super::comparison::{f64_or_nan, spread, ParamRow, Spread, SPREAD_BAND};
use super::{DeltaZero, Identified, SeedRun, Series};
use serde::{Deserialize, Serialize};

/// One run of the data: a test's series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// The test (1–6).
    pub test: u8,
    /// Its label (e.g. `test1-a`).
    pub run: String,
    /// Number of samples.
    pub samples: usize,
    /// Sample period [s].
    pub dt: f64,
}

/// A cogging harmonic (identified by test 5, else configured).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoggingTerm {
    /// Period index `nhd` (cycles per mechanical turn).
    pub index: u32,
    /// Amplitude `Thd` [N·m].
    pub amplitude: f64,
    /// Phase `φ` [rad].
    pub phase: f64,
}

/// A secondary estimate beside the table and the configured value it
/// compares with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckRow {
    /// What, e.g. `L (test 2, test2-b)`.
    pub name: String,
    /// Estimate (SI).
    pub value: f64,
    /// Configured value (SI).
    pub reference: f64,
    /// `(value − reference) / |reference|` [-] (`null` in the JSON when
    /// not finite, read back as NaN).
    #[serde(deserialize_with = "f64_or_nan")]
    pub rel_error: f64,
}

/// `ema_twin identify --json`: the Table 3 comparison and what it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifyResult {
    /// The table, in [`super::PARAMETER_NAMES`] order.
    pub parameters: Vec<ParamRow>,
    /// Zero of the measured deformation found by test 5 [rad, rad/rad].
    pub delta_zero: DeltaZero,
    /// Sensor profile of the virtual tests (`ideal` | `quantised` |
    /// `table1`), or `recorded` for bag data.
    pub sensors: String,
    /// `virtual tests` or `bag PATH`.
    pub source: String,
    /// The runs identified from, in data order.
    pub runs: Vec<RunInfo>,
    /// Cogging harmonics.
    pub cogging: Vec<CoggingTerm>,
    /// Secondary estimates.
    pub checks: Vec<CheckRow>,
    /// What the data lacks that the user should know.
    pub notes: Vec<String>,
}

impl IdentifyResult {
    /// The result of identifying `id` from `series` (its table `rows`).
    pub fn new(
        rows: Vec<ParamRow>,
        id: &Identified,
        sensors: &str,
        source: &str,
        series: &[Series],
        notes: Vec<String>,
    ) -> Self {
        Self {
            parameters: rows,
            delta_zero: id.delta_zero,
            sensors: sensors.to_string(),
            source: source.to_string(),
            runs: series
                .iter()
                .map(|s| RunInfo {
                    test: s.test,
                    run: s.label.clone(),
                    samples: s.len(),
                    dt: s.dt,
                })
                .collect(),
            cogging: id
                .cogging
                .iter()
                .map(|h| CoggingTerm {
                    index: h.index,
                    amplitude: h.amplitude,
                    phase: h.phase,
                })
                .collect(),
            checks: id
                .checks
                .iter()
                .map(|c| CheckRow {
                    name: c.name.clone(),
                    value: c.value,
                    reference: c.reference,
                    rel_error: (c.value - c.reference) / c.reference.abs(),
                })
                .collect(),
            notes,
        }
    }
}

/// One seed's identification in [`SeedsResult`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedRow {
    /// `sim.seed` (the sensors' error draws).
    pub seed: u64,
    /// Its table.
    pub parameters: Vec<ParamRow>,
    /// How many parameters are within [`SPREAD_BAND`].
    pub within_band: usize,
    /// Its deformation zero [rad, rad/rad].
    pub delta_zero: DeltaZero,
}

/// `ema_twin identify --seeds LIST --json`: one identification per seed
/// and each parameter's spread over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeedsResult {
    /// Sensor profile of the virtual tests.
    pub sensors: String,
    /// Always `virtual tests`.
    pub source: String,
    /// The seeds, in the given order.
    pub seeds: Vec<u64>,
    /// The relative-error band `within_band` counts [-] ([`SPREAD_BAND`]).
    pub band: f64,
    /// One entry per seed, in `seeds` order.
    pub per_seed: Vec<SeedRow>,
    /// Each parameter's spread over the seeds.
    pub spread: Vec<Spread>,
}

impl SeedsResult {
    /// The result of the identifications `runs` (one per seed of `seeds`).
    pub fn new(sensors: &str, seeds: &[u64], runs: &[SeedRun]) -> Self {
        let tables: Vec<Vec<ParamRow>> = runs.iter().map(|r| r.rows.clone()).collect();
        Self {
            sensors: sensors.to_string(),
            source: "virtual tests".to_string(),
            seeds: seeds.to_vec(),
            band: SPREAD_BAND,
            per_seed: runs
                .iter()
                .map(|r| SeedRow {
                    seed: r.seed,
                    parameters: r.rows.clone(),
                    within_band: r
                        .rows
                        .iter()
                        .filter(|x| x.rel_error.abs() <= SPREAD_BAND)
                        .count(),
                    delta_zero: r.identified.delta_zero,
                })
                .collect(),
            spread: spread(&tables),
        }
    }
}
