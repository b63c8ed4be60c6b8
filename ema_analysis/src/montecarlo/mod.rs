//! Monitor-robustness Monte Carlo: the "robustness analysis of the
//! health-monitoring performances against model parameter uncertainties"
//! the paper leaves as future work (docs/model-spec.md §6.1).
//!
//! A campaign is `n` random-hardover failure transients and `holds`
//! nominal holds, each run once per OSM variant (by default the literal
//! monitor `none` and the `default` low-pass `[A17]`) with the same draws
//! (paired comparison). Every sample's randomness comes from
//! `(seed, domain, index)` only ([`draws`]), so the campaign splits into
//! disjoint deterministic shards (`K/N`: contiguous index blocks) whose
//! [`merge()`] is bit-identical to the unsharded run.
//!
//! * transient: docs/model-spec.md §7.3 from a *settled hold* at `scenario.theta_o`
//!   (`settle` s of the nominal loaded hold with the monitors running and
//!   their reaction inhibited, latches and counters cleared at `t_FI`, the
//!   filters in their in-service state; `settle = 0`: from the static
//!   equilibrium) under the static load, harmonics with random phases (the
//!   load's phase at the fault instant is random), random part on, Table 1 sensor errors drawn, Table 3 perturbed, hardover
//!   `(vq, vd)` uniform in ±Vmax at `t_FI = 0`, run to `t_end`. A missed
//!   detection is no confirmed monitor by `t_end`; it is *hazardous* when
//!   the deviation exceeded the position-deviation threshold.
//! * hold: `run_hold` under the full Table 2 loads for `hold_time` with the
//!   same kinds of draws; any confirmed monitor is a false alarm.

pub mod draws;
pub mod merge;
pub mod summary;

use ema_model::params::SensorProfile;
use ema_model::scenarios::{no_progress, run_hold, run_transient, HoldLoads};
use ema_model::{ModelParams, ParamError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use thiserror::Error;

pub use draws::{sample_params, sample_seed, Domain};
pub use merge::merge;
pub use summary::{summarize, Histogram, Stats, VariantSummary};

/// Why a campaign or a merge is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum McError {
    /// A bad setting.
    #[error("{what}: {reason}")]
    Config {
        /// Which setting.
        what: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A bad `K/N` shard spec.
    #[error("bad shard `{0}`: expected K/N with N >= 1 and 0 <= K < N")]
    Shard(String),
    /// A bad OSM variant.
    #[error("OSM variant `{0}`: expected none, default or a cut-off in Hz (> 0)")]
    Variant(String),
    /// The model refused a sample's parameters.
    #[error("sample parameters refused: {0}")]
    Param(#[from] ParamError),
    /// Nothing to merge.
    #[error("no shard results to merge")]
    NoInput,
    /// Shards of different campaigns.
    #[error("{part}: not the same campaign as {first} ({field} differs)")]
    Inconsistent {
        /// The offending part.
        part: String,
        /// The reference part.
        first: String,
        /// The differing field.
        field: &'static str,
    },
    /// A shard given twice.
    #[error("shard {k}/{n} given twice ({a} and {b})")]
    Overlap {
        /// Shard index.
        k: u64,
        /// Shard count.
        n: u64,
        /// First file.
        a: String,
        /// Second file.
        b: String,
    },
    /// Shards missing.
    #[error("shards missing: {missing:?} of {n}")]
    Missing {
        /// The missing shard indices.
        missing: Vec<u64>,
        /// Shard count.
        n: u64,
    },
    /// A part whose records do not match its shard.
    #[error("{part}: records do not match shard {k}/{n} ({reason})")]
    Corrupt {
        /// The part.
        part: String,
        /// Shard index.
        k: u64,
        /// Shard count.
        n: u64,
        /// What is wrong.
        reason: String,
    },
}

/// Settings of a campaign (part of every shard's result; merged shards
/// must agree on all of it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McConfig {
    /// Number of random-hardover transients.
    pub n: u64,
    /// Campaign seed.
    pub seed: u64,
    /// ± range of the Table 3 perturbation [%].
    pub perturb_pct: f64,
    /// Number of nominal holds.
    pub holds: u64,
    /// Duration of each hold [s].
    pub hold_time: f64,
    /// Simulated time of each transient after `t_FI = 0` [s].
    pub t_end: f64,
    /// Settled-hold pre-roll of each transient before `t_FI` [s] (0: the
    /// static-equilibrium start; absent in records made before it: 0).
    #[serde(default)]
    pub settle: f64,
    /// Sensor profile of every sample `[A10]`.
    pub sensors: SensorProfile,
    /// Monitor-set variants (`none`: the paper's six; `default`: the
    /// project's set `[A20]`; a cut-off in Hz: the six with the OSM
    /// low-passed; `default:W`: the default set with runaway speed W rad/s).
    pub osm_variants: Vec<String>,
    /// Histogram bins.
    pub bins: usize,
}

impl Default for McConfig {
    fn default() -> Self {
        Self {
            n: 1000,
            seed: 1,
            perturb_pct: 10.0,
            holds: 20,
            hold_time: 10.0,
            t_end: 0.3,
            settle: 1.0,
            sensors: SensorProfile::Table1,
            osm_variants: vec!["none".into(), "default".into()],
            bins: 30,
        }
    }
}

/// The campaign identity: settings, base-parameter fingerprint, hazard
/// threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Campaign {
    /// Settings.
    pub config: McConfig,
    /// FNV-1a 64 of the base parameters' YAML (hex).
    pub params_fingerprint: String,
    /// Deviation above which a missed detection is hazardous [rad]
    /// (`monitors.position_threshold` of the base parameters).
    pub hazard_threshold: f64,
}

/// Shard `k` of `n` (0-based); `0/1` is the whole campaign.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardSpec {
    /// Index.
    pub k: u64,
    /// Count.
    pub n: u64,
}

impl ShardSpec {
    /// The whole campaign.
    pub const WHOLE: ShardSpec = ShardSpec { k: 0, n: 1 };

    /// Parses `K/N`.
    pub fn parse(s: &str) -> Result<Self, McError> {
        let bad = || McError::Shard(s.to_string());
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }

    /// The indices of this shard among `total`: a contiguous block
    /// `[total·k/n, total·(k+1)/n)`.
    pub fn range(&self, total: u64) -> std::ops::Range<u64> {
        let b = |k: u64| ((total as u128 * k as u128) / self.n as u128) as u64;
        b(self.k)..b(self.k + 1)
    }
}

/// One transient under one OSM variant (times [s], deviations [rad]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransientOutcome {
    /// Detection time, None when missed.
    pub t_fd: Option<f64>,
    /// First confirmed monitor.
    pub first_monitor: Option<String>,
    /// Deviation at `t_FD`.
    pub dev_at_fd: Option<f64>,
    /// Deviation at `t_FC`.
    pub dev_at_fc: Option<f64>,
    /// Largest deviation.
    pub dev_max: f64,
    /// Peak |ωm| [rad/s].
    pub peak_omega_m: f64,
    /// Peak dq magnitude |i| [A].
    pub peak_i: f64,
}

/// One random-hardover sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransientSample {
    /// Sample index.
    pub index: u64,
    /// Hardover quadrature voltage [V].
    pub vq: f64,
    /// Hardover direct voltage [V].
    pub vd: f64,
    /// One outcome per OSM variant.
    pub outcomes: Vec<TransientOutcome>,
}

/// One hold under one OSM variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldOutcome {
    /// Confirmed monitors (false alarms).
    pub confirmed: Vec<String>,
    /// Time of the first confirmation [s].
    pub t_first: Option<f64>,
    /// Largest |θo − θcmd| [rad].
    pub pos_err_max: f64,
    /// Largest OSM value [rad/s].
    pub osm_value_max: f64,
}

/// One nominal-hold sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HoldSample {
    /// Sample index.
    pub index: u64,
    /// One outcome per OSM variant.
    pub outcomes: Vec<HoldOutcome>,
}

/// The result of a campaign or of one shard (`ema_twin montecarlo --json`;
/// `montecarlo-merge` and the report read it back whole).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct McResult {
    /// The campaign.
    pub campaign: Campaign,
    /// Which part (`0/1`: whole).
    pub shard: ShardSpec,
    /// Transient records, by index.
    pub transients: Vec<TransientSample>,
    /// Hold records, by index.
    pub holds: Vec<HoldSample>,
    /// Per-variant statistics of these records.
    pub summary: Vec<VariantSummary>,
}

impl McResult {
    /// One-line JSON (f64 in shortest round-trip form).
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a campaign result is serialisable")
    }

    /// Parses [`McResult::to_json`] output back, every f64 exact
    /// (`serde_json`'s `float_roundtrip`).
    pub fn from_json(text: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(text.trim())
    }
}

/// FNV-1a 64 of the parameters' YAML, hex.
pub fn fingerprint(p: &ModelParams) -> String {
    let text = serde_yaml::to_string(p).unwrap_or_default();
    let mut h: u64 = 0xCBF2_9CE4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01B3);
    }
    format!("{h:016x}")
}

fn cfg_err(what: &'static str, reason: impl Into<String>) -> McError {
    McError::Config {
        what,
        reason: reason.into(),
    }
}

impl McConfig {
    /// Checks the settings (and every OSM variant on `base`).
    pub fn validate(&self, base: &ModelParams) -> Result<(), McError> {
        if self.n == 0 {
            return Err(cfg_err("N", "the number of transients must be >= 1"));
        }
        if self.n > 10_000_000 {
            return Err(cfg_err(
                "N",
                format!("{} is more than 1e7 transients", self.n),
            ));
        }
        if !(self.perturb_pct.is_finite() && (0.0..100.0).contains(&self.perturb_pct)) {
            return Err(cfg_err(
                "--perturb",
                format!("{} must be in [0, 100) %", self.perturb_pct),
            ));
        }
        if self.holds > 1_000_000 {
            return Err(cfg_err(
                "--holds",
                format!("{} is more than 1e6 holds", self.holds),
            ));
        }
        if !(self.hold_time.is_finite() && self.hold_time > 0.0 && self.hold_time <= 3600.0) {
            return Err(cfg_err(
                "--hold-time",
                format!("{} must be in (0, 3600] s", self.hold_time),
            ));
        }
        if !(self.t_end.is_finite() && self.t_end > 0.0 && self.t_end <= 10.0) {
            return Err(cfg_err(
                "--t-end",
                format!("{} must be in (0, 10] s", self.t_end),
            ));
        }
        if !(self.settle.is_finite() && (0.0..=10.0).contains(&self.settle)) {
            return Err(cfg_err(
                "--settle",
                format!("{} must be in [0, 10] s", self.settle),
            ));
        }
        if !(1..=1000).contains(&self.bins) {
            return Err(cfg_err(
                "--bins",
                format!("{} must be in 1..=1000", self.bins),
            ));
        }
        if self.osm_variants.is_empty() {
            return Err(cfg_err("--osm-variants", "no variant given"));
        }
        for (i, v) in self.osm_variants.iter().enumerate() {
            if self.osm_variants[..i].contains(v) {
                return Err(cfg_err("--osm-variants", format!("`{v}` given twice")));
            }
            crate::sweep::keys::apply_osm_filter(base, v)
                .map_err(|_| McError::Variant(v.clone()))?;
        }
        Ok(())
    }
}

/// The campaign identity of `cfg` on `base`.
pub fn campaign(base: &ModelParams, cfg: &McConfig) -> Campaign {
    Campaign {
        config: cfg.clone(),
        params_fingerprint: fingerprint(base),
        hazard_threshold: base.monitors.position_threshold,
    }
}

fn transient(
    base: &ModelParams,
    cfg: &McConfig,
    i: u64,
    v: &str,
) -> Result<TransientOutcome, McError> {
    let mut p = sample_params(
        base,
        cfg.seed,
        Domain::Transient,
        i,
        cfg.perturb_pct,
        cfg.sensors,
    );
    p.scenario.t_end = cfg.t_end;
    p.scenario.settle = cfg.settle;
    let p = crate::sweep::keys::apply_osm_filter(&p, v).map_err(|_| McError::Variant(v.into()))?;
    let r = run_transient(&p, false, &mut no_progress)?;
    Ok(TransientOutcome {
        t_fd: r.t_fd,
        first_monitor: r.first_monitor.map(str::to_string),
        dev_at_fd: r.dev_at_fd,
        dev_at_fc: r.dev_at_fc,
        dev_max: r.dev_max,
        peak_omega_m: r.peak_omega_m,
        peak_i: r.peak_i,
    })
}

fn hold(base: &ModelParams, cfg: &McConfig, i: u64, v: &str) -> Result<HoldOutcome, McError> {
    let p = sample_params(
        base,
        cfg.seed,
        Domain::Hold,
        i,
        cfg.perturb_pct,
        cfg.sensors,
    );
    let p = crate::sweep::keys::apply_osm_filter(&p, v).map_err(|_| McError::Variant(v.into()))?;
    let r = run_hold(&p, HoldLoads::Table2, cfg.hold_time, None, &mut no_progress)?;
    Ok(HoldOutcome {
        confirmed: r.confirmed.iter().map(|s| s.to_string()).collect(),
        t_first: r.t_fd,
        pos_err_max: r.pos_err_max,
        osm_value_max: r.osm_value_max,
    })
}

enum Job {
    Transient(u64, usize),
    Hold(u64, usize),
}

enum Out {
    Transient(TransientOutcome),
    Hold(HoldOutcome),
}

/// Runs shard `shard` of the campaign `cfg` on `base`, in parallel.
/// `progress(done, total)` is called from the workers (units: simulated
/// control periods).
pub fn run_campaign(
    base: &ModelParams,
    cfg: &McConfig,
    shard: ShardSpec,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<McResult, McError> {
    base.validate()?;
    cfg.validate(base)?;
    if shard.n == 0 || shard.k >= shard.n {
        return Err(McError::Shard(format!("{}/{}", shard.k, shard.n)));
    }
    let c = campaign(base, cfg);
    let tr = shard.range(cfg.n);
    let hr = shard.range(cfg.holds);
    let nv = cfg.osm_variants.len();
    let mut jobs = Vec::new();
    for i in tr.clone() {
        jobs.extend((0..nv).map(|v| Job::Transient(i, v)));
    }
    for i in hr.clone() {
        jobs.extend((0..nv).map(|v| Job::Hold(i, v)));
    }
    let ts = base.sim.ts;
    let cost_t = ((cfg.t_end + cfg.settle) / ts).round() as u64 + 1;
    let cost_h = (cfg.hold_time / ts).round() as u64;
    let total = jobs
        .iter()
        .map(|j| match j {
            Job::Transient(..) => cost_t,
            Job::Hold(..) => cost_h,
        })
        .sum::<u64>();
    let done = AtomicU64::new(0);
    let outs = jobs
        .par_iter()
        .map(|j| {
            let (o, cost) = match *j {
                Job::Transient(i, v) => (
                    transient(base, cfg, i, &cfg.osm_variants[v]).map(Out::Transient),
                    cost_t,
                ),
                Job::Hold(i, v) => (
                    hold(base, cfg, i, &cfg.osm_variants[v]).map(Out::Hold),
                    cost_h,
                ),
            };
            progress(done.fetch_add(cost, Ordering::Relaxed) + cost, total);
            o
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut it = outs.into_iter();
    let mut transients = Vec::new();
    for i in tr {
        let s = sample_params(
            base,
            cfg.seed,
            Domain::Transient,
            i,
            cfg.perturb_pct,
            cfg.sensors,
        );
        let outcomes = (0..nv)
            .map(|_| match it.next() {
                Some(Out::Transient(o)) => o,
                _ => unreachable!("jobs and outputs are in the same order"),
            })
            .collect();
        transients.push(TransientSample {
            index: i,
            vq: s.scenario.vq_f,
            vd: s.scenario.vd_f,
            outcomes,
        });
    }
    let mut holds = Vec::new();
    for i in hr {
        let outcomes = (0..nv)
            .map(|_| match it.next() {
                Some(Out::Hold(o)) => o,
                _ => unreachable!("jobs and outputs are in the same order"),
            })
            .collect();
        holds.push(HoldSample { index: i, outcomes });
    }
    let summary = summarize(&c, &transients, &holds);
    Ok(McResult {
        campaign: c,
        shard,
        transients,
        holds,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_specs() {
        assert_eq!(ShardSpec::parse("2/4").unwrap(), ShardSpec { k: 2, n: 4 });
        for bad in ["4/4", "1/0", "0/0", "a/2", "3", "-1/2", ""] {
            assert!(ShardSpec::parse(bad).is_err(), "{bad}");
        }
        let all: Vec<u64> = (0..3)
            .flat_map(|k| ShardSpec { k, n: 3 }.range(10))
            .collect();
        assert_eq!(all, (0..10).collect::<Vec<_>>());
        assert!(ShardSpec { k: 0, n: 5 }.range(2).is_empty());
    }
}
