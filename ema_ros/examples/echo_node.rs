//! `echo_node`: a small node that exercises the whole plumbing, for the
//! rclpy test `tests/test_ros_plumbing.py`.
//!
//! * publishes `sensor_msgs/JointState` on `joint_states` at `rate_hz`
//!   (parameter, default 1000): joints `ema_motor`, `ema_output`; position
//!   `[sequence number, last flap command]`, stamp = wall time;
//! * echoes `std_msgs/Float64` from `ema/flap_cmd` to `echo`;
//! * serves `std_srvs/Trigger` on `ema/reset` (answers `reset <count>`);
//! * takes the standard `--ros-args`; stops cleanly on SIGINT / SIGTERM.
//!
//! `cargo run --release -p ema_ros --example echo_node -- --ros-args -r __ns:=/left -p rate_hz:=200`

use std::error::Error;
use std::process::ExitCode;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use ema_msgs::std_types::{Float64, Header, JointState, Time, Trigger, TriggerResponse};
use ema_ros::node::{node_options, parameter_overrides};
use ema_ros::params::ParameterValue;
use ema_ros::{context, names::NameResolver, qos, RosArgs, RosNode, Shutdown};
use smol::future::FutureExt as _;
use smol::stream::StreamExt as _;

fn wall_time() -> Time {
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0);
    Time::from_nanos(nanos)
}

/// The `rate_hz` parameter from the overrides; any other name is an error.
fn rate_from(overrides: &[(String, ParameterValue)]) -> Result<f64, String> {
    let mut rate = 1000.0;
    for (name, value) in overrides {
        match (name.as_str(), value) {
            ("rate_hz", ParameterValue::Integer(i)) => rate = *i as f64,
            ("rate_hz", ParameterValue::Double(d)) => rate = *d,
            ("rate_hz", other) => {
                return Err(format!("parameter rate_hz must be a number, not {other:?}"))
            }
            ("use_sim_time", _) => {}
            (other, _) => {
                return Err(format!(
                    "unknown parameter `{other}` (this node has rate_hz)"
                ))
            }
        }
    }
    if !(rate.is_finite() && rate > 0.0 && rate <= 10_000.0) {
        return Err(format!(
            "parameter rate_hz = {rate} is out of range (0, 10000]"
        ));
    }
    Ok(rate)
}

fn run() -> Result<(), Box<dyn Error>> {
    let shutdown = Shutdown::install()?;
    let (args, _app_args) = RosArgs::from_env()?;
    for warning in args.warnings() {
        eprintln!("echo_node: warning: {warning}");
    }
    let names = NameResolver::new("echo_node", "/", &args)?;
    let rate_hz = rate_from(&parameter_overrides(&args, &names)?)?;
    let declared = [("rate_hz".to_owned(), ParameterValue::Double(rate_hz))];

    let context = context::make_context()?;
    let mut ros = RosNode::new(&context, names, node_options(&declared))?;
    let joints = ros.publisher::<JointState>("joint_states", &qos::reliable(qos::DEFAULT_DEPTH))?;
    let echo = ros.publisher::<Float64>("echo", &qos::reliable(qos::DEFAULT_DEPTH))?;
    let commands =
        ros.subscription::<Float64>("ema/flap_cmd", &qos::reliable(qos::DEFAULT_DEPTH))?;
    let reset = ros.server::<Trigger>("ema/reset", &qos::service())?;
    let executor = smol::Executor::new();
    executor.spawn(ros.spinner()?.spin()).detach();
    println!(
        "echo_node: ready as {} on domain {} ({} Hz)",
        ros.names().node_fqn(),
        context.domain_id(),
        rate_hz
    );

    let last_command = std::cell::Cell::new(0.0_f64);
    let publish = async {
        let mut ticks = smol::Timer::interval(Duration::from_secs_f64(1.0 / rate_hz));
        let mut sequence = 0_u64;
        while ticks.next().await.is_some() {
            sequence += 1;
            let message = JointState {
                header: Header {
                    stamp: wall_time(),
                    frame_id: String::new(),
                },
                name: vec!["ema_motor".into(), "ema_output".into()],
                position: vec![sequence as f64, last_command.get()],
                velocity: vec![0.0, 0.0],
                effort: vec![0.0, 0.0],
            };
            if let Err(e) = joints.async_publish(message).await {
                eprintln!("echo_node: publish failed: {e}");
            }
        }
    };
    let echo_commands = async {
        let mut stream = std::pin::pin!(commands.async_stream());
        while let Some(received) = stream.next().await {
            match received {
                Ok((command, _info)) => {
                    last_command.set(command.data);
                    if let Err(e) = echo.async_publish(command).await {
                        eprintln!("echo_node: echo failed: {e}");
                    }
                }
                Err(e) => eprintln!("echo_node: bad command: {e}"),
            }
        }
    };
    let serve_reset = async {
        let mut count = 0_u64;
        loop {
            match reset.receive().await {
                Ok((id, _request)) => {
                    count += 1;
                    let response = TriggerResponse {
                        success: true,
                        message: format!("reset {count}"),
                    };
                    if let Err(e) = reset.respond(id, response).await {
                        eprintln!("echo_node: {e}");
                    }
                }
                Err(e) => eprintln!("echo_node: {e}"),
            }
        }
    };
    let work = async {
        publish.race(echo_commands).race(serve_reset).await;
    };
    smol::block_on(executor.run(shutdown.wait().race(work)));

    eprintln!("echo_node: shutting down");
    drop(executor); // the spinner task
    drop((joints, echo, commands, reset));
    drop(ros);
    drop(context);
    eprintln!("echo_node: stopped");
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("echo_node: error: {e}");
            ExitCode::from(2)
        }
    }
}
