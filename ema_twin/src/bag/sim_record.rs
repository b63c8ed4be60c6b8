//! Offline runs as bags: `ema_twin transient|hold --cmd-bag BAG --record OUT`.
//!
//! * [`load_commands`]: a bag's `/ema/flap_cmd` and `/ema/load_cmd`
//!   (`std_msgs/msg/Float64`, validated like `play` does) as a
//!   [`CommandSchedule`]; scenario time 0 is the bag's first command, so a
//!   command recorded `t` after it acts at sample `ceil(t / Ts)`.
//! * [`SimRecorder`]: a [`SampleHook`] that writes what the node would
//!   publish in `fast` mode: at every publish sample of `node.publish_rate`
//!   (the node's [`Schedule`]) `/clock`, `/joint_states`, `/ema/currents`,
//!   `/ema/stator_temperature`, `/ema/monitor_flags`, and `/diagnostics`
//!   when the node would send it, built by the node's own functions from
//!   the same [`Snapshot`]; header stamps and log times are sim time from 0
//!   (`k Ts`). The commands applied go to `/ema/flap_cmd` / `/ema/load_cmd`
//!   at their time. A node run on `time_mode: fast` recorded with
//!   `ema_twin record` can so be compared message by message (by stamp).

use std::cell::RefCell;
use std::path::Path;

use ema_bag::{BagError, BagSummary, BagWriter, TopicId, WriterOptions};
use ema_model::scenarios::{CommandSchedule, SampleHook, ScheduledInput, TimedCommand};
use ema_model::{InputError, Twin};
use ema_msgs::std_types::{Clock, Float64, Header};
use ema_msgs::topics as interface;
use ema_msgs::RosType;

use super::play;
use super::suite;
use super::BagCmdError;
use crate::config::{NodeParams, TimeMode};
use crate::output::clock::TimeBase;
use crate::output::diagnostics::Diagnostics;
use crate::output::inputs::{CommandInput, CommandStats};
use crate::output::messages::{self, Templates};
use crate::output::schedule::{Schedule, TimingStats};
use crate::output::Snapshot;
use ema_ros::cdr::to_cdr;

/// A bag's commands as a schedule, and how many of each.
pub fn load_commands(bag: &Path) -> Result<(CommandSchedule, u64, u64), BagCmdError> {
    let (topics, messages) = play::load(bag, &[])?;
    let mut inputs = Vec::new();
    for t in &topics {
        if t.type_name != Float64::TYPE_NAME {
            return Err(BagCmdError::Invalid {
                path: bag.to_path_buf(),
                reason: format!("{} is {}, not std_msgs/msg/Float64", t.name, t.type_name),
            });
        }
        inputs.push(if t.name == interface::FLAP_CMD.root_name {
            ScheduledInput::Flap
        } else {
            ScheduledInput::Load
        });
    }
    let mut commands = Vec::with_capacity(messages.len());
    for m in &messages {
        let value =
            ema_ros::cdr::float64_from_cdr(&m.data).map_err(|reason| BagCmdError::Invalid {
                path: bag.to_path_buf(),
                reason: reason.to_string(),
            })?;
        commands.push(TimedCommand {
            t: m.offset_ns as f64 * 1e-9,
            input: inputs[m.topic],
            value,
        });
    }
    let flaps = commands
        .iter()
        .filter(|c| c.input == ScheduledInput::Flap)
        .count() as u64;
    let loads = commands.len() as u64 - flaps;
    let schedule = CommandSchedule::new(commands).map_err(|e| BagCmdError::Invalid {
        path: bag.to_path_buf(),
        reason: e.to_string(),
    })?;
    Ok((schedule, flaps, loads))
}

struct Ids {
    clock: TopicId,
    joints: TopicId,
    currents: TopicId,
    temperature: TopicId,
    flags: TopicId,
    diagnostics: TopicId,
    flap: TopicId,
    load: TopicId,
}

/// Writes the simulated topics of a run (see the module docs).
pub struct SimRecorder {
    writer: BagWriter,
    ids: Ids,
    schedule: Option<CommandSchedule>,
    publish: Schedule,
    ts_ns: i64,
    n: u64,
    next_k: u64,
    time: TimeBase,
    templates: Templates,
    diagnostics: Diagnostics,
    inputs: [RefCell<CommandStats>; 2],
    error: Option<WriteError>,
}

/// The first failure to write a sample of the `--record` bag.
#[derive(Debug, thiserror::Error)]
enum WriteError {
    /// The message did not serialise.
    #[error(transparent)]
    Cdr(#[from] ema_ros::cdr::CdrError),
    /// The bag writer failed.
    #[error(transparent)]
    Bag(#[from] BagError),
}

impl SimRecorder {
    /// A recorder into the new bag directory `out`, for a twin with control
    /// period `ts` [s] starting with flap command `flap0` and extra load
    /// `load0`; `schedule`: the commands to apply (and record).
    pub fn create(
        out: &Path,
        node: &NodeParams,
        ts: f64,
        flap0: f64,
        load0: f64,
        schedule: Option<CommandSchedule>,
    ) -> Result<SimRecorder, BagCmdError> {
        if !(node.publish_rate.is_finite() && node.publish_rate > 0.0) {
            return Err(BagCmdError::Usage(format!(
                "node.publish_rate {} must be > 0 Hz",
                node.publish_rate
            )));
        }
        let mut writer = BagWriter::create(out, WriterOptions::default())?;
        let qos = suite::offered_qos();
        let mut add = |name: &str, type_name: &str| -> Result<TopicId, BagCmdError> {
            let info =
                suite::topic_info(name, type_name, qos).map_err(|reason| BagCmdError::Topic {
                    topic: name.to_owned(),
                    reason: reason.to_string(),
                })?;
            Ok(writer.add_topic(info)?)
        };
        let mut add = |t: &interface::Topic| add(t.root_name, t.type_name);
        let ids = Ids {
            joints: add(&interface::JOINT_STATES)?,
            currents: add(&interface::CURRENTS)?,
            temperature: add(&interface::STATOR_TEMPERATURE)?,
            flags: add(&interface::MONITOR_FLAGS)?,
            diagnostics: add(&interface::DIAGNOSTICS)?,
            flap: add(&interface::FLAP_CMD)?,
            load: add(&interface::LOAD_CMD)?,
            clock: add(&interface::CLOCK)?,
        };
        Ok(SimRecorder {
            writer,
            ids,
            schedule,
            publish: Schedule::new(node.publish_rate, ts),
            ts_ns: (ts * 1e9).round() as i64,
            n: 0,
            next_k: 0,
            time: TimeBase::start(TimeMode::Fast),
            templates: Templates::new(&node.frame_id, &node.joint_prefix),
            diagnostics: Diagnostics::new(
                "ema_twin",
                &node.hardware_id,
                "fast",
                node.diagnostics_period,
                ts,
            ),
            inputs: [
                RefCell::new(CommandStats::new(CommandInput::Flap, flap0)),
                RefCell::new(CommandStats::new(CommandInput::Load, load0)),
            ],
            error: None,
        })
    }

    fn put(&mut self, id: TopicId, ns: i64, bytes: Result<Vec<u8>, ema_ros::cdr::CdrError>) {
        if self.error.is_some() {
            return;
        }
        let t = ns.max(0) as u64;
        let r = bytes
            .map_err(WriteError::from)
            .and_then(|b| Ok(self.writer.write(id, t, t, &b)?));
        if let Err(e) = r {
            self.error = Some(e);
        }
    }

    fn snapshot(&self, twin: &Twin) -> Snapshot {
        let timing = TimingStats {
            sent: self.n,
            ..TimingStats::default()
        };
        let ts_ns = self.ts_ns;
        Snapshot::of(twin, |k| (k as i64).saturating_mul(ts_ns), timing, 0)
    }

    /// Finishes the bag; the first write error, if any, is returned here.
    pub fn finish(
        mut self,
    ) -> Result<(BagSummary, Option<ema_model::scenarios::ScheduleReport>), BagCmdError> {
        if let Some(e) = self.error.take() {
            return Err(BagCmdError::Io(format!("writing the --record bag: {e}")));
        }
        let report = self.schedule.take().map(CommandSchedule::finish);
        Ok((self.writer.finish()?, report))
    }
}

impl SampleHook for SimRecorder {
    fn before_sample(&mut self, twin: &mut Twin) {
        let Some(mut schedule) = self.schedule.take() else {
            return;
        };
        let t = twin.time();
        let mut applied: Vec<(TimedCommand, Result<(), InputError>)> = Vec::new();
        schedule.apply_due_with(twin, t, &mut |c, r| applied.push((*c, r)));
        self.schedule = Some(schedule);
        for (c, answer) in applied {
            let (id, input) = match c.input {
                ScheduledInput::Flap => (self.ids.flap, 0),
                ScheduledInput::Load => (self.ids.load, 1),
            };
            {
                let mut s = self.inputs[input].borrow_mut();
                match &answer {
                    Ok(()) => {
                        s.accepted += 1;
                        s.value = c.value;
                        s.last_refused = false;
                    }
                    Err(reason) => {
                        s.refused += 1;
                        s.last_refused = true;
                        s.last_refusal = Some(reason.to_string());
                    }
                }
            }
            let ns = (c.t * 1e9).round() as i64;
            self.put(id, ns, to_cdr(&Float64 { data: c.value }));
        }
    }

    fn after_sample(&mut self, twin: &Twin) {
        if twin.sample().k != self.next_k {
            return;
        }
        let s = self.snapshot(twin);
        self.n += 1;
        self.next_k = self.publish.sample_of(self.n).max(s.sample.k + 1);
        let stamp = self.time.stamp(s.node_ns);
        let header = Header {
            stamp: stamp.clone(),
            frame_id: self.templates.frame_id.clone(),
        };
        let ns = s.node_ns;
        let (ids, time) = (&self.ids, self.time);
        let msgs = [
            (
                ids.clock,
                to_cdr(&Clock {
                    clock: stamp.clone(),
                }),
            ),
            (
                ids.joints,
                to_cdr(&messages::joint_state(&s, header.clone(), &self.templates)),
            ),
            (
                ids.currents,
                to_cdr(&messages::currents(&s, header.clone())),
            ),
            (
                ids.temperature,
                to_cdr(&messages::temperature(&s, header.clone())),
            ),
            (
                ids.flags,
                to_cdr(&messages::monitor_flags(&s, header, &time)),
            ),
        ];
        for (id, bytes) in msgs {
            self.put(id, ns, bytes);
        }
        if self.diagnostics.due(&s, &self.inputs) {
            let array = self
                .diagnostics
                .build(&s, &self.inputs, stamp, |t| time.stamp(t));
            let id = self.ids.diagnostics;
            self.put(id, ns, to_cdr(&array));
        }
    }
}

/// The hook of an offline run with `--cmd-bag` and/or `--record`.
pub enum BagHook {
    /// Neither option.
    Plain,
    /// Commands only.
    Commands(CommandSchedule),
    /// Recording (with the commands, if any).
    Record(Box<SimRecorder>),
}

/// What the bag options did.
#[derive(Debug, Default)]
pub struct BagReport {
    /// Flap and load commands read from `--cmd-bag`.
    pub loaded: Option<(u64, u64)>,
    /// How the commands went.
    pub schedule: Option<ema_model::scenarios::ScheduleReport>,
    /// The `--record` bag.
    pub recorded: Option<BagSummary>,
}

impl BagHook {
    /// The hook for a twin with control period `ts` [s], starting at flap
    /// command `flap0` [rad] and extra load `load0` [N·m].
    pub fn new(
        node: &NodeParams,
        ts: f64,
        (flap0, load0): (f64, f64),
        cmd_bag: Option<&Path>,
        record: Option<&Path>,
    ) -> Result<(BagHook, BagReport), BagCmdError> {
        let mut report = BagReport::default();
        if let Some(out) = record {
            if out.exists() {
                return Err(BagError::AlreadyExists {
                    path: out.to_path_buf(),
                }
                .into());
            }
        }
        let schedule = match cmd_bag {
            Some(bag) => {
                let (s, flaps, loads) = load_commands(bag)?;
                report.loaded = Some((flaps, loads));
                Some(s)
            }
            None => None,
        };
        let hook = match (record, schedule) {
            (Some(out), schedule) => BagHook::Record(Box::new(SimRecorder::create(
                out, node, ts, flap0, load0, schedule,
            )?)),
            (None, Some(s)) => BagHook::Commands(s),
            (None, None) => BagHook::Plain,
        };
        Ok((hook, report))
    }

    /// Finishes the recording; completes `report`.
    pub fn finish(self, mut report: BagReport) -> Result<BagReport, BagCmdError> {
        match self {
            BagHook::Plain => {}
            BagHook::Commands(s) => report.schedule = Some(s.finish()),
            BagHook::Record(r) => {
                let (summary, schedule) = r.finish()?;
                report.recorded = Some(summary);
                report.schedule = schedule;
            }
        }
        Ok(report)
    }
}

impl SampleHook for BagHook {
    fn before_sample(&mut self, twin: &mut Twin) {
        match self {
            BagHook::Plain => {}
            BagHook::Commands(s) => {
                let t = twin.time();
                s.apply_due(twin, t);
            }
            BagHook::Record(r) => r.before_sample(twin),
        }
    }
    fn after_sample(&mut self, twin: &Twin) {
        if let BagHook::Record(r) = self {
            r.after_sample(twin);
        }
    }
}

impl BagReport {
    /// Prints what was done on stderr (stdout stays the command's output).
    pub fn print(&self, cmd_bag: Option<&Path>) {
        if let (Some((flaps, loads)), Some(bag)) = (self.loaded, cmd_bag) {
            eprintln!(
                "--cmd-bag {}: {flaps} flap and {loads} load commands",
                bag.display()
            );
        }
        if let Some(s) = &self.schedule {
            eprintln!(
                "  applied {}, refused by the twin {}, after the end of the run {}",
                s.accepted, s.refused_count, s.after_end
            );
            for (c, why) in &s.refused {
                eprintln!(
                    "  refused {:?} = {} at {:.6} s: {why}",
                    c.input, c.value, c.t
                );
            }
        }
        if let Some(b) = &self.recorded {
            eprintln!(
                "--record {}: {} messages in {} chunks",
                b.dir.display(),
                b.message_count,
                b.chunk_count
            );
        }
    }
}
