//! `ema_twin play BAG [--rate X] [--topics T ...] [--ros-args ...]`: publishes
//! a bag's command topics with their recorded timing, like `ros2 bag play`.
//!
//! * Topics: `/ema/flap_cmd` and `/ema/load_cmd` (those the bag has), or the
//!   `--topics` named. Each is published under its recorded name, moved by
//!   `-r __ns:=/NS` (the name is taken relative) or renamed by
//!   `-r /recorded:=/new`.
//! * Timing: message `i` goes out `(t_i − t_0) / rate` after the start,
//!   `t_i` its log time; `--rate 10` plays ten times faster (for a twin in
//!   `scaled` mode with the same `time_scale`, or `fast`).
//! * The whole bag is validated before anything is published: it must open
//!   as a finished rosbag2 bag (a truncated, foreign or non-MCAP file gets
//!   [`ema_bag::BagError`]'s message), every selected message must be
//!   little-endian CDR, and a `std_msgs/msg/Float64` must decode to a finite
//!   number. Any failure: the error, exit status 2, nothing published.
//! * The bytes are published as stored ([`ema_ros::raw`]); QoS reliable,
//!   volatile, keep-last = the number of messages (10 ..= 10 000), so a slow
//!   reliable subscriber is repaired rather than overwritten. With `--wait-subscribers N` the player waits
//!   until every topic has N matched subscribers (so nothing is lost to
//!   discovery); it waits (<= 5 s) for the last messages to be acknowledged.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use ema_bag::BagReader;
use ema_msgs::std_types::Float64;
use ema_msgs::RosType;
use ema_ros::names::NameResolver;
use ema_ros::node::node_options;
use ema_ros::{context, qos, RosArgs, RosError, RosNode, Shutdown};

use ema_ros::rustdds::{DataWriterStatus, StatusEvented as _};

use super::BagCmdError;
use ema_ros::raw::{self, RawCdr};

/// The player's node name (before `__node` remaps).
pub const PLAYER_NODE: &str = "ema_twin_player";

/// The topics played by default (those of them the bag has).
pub fn default_topics() -> [&'static str; 2] {
    ema_msgs::topics::COMMANDS.map(|t| t.root_name)
}

/// Options of `play`.
#[derive(Debug, Clone, clap::Args)]
pub struct PlayArgs {
    /// The bag (directory, its `metadata.yaml`, or the `.mcap` file).
    #[arg(value_name = "BAG")]
    pub bag: PathBuf,
    /// Playback rate: 2 plays twice as fast.
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub rate: f64,
    /// Topics to play (recorded names); default /ema/flap_cmd, /ema/load_cmd.
    #[arg(long, num_args = 1.., value_name = "TOPIC")]
    pub topics: Vec<String>,
    /// Wait until each topic has this many matched subscribers.
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub wait_subscribers: usize,
    /// Give up waiting for subscribers after this long [s].
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    pub wait_timeout: f64,
    /// Pause after the publishers are up, before the first message [s].
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    pub delay: f64,
    /// Validate the bag and print what would be played; publish nothing.
    #[arg(long)]
    pub check: bool,
    /// `--ros-args ...` (namespace, remaps, node name).
    #[arg(
        value_name = "ROS_ARGS",
        trailing_var_arg = true,
        allow_hyphen_values = true
    )]
    pub ros_args: Vec<String>,
}

/// A validated message to publish.
#[derive(Debug, Clone)]
pub struct PlayMessage {
    /// Index into the played topics.
    pub topic: usize,
    /// Offset from the first played message [ns of bag time].
    pub offset_ns: u64,
    /// CDR bytes with header.
    pub data: Vec<u8>,
}

/// A played topic.
#[derive(Debug, Clone)]
pub struct PlayTopic {
    /// Recorded name.
    pub name: String,
    /// ROS type.
    pub type_name: String,
    /// Messages.
    pub count: u64,
}

/// Reads and validates the selected topics of `bag` completely.
pub fn load(
    bag: &std::path::Path,
    requested: &[String],
) -> Result<(Vec<PlayTopic>, Vec<PlayMessage>), BagCmdError> {
    let reader = BagReader::open(bag)?;
    let invalid = |reason: String| BagCmdError::Invalid {
        path: bag.to_path_buf(),
        reason,
    };
    let names: Vec<String> = if requested.is_empty() {
        default_topics()
            .into_iter()
            .filter(|t| reader.topic(t).is_some())
            .map(str::to_owned)
            .collect()
    } else {
        requested.to_vec()
    };
    if names.is_empty() {
        let have: Vec<&str> = reader.topics().iter().map(|t| t.name.as_str()).collect();
        return Err(invalid(format!(
            "has neither /ema/flap_cmd nor /ema/load_cmd (topics: {have:?}); name others with \
             --topics"
        )));
    }
    let mut topics = Vec::new();
    for n in &names {
        let t = reader.topic(n).ok_or_else(|| {
            invalid(format!(
                "has no topic {n:?} (topics: {:?})",
                reader.topics().iter().map(|t| &t.name).collect::<Vec<_>>()
            ))
        })?;
        topics.push(PlayTopic {
            name: t.name.clone(),
            type_name: t.type_name.clone(),
            count: 0,
        });
    }
    let mut messages = Vec::new();
    let mut t0 = None;
    for m in reader.messages_on(&names)? {
        let m = m?;
        let i = topics
            .iter()
            .position(|t| *t.name == *m.topic)
            .ok_or_else(|| invalid(format!("unexpected topic {}", m.topic)))?;
        let where_ = || format!("message {} on {}", topics[i].count + 1, m.topic);
        match raw::check(&m.data) {
            Ok(true) => {}
            Ok(false) => {
                return Err(invalid(format!(
                    "{}: big-endian CDR is not supported by the player",
                    where_()
                )))
            }
            Err(e) => return Err(invalid(format!("{}: {e}", where_()))),
        }
        if topics[i].type_name == Float64::TYPE_NAME {
            let v = ema_ros::cdr::float64_from_cdr(&m.data)
                .map_err(|e| invalid(format!("{}: {e}", where_())))?;
            if !v.is_finite() {
                return Err(invalid(format!("{}: value {v} is not finite", where_())));
            }
        }
        let t0 = *t0.get_or_insert(m.log_time_ns);
        topics[i].count += 1;
        messages.push(PlayMessage {
            topic: i,
            offset_ns: m.log_time_ns.saturating_sub(t0),
            data: m.data,
        });
    }
    if messages.is_empty() {
        return Err(invalid(format!("has no messages on {names:?}")));
    }
    Ok((topics, messages))
}

/// The name a recorded topic is published under.
fn published_name(names: &NameResolver, recorded: &str) -> Result<String, RosError> {
    let remapped = names.resolve(recorded)?;
    if remapped != recorded || names.namespace() == "/" {
        return Ok(remapped);
    }
    Ok(names.resolve(recorded.trim_start_matches('/'))?)
}

/// Waits until every writer has `--wait-subscribers` matched readers;
/// refuses after `--wait-timeout` or on a stop request.
fn wait_for_subscribers(
    a: &PlayArgs,
    shutdown: &Shutdown,
    writers: &[raw::RawWriter],
    targets: &[String],
) -> Result<(), BagCmdError> {
    let deadline = Instant::now() + Duration::from_secs_f64(a.wait_timeout);
    let mut matched = vec![0i32; writers.len()];
    loop {
        for (w, m) in writers.iter().zip(matched.iter_mut()) {
            while let Some(status) = w.try_recv_status() {
                if let DataWriterStatus::PublicationMatched { current, .. } = status {
                    *m = current.count();
                }
            }
        }
        let lacking: Vec<&String> = matched
            .iter()
            .zip(targets)
            .filter(|(m, _)| (**m as i64) < a.wait_subscribers as i64)
            .map(|(_, t)| t)
            .collect();
        if lacking.is_empty() {
            return Ok(());
        }
        if Instant::now() >= deadline || shutdown.is_requested() {
            return Err(BagCmdError::Usage(format!(
                "fewer than {} subscriber(s) matched on {lacking:?} within {} s",
                a.wait_subscribers, a.wait_timeout
            )));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Publishes `messages` at their recorded offsets divided by `rate`, from
/// now, until done or a stop request. Returns the count sent per topic and
/// the failed writes.
fn publish_on_time(
    writers: &[raw::RawWriter],
    messages: Vec<PlayMessage>,
    rate: f64,
    shutdown: &Shutdown,
) -> (Vec<u64>, u64) {
    let start = Instant::now();
    let mut sent = vec![0u64; writers.len()];
    let mut failed = 0u64;
    for m in messages {
        let due = start + Duration::from_secs_f64(m.offset_ns as f64 * 1e-9 / rate);
        let now = Instant::now();
        if due > now && shutdown.wait_timeout(due - now) {
            break;
        }
        if shutdown.is_requested() {
            break;
        }
        match writers[m.topic].write(RawCdr(m.data), None) {
            Ok(()) => sent[m.topic] += 1,
            Err(_) => failed += 1,
        }
    }
    (sent, failed)
}

/// Refuses a `--rate` outside (0, 1e6] and a `--delay` or `--wait-timeout`
/// outside [0, 3600] s.
fn check_numbers(a: &PlayArgs) -> Result<(), BagCmdError> {
    if !(a.rate.is_finite() && a.rate > 0.0 && a.rate <= 1e6) {
        return Err(BagCmdError::Usage(format!(
            "--rate {} must be a number in (0, 1e6]",
            a.rate
        )));
    }
    for (name, v) in [("--delay", a.delay), ("--wait-timeout", a.wait_timeout)] {
        if !(v.is_finite() && (0.0..=3600.0).contains(&v)) {
            return Err(BagCmdError::Usage(format!(
                "{name} {v} must be in [0, 3600] s"
            )));
        }
    }
    Ok(())
}

/// Reliable delivery of the last messages: waits (≤ 5 s per writer) until
/// every matched subscriber acknowledged them, then lingers 300 ms so a late
/// repair can go out before the writers are dropped. Returns how many
/// writers were not acknowledged in time.
fn await_acknowledgments(writers: &[raw::RawWriter]) -> usize {
    let unacked = writers
        .iter()
        .filter(|w| !matches!(w.wait_for_acknowledgments(Duration::from_secs(5)), Ok(true)))
        .count();
    std::thread::sleep(Duration::from_millis(300));
    unacked
}

/// Runs `play`.
pub fn run(a: &PlayArgs) -> Result<(), BagCmdError> {
    check_numbers(a)?;
    let (ros_args, rest) = RosArgs::parse(a.ros_args.iter().cloned()).map_err(RosError::from)?;
    if let Some(first) = rest.first() {
        return Err(BagCmdError::Usage(format!(
            "unexpected argument {first:?} (ROS arguments go after --ros-args)"
        )));
    }
    let names = NameResolver::new(PLAYER_NODE, "/", &ros_args).map_err(RosError::from)?;
    let (topics, messages) = load(&a.bag, &a.topics)?;
    let targets: Vec<String> = topics
        .iter()
        .map(|t| published_name(&names, &t.name))
        .collect::<Result<_, _>>()?;
    let duration = messages.last().map(|m| m.offset_ns).unwrap_or(0) as f64 * 1e-9;
    let plan: Vec<String> = topics
        .iter()
        .zip(&targets)
        .map(|(t, to)| format!("{} -> {to} [{}] x{}", t.name, t.type_name, t.count))
        .collect();
    if a.check {
        println!(
            "ema_twin play: {} valid: {} messages over {duration:.3} s: {}",
            a.bag.display(),
            messages.len(),
            plan.join(", ")
        );
        return Ok(());
    }
    let shutdown = Shutdown::install()?;
    let context = context::make_context()?;
    let mut ros = RosNode::new(&context, names, node_options(&[]))?;
    // Keep-last deep enough for the whole bag (up to 10 000): a reliable subscriber
    // that falls behind is repaired instead of missing overwritten samples.
    let depth = messages.len().clamp(qos::DEFAULT_DEPTH, 10_000);
    let q = qos::reliable(depth);
    let mut writers = Vec::new();
    for (t, to) in topics.iter().zip(&targets) {
        writers.push(
            raw::writer(&context, ros.node_mut(), to, &t.type_name, &q).map_err(|reason| {
                BagCmdError::Topic {
                    topic: to.clone(),
                    reason: reason.to_string(),
                }
            })?,
        );
    }
    if a.wait_subscribers > 0 {
        wait_for_subscribers(a, &shutdown, &writers, &targets)?;
    }
    if a.delay > 0.0 && shutdown.wait_timeout(Duration::from_secs_f64(a.delay)) {
        return Ok(());
    }
    println!(
        "ema_twin play: playing {} messages over {:.3} s at rate {}: {}",
        messages.len(),
        duration / a.rate,
        a.rate,
        plan.join(", ")
    );
    let _ = std::io::Write::flush(&mut std::io::stdout());
    let (sent, failed) = publish_on_time(&writers, messages, a.rate, &shutdown);
    let unacked = await_acknowledgments(&writers);
    drop(writers);
    drop(ros);
    drop(context);
    let counts: Vec<String> = targets
        .iter()
        .zip(&sent)
        .map(|(t, n)| format!("{t}: {n}"))
        .collect();
    if unacked > 0 {
        eprintln!(
            "ema_twin play: warning: {unacked} topic(s) not acknowledged by every subscriber \
             within 5 s"
        );
    }
    eprintln!(
        "ema_twin play: published {} ({failed} failed){}",
        counts.join(", "),
        if shutdown.is_requested() {
            "; stopped by a signal"
        } else {
            ""
        }
    );
    if failed > 0 {
        return Err(BagCmdError::Io(format!("{failed} publishes failed")));
    }
    Ok(())
}
