//! `ema_twin record -o DIR [TOPIC ...] [--ros-args ...]`: records topics into
//! a rosbag2 bag directory (MCAP, [`ema_bag::BagWriter`]), like
//! `ros2 bag record -o DIR`.
//!
//! * Topics: the suite's by default ([`super::suite::SUITE_TOPICS`], `/clock`
//!   and the monitor node's `ema_monitor/monitor_flags` included: each enters
//!   the bag only if something publishes it); or the
//!   named ones. Names resolve like the nodes' (`-r __ns:=/NS` moves the
//!   relative suite names, `-r from:=to` remaps); a name that is not a suite
//!   topic takes its type from DDS discovery (waiting up to
//!   `--discovery-timeout`), which must be a type of the `ema_msgs` registry.
//! * Each message is stored as the raw CDR bytes received ([`ema_ros::raw`]),
//!   log time = wall-clock receive time, publish time = the writer's source
//!   timestamp. A topic enters the bag with its first message.
//! * Stdout: `ema_twin record: recording N topic(s) to DIR ...` once the
//!   readers exist, then `ema_twin record: TOPIC matched N publisher(s)` each
//!   time a publisher is matched (its messages are recorded from then on).
//! * One thread per role: the main thread polls the DDS readers every
//!   `--poll-ms` (10 ms) and hands each batch over an unbounded channel to the
//!   writer thread, which closes a chunk after at most 1 s of log time (or
//!   when it was idle that long). Log time is RustDDS's receive instant.
//! * SIGINT / SIGTERM: the readers are drained of what DDS already received,
//!   the bag is finished (summary, indexes, `metadata.yaml`). After SIGKILL a
//!   linear reader ([`ema_bag::BagReader::recover`]) gets every complete
//!   chunk: at most the last ~1 s of messages (the open chunk, plus what is
//!   still queued to the writer thread) is lost.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ema_bag::{BagWriter, WriterOptions};
use ema_ros::names::NameResolver;
use ema_ros::node::node_options;
use ema_ros::ros2_client::QosProfile;
use ema_ros::rustdds::{DataReaderStatus, StatusEvented as _};
use ema_ros::{context, qos, RosArgs, RosError, RosNode, Shutdown};

use super::suite::{self, SUITE_TOPICS};
use super::BagCmdError;
use ema_ros::raw;

/// The recorder's node name (before `__node` remaps).
pub const RECORDER_NODE: &str = "ema_twin_recorder";

/// Options of `record`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordArgs {
    /// Output bag directory (must not exist).
    #[arg(short = 'o', long = "output", value_name = "DIR")]
    pub output: PathBuf,
    /// Reader history depth per topic (reliable; large enough to ride out a
    /// stall of the writer thread at 1 kHz).
    #[arg(long, default_value_t = 1000, value_name = "N")]
    pub depth: usize,
    /// Polling period of the readers [ms] (each poll takes every message DDS has
    /// received; log times are DDS's receive instants, not the poll time).
    #[arg(long, default_value_t = 10.0, value_name = "MS")]
    pub poll_ms: f64,
    /// Stop by itself after this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// How long to wait for a non-suite topic to be discovered [s].
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    pub discovery_timeout: f64,
    /// Store chunks uncompressed (rosbag2's default); default zstd.
    #[arg(long)]
    pub no_compression: bool,
    /// Print one JSON line of statistics (counts, CPU use) at the end.
    #[arg(long)]
    pub stats: bool,
    /// Topics to record (default: the suite's), then `--ros-args ...`.
    #[arg(
        value_name = "TOPIC",
        trailing_var_arg = true,
        allow_hyphen_values = true
    )]
    pub args: Vec<String>,
}

/// A resolved topic to record.
#[derive(Debug, Clone)]
struct Wanted {
    name: String,
    type_name: String,
    best_effort: bool,
}

/// One received message.
struct Received {
    topic: usize,
    log_ns: u64,
    publish_ns: u64,
    data: Vec<u8>,
}

fn wall_ns() -> u64 {
    ema_ros::wall_clock::wall_ns().max(0) as u64
}

fn dds_ns(t: ema_ros::rustdds::Timestamp) -> u64 {
    let ticks = t.to_ticks();
    (ticks >> 32) * 1_000_000_000 + (((ticks & 0xffff_ffff) * 1_000_000_000) >> 32)
}

/// CPU time of this process [s] (user + system, from `/proc/self/stat`).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ is 100 on Linux
}

/// Runs `record`.
pub fn run(a: &RecordArgs) -> Result<(), BagCmdError> {
    let (ros_args, topics) = RosArgs::parse(a.args.iter().cloned()).map_err(RosError::from)?;
    check_options(a, &topics)?;
    let names = NameResolver::new(RECORDER_NODE, "/", &ros_args).map_err(RosError::from)?;
    let (mut wanted, unknown) = wanted_topics(&names, &topics)?;
    let opts = WriterOptions {
        compression: if a.no_compression {
            ema_bag::ChunkCompression::None
        } else {
            ema_bag::ChunkCompression::Zstd
        },
        ..WriterOptions::default()
    };
    // An existing output fails before any DDS entity exists; the bag itself is
    // created once every topic is known, so a refused topic leaves nothing behind.
    if a.output.exists() {
        return Err(ema_bag::BagError::AlreadyExists {
            path: a.output.clone(),
        }
        .into());
    }
    let shutdown = Shutdown::install()?;
    let context = context::make_context()?;
    let mut ros = RosNode::new(&context, names, node_options(&[]))?;
    if !unknown.is_empty() {
        wanted.extend(discover(&context, &unknown, a.discovery_timeout)?);
    }
    let writer = BagWriter::create(&a.output, opts)?;
    let (infos, readers) = open_readers(&context, &mut ros, &wanted, a.depth)?;
    let (tx, rx) = mpsc::channel::<Vec<Received>>();
    let writer_thread = std::thread::Builder::new()
        .name("bag_writer".into())
        .spawn(move || write_loop(writer, infos, rx))
        .map_err(|e| BagCmdError::Io(format!("cannot start the writer thread: {e}")))?;
    println!(
        "ema_twin record: recording {} topic(s) to {} on domain {}: {}",
        wanted.len(),
        a.output.display(),
        context.domain_id(),
        wanted
            .iter()
            .map(|w| w.name.as_str())
            .collect::<Vec<_>>()
            .join(" ")
    );
    let _ = std::io::Write::flush(&mut std::io::stdout());
    let started = Instant::now();
    let cpu0 = cpu_seconds();
    poll_readers(a, &shutdown, &readers, &wanted, started, &tx);
    drop(tx);
    let wall = started.elapsed().as_secs_f64();
    let cpu = match (cpu0, cpu_seconds()) {
        (Some(a0), Some(a1)) => Some(a1 - a0),
        _ => None,
    };
    let summary = writer_thread
        .join()
        .map_err(|_| BagCmdError::Io("the writer thread panicked".into()))??;
    drop(readers);
    drop(ros);
    drop(context);
    print_summary(&summary, a.stats.then_some((wall, cpu)));
    Ok(())
}

/// Refuses out-of-range options and options among the topics.
fn check_options(a: &RecordArgs, topics: &[String]) -> Result<(), BagCmdError> {
    if let Some(opt) = topics.iter().find(|t| t.starts_with('-')) {
        return Err(BagCmdError::Usage(format!(
            "unexpected option {opt:?} among the topics (options go before the topics, ROS \
             arguments after --ros-args)"
        )));
    }
    if a.depth == 0 || a.depth > 100_000 {
        return Err(BagCmdError::Usage(format!(
            "--depth {} must be in 1..=100000",
            a.depth
        )));
    }
    if !(a.poll_ms.is_finite() && (0.1..=500.0).contains(&a.poll_ms)) {
        return Err(BagCmdError::Usage(format!(
            "--poll-ms {} must be in [0.1, 500] ms",
            a.poll_ms
        )));
    }
    if let Some(d) = a.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(BagCmdError::Usage(format!("--duration {d} must be > 0 s")));
        }
    }
    Ok(())
}

/// The topics to record, resolved: the suite's (all of them when `topics`
/// is empty, else those named), and the names that are not suite topics
/// (their types are discovered).
fn wanted_topics(
    names: &NameResolver,
    topics: &[String],
) -> Result<(Vec<Wanted>, Vec<String>), BagCmdError> {
    let suite: Vec<(String, &suite::SuiteTopic)> = SUITE_TOPICS
        .iter()
        .map(|t| Ok((names.resolve(t.name)?, t)))
        .collect::<Result<_, ema_ros::names::NameError>>()
        .map_err(RosError::from)?;
    let mut wanted = Vec::new();
    let mut unknown = Vec::new();
    if topics.is_empty() {
        for (name, t) in &suite {
            wanted.push(Wanted {
                name: name.clone(),
                type_name: t.type_name.to_owned(),
                best_effort: t.best_effort_ok,
            });
        }
    } else {
        for t in topics {
            let name = names.resolve(t).map_err(RosError::from)?;
            if wanted.iter().any(|w: &Wanted| w.name == name) || unknown.contains(&name) {
                continue;
            }
            match suite.iter().find(|(n, _)| *n == name) {
                Some((_, s)) => wanted.push(Wanted {
                    name,
                    type_name: s.type_name.to_owned(),
                    best_effort: s.best_effort_ok,
                }),
                None => unknown.push(name),
            }
        }
    }
    Ok((wanted, unknown))
}

/// The bag's topic descriptions and one raw reader per wanted topic.
fn open_readers(
    context: &ema_ros::ros2_client::Context,
    ros: &mut RosNode,
    wanted: &[Wanted],
    depth: usize,
) -> Result<(Vec<ema_bag::TopicInfo>, Vec<raw::RawReader>), BagCmdError> {
    let mut infos = Vec::new();
    let mut readers = Vec::new();
    for w in wanted {
        let topic_error = |reason: &dyn std::fmt::Display| BagCmdError::Topic {
            topic: w.name.clone(),
            reason: reason.to_string(),
        };
        let info = suite::topic_info(&w.name, &w.type_name, suite::offered_qos())
            .map_err(|e| topic_error(&e))?;
        let q: QosProfile = if w.best_effort {
            qos::best_effort(depth)
        } else {
            qos::reliable(depth)
        };
        let r = raw::reader(context, ros.node_mut(), &w.name, &w.type_name, &q)
            .map_err(|e| topic_error(&e))?;
        infos.push(info);
        readers.push(r);
    }
    Ok((infos, readers))
}

/// Polls every reader each `--poll-ms` until the stop request or
/// `--duration`, sending each period's messages (in receive order) to the
/// writer thread. One wake-up per period takes all that DDS has received
/// (log time = RustDDS's receive instant, so polling does not blur it),
/// rather than one executor wake-up per message.
fn poll_readers(
    a: &RecordArgs,
    shutdown: &Shutdown,
    readers: &[raw::RawReader],
    wanted: &[Wanted],
    started: Instant,
    tx: &mpsc::Sender<Vec<Received>>,
) {
    let poll = Duration::from_secs_f64(a.poll_ms * 1e-3);
    let stop_at = a.duration.map(|d| started + Duration::from_secs_f64(d));
    loop {
        let stop = shutdown.wait_timeout(poll) || stop_at.is_some_and(|t| Instant::now() >= t);
        // After the stop request this drains what DDS already received: it goes in too.
        let mut batch = Vec::new();
        for (i, (r, w)) in readers.iter().zip(wanted).enumerate() {
            while let Some(status) = r.try_recv_status() {
                if let DataReaderStatus::SubscriptionMatched { current, .. } = status {
                    if current.count_change() > 0 {
                        println!(
                            "ema_twin record: {} matched {} publisher(s)",
                            w.name,
                            current.count()
                        );
                        let _ = std::io::Write::flush(&mut std::io::stdout());
                    }
                }
            }
            r.drain_read_notifications();
            while let Ok(Some(dcc)) = r.try_take_one() {
                batch.push(received(i, dcc));
            }
        }
        if !batch.is_empty() {
            batch.sort_by_key(|m| m.log_ns);
            if tx.send(batch).is_err() {
                break; // the writer thread stopped: its error is reported by the caller
            }
        }
        if stop {
            break;
        }
    }
}

/// Prints what was written (stderr) and, with `--stats` (`Some((wall [s],
/// cpu [s]))`), one JSON line of counts and CPU use (stdout).
fn print_summary(summary: &ema_bag::BagSummary, stats: Option<(f64, Option<f64>)>) {
    eprintln!(
        "ema_twin record: {} messages in {} chunks written to {}",
        summary.message_count,
        summary.chunk_count,
        summary.dir.display()
    );
    for (topic, n) in &summary.topics {
        eprintln!("  {topic}: {n}");
    }
    if let Some((wall, cpu)) = stats {
        let counts: BTreeMap<&str, u64> = summary
            .topics
            .iter()
            .map(|(t, n)| (t.as_str(), *n))
            .collect();
        let v = serde_json::json!({
            "messages": summary.message_count,
            "chunks": summary.chunk_count,
            "topics": counts,
            "wall_s": wall,
            "cpu_s": cpu,
            "cpu_fraction_of_one_core": cpu.map(|c| c / wall.max(1e-9)),
        });
        println!("{v}");
    }
}

fn received(
    topic: usize,
    dcc: ema_ros::rustdds::no_key::DeserializedCacheChange<raw::RawCdr>,
) -> Received {
    let log_ns = dds_ns(dcc.receive_instant);
    let publish_ns = dcc
        .write_options
        .source_timestamp()
        .map(dds_ns)
        .unwrap_or(log_ns);
    Received {
        topic,
        log_ns,
        publish_ns,
        data: dcc.sample.0,
    }
}

/// The writer thread: adds a topic with its first message, closes chunks
/// by time even when idle, finishes the bag when the channel closes.
fn write_loop(
    mut writer: BagWriter,
    infos: Vec<ema_bag::TopicInfo>,
    rx: mpsc::Receiver<Vec<Received>>,
) -> Result<ema_bag::BagSummary, BagCmdError> {
    let mut ids: Vec<Option<ema_bag::TopicId>> = vec![None; infos.len()];
    loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(batch) => {
                for m in batch {
                    let id = match ids[m.topic] {
                        Some(id) => id,
                        None => {
                            let id = writer.add_topic(infos[m.topic].clone())?;
                            ids[m.topic] = Some(id);
                            id
                        }
                    };
                    writer.write(id, m.log_ns, m.publish_ns, &m.data)?;
                }
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
        writer.flush_if_due(wall_ns())?;
    }
    Ok(writer.finish()?)
}

/// Types of non-suite topics from DDS discovery.
fn discover(
    context: &ema_ros::ros2_client::Context,
    names: &[String],
    timeout_s: f64,
) -> Result<Vec<Wanted>, BagCmdError> {
    let deadline = Instant::now() + Duration::from_secs_f64(timeout_s.clamp(0.0, 600.0));
    loop {
        let found = context.discovered_topics();
        let mut out = Vec::new();
        for name in names {
            if let Some(t) = found.iter().find(|t| t.name == *name) {
                let type_name = ema_ros::cdr::ros_type_of_dds(&t.type_name).ok_or_else(|| {
                    BagCmdError::Topic {
                        topic: name.clone(),
                        reason: format!("DDS type {:?} is not a ROS 2 message type", t.type_name),
                    }
                })?;
                if ema_msgs::registry::definition(&type_name).is_none() {
                    return Err(BagCmdError::Topic {
                        topic: name.clone(),
                        reason: format!(
                            "type {type_name} has no definition in the ema_msgs registry, so \
                             its schema cannot be written"
                        ),
                    });
                }
                out.push(Wanted {
                    name: name.clone(),
                    type_name,
                    best_effort: false,
                });
            }
        }
        if out.len() == names.len() {
            return Ok(out);
        }
        if Instant::now() >= deadline {
            let missing: Vec<&String> = names
                .iter()
                .filter(|n| !out.iter().any(|w| w.name == **n))
                .collect();
            return Err(BagCmdError::Topic {
                topic: missing.first().map(|s| s.to_string()).unwrap_or_default(),
                reason: format!(
                    "not a suite topic and not discovered within {timeout_s} s (missing: \
                     {missing:?}); start its publisher first or raise --discovery-timeout"
                ),
            });
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}
