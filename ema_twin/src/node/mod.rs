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
//!   ([`topics`], [`clock`]) and forwards the [`model::Snapshot`]s the
//!   diagnostics need through a bounded channel;
//! * the **main thread** runs a single-threaded smol executor with the
//!   `ros2-client` spinner (parameter services, graph), the diagnostics task
//!   ([`diagnostics`]), the matched-reader tracking of the state topics, the
//!   command subscriptions ([`commands`]) and the services ([`services`]);
//!   requests reach the model thread through a channel and are answered by
//!   it.
//!
//! Start-up refuses bad ROS arguments, names or parameters ([`params`]) with
//! a message naming them and exit status 2, before any DDS entity exists.
//! SIGINT / SIGTERM stop it in a few ms: executor tasks first, then the
//! model thread, then publishers / subscriptions / servers, then the node,
//! then the context (the order `ros2-client` needs). The line
//! `ema_twin: ready as <fqn> ...` on stdout says the node is up.

pub mod clock;
pub mod commands;
pub mod diagnostics;

pub mod model;
pub mod params;
pub mod sched;
pub mod services;
pub mod timing;
pub mod topics;

use std::cell::RefCell;
use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use ema_model::Twin;
use ema_ros::names::NameResolver;
use ema_ros::node::{node_options, parameter_overrides, with_descriptors};
use ema_ros::{context, RosArgs, RosError, RosNode, Shutdown};
use smol::future::FutureExt as _;

use crate::config::TimeMode;
use clock::TimeBase;
use commands::{Commands, Input, InputStats};
use diagnostics::Diagnostics;
use ema_ros::log::{Level, Logger};
use model::{ModelHandle, ModelSetup};
use services::Services;
use topics::{Templates, Topics};

/// The node's name before `__node` remaps.
pub const NODE_NAME: &str = "ema_twin";

/// Snapshots the model thread may queue ahead of the diagnostics task.
pub const SNAPSHOT_QUEUE: usize = 64;

/// Why the node did not start or stopped abnormally.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// ROS plumbing (arguments, names, context, entities, signals).
    #[error(transparent)]
    Ros(#[from] RosError),
    /// Arguments that are not ROS arguments.
    #[error("unexpected argument `{0}`: `ema_twin run` takes ROS arguments only (`ema_twin run --ros-args -p name:=value ...`)")]
    AppArgs(String),
    /// A refused parameter.
    #[error(transparent)]
    Params(#[from] params::ParamsError),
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
    match run(args) {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("ema_twin: error: {e}");
            2
        }
    }
}

/// Runs the node with `args` (the command line after `run`) until a
/// termination signal.
///
/// Longer than most functions on purpose: it is the node's start-up and
/// shut-down sequence, and the order in which the DDS entities are created
/// here is the reverse of the order in which they must be dropped; one
/// function keeps that order visible in one place.
pub fn run(args: &[String]) -> Result<(), NodeError> {
    let (ros_args, app_args) = RosArgs::parse(args.iter().cloned()).map_err(RosError::from)?;
    if let Some(first) = app_args.first() {
        return Err(NodeError::AppArgs(first.clone()));
    }
    let names = NameResolver::new(NODE_NAME, "/", &ros_args).map_err(RosError::from)?;
    let logger = Logger::new(
        names.node_name(),
        Level::from_args(&ros_args, names.node_name()),
    );
    for warning in ros_args.warnings() {
        logger.warn(&warning);
    }
    let nc = params::load(&parameter_overrides(&ros_args, &names)?)?;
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
    let frozen = Arc::new(AtomicBool::new(false));
    let options = with_descriptors(
        node_options(&nc.declared).parameter_validator(params::read_only_validator(frozen.clone())),
        params::descriptors(&nc)?,
    );
    let mut ros = RosNode::new(&context, names, options)?;
    frozen.store(true, Ordering::SeqCst);
    logger.attach_rosout(ros.node().logging_handle());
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
        RefCell::new(InputStats::new(Input::Flap, twin.flap_cmd())),
        RefCell::new(InputStats::new(Input::Load, twin.load_extra())),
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
