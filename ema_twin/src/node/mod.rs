//! `ema_twin run`: the twin as a ROS 2 node (docs/interface.md).
//!
//! ```text
//! ema_twin run [--ros-args [-r __node:=NAME] [-r __ns:=/NS] [-r from:=to]
//!              [--params-file FILE] [-p name:=value] [--log-level LEVEL]]
//! ```
//!
//! Threads and tasks:
//!
//! * the **model thread** ([`model`]) owns the twin, steps it at `Ts`, paces
//!   itself against the wall clock ([`timing`], optionally with SCHED_FIFO
//!   and a CPU of its own: [`sched`]), writes the state topics and `/clock`
//!   ([`topics`], [`crate::output::clock`]) and forwards the
//!   [`Snapshot`](crate::output::Snapshot)s the diagnostics need through a
//!   bounded channel;
//! * the **main thread** runs a single-threaded smol executor with the
//!   `ros2-client` spinner (parameter services, graph), the diagnostics task
//!   ([`crate::output::diagnostics`]), the matched-reader tracking of the state topics, the
//!   command subscriptions ([`commands`]) and the services ([`services`]);
//!   requests reach the model thread through a channel and are answered by
//!   it.
//!
//! What it publishes is computed by [`crate::output`], without DDS; this
//! module is the I/O around it.
//!
//! Start-up ([`ema_ros::startup`], shared with `ema_monitor`) refuses bad
//! ROS arguments, names or parameters ([`params`]) with
//! a message naming them and exit status 2, before any DDS entity exists.
//! SIGINT / SIGTERM stop it in a few ms: executor tasks first, then the
//! model thread, then publishers / subscriptions / servers, then the node,
//! then the context (the order `ros2-client` needs). The line
//! `ema_twin: ready as <fqn> ...` on stdout says the node is up.

pub mod commands;
pub mod model;
pub mod params;
pub mod sched;
pub mod services;
pub mod timing;
pub mod topics;

use std::cell::RefCell;
use std::io::Write as _;

use ema_model::Twin;
use ema_ros::{context, RosError, Shutdown, Startup, StartupError};
use smol::future::FutureExt as _;

use crate::config::TimeMode;
use crate::output::clock::TimeBase;
use crate::output::diagnostics::Diagnostics;
use crate::output::inputs::{CommandInput, CommandStats};
use crate::output::messages::Templates;
use commands::Commands;
use ema_ros::log::Logger;
use model::{ModelHandle, ModelSetup};
use services::Services;
use topics::Topics;

/// The node's name before `__node` remaps.
pub const NODE_NAME: &str = "ema_twin";

/// Snapshots the model thread may queue ahead of the diagnostics task.
pub const SNAPSHOT_QUEUE: usize = 64;

/// How the node is run, for the message refusing other arguments.
const COMMAND: &str = "ema_twin run";

/// Why the node did not start or stopped abnormally.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The start-up both nodes share: ROS arguments, names, parameters,
    /// context, entities, signals.
    #[error(transparent)]
    Startup(#[from] StartupError),
    /// The model refused its parameters.
    #[error(transparent)]
    Model(#[from] ema_model::ParamError),
    /// `node.fault_at_start` could not arm the scenario's fault.
    #[error("node.fault_at_start: {0}")]
    Fault(ema_model::fault::FaultError),
    /// The model thread could not start.
    #[error("cannot start the model thread: {0}")]
    Thread(#[from] std::io::Error),
    /// The model thread ended abnormally.
    #[error("the model thread stopped unexpectedly")]
    ModelDied,
}

impl From<RosError> for NodeError {
    fn from(e: RosError) -> Self {
        NodeError::Startup(e.into())
    }
}

impl From<params::ParamsError> for NodeError {
    fn from(e: params::ParamsError) -> Self {
        NodeError::Startup(e.into())
    }
}

fn mode_name(mode: TimeMode) -> &'static str {
    match mode {
        TimeMode::Realtime => "realtime",
        TimeMode::Fast => "fast",
        TimeMode::Scaled => "scaled",
    }
}

/// Logs the scheduling outcome: one line for what was applied, one for
/// what was refused (then the node runs with normal scheduling).
fn log_scheduling(logger: &Logger, outcome: &sched::Outcome) {
    if !outcome.applied.is_empty() {
        logger.info(&format!("scheduling: {}", outcome.applied.join(", ")));
    }
    if !outcome.refused.is_empty() {
        logger.warn(&format!(
            "scheduling refused, running with normal scheduling: {}",
            outcome.refused.join("; ")
        ));
    }
}

/// `ema_twin run`; returns the process exit status (0, or 2 on error).
pub fn main(args: &[String]) -> i32 {
    ema_ros::startup::exit_status(NODE_NAME, run(args))
}

/// Runs the node with `args` (the command line after `run`) until a
/// termination signal.
///
/// Longer than most functions on purpose: it is the node's start-up and
/// shut-down sequence, and the order in which the DDS entities are created
/// here is the reverse of the order in which they must be dropped; one
/// function keeps that order visible in one place.
pub fn run(args: &[String]) -> Result<(), NodeError> {
    let start = Startup::from_args(NODE_NAME, COMMAND, args)?;
    let logger = start.logger.clone();
    let nc = params::load(&start.overrides)?;
    let node_params = nc.config.node.clone();
    let mut twin = Twin::new(nc.config.model.clone())?;
    if nc.fault_at_start {
        let t_fi = model::arm_scenario_fault(&mut twin).map_err(NodeError::Fault)?;
        logger.warn(&format!(
            "node.fault_at_start: scenario hardover armed, acts from model time {t_fi} s"
        ));
    }
    if nc.use_sim_time {
        logger.warn(
            "use_sim_time has no effect on ema_twin: it is the clock source (node.time_mode)",
        );
    }
    logger.debug(&format!(
        "{} parameters declared (read-only)",
        nc.declared.len()
    ));
    let shutdown = Shutdown::install()?;

    // DDS entities, in the order they must be dropped in reverse.
    let context = context::make_context()?;
    let (mut ros, _) = start.read_only_node(
        &context,
        &nc.declared,
        params::descriptors(&nc)?,
        params::READ_ONLY_REASON,
    )?;
    let time_preview = TimeBase::start(node_params.time_mode);
    let topics = Topics::new(&mut ros, &time_preview)?;
    let commands = Commands::new(&mut ros)?;
    let services = Services::new(&mut ros)?;
    let spinner = ros.spinner()?;

    // The twin starts now: its time base and pacing start with the thread.
    let time = TimeBase::start(node_params.time_mode);
    let start = std::time::Instant::now();
    let setup = ModelSetup {
        mode: node_params.time_mode,
        time_scale: node_params.time_scale,
        publish_rate: node_params.publish_rate,
        time,
        start,
        spin: std::time::Duration::from_secs_f64(node_params.spin_before_deadline),
        sched_priority: node_params.sched_priority as i32,
        cpu: usize::try_from(node_params.cpu_affinity).ok(),
        diagnostics_period: node_params.diagnostics_period,
    };
    let inputs = [
        RefCell::new(CommandStats::new(CommandInput::Flap, twin.flap_cmd())),
        RefCell::new(CommandStats::new(CommandInput::Load, twin.load_extra())),
    ];
    let templates = Templates::new(&node_params.frame_id, &node_params.joint_prefix);
    let (snapshot_tx, snapshot_rx) = smol::channel::bounded(SNAPSHOT_QUEUE);
    let (model, mut scheduling) = ModelHandle::spawn(
        twin,
        setup,
        topics.state_topics(&templates, time),
        snapshot_tx,
    )?;
    sched::apply_to_dds_threads(setup.sched_priority, setup.cpu, &mut scheduling);
    log_scheduling(&logger, &scheduling);
    let mode = mode_name(node_params.time_mode);
    let mut diagnostics = Diagnostics::new(
        ros.names().node_name(),
        &node_params.hardware_id,
        mode,
        node_params.diagnostics_period,
        nc.config.model.sim.ts,
    );
    println!(
        "ema_twin: ready as {} on domain {} ({mode}{}, {} Hz, /clock {})",
        ros.names().node_fqn(),
        context.domain_id(),
        if node_params.time_mode == TimeMode::Scaled {
            format!(" x{}", node_params.time_scale)
        } else {
            String::new()
        },
        node_params.publish_rate,
        if time.publishes_clock() { "on" } else { "off" },
    );
    let _ = std::io::stdout().flush();

    let executor = smol::LocalExecutor::new();
    executor.spawn(spinner.spin()).detach();
    let model_stopped = std::cell::Cell::new(false);
    let publishing = async {
        topics
            .run(snapshot_rx, time, &mut diagnostics, &inputs, &logger)
            .or(topics.track_readers(&ros))
            .await;
        model_stopped.set(true);
    };
    let work = publishing
        .or(commands.run(&model, &inputs, &logger))
        .or(services.run(&model, &logger));
    smol::block_on(executor.run(shutdown.wait().or(work)));

    // Orderly stop: tasks (the spinner, the snapshot receiver), the model
    // thread, entities, node, context.
    logger.info("shutting down");
    model.request_stop();
    drop(executor);
    let model_ok = model.join();
    logger.detach_rosout();
    drop((topics, commands, services));
    drop(ros);
    drop(context);
    eprintln!("ema_twin: stopped");
    if !model_ok || (model_stopped.get() && !shutdown.is_requested()) {
        logger.error("the model thread stopped before the node was asked to");
        return Err(NodeError::ModelDied);
    }
    Ok(())
}
