//! The MON-lane checks on topic samples: the same [`MonitorBank`] as the
//! twin's MON lane (docs/model-spec.md §6), fed from the latest sample of each input
//! (zero-order hold) with the persistence counted in the inputs' time.
//!
//! Inputs and the monitored quantities they give:
//!
//! | input | quantity | monitors |
//! |---|---|---|
//! | `joint_states` (`<prefix>ema_motor`, `<prefix>ema_output`) | `ωo = ωm / τg` (motor velocity), `δ = θm / τg − θo` | over_speed, mechanical_consistency |
//! | `joint_states` + `ema/flap_cmd` | `θdem − θo`, `θdem` = the command through the same saturation and rate limit as the MON lane | position_deviation |
//! | `ema/currents` | `iq` (as the drive reports it), `ia + ib + ic`, `|i_αβ|` of `ia, ib, ic` | over_current, currents_consistency, current_magnitude |
//! | `ema/currents` | `id` (as the drive reports it), `vd`, `vq`, `inverter_enabled`: the d-axis law's residual | d_axis_command |
//! | `joint_states` + `ema/flap_cmd` | `sign(θo − θdem)·ωo` | runaway |
//! | `joint_states` + `ema/flap_cmd` | `|LP(θdem − θo)|` | sustained_deviation |
//! | `ema/stator_temperature` | `T` [°C] | over_temperature |
//!
//! The quantities are derived by [`MonSignals::inputs`], the twin's MON
//! lane's own derivation, and the command is accepted or refused by
//! [`accept_flap_cmd`], the twin's own rule.
//!
//! **Time.** The samples are gathered by header stamp: the bank is updated
//! once per stamp, when the first sample of a newer stamp arrives (or, if
//! none does, by the node's watchdog), with the latest sample of every
//! input (zero-order hold), so the three topics a twin publishes with one
//! stamp make one update whatever order they arrive in. The update's time
//! step is the advance of that stamp over the previous update's (an advance
//! longer than the input timeout counts as 0, so a gap in the inputs never
//! counts as symptom time): the persistence `count × Ts` is symptom time of
//! the source (twin time in `fast` mode too), and the detection stamp is
//! the stamp of the confirming update.
//!
//! **Staleness.** A sensor input is stale when it was never received, when
//! it was received more than `node.input_timeout` ago (wall clock), when its
//! stamp is more than the timeout behind the newest stamp, or when the value
//! the monitor needs is missing or non-finite in its last sample. The
//! command is stale until one is received (and after `node.cmd_timeout`,
//! if set). A monitor whose input is stale is reported `stale` (STALE),
//! never OK; its persistence neither rises nor falls meanwhile; a confirmed
//! monitor stays latched. Before any input arrives every monitor is stale.

use ema_msgs::topics;
use std::time::{Duration, Instant};

use ema_model::com::shaping::CommandShaper;
use ema_model::command::accept_flap_cmd;
use ema_model::mon::{
    DCommand, InverterCommand, MonSignals, MonitorBank, MonitorId, MonitorInputs, MonitorStates,
};
use ema_model::{InputError, ModelParams};
use ema_msgs::msg::MotorCurrents;
use ema_msgs::std_types::{JointState, Temperature, Time};

use crate::params::MonitorNodeParams;

/// The four inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    /// `joint_states`.
    Joints,
    /// `ema/currents`.
    Currents,
    /// `ema/stator_temperature`.
    Temperature,
    /// `ema/flap_cmd`.
    FlapCmd,
}

impl Input {
    /// All four, in report order.
    pub const ALL: [Input; 4] = [
        Input::Joints,
        Input::Currents,
        Input::Temperature,
        Input::FlapCmd,
    ];

    /// The (relative) topic name.
    pub fn topic(self) -> &'static str {
        match self {
            Input::Joints => topics::JOINT_STATES.name,
            Input::Currents => topics::CURRENTS.name,
            Input::Temperature => topics::STATOR_TEMPERATURE.name,
            Input::FlapCmd => topics::FLAP_CMD.name,
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// One input's last sample time and counters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputStats {
    /// Samples received.
    pub received: u64,
    /// Samples with a missing or non-finite value the monitors need.
    pub bad: u64,
    /// Wall-clock instant of the last sample.
    pub last_received: Option<Instant>,
    /// Header stamp of the last sample [ns] (none for the command).
    pub last_stamp_ns: Option<i64>,
    /// Whether the last sample was bad.
    pub last_bad: bool,
}

#[derive(Debug, Clone, Copy, Default)]
struct Joints {
    theta_m: Option<f64>,
    omega_m: Option<f64>,
    theta_o: Option<f64>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Currents {
    iq: Option<f64>,
    d_command: Option<DCommand>,
    i_abc: Option<[f64; 3]>,
    inverter_enabled: bool,
    damper_active: bool,
}

/// The fault the node confirmed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Detection {
    /// The monitor that confirmed first.
    pub first: MonitorId,
    /// Stamp of the confirming update [ns].
    pub stamp_ns: i64,
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// One bank update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The stamp it was made for [ns].
    pub stamp_ns: i64,
    /// The first fault, if this update confirmed it.
    pub confirmed: Option<Detection>,
}

/// Nanoseconds of a stamp.
pub fn stamp_ns(t: &Time) -> i64 {
    i64::from(t.sec) * 1_000_000_000 + i64::from(t.nanosec)
}

/// The checks of one monitor node.
#[derive(Debug, Clone)]
pub struct Checks {
    bank: MonitorBank,
    model: ModelParams,
    inv_tau: f64,
    theta_cmd_max: f64,
    theta_rate_max: f64,
    timeout: Duration,
    timeout_ns: i64,
    cmd_timeout: Option<Duration>,
    joint_names: [String; 2],
    joints: Joints,
    currents: Currents,
    temperature: Option<f64>,
    cmd: Option<f64>,
    shaper: Option<CommandShaper>,
    stats: [InputStats; 4],
    newest_ns: Option<i64>,
    pending_ns: Option<i64>,
    updated_ns: Option<i64>,
    detection: Option<Detection>,
    updates: u64,
}

impl Checks {
    /// From the model parameters (`monitors.*`, `sim.ts`, `drivetrain.tau_g`,
    /// `control.theta_cmd_max`, `control.theta_rate_max`) and `node.*`.
    pub fn new(model: &ModelParams, node: &MonitorNodeParams) -> Checks {
        let timeout = Duration::from_secs_f64(node.input_timeout);
        // Nothing received yet: every monitor starts stale, never OK.
        let mut bank = MonitorBank::new(model);
        bank.update(&MonitorInputs::default(), 0);
        Checks {
            bank,
            model: model.clone(),
            inv_tau: 1.0 / model.drivetrain.tau_g,
            theta_cmd_max: model.control.theta_cmd_max,
            theta_rate_max: model.control.theta_rate_max,
            timeout,
            timeout_ns: i64::try_from(timeout.as_nanos()).unwrap_or(i64::MAX),
            cmd_timeout: (node.cmd_timeout > 0.0)
                .then(|| Duration::from_secs_f64(node.cmd_timeout)),
            joint_names: [
                format!("{}ema_motor", node.joint_prefix),
                format!("{}ema_output", node.joint_prefix),
            ],
            joints: Joints::default(),
            currents: Currents::default(),
            temperature: None,
            cmd: None,
            shaper: None,
            stats: [InputStats::default(); 4],
            newest_ns: None,
            pending_ns: None,
            updated_ns: None,
            detection: None,
            updates: 0,
        }
    }

    fn note(&mut self, input: Input, now: Instant, stamp: Option<i64>, bad: bool) {
        let s = &mut self.stats[input.index()];
        s.received += 1;
        s.last_received = Some(now);
        s.last_bad = bad;
        if bad {
            s.bad += 1;
        }
        if let Some(t) = stamp {
            s.last_stamp_ns = Some(t);
            self.newest_ns = Some(self.newest_ns.map_or(t, |n| n.max(t)));
        }
    }

    /// Before a sample stamped `t` is stored: completes the pending update
    /// if `t` is newer, and makes `t` the pending stamp.
    fn gather(&mut self, t: i64, now: Instant) -> Option<Step> {
        match self.pending_ns {
            Some(p) if t > p => {
                let step = self.step(p, now);
                self.pending_ns = Some(t);
                Some(step)
            }
            Some(_) => None,
            None => {
                self.pending_ns = Some(t);
                None
            }
        }
    }

    /// A `joint_states` sample received at `now`; returns the update it
    /// completed, if any.
    pub fn on_joint_states(&mut self, m: &JointState, now: Instant) -> Option<Step> {
        let step = self.gather(stamp_ns(&m.header.stamp), now);
        let find = |name: &str| m.name.iter().position(|n| n == name);
        let (motor, output) = (find(&self.joint_names[0]), find(&self.joint_names[1]));
        let at =
            |v: &Vec<f64>, i: Option<usize>| i.and_then(|i| v.get(i)).copied().and_then(finite);
        self.joints = Joints {
            theta_m: at(&m.position, motor),
            omega_m: at(&m.velocity, motor),
            theta_o: at(&m.position, output),
        };
        let j = self.joints;
        let bad = j.theta_m.is_none() || j.omega_m.is_none() || j.theta_o.is_none();
        self.note(Input::Joints, now, Some(stamp_ns(&m.header.stamp)), bad);
        step
    }

    /// An `ema/currents` sample.
    pub fn on_currents(&mut self, m: &MotorCurrents, now: Instant) -> Option<Step> {
        let step = self.gather(stamp_ns(&m.header.stamp), now);
        self.currents = Currents {
            iq: finite(m.iq),
            d_command: Some(DCommand {
                id: m.id,
                v: InverterCommand {
                    vd: m.vd,
                    vq: m.vq,
                    enabled: m.inverter_enabled,
                },
            })
            .filter(|c| c.id.is_finite() && c.v.vd.is_finite() && c.v.vq.is_finite()),
            i_abc: (m.ia.is_finite() && m.ib.is_finite() && m.ic.is_finite())
                .then_some([m.ia, m.ib, m.ic]),
            inverter_enabled: m.inverter_enabled,
            damper_active: m.damper_active,
        };
        let bad = self.currents.iq.is_none()
            || self.currents.d_command.is_none()
            || self.currents.i_abc.is_none();
        self.note(Input::Currents, now, Some(stamp_ns(&m.header.stamp)), bad);
        step
    }

    /// An `ema/stator_temperature` sample.
    pub fn on_temperature(&mut self, m: &Temperature, now: Instant) -> Option<Step> {
        let step = self.gather(stamp_ns(&m.header.stamp), now);
        self.temperature = finite(m.temperature);
        let bad = self.temperature.is_none();
        self.note(
            Input::Temperature,
            now,
            Some(stamp_ns(&m.header.stamp)),
            bad,
        );
        step
    }

    /// An `ema/flap_cmd` value [rad]. A value the twin refuses (non-finite
    /// or beyond the end stops, [`accept_flap_cmd`]) is refused here too
    /// (counted) and the last valid command kept, as the twin does; no bank
    /// update.
    pub fn on_flap_cmd(&mut self, v: f64, now: Instant) -> Result<(), InputError> {
        let accepted = accept_flap_cmd(&self.model, v);
        self.note(Input::FlapCmd, now, None, accepted.is_err());
        let v = accepted?;
        if self.shaper.is_none() {
            // Start the demand where the output is (or at the command).
            let start = self
                .joints
                .theta_o
                .filter(|_| self.fresh(Input::Joints, now))
                .unwrap_or(v);
            self.shaper = Some(CommandShaper::new(
                self.theta_cmd_max,
                self.theta_rate_max,
                0.0,
                start,
            ));
        }
        self.cmd = Some(v);
        Ok(())
    }

    /// Whether `input` is fresh at `now` (see the module doc).
    pub fn fresh(&self, input: Input, now: Instant) -> bool {
        let s = &self.stats[input.index()];
        let Some(at) = s.last_received else {
            return false;
        };
        if input == Input::FlapCmd {
            return self.cmd.is_some()
                && self
                    .cmd_timeout
                    .is_none_or(|t| now.saturating_duration_since(at) <= t);
        }
        if now.saturating_duration_since(at) > self.timeout {
            return false;
        }
        match (s.last_stamp_ns, self.newest_ns) {
            (Some(t), Some(newest)) => newest - t <= self.timeout_ns,
            _ => true,
        }
    }

    /// The watchdog's update at `now`, when no newer sample came: completes
    /// the pending update if there is one, else updates with `dt = 0` (only
    /// the staleness changes).
    pub fn flush(&mut self, now: Instant) -> Step {
        match self.pending_ns.take() {
            Some(p) => self.step(p, now),
            None => {
                let t = self.updated_ns.or(self.newest_ns).unwrap_or(0);
                self.step(t, now)
            }
        }
    }

    /// Wall time since the last sensor sample (any of the three), if any.
    pub fn quiet_for(&self, now: Instant) -> Option<Duration> {
        [Input::Joints, Input::Currents, Input::Temperature]
            .iter()
            .filter_map(|i| self.stats[i.index()].last_received)
            .max()
            .map(|t| now.saturating_duration_since(t))
    }

    /// Whether an update is waiting for the samples of its stamp.
    pub fn pending(&self) -> bool {
        self.pending_ns.is_some()
    }

    /// One bank update for stamp `t` [ns] at `now`.
    fn step(&mut self, t: i64, now: Instant) -> Step {
        let dt_ns = match self.updated_ns {
            Some(prev) if t - prev <= self.timeout_ns => (t - prev).max(0),
            _ => 0,
        };
        self.updated_ns = Some(self.updated_ns.map_or(t, |p| p.max(t)));
        let dt = dt_ns as f64 * 1e-9;
        let joints = if self.fresh(Input::Joints, now) {
            self.joints
        } else {
            Joints::default()
        };
        let currents = if self.fresh(Input::Currents, now) {
            self.currents
        } else {
            Currents::default()
        };
        let temperature = self
            .temperature
            .filter(|_| self.fresh(Input::Temperature, now));
        let cmd_fresh = self.fresh(Input::FlapCmd, now);
        let theta_dem = match (&mut self.shaper, self.cmd) {
            (Some(shaper), Some(cmd)) => {
                // The MON lane's shaper, stepped over this update's dt.
                let mut s = CommandShaper::new(
                    self.theta_cmd_max,
                    self.theta_rate_max,
                    dt,
                    shaper.theta_dem,
                );
                s.step(cmd);
                *shaper = s;
                cmd_fresh.then_some(s.theta_dem)
            }
            _ => None,
        };
        let x = MonSignals {
            theta_m: joints.theta_m,
            omega_m: joints.omega_m,
            theta_o: joints.theta_o,
            i_abc: currents.i_abc,
            iq: currents.iq,
            d_command: currents.d_command,
            temperature,
            theta_dem,
        }
        .inputs(self.inv_tau);
        self.updates += 1;
        let confirmed = self
            .bank
            .update(&x, u64::try_from(dt_ns).unwrap_or(0))
            .map(|first| {
                let d = Detection { first, stamp_ns: t };
                self.detection = Some(d);
                d
            });
        Step {
            stamp_ns: t,
            confirmed,
        }
    }

    /// Stamp of the last update [ns], if any.
    pub fn updated_stamp_ns(&self) -> Option<i64> {
        self.updated_ns
    }

    /// The monitors, in message order.
    pub fn states(&self) -> &MonitorStates {
        self.bank.states()
    }

    /// The first confirmed fault, if any.
    pub fn detection(&self) -> Option<Detection> {
        self.detection
    }

    /// Counters of `input`.
    pub fn stats(&self, input: Input) -> &InputStats {
        &self.stats[input.index()]
    }

    /// The newest stamp seen [ns], if any.
    pub fn newest_stamp_ns(&self) -> Option<i64> {
        self.newest_ns
    }

    /// Bank updates so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Inverter enabled and damper active as the last fresh `ema/currents`
    /// reported them (`None` when stale).
    pub fn drive_state(&self, now: Instant) -> Option<(bool, bool)> {
        self.fresh(Input::Currents, now)
            .then_some((self.currents.inverter_enabled, self.currents.damper_active))
    }

    /// The last valid command [rad], if any.
    pub fn flap_cmd(&self) -> Option<f64> {
        self.cmd
    }

    /// Clears every latch and counter (the node's `~/reset`); inputs are kept.
    pub fn reset(&mut self) {
        self.bank.reset();
        self.detection = None;
        let now = Instant::now();
        let t = self.updated_ns.unwrap_or(0);
        let pending = self.pending_ns.take();
        // Re-judge the inputs at once (a reset monitor is stale until then).
        self.bank.update(&MonitorInputs::default(), 0);
        self.step(t, now);
        self.pending_ns = pending;
    }
}
