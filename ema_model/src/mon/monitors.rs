//! The MON-lane health monitors (§6): symptom predicates with persistence,
//! shared by the twin's MON lane and the `ema_monitor` node. The bank holds
//! the paper's six ([`MonitorId::ALL`]) and, with `osm_filter: extended`,
//! the added monitors of `[A20]` ([`MonitorId::ADDED`]: `[A21]`–`[A24]`)
//! after them.

use std::ops::Deref;

use super::d_axis_command::{DAxisReplica, DCommand};
use super::over_speed::OverSpeedFilter;
use super::persistence::Persistence;
use super::runaway::speed_away;
use super::sustained_deviation::SustainedDeviation;
use crate::com::voltage_limit::vector_max;
use crate::filters::Lowpass1;
use crate::params::{ModelParams, VoltageLimit};

/// The monitors, in the order of `ema_msgs/MonitorFlags.monitors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum MonitorId {
    /// The over-speed monitor (OSM, [`super::over_speed`]): `|ωo,MON| > ωth`
    /// (after the `[A17]` filter).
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
    /// `[A21]` `sign(θo,MON − θdem)·ωo,MON > ω_r` beyond `ε_r`.
    Runaway,
    /// `[A22]` `|i_αβ,MON| > I_mag`.
    CurrentMagnitude,
    /// `[A23]` `|LP_fs(θdem − θo,MON)| > e_s`.
    SustainedDeviation,
    /// `[A24]` `|z|`, the MON replica of the d-axis current law against
    /// the transmitted `vd_c`.
    DAxisCommand,
}

/// Most monitors a bank holds.
pub const MAX_MONITORS: usize = 10;

impl MonitorId {
    /// The added monitors of `[A20]`, in message order after the six.
    pub const ADDED: [MonitorId; 4] = [
        MonitorId::Runaway,
        MonitorId::CurrentMagnitude,
        MonitorId::SustainedDeviation,
        MonitorId::DAxisCommand,
    ];

    /// The paper's six, in message order.
    pub const ALL: [MonitorId; 6] = [
        MonitorId::OverSpeed,
        MonitorId::OverCurrent,
        MonitorId::CurrentsConsistency,
        MonitorId::MechanicalConsistency,
        MonitorId::PositionDeviation,
        MonitorId::OverTemperature,
    ];

    /// Name as in docs/interface.md (`over_speed`, ...).
    pub fn name(self) -> &'static str {
        match self {
            MonitorId::OverSpeed => "over_speed",
            MonitorId::OverCurrent => "over_current",
            MonitorId::CurrentsConsistency => "currents_consistency",
            MonitorId::MechanicalConsistency => "mechanical_consistency",
            MonitorId::PositionDeviation => "position_deviation",
            MonitorId::OverTemperature => "over_temperature",
            MonitorId::Runaway => "runaway",
            MonitorId::CurrentMagnitude => "current_magnitude",
            MonitorId::SustainedDeviation => "sustained_deviation",
            MonitorId::DAxisCommand => "d_axis_command",
        }
    }

    /// From a name as in docs/interface.md (or of an added monitor).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL
            .into_iter()
            .chain(Self::ADDED)
            .find(|m| m.name() == name)
    }

    /// Unit of the monitored value.
    pub fn unit(self) -> &'static str {
        match self {
            MonitorId::OverSpeed | MonitorId::Runaway => "rad/s",
            MonitorId::OverCurrent
            | MonitorId::CurrentsConsistency
            | MonitorId::CurrentMagnitude => "A",
            MonitorId::DAxisCommand => "V",
            MonitorId::MechanicalConsistency
            | MonitorId::PositionDeviation
            | MonitorId::SustainedDeviation => "rad",
            MonitorId::OverTemperature => "degC",
        }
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
    /// The transmitted d-axis command and the `id,MON` it answered
    /// (`[A24]`).
    pub d_command: Option<DCommand>,
    /// Phase-current sum `ia + ib + ic` [A].
    pub i_sum: Option<f64>,
    /// Deformation `θm,MON/τg − θo,MON` [rad].
    pub delta: Option<f64>,
    /// Position deviation `θdem − θo,MON` [rad].
    pub pos_error: Option<f64>,
    /// Stator temperature `T_MON` [°C].
    pub temperature: Option<f64>,
    /// Current magnitude `|i_αβ,MON|` [A] (`[A22]`).
    pub i_mag: Option<f64>,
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

/// The states of a bank's monitors, in message order (a fixed-capacity,
/// `Copy` list; derefs to a slice).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorStates {
    states: [MonitorState; MAX_MONITORS],
    len: usize,
}

impl Deref for MonitorStates {
    type Target = [MonitorState];
    fn deref(&self) -> &[MonitorState] {
        &self.states[..self.len]
    }
}

/// The monitors of a set and the OSM filter.
#[derive(Debug, Clone)]
pub struct MonitorBank {
    states: MonitorStates,
    persist: [Persistence; MAX_MONITORS],
    osm_speed: OverSpeedFilter,
    runaway_filter: Lowpass1,
    eps_r: f64,
    sustained: SustainedDeviation,
    d_axis: DAxisReplica,
    first: Option<MonitorId>,
}

impl MonitorBank {
    /// From `p.monitors`, with the counters in samples of `p.sim.ts`: the
    /// paper's six, and the added ones when `osm_filter` is `extended`.
    pub fn new(p: &ModelParams) -> Self {
        let m = &p.monitors;
        let ts_ns = (p.sim.ts * 1e9).round() as u64;
        let added: &[MonitorId] = if m.osm_filter.added_monitors() {
            &MonitorId::ADDED
        } else {
            &[]
        };
        let blank = MonitorState {
            id: MonitorId::OverSpeed,
            value: 0.0,
            limit: 0.0,
            symptom: false,
            counter: 0,
            counter_limit: 0,
            confirmed: false,
            stale: false,
        };
        let mut states = MonitorStates {
            states: [blank; MAX_MONITORS],
            len: 0,
        };
        let mut persist = [Persistence::new(m.persistence, 1, ts_ns); MAX_MONITORS];
        for (k, id) in MonitorId::ALL.iter().chain(added).copied().enumerate() {
            let (limit, count) = match id {
                MonitorId::OverSpeed => (m.osm_threshold, m.osm_count),
                MonitorId::OverCurrent => (m.over_current_threshold, m.over_current_count),
                MonitorId::CurrentsConsistency => (m.currents_sum_threshold, m.currents_sum_count),
                MonitorId::MechanicalConsistency => (m.mechanical_threshold, m.mechanical_count),
                MonitorId::PositionDeviation => (m.position_threshold, m.position_count),
                MonitorId::OverTemperature => (m.temperature_threshold, m.temperature_count),
                MonitorId::Runaway => (m.runaway_speed, m.runaway_count),
                MonitorId::CurrentMagnitude => {
                    (m.current_magnitude_threshold, m.current_magnitude_count)
                }
                MonitorId::SustainedDeviation => (m.sustained_threshold, m.sustained_count),
                MonitorId::DAxisCommand => (m.d_command_threshold, m.d_command_count),
            };
            persist[k] = Persistence::new(m.persistence, count, ts_ns);
            states.states[k] = MonitorState {
                id,
                limit,
                counter_limit: persist[k].counter_limit(),
                ..blank
            };
            states.len = k + 1;
        }
        Self {
            states,
            persist,
            osm_speed: OverSpeedFilter::new(m, p.sim.ts),
            runaway_filter: Lowpass1::new(m.runaway_filter_hz, p.sim.ts),
            eps_r: m.runaway_deviation,
            sustained: SustainedDeviation::new(m.sustained_filter_hz, p.sim.ts),
            d_axis: DAxisReplica::new(
                p.control.current.kp,
                p.control.current.ki,
                p.control.current.limit,
                match p.inverter.voltage_limit {
                    VoltageLimit::Vector => vector_max(p.inverter.v_dc),
                    VoltageLimit::PerAxis => f64::INFINITY,
                },
                m.d_command_limit_margin,
                m.d_command_tau,
            ),
            first: None,
        }
    }

    /// One update with the samples `x`, `dt_ns` [ns] after the previous one.
    /// Returns the monitor that confirmed the *first* fault of the bank, if
    /// this update did.
    #[inline]
    pub fn update(&mut self, x: &MonitorInputs, dt_ns: u64) -> Option<MonitorId> {
        let dt = dt_ns as f64 * 1e-9;
        let omega_o = x.omega_o.filter(|v| v.is_finite());
        let osm = omega_o.map(|w| self.osm_speed.step(w, dt));
        let eps_r = self.eps_r;
        let added = self.states.len > MonitorId::ALL.len();
        let omega_r = if added {
            omega_o.map(|w| self.runaway_filter.step_dt(w, dt))
        } else {
            None
        };
        let sustained = if added {
            x.pos_error
                .filter(|e| e.is_finite())
                .map(|e| self.sustained.step(e, dt))
        } else {
            None
        };
        let d_command = if added {
            x.d_command.map(|c| self.d_axis.step(c, dt))
        } else {
            None
        };
        // The monitored values in bank order, NaN for a missing one: the bank
        // holds `ALL` and then `ADDED` (see `new`), so position `k` is the
        // monitor whose discriminant is `k` (tested below) and no per-monitor
        // dispatch on the id is needed; a missing and a non-finite value are
        // both stale, so NaN stands for `None` without an `Option` per monitor.
        let nan = f64::NAN;
        let values: [f64; MAX_MONITORS] = [
            osm.map_or(nan, f64::abs),
            x.iq.map_or(nan, f64::abs),
            x.i_sum.map_or(nan, f64::abs),
            x.delta.map_or(nan, f64::abs),
            x.pos_error.map_or(nan, f64::abs),
            x.temperature.unwrap_or(nan),
            omega_r
                .zip(x.pos_error)
                .map_or(nan, |(w, e)| speed_away(w, e, eps_r)),
            x.i_mag.unwrap_or(nan),
            sustained.unwrap_or(nan),
            d_command.unwrap_or(nan),
        ];
        let mut newly_first = None;
        let n = self.states.len;
        for ((st, pe), &v) in self.states.states[..n]
            .iter_mut()
            .zip(&mut self.persist[..n])
            .zip(&values[..n])
        {
            if v.is_finite() {
                st.stale = false;
                st.value = v;
                st.symptom = v > st.limit;
                if pe.update_value(v, st.limit, dt_ns) && self.first.is_none() {
                    self.first = Some(st.id);
                    newly_first = Some(st.id);
                }
            } else {
                pe.forget();
                st.stale = true;
                st.value = f64::NAN;
                st.symptom = false;
            }
            st.counter = pe.counter();
            st.confirmed = pe.confirmed();
        }
        newly_first
    }

    /// States of the monitors, in message order.
    pub fn states(&self) -> &MonitorStates {
        &self.states
    }

    /// State of one monitor, if it is in the set.
    pub fn state(&self, id: MonitorId) -> Option<&MonitorState> {
        self.states.iter().find(|s| s.id == id)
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

    /// Clears every counter and latch; the OSM filter keeps its state (the
    /// state it has in service). See [`MonitorBank::reset`].
    pub fn clear_latches(&mut self) {
        let n = self.states.len;
        for (st, p) in self.states.states[..n]
            .iter_mut()
            .zip(self.persist.iter_mut())
        {
            p.reset();
            st.symptom = false;
            st.counter = 0;
            st.confirmed = false;
        }
        self.first = None;
    }

    /// Clears every counter, latch and filter.
    pub fn reset(&mut self) {
        self.clear_latches();
        let n = self.states.len;
        for st in self.states.states[..n].iter_mut() {
            st.stale = false;
            st.value = 0.0;
        }
        self.osm_speed.reset();
        self.runaway_filter.y = 0.0;
        self.sustained.reset();
        self.d_axis.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::OsmFilter;

    /// `update` reads the monitored values by position: position `k` of every
    /// bank must hold the monitor whose discriminant is `k`.
    #[test]
    fn bank_position_is_the_monitor_discriminant() {
        for filter in [OsmFilter::None, OsmFilter::Lowpass, OsmFilter::Extended] {
            let mut p = ModelParams::default();
            p.monitors.osm_filter = filter;
            let bank = MonitorBank::new(&p);
            let ids: Vec<MonitorId> = bank.states().iter().map(|s| s.id).collect();
            assert!(!ids.is_empty());
            for (k, id) in ids.iter().enumerate() {
                assert_eq!(*id as usize, k, "{filter:?}: {ids:?}");
            }
        }
    }
}
