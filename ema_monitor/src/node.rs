//! `ema_monitor`: the MON-lane checks ([`crate::checks`]) as a ROS 2 node.
//!
//! ```text
//! ema_monitor [--ros-args [-r __node:=NAME] [-r __ns:=/NS] [-r from:=to]
//!             [--params-file FILE] [-p name:=value] [--log-level LEVEL]]
//! ```
//!
//! | topic / service | type | dir | QoS |
//! |---|---|---|---|
//! | `joint_states` | `sensor_msgs/JointState` | sub | reliable, keep-last 100 |
//! | `ema/currents` | `ema_msgs/MotorCurrents` | sub | reliable, keep-last 100 |
//! | `ema/stator_temperature` | `sensor_msgs/Temperature` | sub | reliable, keep-last 100 |
//! | `ema/flap_cmd` | `std_msgs/Float64` | sub | reliable, keep-last 10 |
//! | `~/monitor_flags` | `ema_msgs/MonitorFlags` | pub | reliable, keep-last 10: one per update (one per input stamp), and one per watchdog tick while the inputs are stale |
//! | `diagnostics` | `diagnostic_msgs/DiagnosticArray` | pub | reliable, keep-last 10, see [`crate::output`] |
//! | `~/reset` | `std_srvs/Trigger` | server | clears the latches and counters (as the twin's `ema/reset` does for its MON lane) |
//!
//! All names are relative, so `-r __ns:=/left` moves them all
//! (`/left/ema_monitor/monitor_flags`), and every one can be remapped.
//!
//! One single-threaded smol executor runs the `ros2-client` spinner
//! (parameter services), one task per subscription, a watchdog (every
//! `min(input_timeout / 2, 50 ms)`: staleness is seen even when nothing
//! arrives), the reset server, and one publishing task per output topic.
//! The input tasks never wait for DDS: they queue their flags and
//! diagnostics in an [`Outbox`] (keep-last 10, like the writers' history)
//! that the publishing task empties, so a reliable send window that is full
//! (a reader slow to acknowledge on a loaded machine, or one gone without a
//! goodbye) delays or drops outputs, never the checks; dropped samples are
//! logged with their count. Start-up refuses bad ROS arguments, names
//! or parameters with a message naming them and exit status 2, before any
//! DDS entity exists. SIGINT / SIGTERM stop it in a few ms (tasks, then
//! entities, then the node, then the context). The line
//! `ema_monitor: ready as <fqn> ...` on stdout says the node is up.

use ema_msgs::topics;
use std::cell::RefCell;
use std::io::Write as _;
use std::time::{Duration, Instant};

use ema_msgs::msg::{MonitorFlags, MotorCurrents};
use ema_msgs::std_types::{
    DiagnosticArray, Float64, JointState, Temperature, Trigger, TriggerResponse,
};
use ema_ros::outbox::Outbox;
use ema_ros::params::ParamsError;
use ema_ros::ros2_client::{Publisher, Subscription};
use ema_ros::service::ServiceServer;
use ema_ros::{context, qos, startup, RosError, RosNode, Shutdown, Startup, StartupError};
use smol::future::FutureExt as _;
use smol::stream::StreamExt as _;

use crate::checks::{Checks, Input};
use crate::output::{self, MonitorNodeDiagnostics};
use crate::params::{self, MonitorConfig};
use ema_ros::log::{Logger, Throttle};

/// The node's name before `__node` remaps.
pub const NODE_NAME: &str = "ema_monitor";

/// Depth of the sensor subscriptions (a 1 kHz stream survives a 100 ms stall).
pub const SENSOR_DEPTH: usize = 100;

/// How the node is run, for the message refusing other arguments.
const COMMAND: &str = "ema_monitor";

/// Runs the node with `args` (the command line without the program name);
/// returns the exit status (0, or 2 on a start-up error).
pub fn main(args: &[String]) -> i32 {
    startup::exit_status(NODE_NAME, run(args))
}

struct Entities {
    joints: Subscription<JointState>,
    currents: Subscription<MotorCurrents>,
    temperature: Subscription<Temperature>,
    flap_cmd: Subscription<Float64>,
    flags: Publisher<MonitorFlags>,
    diagnostics: Publisher<DiagnosticArray>,
    reset: ServiceServer<Trigger>,
}

impl Entities {
    fn new(ros: &mut RosNode) -> Result<Entities, RosError> {
        let sensors = qos::reliable(SENSOR_DEPTH);
        let q = qos::reliable(topics::DEPTH);
        Ok(Entities {
            joints: ros.subscription(Input::Joints.topic(), &sensors)?,
            currents: ros.subscription(Input::Currents.topic(), &sensors)?,
            temperature: ros.subscription(Input::Temperature.topic(), &sensors)?,
            flap_cmd: ros.subscription(Input::FlapCmd.topic(), &q)?,
            flags: ros.publisher(topics::MONITOR_NODE_FLAGS.name, &q)?,
            diagnostics: ros.publisher(topics::DIAGNOSTICS.name, &q)?,
            reset: ros.server(topics::MONITOR_NODE_RESET.name, &qos::service())?,
        })
    }
}

/// The running node's state, shared by its tasks (one thread).
struct Monitor<'a> {
    checks: RefCell<Checks>,
    diagnostics: RefCell<MonitorNodeDiagnostics>,
    source: String,
    entities: &'a Entities,
    logger: &'a Logger,
    failures: RefCell<Throttle>,
    read_errors: RefCell<Throttle>,
    detected_logged: RefCell<bool>,
    flags_out: Outbox<MonitorFlags>,
    diagnostics_out: Outbox<DiagnosticArray>,
}

impl Monitor<'_> {
    fn publish_flags(&self, now: Instant) {
        let flags = output::monitor_flags(&self.checks.borrow(), &self.source, now);
        self.flags_out.push(flags);
    }

    async fn after_update(&self, now: Instant, flags: bool) {
        self.log_detection();
        if flags {
            self.publish_flags(now);
        }
        let array = {
            let checks = self.checks.borrow();
            let mut d = self.diagnostics.borrow_mut();
            d.due(&checks, now).then(|| d.build(&checks, now))
        };
        if let Some(array) = array {
            self.diagnostics_out.push(array);
        }
        // Let the publishing tasks (and the other inputs) run.
        smol::future::yield_now().await;
    }

    /// Publishes the queued flags (see the module doc).
    async fn send_flags(&self) {
        let mut reported = 0;
        self.flags_out
            .run(
                |m| self.entities.flags.async_publish(m),
                |e| {
                    let dropped = self.flags_out.dropped();
                    self.publish_failed("monitor_flags", &e.to_string(), dropped - reported);
                    reported = dropped;
                },
            )
            .await;
    }

    /// Publishes the queued diagnostics.
    async fn send_diagnostics(&self) {
        let mut reported = 0;
        self.diagnostics_out
            .run(
                |m| self.entities.diagnostics.async_publish(m),
                |e| {
                    let dropped = self.diagnostics_out.dropped();
                    self.publish_failed("diagnostics", &e.to_string(), dropped - reported);
                    reported = dropped;
                },
            )
            .await;
    }

    fn log_detection(&self) {
        let detection = self.checks.borrow().detection();
        let mut logged = self.detected_logged.borrow_mut();
        match detection {
            Some(d) if !*logged => {
                *logged = true;
                self.logger.warn(&format!(
                    "fault confirmed by {} at stamp {:.6} s",
                    d.first.name(),
                    d.stamp_ns as f64 * 1e-9
                ));
            }
            None => *logged = false,
            _ => {}
        }
    }

    fn publish_failed(&self, topic: &str, e: &str, dropped: u64) {
        if let Some(n) = self.failures.borrow_mut().allow() {
            self.logger.warn(&format!(
                "publish on {topic} failed: {e} ({n} more not logged; {dropped} queued \
                 samples dropped since the last report, the newest kept)"
            ));
        }
    }

    fn read_error(&self, topic: &str, e: &str) {
        if let Some(n) = self.read_errors.borrow_mut().allow() {
            self.logger
                .warn(&format!("{topic}: bad message ({e}); {n} more suppressed"));
        }
    }

    async fn joints(&self) {
        let mut stream = std::pin::pin!(self.entities.joints.async_stream());
        while let Some(r) = stream.next().await {
            match r {
                Ok((m, _)) => {
                    let now = Instant::now();
                    let step = self.checks.borrow_mut().on_joint_states(&m, now);
                    self.after_update(now, step.is_some()).await;
                }
                Err(e) => self.read_error(Input::Joints.topic(), &e.to_string()),
            }
        }
    }

    async fn currents(&self) {
        let mut stream = std::pin::pin!(self.entities.currents.async_stream());
        while let Some(r) = stream.next().await {
            match r {
                Ok((m, _)) => {
                    let now = Instant::now();
                    let step = self.checks.borrow_mut().on_currents(&m, now);
                    self.after_update(now, step.is_some()).await;
                }
                Err(e) => self.read_error(Input::Currents.topic(), &e.to_string()),
            }
        }
    }

    async fn temperature(&self) {
        let mut stream = std::pin::pin!(self.entities.temperature.async_stream());
        while let Some(r) = stream.next().await {
            match r {
                Ok((m, _)) => {
                    let now = Instant::now();
                    let step = self.checks.borrow_mut().on_temperature(&m, now);
                    self.after_update(now, step.is_some()).await;
                }
                Err(e) => self.read_error(Input::Temperature.topic(), &e.to_string()),
            }
        }
    }

    async fn flap_cmd(&self) {
        let mut stream = std::pin::pin!(self.entities.flap_cmd.async_stream());
        let mut refused = Throttle::new(Duration::from_secs(2));
        while let Some(r) = stream.next().await {
            match r {
                Ok((m, _)) => {
                    let now = Instant::now();
                    let answer = self.checks.borrow_mut().on_flap_cmd(m.data, now);
                    if let Err(why) = answer {
                        if let Some(n) = refused.allow() {
                            let kept = match self.checks.borrow().flap_cmd() {
                                Some(v) => format!("keeping {v} rad"),
                                None => "no valid command yet".to_owned(),
                            };
                            let kind = match why {
                                ema_model::InputError::NonFinite { .. } => "non-finite",
                                _ => "out-of-range",
                            };
                            self.logger.warn(&format!(
                                "ema/flap_cmd: refused {kind} value {} ({why}; {n} more not \
                                 logged); {kept}",
                                m.data
                            ));
                        }
                    }
                    self.after_update(now, false).await;
                }
                Err(e) => self.read_error(Input::FlapCmd.topic(), &e.to_string()),
            }
        }
    }

    async fn watchdog(&self, period: Duration) {
        let mut timer = smol::Timer::interval(period);
        while timer.next().await.is_some() {
            let now = Instant::now();
            // Complete an update nobody completed (the inputs stopped), or
            // show the staleness when nothing arrives at all.
            let flush = {
                let c = self.checks.borrow();
                let quiet = c.quiet_for(now).is_none_or(|q| q >= period);
                quiet && (c.pending() || !c.fresh(Input::Joints, now))
            };
            if flush {
                self.checks.borrow_mut().flush(now);
            }
            self.after_update(now, flush).await;
        }
    }

    async fn serve_reset(&self) {
        loop {
            let (id, _request) = match self.entities.reset.receive().await {
                Ok(r) => r,
                Err(e) => {
                    self.read_error(self.entities.reset.name(), &e.to_string());
                    continue;
                }
            };
            self.checks.borrow_mut().reset();
            self.logger
                .info(&format!("{}: monitors cleared", self.entities.reset.name()));
            let response = TriggerResponse {
                success: true,
                message: "monitors cleared: latches, persistence and OSM filter reset".to_owned(),
            };
            if let Err(e) = self.entities.reset.respond(id, response).await {
                self.logger.warn(&e.to_string());
            }
            self.after_update(Instant::now(), true).await;
        }
    }
}

/// Samples of each output the outboxes keep while DDS cannot take them.
const OUTBOX_DEPTH: usize = qos::DEFAULT_DEPTH;

/// Runs the node until a termination signal.
///
/// Longer than most functions on purpose: it is the node's start-up and
/// shut-down sequence, whose DDS entities must be dropped in the reverse of
/// the order they are created here; one function keeps that order visible.
pub fn run(args: &[String]) -> Result<(), StartupError> {
    let start = Startup::from_args(NODE_NAME, COMMAND, args)?;
    let config = params::load(&start.overrides)?;
    let MonitorConfig {
        ref model,
        node: ref np,
        use_sim_time,
        ..
    } = config;
    if use_sim_time {
        start.logger.warn(
            "use_sim_time has no effect on ema_monitor: persistence runs on the inputs' stamps, \
             staleness on the wall clock",
        );
    }
    let shutdown = Shutdown::install()?;

    // DDS entities, in the order they must be dropped in reverse.
    let context = context::make_context()?;
    let descriptors = params::descriptors(&config).map_err(ParamsError::from)?;
    let (mut ros, logger) = start.read_only_node(
        &context,
        &config.declared,
        descriptors,
        params::READ_ONLY_REASON,
    )?;
    let entities = Entities::new(&mut ros)?;
    let spinner = ros.spinner()?;

    let node_name = ros.names().node_name().to_owned();
    let source = if np.source.is_empty() {
        node_name.clone()
    } else {
        np.source.clone()
    };
    let monitor = Monitor {
        checks: RefCell::new(Checks::new(model, np)),
        diagnostics: RefCell::new(MonitorNodeDiagnostics::new(
            &node_name,
            &np.hardware_id,
            model.sim.ts,
            np.diagnostics_period,
        )),
        source,
        entities: &entities,
        logger: &logger,
        failures: RefCell::new(Throttle::new(Duration::from_secs(10))),
        read_errors: RefCell::new(Throttle::new(Duration::from_secs(10))),
        detected_logged: RefCell::new(false),
        flags_out: Outbox::new(OUTBOX_DEPTH),
        diagnostics_out: Outbox::new(OUTBOX_DEPTH),
    };
    let watchdog_period = Duration::from_secs_f64((np.input_timeout / 2.0).min(0.05));
    let flags_name = ros
        .names()
        .resolve("~/monitor_flags")
        .map_err(RosError::from)?;
    println!(
        "ema_monitor: ready as {} on domain {} (flags on {flags_name}, input timeout {} s)",
        ros.names().node_fqn(),
        context.domain_id(),
        np.input_timeout,
    );
    let _ = std::io::stdout().flush();

    let executor = smol::LocalExecutor::new();
    executor.spawn(spinner.spin()).detach();
    let work = async {
        smol::future::zip(
            smol::future::zip(monitor.joints(), monitor.currents()),
            smol::future::zip(monitor.temperature(), monitor.flap_cmd()),
        )
        .await;
    }
    .or(monitor.watchdog(watchdog_period))
    .or(monitor.serve_reset())
    .or(async {
        smol::future::zip(monitor.send_flags(), monitor.send_diagnostics()).await;
    });
    smol::block_on(executor.run(shutdown.wait().or(work)));

    // Orderly stop: tasks, entities, node, context.
    logger.info("shutting down");
    drop(executor);
    drop(monitor);
    logger.detach_rosout();
    drop(entities);
    drop(ros);
    drop(context);
    eprintln!("ema_monitor: stopped");
    Ok(())
}
