//! The published topics, all relative (a namespace moves them) except
//! `/clock`, all reliable, volatile, keep-last 10 (docs/interface.md; set
//! explicitly, never the crate defaults):
//!
//! | topic | type | content |
//! |---|---|---|
//! | `joint_states` | `sensor_msgs/JointState` | joints `<prefix>ema_motor`, `<prefix>ema_output`: position [rad] and velocity [rad/s] as the COM lane measures them (resolver θm,COM / ωm,COM; output encoder θo,COM / ωo,COM), effort [N·m] = motor electromagnetic torque `kt iq` and transmitted shaft torque (true model values: no torque sensor) |
//! | `ema/currents` | `ema_msgs/MotorCurrents` | measured ia ib ic; id iq as COM computes them; id_ref iq_ref; vd vq applied; inverter / damper |
//! | `ema/stator_temperature` | `sensor_msgs/Temperature` | COM stator temperature sensor [°C], variance 0 (unknown) |
//! | `ema/monitor_flags` | `ema_msgs/MonitorFlags` | source `mon_lane`, the six monitors in order, detection and reaction flags |
//! | `diagnostics` | `diagnostic_msgs/DiagnosticArray` | see [`crate::output::diagnostics`] |
//! | `/clock` | `rosgraph_msgs/Clock` | node time, with every snapshot, only on sim time (reliable keep-last 10: matches best-effort and reliable readers) |
//!
//! The state topics and `/clock` are written by the model thread itself
//! ([`StateTopics`]), right after it computed the sample, so a sample is
//! stamped, computed and handed to DDS within microseconds of its deadline;
//! one snapshot gives one message on each (`/clock` first), all with the
//! same stamp. The diagnostics are built and published by the main thread
//! ([`Topics::run`]) from the snapshots the model thread forwards.
//!
//! Publish path without allocation: each message is a buffer built once
//! ([`StateMessages`]) and updated in place (numbers, the stamp, and
//! `first_monitor` within its reserved capacity); `publish` gets a clone of
//! its `Arc` ([`Reused`]), which DDS serialises and drops before `write`
//! returns, so the buffer is ours again for the next sample. The
//! `no_allocation_when_filling` test counts it. (RustDDS itself allocates
//! the serialised payload and its cache entry per write.)
//!
//! A topic without a matched reader is not written: its writer is volatile,
//! so nobody could ever receive those samples, and each write would cost a
//! serialisation and a wake-up of the DDS event loop. The main thread
//! refreshes the matched flags every [`MATCH_REFRESH`].
//!
//! Writes never wait in `realtime` / `scaled` mode (QoS `when_full: Fail`):
//! a message a reliable reader has no room for is dropped and counted. In
//! `fast` mode the model thread waits for room instead (the readers set the
//! pace), serving requests meanwhile.

use ema_msgs::topics as interface;
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ema_msgs::msg::{MonitorFlags, MotorCurrents};
use ema_msgs::std_types::{Clock, DiagnosticArray, Header, JointState, Temperature};
use ema_ros::ros2_client::{Publisher, WriteError};
use ema_ros::{qos, RosError, RosNode};
use serde::{Serialize, Serializer};
use smol::channel::Receiver;

use crate::output::clock::TimeBase;
use crate::output::diagnostics::Diagnostics;
use crate::output::inputs::CommandStats;
use crate::output::messages::{
    currents, fill_currents, fill_joint_state, fill_monitor_flags, fill_temperature, joint_state,
    monitor_flags, temperature, Templates,
};
use crate::output::Snapshot;
use ema_ros::log::{Logger, Throttle};

/// How often the main thread refreshes the matched-reader flags.
pub const MATCH_REFRESH: Duration = Duration::from_millis(10);

/// A message buffer shared with DDS for the duration of one write (see the
/// module doc); serialises as the message itself.
#[derive(Debug)]
pub struct Reused<T>(Arc<T>);

impl<T: Serialize> Serialize for Reused<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        (*self.0).serialize(s)
    }
}

/// The state topics, in publish order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateTopic {
    /// `/clock` (sim time only).
    Clock = 0,
    /// `joint_states`.
    Joints = 1,
    /// `ema/currents`.
    Currents = 2,
    /// `ema/stator_temperature`.
    Temperature = 3,
    /// `ema/monitor_flags`.
    Flags = 4,
}

impl StateTopic {
    /// All, in publish order.
    pub const ALL: [StateTopic; 5] = [
        StateTopic::Clock,
        StateTopic::Joints,
        StateTopic::Currents,
        StateTopic::Temperature,
        StateTopic::Flags,
    ];
}

/// Why a state message was not written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unwritten {
    /// A reliable reader's send window is full (retry later, or drop).
    Full,
    /// Any other write error (its text).
    Failed(String),
}

/// The publishers of the state topics, shared by the model thread (writes)
/// and the main thread (matched flags).
pub struct StatePublishers {
    clock: Option<Publisher<Reused<Clock>>>,
    joints: Publisher<Reused<JointState>>,
    currents: Publisher<Reused<MotorCurrents>>,
    temperature: Publisher<Reused<Temperature>>,
    flags: Publisher<Reused<MonitorFlags>>,
    matched: [AtomicBool; 5],
}

impl StatePublishers {
    /// Whether `t` has a matched reader (as of the last refresh).
    pub fn matched(&self, t: StateTopic) -> bool {
        self.matched[t as usize].load(Ordering::Relaxed)
    }

    /// Refreshes the matched flags from `ros`'s graph.
    fn refresh(&self, ros: &RosNode) {
        let node = ros.node();
        let counts = [
            self.clock
                .as_ref()
                .map_or(0, |p| p.get_subscription_count(node)),
            self.joints.get_subscription_count(node),
            self.currents.get_subscription_count(node),
            self.temperature.get_subscription_count(node),
            self.flags.get_subscription_count(node),
        ];
        for (flag, n) in self.matched.iter().zip(counts) {
            flag.store(n > 0, Ordering::Relaxed);
        }
    }
}

/// One reusable buffer per state topic (see the module doc).
#[derive(Debug)]
pub struct StateMessages {
    clock: Arc<Clock>,
    joints: Arc<JointState>,
    currents: Arc<MotorCurrents>,
    temperature: Arc<Temperature>,
    flags: Arc<MonitorFlags>,
}

/// Longest monitor name (capacity reserved for `first_monitor`).
const NAME_CAPACITY: usize = 32;

/// The buffer of an `Arc` that no write holds any more (a clone if one
/// still did, which the writes never do).
fn own<T: Clone>(a: &mut Arc<T>) -> &mut T {
    Arc::make_mut(a)
}

impl StateMessages {
    /// The buffers for `templates`, filled from `first`.
    pub fn new(templates: &Templates, first: &Snapshot, time: &TimeBase) -> StateMessages {
        let stamp = time.stamp(first.node_ns);
        let header = Header {
            stamp: stamp.clone(),
            frame_id: templates.frame_id.clone(),
        };
        let mut flags = monitor_flags(first, header.clone(), time);
        flags.first_monitor.reserve(NAME_CAPACITY);
        StateMessages {
            clock: Arc::new(Clock { clock: stamp }),
            joints: Arc::new(joint_state(first, header.clone(), templates)),
            currents: Arc::new(currents(first, header.clone())),
            temperature: Arc::new(temperature(first, header)),
            flags: Arc::new(flags),
        }
    }

    /// Updates every buffer to snapshot `s` in place: no allocation (the
    /// vectors keep their lengths, `first_monitor` its capacity).
    pub fn fill(&mut self, s: &Snapshot, time: &TimeBase) {
        let stamp = time.stamp(s.node_ns);
        own(&mut self.clock).clock = stamp.clone();
        fill_joint_state(own(&mut self.joints), s, &stamp);
        fill_currents(own(&mut self.currents), s, &stamp);
        fill_temperature(own(&mut self.temperature), s, &stamp);
        fill_monitor_flags(own(&mut self.flags), s, &stamp, time);
    }
}

/// What the model thread writes with: the shared publishers and the buffers.
pub struct StateTopics {
    publishers: Arc<StatePublishers>,
    messages: Option<StateMessages>,
    templates: Templates,
    time: TimeBase,
}

fn write<T: Serialize>(p: &Publisher<Reused<T>>, m: &Arc<T>) -> Result<(), Unwritten> {
    match p.publish(Reused(Arc::clone(m))) {
        Ok(()) => Ok(()),
        Err(WriteError::WouldBlock { .. }) => Err(Unwritten::Full),
        Err(e) => Err(Unwritten::Failed(e.to_string())),
    }
}

impl StateTopics {
    /// Fills the buffers from snapshot `s` (the first call builds them).
    pub fn fill(&mut self, s: &Snapshot) {
        match &mut self.messages {
            Some(m) => m.fill(s, &self.time),
            None => self.messages = Some(StateMessages::new(&self.templates, s, &self.time)),
        }
    }

    /// Whether `t` is published and has a reader.
    pub fn wanted(&self, t: StateTopic) -> bool {
        (t != StateTopic::Clock || self.publishers.clock.is_some()) && self.publishers.matched(t)
    }

    /// Writes topic `t` of the last [`Self::fill`]; never waits.
    pub fn write(&self, t: StateTopic) -> Result<(), Unwritten> {
        let (p, m) = (&*self.publishers, self.messages.as_ref());
        let Some(m) = m else {
            return Err(Unwritten::Failed("no sample yet".to_owned()));
        };
        match t {
            StateTopic::Clock => match &p.clock {
                Some(c) => write(c, &m.clock),
                None => Ok(()),
            },
            StateTopic::Joints => write(&p.joints, &m.joints),
            StateTopic::Currents => write(&p.currents, &m.currents),
            StateTopic::Temperature => write(&p.temperature, &m.temperature),
            StateTopic::Flags => write(&p.flags, &m.flags),
        }
    }
}

/// The main thread's side: the diagnostics publisher and the state
/// publishers' matched flags.
pub struct Topics {
    state: Arc<StatePublishers>,
    diagnostics: Publisher<DiagnosticArray>,
}

impl Topics {
    /// Creates the publishers (`/clock` only if `time.publishes_clock()`).
    pub fn new(ros: &mut RosNode, time: &TimeBase) -> Result<Topics, RosError> {
        let q = qos::reliable(interface::DEPTH);
        let state = qos::reliable_no_wait(interface::DEPTH);
        Ok(Topics {
            state: Arc::new(StatePublishers {
                clock: if time.publishes_clock() {
                    Some(ros.publisher_as::<Clock, _>(interface::CLOCK.name, &state)?)
                } else {
                    None
                },
                joints: ros.publisher_as::<JointState, _>(interface::JOINT_STATES.name, &state)?,
                currents: ros.publisher_as::<MotorCurrents, _>(interface::CURRENTS.name, &state)?,
                temperature: ros
                    .publisher_as::<Temperature, _>(interface::STATOR_TEMPERATURE.name, &state)?,
                flags: ros
                    .publisher_as::<MonitorFlags, _>(interface::MONITOR_FLAGS.name, &state)?,
                matched: Default::default(),
            }),
            diagnostics: ros.publisher(interface::DIAGNOSTICS.name, &q)?,
        })
    }

    /// The model thread's writer.
    pub fn state_topics(&self, templates: &Templates, time: TimeBase) -> StateTopics {
        StateTopics {
            publishers: Arc::clone(&self.state),
            messages: None,
            templates: templates.clone(),
            time,
        }
    }

    /// Refreshes the matched flags every [`MATCH_REFRESH`], forever.
    pub async fn track_readers(&self, ros: &RosNode) {
        loop {
            self.state.refresh(ros);
            smol::Timer::after(MATCH_REFRESH).await;
        }
    }

    /// Publishes the diagnostics of the snapshots the model thread forwards,
    /// and logs lost publishes, until the model thread stops.
    pub async fn run(
        &self,
        snapshots: Receiver<Snapshot>,
        time: TimeBase,
        diagnostics: &mut Diagnostics,
        inputs: &[RefCell<CommandStats>; 2],
        logger: &Logger,
    ) {
        let mut failures = Throttle::new(Duration::from_secs(10));
        let mut reported = 0;
        while let Ok(s) = snapshots.recv().await {
            if diagnostics.due(&s, inputs) {
                let array =
                    diagnostics.build(&s, inputs, time.stamp(s.node_ns), |ns| time.stamp(ns));
                if let Err(e) = self.diagnostics.async_publish(array).await {
                    if let Some(n) = failures.allow() {
                        logger.warn(&format!(
                            "publish on diagnostics failed: {e} ({n} more not logged)"
                        ));
                    }
                }
            }
            let t = &s.timing;
            if t.dropped > reported {
                if let Some(n) = failures.allow() {
                    logger.warn(&format!(
                        "{} state publishes dropped so far ({} messages: a reliable reader's \
                         window was full); the model keeps its pace ({n} warnings suppressed)",
                        t.dropped, t.failed_messages
                    ));
                    reported = t.dropped;
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(unsafe_code)]
mod tests {
    use super::*;
    use crate::config::TimeMode;
    use ema_model::mon::MonitorId;
    use ema_model::{ModelParams, Twin};
    use std::alloc::{GlobalAlloc, Layout, System};
    use std::cell::Cell;

    thread_local! {
        /// Allocations made by this thread (a const-initialised `Cell`: no
        /// destructor, so it is usable from the allocator at any time).
        static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
    }

    /// The system allocator, counting each thread's allocations.
    struct Counting;

    // SAFETY: every call is forwarded unchanged to `System`, which upholds
    // the `GlobalAlloc` contract; the count has no effect on the memory.
    unsafe impl GlobalAlloc for Counting {
        unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            // SAFETY: forwarded with the caller's layout.
            unsafe { System.alloc(layout) }
        }
        unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
            // SAFETY: `ptr` came from `System.alloc` with this layout.
            unsafe { System.dealloc(ptr, layout) }
        }
        unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
            let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
            // SAFETY: forwarded unchanged.
            unsafe { System.realloc(ptr, layout, new_size) }
        }
    }

    #[global_allocator]
    static COUNTING: Counting = Counting;

    fn allocations() -> u64 {
        ALLOCATIONS.with(Cell::get)
    }

    fn snapshot(twin: &Twin, node_ns: i64) -> Snapshot {
        Snapshot::of(twin, |_| node_ns, Default::default(), 0)
    }

    #[test]
    fn no_allocation_when_filling() {
        let mut twin = Twin::new(ModelParams::default()).unwrap();
        twin.step();
        let time = TimeBase::start(TimeMode::Realtime);
        let templates = Templates::new("flap", "left_");
        let mut m = StateMessages::new(&templates, &snapshot(&twin, 0), &time);
        for _ in 0..10 {
            twin.step();
        }
        // Everything that changes from sample to sample, the longest monitor
        // name included.
        let mut s = snapshot(&twin, 1_000_000);
        s.first = Some(MonitorId::MechanicalConsistency);
        s.fault_detected_ns = Some(900_000);
        let before = allocations();
        m.fill(&s, &time);
        // What a write does with the buffer: an `Arc` clone, dropped by DDS.
        let lent = Reused(Arc::clone(&m.joints));
        drop(lent);
        m.fill(&s, &time);
        assert_eq!(allocations() - before, 0, "allocations on the publish path");
        // And it is the message the allocating builders make.
        let stamp = time.stamp(s.node_ns);
        let header = Header {
            stamp,
            frame_id: "flap".into(),
        };
        assert_eq!(*m.joints, joint_state(&s, header.clone(), &templates));
        assert_eq!(*m.currents, currents(&s, header.clone()));
        assert_eq!(*m.temperature, temperature(&s, header.clone()));
        assert_eq!(*m.flags, monitor_flags(&s, header, &time));
        assert_eq!(m.flags.first_monitor, "mechanical_consistency");
        assert_eq!(m.joints.name, ["left_ema_motor", "left_ema_output"]);
    }

    #[test]
    fn the_counter_counts() {
        let before = allocations();
        let v: Vec<u8> = Vec::with_capacity(16);
        drop(v);
        assert_eq!(allocations() - before, 1);
    }
}
