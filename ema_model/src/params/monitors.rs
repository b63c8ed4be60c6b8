//! The MON lane's parameter group `monitors.*` (§6): thresholds, counters,
//! the OSM filter `[A17]` and the monitor set `[A20]`, the added monitors'
//! parameters `[A21]`–`[A24]`. Each field's doc comment gives unit, default
//! and, for an assumption, its tag.

use serde::{Deserialize, Serialize};

/// Persistence-counter rule `[A14]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PersistenceRule {
    /// +1 per sample with the symptom, −1 (floor 0) without (default).
    UpDown,
    /// +1 with the symptom, reset to 0 without.
    Reset,
}

/// Speed-estimate filter of the over-speed monitor `[A17]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OsmFilter {
    /// The literal monitor: `ωo,MON` straight from the estimator of `[A11]`.
    None,
    /// A first-order low-pass of cut-off `osm_filter_hz` on `ωo,MON`.
    Lowpass,
    /// The project's default set `[A20]`: the six monitors with the OSM
    /// low-passed as in `lowpass`, plus the added monitors `runaway`
    /// `[A21]`, `current_magnitude` `[A22]`, `sustained_deviation`
    /// `[A23]` and `d_axis_command` `[A24]` (docs/model.md §4, default
    /// monitor set).
    Extended,
}

impl OsmFilter {
    /// Whether the added monitors `[A21]`–`[A24]` are in the set (only
    /// with `extended`; `none` is the paper's literal six).
    pub fn added_monitors(self) -> bool {
        self == OsmFilter::Extended
    }

    /// Whether the OSM speed goes through the `osm_filter_hz` low-pass.
    pub fn lowpass(self) -> bool {
        self != OsmFilter::None
    }
}

/// MON lane (§6). Thresholds `[A15]` except the OSM's (paper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonitorParams {
    /// Persistence rule `[A14]`. Default `up_down`.
    pub persistence: PersistenceRule,
    /// OSM threshold `ωth` on the output speed [rad/s]. Default 0.0175 (paper).
    pub osm_threshold: f64,
    /// OSM counter threshold [samples]. Default 250 (paper).
    pub osm_count: u32,
    /// OSM speed filter `[A17]` and monitor set `[A20]`: `none` (the
    /// paper's literal six monitors), `lowpass` (the six, OSM low-passed at
    /// `osm_filter_hz`), `extended` (`lowpass` plus the added monitors
    /// `[A21]`–`[A24]`). Default `extended`.
    pub osm_filter: OsmFilter,
    /// OSM low-pass cut-off `f_osm` `[A17]` [Hz]. Default 0.3: the highest
    /// cut-off tried (3, 2, 1, 0.5, 0.3 Hz) with no confirmed monitor over a
    /// 10 s hold under the full Table 2 loads *and* over ±100 N·m load steps
    /// at +θomax (`ema_twin hold --load-step`); 2 Hz already passes the hold
    /// but trips on the load step, whose position recovery moves the motor
    /// faster than 1°/s output-referred for ~0.2 s.
    pub osm_filter_hz: f64,
    /// Over-current threshold on `|iq,MON|` `[A15]` [A]. Default 4.4.
    pub over_current_threshold: f64,
    /// Over-current counter [samples]. Default 50.
    pub over_current_count: u32,
    /// Currents-consistency threshold on `|ia + ib + ic|` `[A15]` [A]. Default 0.5.
    pub currents_sum_threshold: f64,
    /// Currents-consistency counter [samples]. Default 50.
    pub currents_sum_count: u32,
    /// Mechanical-consistency threshold on `|θm/τg − θo|` `[A15]` [rad]. Default 0.015.
    pub mechanical_threshold: f64,
    /// Mechanical-consistency counter [samples]. Default 100.
    pub mechanical_count: u32,
    /// Position-deviation threshold on `|θdem − θo|` `[A15]` [rad]. Default 0.01.
    pub position_threshold: f64,
    /// Position-deviation counter [samples]. Default 1000.
    pub position_count: u32,
    /// Over-temperature threshold `[A15]` [°C]. Default 120.
    pub temperature_threshold: f64,
    /// Over-temperature counter [samples]. Default 100.
    pub temperature_count: u32,
    /// Runaway monitor `[A21]` (with `osm_filter: extended`): speed
    /// threshold `ω_r` on the output speed *away from the demand*,
    /// `sign(θo,MON − θdem)·LP_fr(ωo,MON)` [rad/s]. Default 0.1 (verified
    /// quiet on Table 2 holds and 100 N·m steps, which give 0.026 rad/s);
    /// 0.03 with `runaway_deviation` 0.002 detects the slow 0.06 rad/s
    /// runaways earlier (docs/analyses.md, default monitor set).
    pub runaway_speed: f64,
    /// Runaway monitor `[A21]`: the deviation `|θo,MON − θdem|` beyond which
    /// its direction is trusted, `ε_r` [rad]. Default 0.004: above the
    /// freeplay (1.3 mrad) plus the output-encoder accuracy of Table 1.
    pub runaway_deviation: f64,
    /// Runaway monitor `[A21]`: cut-off `f_r` of the first-order low-pass
    /// on `ωo,MON` before the direction test [Hz]. Default 5: it removes the
    /// motor's vibration near the 77 Hz drivetrain mode that the Table 2
    /// loads excite (up to 0.26 rad/s output-referred, docs/model.md §8)
    /// while a runaway's sustained speed passes within milliseconds.
    pub runaway_filter_hz: f64,
    /// Runaway monitor counter `[A21]` [samples]. Default 50 (5 ms).
    pub runaway_count: u32,
    /// Current-magnitude monitor `[A22]` (with `osm_filter: extended`):
    /// threshold on `|i_αβ,MON|` (the dq vector magnitude, from the phase
    /// currents alone) [A]. Default 7: a 100 N·m load step drives the current
    /// loop's overshoot to |i| = 5.9 A (|iq| 5.8 A, above `Iqmax`), 18 %
    /// below it; a stalled hardover with |vd_f| > 11 V exceeds it.
    pub current_magnitude_threshold: f64,
    /// Current-magnitude counter `[A22]` [samples]. Default 50.
    pub current_magnitude_count: u32,
    /// Sustained-deviation monitor `[A23]` (with `osm_filter: extended`):
    /// threshold `e_s` on the low-passed position error
    /// `|LP_fs(θdem − θo,MON)|` [rad]. Default 0.007: with 2000 counts,
    /// no confirmation after a +100 N·m load step in 30 + 40 Table 1 holds,
    /// where 6 mrad false-alarms (the COM/MON output-channel offset plus the
    /// step's compliance transient reach 9.1 mrad for less than 0.2 s;
    /// docs/analyses.md, default monitor set).
    pub sustained_threshold: f64,
    /// Sustained-deviation monitor `[A23]`: cut-off `f_s` of the
    /// first-order low-pass on the position error [Hz]. Default 2: it
    /// removes the output's harmonic motion under the Table 2 loads and
    /// the noise; 5 Hz lets more of the load-step transient through.
    pub sustained_filter_hz: f64,
    /// Sustained-deviation counter `[A23]` [samples]. Default 2000 (0.2 s):
    /// longer than the part of a load-step transient above `e_s` (1000
    /// counts at 8 mrad false-alarm in a Table 1 hold).
    pub sustained_count: u32,
    /// d-axis command monitor `[A24]` (with `osm_filter: extended`):
    /// threshold `V_d` on `|z|`, the residual of the MON-lane replica of the
    /// d-axis current law against the transmitted `vd_c` [V]. Default 5:
    /// the largest `|z|` in nominal operation (Table 1 sensors, Table 2
    /// holds, 100 N·m load steps, stroke moves; twin and `ema_monitor`
    /// node) stays below 1.7 V, so the threshold keeps a margin of about
    /// 3 (docs/analyses.md, "The d-axis command monitor [A24]").
    pub d_command_threshold: f64,
    /// d-axis command monitor `[A24]`: accumulation time `τ_d` of the
    /// residual [s]. Default 0.005: a hardover's residual grows by
    /// `Ki Ts id` each sample and reaches `V_d` within a few ms, while the
    /// zero-mean quantisation and noise part of `r` does not build up over
    /// 50 samples; a longer `τ_d` also accumulates the slow COM/MON sensor
    /// offsets.
    pub d_command_tau: f64,
    /// d-axis command monitor `[A24]`: a command within this margin of the
    /// voltage limit counts as saturated (the law says nothing there) [V].
    /// Default 1: the `ema_monitor` node sees the applied voltages, the
    /// command rotated by the COM lane's angle error (≲ 0.01 rad electrical
    /// with Table 1 sensors, i.e. ≲ 0.3 V at 28 V).
    pub d_command_limit_margin: f64,
    /// d-axis command counter `[A24]` [samples]. Default 20 (2 ms at
    /// 10 kHz): the residual is already an accumulation over `τ_d`, so the
    /// counter only has to reject single-sample spikes (a freeplay contact,
    /// a sensor quantum), and 2 ms keeps the detection within the
    /// §7.3 budget.
    pub d_command_count: u32,
}

impl Default for MonitorParams {
    fn default() -> Self {
        Self {
            persistence: PersistenceRule::UpDown,
            osm_threshold: 0.0175,
            osm_count: 250,
            osm_filter: OsmFilter::Extended,
            osm_filter_hz: 0.3,
            over_current_threshold: 4.4,
            over_current_count: 50,
            currents_sum_threshold: 0.5,
            currents_sum_count: 50,
            mechanical_threshold: 0.015,
            mechanical_count: 100,
            position_threshold: 0.01,
            position_count: 1000,
            temperature_threshold: 120.0,
            temperature_count: 100,
            runaway_speed: 0.1,
            runaway_deviation: 0.004,
            runaway_filter_hz: 5.0,
            runaway_count: 50,
            current_magnitude_threshold: 7.0,
            current_magnitude_count: 50,
            sustained_threshold: 0.007,
            sustained_filter_hz: 2.0,
            sustained_count: 2000,
            d_command_threshold: 5.0,
            d_command_tau: 0.005,
            d_command_limit_margin: 1.0,
            d_command_count: 20,
        }
    }
}
