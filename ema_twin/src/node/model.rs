//! The model thread: owns the [`Twin`], steps it one control period `Ts` at
//! a time, paces itself against the wall clock and hands a [`Snapshot`] of
//! every published sample to the async publishing task.
//!
//! * DDS never blocks it: in `realtime` and `scaled` mode snapshots go
//!   through a bounded channel with `try_send`; when the publishing task is
//!   behind, the snapshot is dropped and counted ([`TimingStats::dropped`]).
//!   In `fast` mode ("as fast as possible") the channel's back-pressure is
//!   the pace, so every publish instant is published.
//! * Pacing: it sleeps until the next publish instant is due (waking at once
//!   for a request), then computes the samples up to it; when it wakes late
//!   it catches up without sleeping, and the lateness is counted.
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
use std::time::Instant;

use ema_model::fault::{HardoverKind, HardoverRequest};
use ema_model::mon::{MonitorId, MonitorStates};
use ema_model::params::HardoverMode;
use ema_model::{Sample, Twin};
use ema_msgs::srv::{InjectFaultRequest, InjectFaultResponse};
use ema_msgs::std_types::TriggerResponse;
use smol::channel::{Sender, TrySendError};

use super::clock::TimeBase;
use super::timing::{Pacer, Schedule, TimingStats};
use crate::config::TimeMode;

/// Queue of requests to the model thread.
const REQUEST_QUEUE: usize = 64;

/// How often the model thread, held back by a full snapshot queue in fast
/// mode, looks for room again while it serves requests.
const BACKPRESSURE_POLL: std::time::Duration = std::time::Duration::from_micros(200);

/// A reply channel (capacity 1).
pub type Reply<T> = Sender<T>;

/// A request to the model thread.
#[derive(Debug)]
pub enum Request {
    /// New raw flap command [rad]; the reply is the model's refusal, if any.
    FlapCmd(f64, Reply<Result<(), String>>),
    /// New extra output load [N·m]; the reply is the model's refusal, if any.
    LoadCmd(f64, Reply<Result<(), String>>),
    /// Arm a hardover.
    InjectFault(InjectFaultRequest, Reply<InjectFaultResponse>),
    /// Back to the initial state.
    Reset(Reply<TriggerResponse>),
}

/// Everything published about one sample. Plain data (`Copy`, no heap).
#[derive(Debug, Clone, Copy)]
pub struct Snapshot {
    /// Node time of the sample [ns] (see [`super::clock`]).
    pub node_ns: i64,
    /// The sample.
    pub sample: Sample,
    /// The monitors, in message order.
    pub monitors: MonitorStates,
    /// The monitor that confirmed first.
    pub first: Option<MonitorId>,
    /// Node time of the fault detection `t_FD` [ns].
    pub fault_detected_ns: Option<i64>,
    /// Node time at which the armed hardover acts `t_FI` [ns].
    pub fault_ns: Option<i64>,
    /// Extra output load now [N·m].
    pub load_extra: f64,
    /// How the model thread kept up.
    pub timing: TimingStats,
    /// Resets so far.
    pub resets: u32,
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
    /// Starts the model thread on `twin`; snapshots go to `snapshots`.
    pub fn spawn(
        twin: Twin,
        setup: ModelSetup,
        snapshots: Sender<Snapshot>,
    ) -> std::io::Result<ModelHandle> {
        let (requests, rx) = mpsc::sync_channel(REQUEST_QUEUE);
        let stop = Arc::new(AtomicBool::new(false));
        let model = ModelLoop::new(twin, setup, rx, snapshots, stop.clone());
        let thread = std::thread::Builder::new()
            .name("ema_model".into())
            .spawn(move || model.run())?;
        Ok(ModelHandle {
            requests,
            stop,
            thread: Some(thread),
        })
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

struct ModelLoop {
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
    snapshots: Sender<Snapshot>,
    stop: Arc<AtomicBool>,
}

impl ModelLoop {
    fn new(
        twin: Twin,
        setup: ModelSetup,
        requests: Receiver<Request>,
        snapshots: Sender<Snapshot>,
        stop: Arc<AtomicBool>,
    ) -> ModelLoop {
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
            pacer: Pacer::start(setup.mode, setup.time_scale),
            setup,
            twin,
            base_ns: 0,
            n: 0,
            next_k: 0,
            stats: TimingStats::default(),
            resets: 0,
            requests,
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
            if let Some(due) = self.pacer.due(self.node_ns(self.next_k)) {
                let now = Instant::now();
                if now < due {
                    match self.requests.recv_timeout(due - now) {
                        Ok(r) => self.handle(r),
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => return,
                    }
                    continue; // re-check stop, requests and the clock
                }
                let late = now.duration_since(due).as_secs_f64();
                self.stats.record_lateness(late, self.period_wall_s);
            }
            let snapshot = self.advance();
            if self.pacer.paced() {
                match self.snapshots.try_send(snapshot) {
                    Ok(()) => self.stats.sent += 1,
                    Err(TrySendError::Full(_)) => self.stats.dropped += 1,
                    Err(TrySendError::Closed(_)) => return,
                }
            } else if !self.send_with_backpressure(snapshot) {
                return;
            }
        }
    }

    /// Fast mode: waits for room in the snapshot queue (the publisher sets
    /// the pace), serving requests meanwhile, so a command, fault or reset
    /// is never stuck behind a full queue. `false`: stop (receiver gone,
    /// stop requested or request channel closed).
    fn send_with_backpressure(&mut self, snapshot: Snapshot) -> bool {
        let mut pending = snapshot;
        loop {
            match self.snapshots.try_send(pending) {
                Ok(()) => {
                    self.stats.sent += 1;
                    return true;
                }
                Err(TrySendError::Closed(_)) => return false,
                Err(TrySendError::Full(s)) => pending = s,
            }
            if self.stop.load(Ordering::Relaxed) {
                return false;
            }
            match self.requests.recv_timeout(BACKPRESSURE_POLL) {
                Ok(r) => self.handle(r),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return false,
            }
        }
    }

    /// Steps the twin up to the next publish sample and snapshots it.
    fn advance(&mut self) -> Snapshot {
        let k = self.next_k;
        while self.twin.k() <= k {
            self.twin.step();
        }
        let sample = *self.twin.sample();
        self.n += 1;
        self.next_k = self.schedule.sample_of(self.n).max(k + 1);
        let reaction = self.twin.reaction();
        Snapshot {
            node_ns: self.node_ns(sample.k),
            sample,
            monitors: *self.twin.monitors().states(),
            first: reaction.first,
            fault_detected_ns: reaction.k_fd.map(|k| self.node_ns(k)),
            fault_ns: self.twin.fault().map(|f| self.node_ns(f.k_fi)),
            load_extra: self.twin.load_extra(),
            timing: self.stats,
            resets: self.resets,
        }
    }

    fn handle(&mut self, request: Request) {
        // A reply that cannot be delivered (the caller gave up) is dropped.
        match request {
            Request::FlapCmd(v, reply) => {
                let _ = reply.try_send(self.twin.set_flap_cmd(v).map_err(|e| e.to_string()));
            }
            Request::LoadCmd(v, reply) => {
                let _ = reply.try_send(self.twin.set_load_extra(v).map_err(|e| e.to_string()));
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
pub fn arm_scenario_fault(twin: &mut Twin) -> Result<f64, String> {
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
        .map_err(|e| format!("node.fault_at_start: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_model::ModelParams;

    fn setup(mode: TimeMode) -> ModelSetup {
        ModelSetup {
            mode,
            time_scale: 1.0,
            publish_rate: 1000.0,
            time: TimeBase::start(mode),
        }
    }

    fn twin(theta: f64) -> Twin {
        let mut p = ModelParams::embedded_default();
        p.initial.theta_o = theta;
        Twin::new(p).unwrap()
    }

    #[test]
    fn fast_mode_publishes_every_period_and_applies_requests() {
        let (snap_tx, snap_rx) = smol::channel::bounded(4);
        let handle = ModelHandle::spawn(twin(0.0), setup(TimeMode::Fast), snap_tx).unwrap();
        let first: Vec<Snapshot> = (0..3).map(|_| snap_rx.recv_blocking().unwrap()).collect();
        assert_eq!(
            first.iter().map(|s| s.sample.k).collect::<Vec<_>>(),
            [0, 10, 20]
        );
        assert_eq!(first[1].node_ns, 1_000_000);
        let refused = smol::block_on(handle.call(|r| Request::FlapCmd(f64::NAN, r))).unwrap();
        assert!(refused.unwrap_err().contains("not finite"));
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
        // Node time runs on across the reset while model time restarts.
        let after = loop {
            let s = snap_rx.recv_blocking().unwrap();
            if s.resets == 1 {
                break s;
            }
        };
        assert_eq!(after.sample.k, 0);
        assert!(after.node_ns > first[2].node_ns);
        assert_eq!(after.sample.cmd, 0.0);
        drop(snap_rx);
        assert!(handle.join());
    }

    #[test]
    fn fault_at_start_acts_at_sample_zero() {
        let mut t = twin(0.14);
        assert_eq!(arm_scenario_fault(&mut t), Ok(0.0));
        assert_eq!(t.fault().map(|f| f.k_fi), Some(0));
    }
}
