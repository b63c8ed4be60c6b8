//! The model thread: owns the [`Twin`], steps it one control period `Ts` at
//! a time, paces itself against the wall clock, writes the state topics of
//! every published sample itself ([`super::topics::StateTopics`]) and
//! forwards the snapshots the diagnostics need to the main thread.
//!
//! * DDS never blocks it in `realtime` and `scaled` mode: a write a reliable
//!   reader has no room for fails at once and is counted
//!   ([`TimingStats::dropped`]). In `fast` mode ("as fast as possible") it
//!   waits for room, serving requests meanwhile: the readers set the pace,
//!   so every publish instant is published.
//! * Pacing: it waits for the next publish instant ([`Pacer::wait_until`]:
//!   sleep to `due - node.spin_before_deadline`, waking at once for a
//!   request, then spin), computes the samples up to it and writes them;
//!   when it wakes late it catches up without sleeping. The lateness of every
//!   publish (write time − deadline) goes into [`TimingStats`].
//! * Scheduling: optional SCHED_FIFO priority and CPU affinity
//!   ([`super::sched`]), applied by the thread itself when it starts.
//! * Commands, fault injections and resets arrive as [`Request`]s and are
//!   applied before the next control sample; the reply carries the model's
//!   answer.
//! * Reset restarts the model at its t = 0, but node time runs on: the new
//!   run's t = 0 is the node time of the sample that came next, so stamps and
//!   `/clock` never go back.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, SyncSender, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ema_model::fault::{FaultError, HardoverKind, HardoverRequest};
use ema_model::params::HardoverMode;
use ema_model::{InputError, Twin};
use ema_msgs::srv::{InjectFaultRequest, InjectFaultResponse};
use ema_msgs::std_types::TriggerResponse;
use smol::channel::{Sender, TrySendError};

use super::sched;
use super::timing::{Pacer, Wait};
use super::topics::{StateTopic, StateTopics, Unwritten};
use crate::config::TimeMode;
use crate::output::clock::TimeBase;
use crate::output::diagnostics::Gate;
use crate::output::schedule::{Schedule, TimingStats};
use crate::output::Snapshot;

/// Queue of requests to the model thread.
const REQUEST_QUEUE: usize = 64;

/// How often the model thread, held back by a reader's full send window in
/// fast mode, looks for room again while it serves requests.
const BACKPRESSURE_POLL: Duration = Duration::from_micros(200);

/// A reply channel (capacity 1).
pub type Reply<T> = Sender<T>;

/// A request to the model thread.
#[derive(Debug)]
pub enum Request {
    /// New raw flap command [rad]; the reply is the model's refusal, if any.
    FlapCmd(f64, Reply<Result<(), InputError>>),
    /// New extra output load [N·m]; the reply is the model's refusal, if any.
    LoadCmd(f64, Reply<Result<(), InputError>>),
    /// Arm a hardover.
    InjectFault(InjectFaultRequest, Reply<InjectFaultResponse>),
    /// Back to the initial state.
    Reset(Reply<TriggerResponse>),
}

/// What the model thread needs besides the twin.
#[derive(Debug, Clone, Copy)]
pub struct ModelSetup {
    /// Time mode.
    pub mode: TimeMode,
    /// Node seconds per wall second with `scaled`.
    pub time_scale: f64,
    /// Publish rate [Hz of node time].
    pub publish_rate: f64,
    /// Stamps.
    pub time: TimeBase,
    /// The instant of node time 0 (taken with `time`).
    pub start: Instant,
    /// `node.spin_before_deadline`.
    pub spin: Duration,
    /// `node.sched_priority` (0: normal scheduling).
    pub sched_priority: i32,
    /// `node.cpu_affinity` (`None`: any CPU).
    pub cpu: Option<usize>,
    /// `node.diagnostics_period` [s of node time].
    pub diagnostics_period: f64,
}

/// Where the model thread writes the state topics: [`StateTopics`] in the
/// node, a recorder in tests.
pub trait StateSink: Send + 'static {
    /// Updates the messages to snapshot `s`.
    fn fill(&mut self, s: &Snapshot);
    /// Whether topic `t` is written at all (published, with a reader).
    fn wanted(&self, t: StateTopic) -> bool;
    /// Writes topic `t` of the last fill; never waits.
    fn write(&self, t: StateTopic) -> Result<(), Unwritten>;
}

impl StateSink for StateTopics {
    fn fill(&mut self, s: &Snapshot) {
        StateTopics::fill(self, s)
    }
    fn wanted(&self, t: StateTopic) -> bool {
        StateTopics::wanted(self, t)
    }
    fn write(&self, t: StateTopic) -> Result<(), Unwritten> {
        StateTopics::write(self, t)
    }
}

/// The async side's handle on the model thread.
pub struct ModelHandle {
    requests: SyncSender<Request>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// Why a request got no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum Unanswered {
    /// The request queue is full.
    #[error("the twin is busy (request queue full); try again")]
    Busy,
    /// The model thread has stopped.
    #[error("the twin is shutting down")]
    Stopped,
}

impl ModelHandle {
    /// Starts the model thread on `twin`: it writes the state topics to
    /// `sink` and forwards the snapshots the diagnostics need to
    /// `snapshots`. Returns once the thread has applied its scheduling,
    /// with the outcome (to log).
    pub fn spawn<S: StateSink>(
        twin: Twin,
        setup: ModelSetup,
        sink: S,
        snapshots: Sender<Snapshot>,
    ) -> std::io::Result<(ModelHandle, sched::Outcome)> {
        let (requests, rx) = mpsc::sync_channel(REQUEST_QUEUE);
        let stop = Arc::new(AtomicBool::new(false));
        let model = ModelLoop::new(twin, setup, rx, sink, snapshots, stop.clone());
        let (sched_tx, sched_rx) = mpsc::sync_channel(1);
        let thread = std::thread::Builder::new()
            .name("ema_model".into())
            .spawn(move || {
                let outcome = sched::apply_to_current(setup.sched_priority, setup.cpu);
                let _ = sched_tx.send(outcome);
                model.run()
            })?;
        let outcome = sched_rx.recv().unwrap_or_default();
        Ok((
            ModelHandle {
                requests,
                stop,
                thread: Some(thread),
            },
            outcome,
        ))
    }

    /// Sends a request and waits for the model's answer.
    pub async fn call<T>(&self, make: impl FnOnce(Reply<T>) -> Request) -> Result<T, Unanswered> {
        let (reply, answer) = smol::channel::bounded(1);
        self.requests.try_send(make(reply)).map_err(|e| match e {
            mpsc::TrySendError::Full(_) => Unanswered::Busy,
            mpsc::TrySendError::Disconnected(_) => Unanswered::Stopped,
        })?;
        answer.recv().await.map_err(|_| Unanswered::Stopped)
    }

    /// Asks the thread to stop (it stops within one publish period, or as
    /// soon as the snapshot receiver is dropped).
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// Stops the thread and waits for it; whether it ended normally.
    pub fn join(mut self) -> bool {
        self.request_stop();
        drop(self.requests);
        self.thread.take().is_none_or(|t| t.join().is_ok())
    }
}

struct ModelLoop<S: StateSink> {
    twin: Twin,
    setup: ModelSetup,
    ts_ns: i64,
    schedule: Schedule,
    /// Wall seconds of one publish period (for lateness counting).
    period_wall_s: f64,
    pacer: Pacer,
    /// Node time of the current run's t = 0 [ns].
    base_ns: i64,
    /// Publish index within the current run.
    n: u64,
    /// Sample of the next publish.
    next_k: u64,
    stats: TimingStats,
    resets: u32,
    requests: Receiver<Request>,
    sink: S,
    gate: Gate,
    /// A command was handled since the last forwarded snapshot.
    command_seen: bool,
    snapshots: Sender<Snapshot>,
    stop: Arc<AtomicBool>,
}

impl<S: StateSink> ModelLoop<S> {
    fn new(
        twin: Twin,
        setup: ModelSetup,
        requests: Receiver<Request>,
        sink: S,
        snapshots: Sender<Snapshot>,
        stop: Arc<AtomicBool>,
    ) -> ModelLoop<S> {
        let ts = twin.params().sim.ts;
        let schedule = Schedule::new(setup.publish_rate, ts);
        let scale = match setup.mode {
            TimeMode::Scaled => setup.time_scale,
            _ => 1.0,
        };
        ModelLoop {
            ts_ns: (ts * 1e9).round() as i64,
            period_wall_s: schedule.period(ts) / scale,
            schedule,
            pacer: Pacer::new(setup.mode, setup.time_scale, setup.start, setup.spin),
            gate: Gate::new(setup.diagnostics_period),
            setup,
            twin,
            base_ns: 0,
            n: 0,
            next_k: 0,
            stats: TimingStats::default(),
            resets: 0,
            requests,
            sink,
            command_seen: false,
            snapshots,
            stop,
        }
    }

    fn node_ns(&self, k: u64) -> i64 {
        self.base_ns
            .saturating_add((k as i64).saturating_mul(self.ts_ns))
    }

    fn run(mut self) {
        loop {
            if self.stop.load(Ordering::Relaxed) {
                return;
            }
            loop {
                match self.requests.try_recv() {
                    Ok(r) => self.handle(r),
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => return,
                }
            }
            let due = self.pacer.due(self.node_ns(self.next_k));
            if let Some(due) = due {
                if Instant::now() < due {
                    let requests = &self.requests;
                    let woke = self
                        .pacer
                        .wait_until(due, |d| match requests.recv_timeout(d) {
                            Ok(r) => Some(Some(r)),
                            Err(RecvTimeoutError::Timeout) => None,
                            Err(RecvTimeoutError::Disconnected) => Some(None),
                        });
                    match woke {
                        Wait::Due => {}
                        Wait::Interrupted(Some(r)) => {
                            self.handle(r);
                            continue; // re-check stop, requests and the clock
                        }
                        Wait::Interrupted(None) => return,
                    }
                }
            }
            let mut snapshot = self.advance();
            if !self.publish(&snapshot, due) {
                return;
            }
            snapshot.timing = self.stats;
            if self.gate.forward(&snapshot, self.command_seen) {
                self.command_seen = false;
                // A full queue (the main thread is behind) loses nothing the
                // next forwarded snapshot does not carry.
                if let Err(TrySendError::Closed(_)) = self.snapshots.try_send(snapshot) {
                    return;
                }
            }
        }
    }

    /// Writes the state topics of `s`, due at `due` (paced modes): the
    /// lateness is the time of the `joint_states` write. `false`: stop.
    fn publish(&mut self, s: &Snapshot, due: Option<Instant>) -> bool {
        self.sink.fill(s);
        let mut failed = 0;
        for t in StateTopic::ALL {
            if self.sink.wanted(t) {
                loop {
                    match self.sink.write(t) {
                        Ok(()) => break,
                        Err(Unwritten::Full) if !self.pacer.paced() => {
                            if !self.wait_for_room() {
                                return false;
                            }
                        }
                        Err(_) => {
                            failed += 1;
                            break;
                        }
                    }
                }
            }
            if let (StateTopic::Joints, Some(due)) = (t, due) {
                let late = Instant::now().saturating_duration_since(due);
                self.stats
                    .record_lateness(late.as_secs_f64(), self.period_wall_s);
            }
        }
        if failed > 0 {
            self.stats.dropped += 1;
            self.stats.failed_messages += failed;
        } else {
            self.stats.sent += 1;
        }
        true
    }

    /// Fast mode, a reader's window full: serves requests for up to
    /// [`BACKPRESSURE_POLL`], so a command, fault or reset is never stuck
    /// behind a slow reader. `false`: stop (requested, or the request
    /// channel closed).
    fn wait_for_room(&mut self) -> bool {
        if self.stop.load(Ordering::Relaxed) || self.snapshots.is_closed() {
            return false;
        }
        match self.requests.recv_timeout(BACKPRESSURE_POLL) {
            Ok(r) => {
                self.handle(r);
                true
            }
            Err(RecvTimeoutError::Timeout) => true,
            Err(RecvTimeoutError::Disconnected) => false,
        }
    }

    /// Steps the twin up to the next publish sample and snapshots it.
    fn advance(&mut self) -> Snapshot {
        let k = self.next_k;
        while self.twin.k() <= k {
            self.twin.step();
        }
        self.n += 1;
        self.next_k = self.schedule.sample_of(self.n).max(k + 1);
        Snapshot::of(&self.twin, |k| self.node_ns(k), self.stats, self.resets)
    }

    fn handle(&mut self, request: Request) {
        // A reply that cannot be delivered (the caller gave up) is dropped.
        match request {
            Request::FlapCmd(v, reply) => {
                self.command_seen = true;
                let _ = reply.try_send(self.twin.set_flap_cmd(v));
            }
            Request::LoadCmd(v, reply) => {
                self.command_seen = true;
                let _ = reply.try_send(self.twin.set_load_extra(v));
            }
            Request::InjectFault(req, reply) => {
                let _ = reply.try_send(self.inject(&req));
            }
            Request::Reset(reply) => {
                let _ = reply.try_send(self.reset());
            }
        }
    }

    /// Arms a hardover; the answer says when it acts, or why not.
    fn inject(&mut self, req: &InjectFaultRequest) -> InjectFaultResponse {
        let refuse = |message: String| InjectFaultResponse {
            accepted: false,
            message,
            fault_stamp: Default::default(),
        };
        let kind = match HardoverKind::from_code(req.kind) {
            Ok(kind) => kind,
            Err(e) => return refuse(e.to_string()),
        };
        let request = HardoverRequest {
            kind,
            vq: req.vq,
            vd: req.vd,
            seed: req.seed,
            delay: req.delay,
        };
        match self.twin.arm_fault(&request) {
            Ok(t_fi) => match self.twin.fault() {
                Some(f) => InjectFaultResponse {
                    accepted: true,
                    message: format!(
                        "hardover vq = {:.3} V, vd = {:.3} V armed; acts at model time {t_fi:.4} s",
                        f.hardover.vq, f.hardover.vd
                    ),
                    fault_stamp: self.setup.time.stamp(self.node_ns(f.k_fi)),
                },
                None => refuse("internal: the armed fault is not visible".to_owned()),
            },
            Err(e) => refuse(e.to_string()),
        }
    }

    fn reset(&mut self) -> TriggerResponse {
        self.base_ns = self.node_ns(self.twin.k());
        self.twin.reset();
        self.n = 0;
        self.next_k = 0;
        self.resets += 1;
        TriggerResponse {
            success: true,
            message: format!(
                "reset to the initial state (equilibrium at theta_o = {} rad, faults cleared, \
                 brakes released); model time restarts at 0, node time goes on at {:.4} s",
                self.twin.flap_cmd(),
                self.base_ns as f64 * 1e-9
            ),
        }
    }
}

/// Arms the configured `scenario.*` hardover (`hardover`, `vq_f`, `vd_f`,
/// `hardover_seed`) with no delay, as `node.fault_at_start` asks: on a twin
/// that has not stepped yet it acts from sample 0, as in `ema_twin
/// transient`. Returns `t_FI` [s of model time].
pub fn arm_scenario_fault(twin: &mut Twin) -> Result<f64, FaultError> {
    let sc = &twin.params().scenario;
    let request = HardoverRequest {
        kind: match sc.hardover {
            HardoverMode::Given => HardoverKind::Given,
            HardoverMode::Random => HardoverKind::Random,
        },
        vq: sc.vq_f,
        vd: sc.vd_f,
        seed: sc.hardover_seed,
        delay: 0.0,
    };
    twin.arm_fault(&request)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_model::ModelParams;
    use std::sync::Mutex;

    /// Records every `joint_states` write; a full channel is a reader's
    /// full window.
    struct Recorder {
        last: Option<Snapshot>,
        out: Mutex<mpsc::SyncSender<Snapshot>>,
    }

    impl StateSink for Recorder {
        fn fill(&mut self, s: &Snapshot) {
            self.last = Some(*s);
        }
        fn wanted(&self, t: StateTopic) -> bool {
            t == StateTopic::Joints
        }
        fn write(&self, _t: StateTopic) -> Result<(), Unwritten> {
            let s = self.last.expect("filled before written");
            match self.out.lock().unwrap().try_send(s) {
                Ok(()) => Ok(()),
                Err(mpsc::TrySendError::Full(_)) => Err(Unwritten::Full),
                Err(mpsc::TrySendError::Disconnected(_)) => Err(Unwritten::Failed("gone".into())),
            }
        }
    }

    fn setup(mode: TimeMode) -> ModelSetup {
        ModelSetup {
            mode,
            time_scale: 1.0,
            publish_rate: 1000.0,
            time: TimeBase::start(mode),
            start: Instant::now(),
            spin: Duration::from_micros(200),
            sched_priority: 0,
            cpu: None,
            diagnostics_period: 1.0,
        }
    }

    fn twin(theta: f64) -> Twin {
        let mut p = ModelParams::default();
        p.initial.theta_o = theta;
        Twin::new(p).unwrap()
    }

    fn spawn(
        mode: TimeMode,
        depth: usize,
    ) -> (
        ModelHandle,
        Receiver<Snapshot>,
        smol::channel::Receiver<Snapshot>,
    ) {
        let (tx, rx) = mpsc::sync_channel(depth);
        let (diag_tx, diag_rx) = smol::channel::bounded(64);
        let sink = Recorder {
            last: None,
            out: Mutex::new(tx),
        };
        let (handle, outcome) = ModelHandle::spawn(twin(0.0), setup(mode), sink, diag_tx).unwrap();
        assert!(outcome.refused.is_empty(), "{outcome:?}");
        (handle, rx, diag_rx)
    }

    #[test]
    fn fast_mode_publishes_every_period_and_applies_requests() {
        // A reader with room for 4: the model waits for it (back-pressure).
        let (handle, snap_rx, diag_rx) = spawn(TimeMode::Fast, 4);
        let first: Vec<Snapshot> = (0..3).map(|_| snap_rx.recv().unwrap()).collect();
        assert_eq!(
            first.iter().map(|s| s.sample.k).collect::<Vec<_>>(),
            [0, 10, 20]
        );
        assert_eq!(first[1].node_ns, 1_000_000);
        let refused = smol::block_on(handle.call(|r| Request::FlapCmd(f64::NAN, r))).unwrap();
        assert!(matches!(refused.unwrap_err(), InputError::NonFinite { .. }));
        smol::block_on(handle.call(|r| Request::FlapCmd(0.01, r)))
            .unwrap()
            .unwrap();
        let bad = smol::block_on(handle.call(|r| {
            Request::InjectFault(
                InjectFaultRequest {
                    kind: 7,
                    ..Default::default()
                },
                r,
            )
        }))
        .unwrap();
        assert!(
            !bad.accepted && bad.message.contains("unknown fault kind 7"),
            "{}",
            bad.message
        );
        let reset = smol::block_on(handle.call(Request::Reset)).unwrap();
        assert!(reset.success);
        // No publish instant is skipped; node time runs on across the reset
        // (the new run's t = 0 is the sample after the last one computed)
        // while model time restarts.
        let mut prev = first[2];
        let after = loop {
            let s = snap_rx.recv().unwrap();
            if s.resets == 1 {
                break s;
            }
            assert_eq!(s.sample.k, prev.sample.k + 10);
            assert_eq!(s.node_ns, prev.node_ns + 1_000_000);
            prev = s;
        };
        assert_eq!(after.node_ns, prev.node_ns + 100_000);
        assert_eq!(after.sample.k, 0);
        assert_eq!(after.sample.cmd, 0.0);
        // The diagnostics got the first snapshot and the reset, not every one.
        let forwarded: Vec<Snapshot> = std::iter::from_fn(|| diag_rx.try_recv().ok()).collect();
        assert_eq!(forwarded[0].sample.k, 0);
        assert!(forwarded.len() < 10, "{} forwarded", forwarded.len());
        drop(snap_rx);
        drop(diag_rx);
        assert!(handle.join());
    }

    #[test]
    fn realtime_mode_meets_its_deadlines_and_counts_lateness() {
        // Before the pacer's start (taken in `setup`): publish n is due at
        // start + n ms, so the 50th cannot come before t0 + 49 ms.
        let t0 = Instant::now();
        let (handle, snap_rx, _diag_rx) = spawn(TimeMode::Realtime, 1000);
        let got: Vec<Snapshot> = (0..50).map(|_| snap_rx.recv().unwrap()).collect();
        assert!(
            t0.elapsed() >= Duration::from_millis(49),
            "{:?}",
            t0.elapsed()
        );
        let ks: Vec<u64> = got.iter().map(|s| s.sample.k).collect();
        assert_eq!(ks, (0..50).map(|n| 10 * n).collect::<Vec<_>>());
        // The snapshot handed to the writer carries the stats up to the
        // previous publish: one lateness per publish.
        assert_eq!(got[49].timing.lateness.total(), 49);
        assert_eq!(got[49].timing.dropped, 0);
        drop(snap_rx);
        assert!(handle.join());
    }

    #[test]
    fn paced_mode_drops_and_counts_what_a_full_reader_refuses() {
        // A reader with room for 2 that never reads: the model keeps its pace.
        let (handle, snap_rx, diag_rx) = spawn(TimeMode::Realtime, 2);
        std::thread::sleep(Duration::from_millis(60));
        let last = std::iter::from_fn(|| diag_rx.try_recv().ok()).last();
        let dropped = |s: &Option<Snapshot>| s.map_or(0, |s| s.timing.dropped);
        // The gate forwards on the change of the drop count (20 ms hold-off).
        assert!(dropped(&last) > 0, "{last:?}");
        let s = last.unwrap();
        assert_eq!(s.timing.sent, 2);
        assert_eq!(s.timing.failed_messages, s.timing.dropped);
        drop(snap_rx);
        drop(diag_rx);
        assert!(handle.join());
    }

    #[test]
    fn fault_at_start_acts_at_sample_zero() {
        let mut t = twin(0.14);
        assert_eq!(arm_scenario_fault(&mut t), Ok(0.0));
        assert_eq!(t.fault().map(|f| f.k_fi), Some(0));
    }
}
