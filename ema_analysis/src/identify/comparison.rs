//! The Table 3 comparison: configured ("true") value, identified value,
//! relative error and the test that identified it.

use super::{Identified, Value};
use ema_model::params::ModelParams;
use ema_model::scenarios::names::static_name;
use serde::{Deserialize, Deserializer, Serialize};

/// A parameter's name (one of [`PARAMETER_NAMES`]). A named type on
/// purpose: serde's derive would borrow a field spelled `&'static str` from
/// its input, which JSON read at run time cannot give.
pub type ParameterName = &'static str;

/// The identified parameters, in table order (JSON names).
pub const PARAMETER_NAMES: [ParameterName; 16] = [
    "L",
    "R",
    "lambda_m",
    "J_m",
    "T_sfm",
    "omega_sfm",
    "d_vfm",
    "J_o",
    "T_sfo",
    "omega_sfo",
    "d_vfo",
    "k_b",
    "d_b",
    "T_hd1",
    "T_hd2",
    "T_hd3",
];

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamRow {
    /// Parameter name (one of [`PARAMETER_NAMES`]).
    #[serde(deserialize_with = "parameter_name")]
    pub name: ParameterName,
    /// Configured value (SI).
    #[serde(rename = "true")]
    pub truth: f64,
    /// Identified value (SI); the configured value when `test` is `None`.
    pub identified: f64,
    /// `(identified − true) / |true|` [-] (infinite when only the true
    /// value is 0: `null` in the JSON, read back as NaN).
    #[serde(deserialize_with = "f64_or_nan")]
    pub rel_error: f64,
    /// The test (1–5) that identified it; `None`: not identified (no data).
    pub test: Option<u8>,
}

/// Reads a parameter name (one of [`PARAMETER_NAMES`]).
fn parameter_name<'de, D: Deserializer<'de>>(d: D) -> Result<ParameterName, D::Error> {
    static_name("parameter", &String::deserialize(d)?, PARAMETER_NAMES)
}

/// Reads an f64 that JSON may hold as `null` (serde_json writes a
/// non-finite f64 so): `null` is NaN.
pub(crate) fn f64_or_nan<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Unit of a parameter (for printing).
pub fn unit(name: &str) -> &'static str {
    match name {
        "L" => "H",
        "R" => "ohm",
        "lambda_m" => "V s/rad",
        "J_m" | "J_o" => "kg m^2",
        "T_sfm" | "T_sfo" | "T_hd1" | "T_hd2" | "T_hd3" => "N m",
        "omega_sfm" | "omega_sfo" => "rad/s",
        "d_vfm" | "d_vfo" | "d_b" => "N m s/rad",
        "k_b" => "N m/rad",
        _ => "",
    }
}

/// The table for the identification `id` against the configured `truth`.
/// `T_hd_i` compares the harmonic of index `nhd_i` (0 when it was not found).
pub fn table(id: &Identified, truth: &ModelParams) -> Vec<ParamRow> {
    let m = &truth.motor;
    let d = &truth.drivetrain;
    let row = |name: &'static str, t: f64, v: Value| ParamRow {
        name,
        truth: t,
        identified: v.value,
        rel_error: rel(v.value, t),
        test: v.test,
    };
    let mut rows = vec![
        row("L", m.l, id.l),
        row("R", m.r, id.r),
        row("lambda_m", m.lambda_m, id.lambda_m),
        row("J_m", m.j_m, id.j_m),
        row("T_sfm", m.t_sfm, id.t_sfm),
        row("omega_sfm", m.omega_sfm, id.omega_sfm),
        row("d_vfm", m.d_vfm, id.d_vfm),
        row("J_o", d.j_o, id.j_o),
        row("T_sfo", d.t_sfo, id.t_sfo),
        row("omega_sfo", d.omega_sfo, id.omega_sfo),
        row("d_vfo", d.d_vfo, id.d_vfo),
        row("k_b", truth.brakes.k_b, id.k_b),
        row("d_b", truth.brakes.d_b, id.d_b),
    ];
    for (i, name) in ["T_hd1", "T_hd2", "T_hd3"].into_iter().enumerate() {
        let t = m.cogging_amplitudes.get(i).copied().unwrap_or(0.0);
        let n = m.cogging_indices.get(i).copied();
        let found = id
            .cogging
            .iter()
            .find(|h| Some(h.index) == n)
            .map(|h| h.amplitude)
            .unwrap_or(0.0);
        let v = Value {
            value: found,
            test: id.cogging_identified.then_some(5),
        };
        rows.push(row(name, t, v));
    }
    rows
}

fn rel(v: f64, t: f64) -> f64 {
    if t == 0.0 {
        if v == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    } else {
        (v - t) / t.abs()
    }
}

/// The spread of one parameter over several identifications (seeds).
/// Relative errors [-] as in [`ParamRow::rel_error`] (`null`: not finite).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Parameter name (one of [`PARAMETER_NAMES`]).
    #[serde(deserialize_with = "parameter_name")]
    pub name: ParameterName,
    /// Configured value (SI).
    #[serde(rename = "true")]
    pub truth: f64,
    /// Mean identified value (SI).
    pub mean: f64,
    /// Standard deviation of the identified values over the seeds (SI, `n − 1`).
    pub std: f64,
    /// Smallest relative error.
    #[serde(deserialize_with = "f64_or_nan")]
    pub min_rel_error: f64,
    /// Largest relative error.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_rel_error: f64,
    /// Largest `|relative error|`.
    #[serde(deserialize_with = "f64_or_nan")]
    pub max_abs_rel_error: f64,
    /// How many of the identifications are within [`SPREAD_BAND`].
    pub within_band: usize,
}

/// The relative-error band [`Spread::within_band`] counts (10 %).
pub const SPREAD_BAND: f64 = 0.10;

/// Each parameter's spread over the tables `tables` (one per seed, rows in
/// [`PARAMETER_NAMES`] order); empty without tables.
pub fn spread(tables: &[Vec<ParamRow>]) -> Vec<Spread> {
    let Some(first) = tables.first() else {
        return Vec::new();
    };
    let n = tables.len() as f64;
    first
        .iter()
        .enumerate()
        .map(|(i, r0)| {
            let rows: Vec<&ParamRow> = tables.iter().filter_map(|t| t.get(i)).collect();
            let mean = rows.iter().map(|r| r.identified).sum::<f64>() / n;
            let var = rows
                .iter()
                .map(|r| (r.identified - mean).powi(2))
                .sum::<f64>()
                / (n - 1.0).max(1.0);
            let errs = rows.iter().map(|r| r.rel_error);
            Spread {
                name: r0.name,
                truth: r0.truth,
                mean,
                std: var.sqrt(),
                min_rel_error: errs.clone().fold(f64::INFINITY, f64::min),
                max_rel_error: errs.clone().fold(f64::NEG_INFINITY, f64::max),
                max_abs_rel_error: errs.clone().map(f64::abs).fold(0.0, f64::max),
                within_band: errs.filter(|e| e.abs() <= SPREAD_BAND).count(),
            }
        })
        .collect()
}
