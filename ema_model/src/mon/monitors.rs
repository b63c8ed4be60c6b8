//! The six MON-lane health monitors (§6): symptom predicates with
//! persistence, shared by the twin's MON lane and the `ema_monitor` node.

use super::persistence::Persistence;
use crate::filters::Lowpass1;
use crate::params::{ModelParams, OsmFilter};

/// The monitors, in the order of `ema_msgs/MonitorFlags.monitors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MonitorId {
    /// `|ωo,MON| > ωth` (after the `[A17]` filter).
    OverSpeed,
    /// `|iq,MON| > Ith`.
    OverCurrent,
    /// `|ia + ib + ic| > Isum`.
    CurrentsConsistency,
    /// `|θm,MON/τg − θo,MON| > δth`.
    MechanicalConsistency,
    /// `|θdem − θo,MON| > eth`.
    PositionDeviation,
    /// `T_MON > Tth`.
    OverTemperature,
}

impl MonitorId {
    /// All six, in message order.
    pub const ALL: [MonitorId; 6] = [
        MonitorId::OverSpeed,
        MonitorId::OverCurrent,
        MonitorId::CurrentsConsistency,
        MonitorId::MechanicalConsistency,
        MonitorId::PositionDeviation,
        MonitorId::OverTemperature,
    ];

    /// Name as in INTERFACE.md (`over_speed`, ...).
    pub fn name(self) -> &'static str {
        match self {
            MonitorId::OverSpeed => "over_speed",
            MonitorId::OverCurrent => "over_current",
            MonitorId::CurrentsConsistency => "currents_consistency",
            MonitorId::MechanicalConsistency => "mechanical_consistency",
            MonitorId::PositionDeviation => "position_deviation",
            MonitorId::OverTemperature => "over_temperature",
        }
    }

    /// From a name as in INTERFACE.md.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// Unit of the monitored value.
    pub fn unit(self) -> &'static str {
        match self {
            MonitorId::OverSpeed => "rad/s",
            MonitorId::OverCurrent | MonitorId::CurrentsConsistency => "A",
            MonitorId::MechanicalConsistency | MonitorId::PositionDeviation => "rad",
            MonitorId::OverTemperature => "degC",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One sample of the monitored quantities. `None` = the input is missing,
/// late or non-finite: the monitor is reported stale, never healthy.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MonitorInputs {
    /// Output speed `ωo,MON = ωm,MON/τg` before the OSM filter [rad/s].
    pub omega_o: Option<f64>,
    /// Quadrature current `iq,MON` [A].
    pub iq: Option<f64>,
    /// Phase-current sum `ia + ib + ic` [A].
    pub i_sum: Option<f64>,
    /// Deformation `θm,MON/τg − θo,MON` [rad].
    pub delta: Option<f64>,
    /// Position deviation `θdem − θo,MON` [rad].
    pub pos_error: Option<f64>,
    /// Stator temperature `T_MON` [°C].
    pub temperature: Option<f64>,
}

/// Reported state of one monitor (fields of `ema_msgs/MonitorState`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorState {
    /// Which monitor.
    pub id: MonitorId,
    /// Monitored value (NaN when stale) [its unit].
    pub value: f64,
    /// Symptom threshold.
    pub limit: f64,
    /// Symptom now.
    pub symptom: bool,
    /// Persistence counter [samples of Ts].
    pub counter: u32,
    /// Count at which the fault is confirmed.
    pub counter_limit: u32,
    /// Latched.
    pub confirmed: bool,
    /// Input missing / late / non-finite.
    pub stale: bool,
}

/// The six monitors and the OSM filter.
#[derive(Debug, Clone)]
pub struct MonitorBank {
    states: [MonitorState; 6],
    persist: [Persistence; 6],
    osm_filter: Option<Lowpass1>,
    first: Option<MonitorId>,
}

impl MonitorBank {
    /// From `p.monitors`, with the counters in samples of `p.sim.ts`.
    pub fn new(p: &ModelParams) -> Self {
        let m = &p.monitors;
        let ts_ns = (p.sim.ts * 1e9).round() as u64;
        let cfg = [
            (m.osm_threshold, m.osm_count),
            (m.over_current_threshold, m.over_current_count),
            (m.currents_sum_threshold, m.currents_sum_count),
            (m.mechanical_threshold, m.mechanical_count),
            (m.position_threshold, m.position_count),
            (m.temperature_threshold, m.temperature_count),
        ];
        let persist = cfg.map(|(_, n)| Persistence::new(m.persistence, n, ts_ns));
        let mut states = [MonitorState {
            id: MonitorId::OverSpeed,
            value: 0.0,
            limit: 0.0,
            symptom: false,
            counter: 0,
            counter_limit: 0,
            confirmed: false,
            stale: false,
        }; 6];
        for (k, id) in MonitorId::ALL.into_iter().enumerate() {
            states[k].id = id;
            states[k].limit = cfg[k].0;
            states[k].counter_limit = persist[k].counter_limit();
        }
        Self {
            states,
            persist,
            osm_filter: match m.osm_filter {
                OsmFilter::None => None,
                OsmFilter::Lowpass => Some(Lowpass1::new(m.osm_filter_hz, p.sim.ts)),
            },
            first: None,
        }
    }

    /// One update with the samples `x`, `dt_ns` [ns] after the previous one.
    /// Returns the monitor that confirmed the *first* fault of the bank, if
    /// this update did.
    #[inline]
    pub fn update(&mut self, x: &MonitorInputs, dt_ns: u64) -> Option<MonitorId> {
        let dt = dt_ns as f64 * 1e-9;
        let osm = x
            .omega_o
            .filter(|v| v.is_finite())
            .map(|w| match &mut self.osm_filter {
                Some(f) => f.step_dt(w, dt),
                None => w,
            });
        let values = [
            osm.map(f64::abs),
            x.iq.map(f64::abs),
            x.i_sum.map(f64::abs),
            x.delta.map(f64::abs),
            x.pos_error.map(f64::abs),
            x.temperature,
        ];
        let mut newly_first = None;
        for (k, v) in values.into_iter().enumerate() {
            let st = &mut self.states[k];
            match v.filter(|v| v.is_finite()) {
                Some(v) => {
                    st.stale = false;
                    st.value = v;
                    st.symptom = v > st.limit;
                    if self.persist[k].update(st.symptom, dt_ns) && self.first.is_none() {
                        self.first = Some(st.id);
                        newly_first = Some(st.id);
                    }
                }
                None => {
                    st.stale = true;
                    st.value = f64::NAN;
                    st.symptom = false;
                }
            }
            st.counter = self.persist[k].counter();
            st.confirmed = self.persist[k].confirmed();
        }
        newly_first
    }

    /// States of the six monitors, in message order.
    pub fn states(&self) -> &[MonitorState; 6] {
        &self.states
    }

    /// State of one monitor.
    pub fn state(&self, id: MonitorId) -> &MonitorState {
        &self.states[id.index()]
    }

    /// The monitor that confirmed first, if any.
    pub fn first_confirmed(&self) -> Option<MonitorId> {
        self.first
    }

    /// Names of the confirmed monitors, in message order.
    pub fn confirmed_names(&self) -> Vec<&'static str> {
        self.states
            .iter()
            .filter(|s| s.confirmed)
            .map(|s| s.id.name())
            .collect()
    }

    /// Clears every counter, latch and filter.
    pub fn reset(&mut self) {
        for (st, p) in self.states.iter_mut().zip(self.persist.iter_mut()) {
            p.reset();
            st.symptom = false;
            st.counter = 0;
            st.confirmed = false;
            st.stale = false;
            st.value = 0.0;
        }
        if let Some(f) = &mut self.osm_filter {
            f.y = 0.0;
        }
        self.first = None;
    }
}
