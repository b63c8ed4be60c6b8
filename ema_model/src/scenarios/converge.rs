//! Step-size convergence study (§8): the transient figures over
//! `h = Ts/N`, `N = 1, 2, 4, …`; the default is the coarsest `N` whose
//! figures change by less than the tolerance on halving `h`.

use super::names::{self, FigureName};
use super::{no_progress, run_transient, Progress, TransientResult};
use crate::params::{ModelParams, ParamError};
use serde::{Deserialize, Serialize};

/// One row of the study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergeRow {
    /// Sub-steps N.
    pub substeps: u32,
    /// h [s].
    pub h: f64,
    /// The transient figures.
    pub figures: TransientResult,
    /// Largest relative change of any figure against the next finer step
    /// (None for the finest).
    pub max_rel_change: Option<f64>,
    /// The figure with that change.
    #[serde(deserialize_with = "names::figure_opt")]
    pub worst_figure: Option<FigureName>,
}

/// The study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConvergeResult {
    /// Rows, coarse to fine.
    pub rows: Vec<ConvergeRow>,
    /// Tolerance on the relative change.
    pub tolerance: f64,
    /// Coarsest N meeting the tolerance.
    pub recommended_substeps: Option<u32>,
    /// Configured N.
    pub configured_substeps: u32,
}

/// The names of the figures compared by the study, in [`figures`] order.
pub const FIGURE_NAMES: [FigureName; 8] = [
    "t_fd",
    "t_fc",
    "dev_at_fd",
    "dev_at_fc",
    "dev_max",
    "peak_omega_m",
    "peak_iq",
    "peak_i",
];

/// Named figures compared by the study.
pub fn figures(r: &TransientResult) -> [(FigureName, Option<f64>); 8] {
    let n = FIGURE_NAMES;
    [
        (n[0], r.t_fd),
        (n[1], r.t_fc),
        (n[2], r.dev_at_fd),
        (n[3], r.dev_at_fc),
        (n[4], Some(r.dev_max)),
        (n[5], Some(r.peak_omega_m)),
        (n[6], Some(r.peak_iq)),
        (n[7], Some(r.peak_i)),
    ]
}

/// Largest relative change between two results, and which figure.
/// A figure present in one and missing in the other counts as infinite.
pub fn max_rel_change(a: &TransientResult, b: &TransientResult) -> (f64, &'static str) {
    let mut worst = (0.0, "none");
    for ((name, x), (_, y)) in figures(a).into_iter().zip(figures(b)) {
        let c = match (x, y) {
            (Some(x), Some(y)) => {
                let den = y.abs().max(1e-300);
                (x - y).abs() / den
            }
            (None, None) => 0.0,
            _ => f64::INFINITY,
        };
        if c > worst.0 {
            worst = (c, name);
        }
    }
    worst
}

/// Runs the transient at each `N` in `substeps` (ascending).
pub fn run_converge(
    p: &ModelParams,
    substeps: &[u32],
    tolerance: f64,
    progress: Progress<'_>,
) -> Result<ConvergeResult, ParamError> {
    let mut results = Vec::new();
    for (i, &n) in substeps.iter().enumerate() {
        let mut q = p.clone();
        q.sim.substeps = n;
        q.validate()?;
        results.push((n, q.h(), run_transient(&q, false, &mut no_progress)?));
        progress((i + 1) as f64 / substeps.len() as f64);
    }
    let mut rows = Vec::new();
    for i in 0..results.len() {
        let (n, h, r) = &results[i];
        let change = results.get(i + 1).map(|(_, _, f)| max_rel_change(r, f));
        rows.push(ConvergeRow {
            substeps: *n,
            h: *h,
            figures: r.clone(),
            max_rel_change: change.map(|c| c.0),
            worst_figure: change.map(|c| c.1),
        });
    }
    let recommended = rows
        .iter()
        .find(|r| r.max_rel_change.is_some_and(|c| c < tolerance))
        .map(|r| r.substeps);
    Ok(ConvergeResult {
        rows,
        tolerance,
        recommended_substeps: recommended,
        configured_substeps: p.sim.substeps,
    })
}
