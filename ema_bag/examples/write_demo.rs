//! Writes a demo bag: flap commands (std_msgs/msg/Float64 on /ema/flap_cmd) and joint
//! states (sensor_msgs/msg/JointState on /joint_states), interleaved, and prints what it
//! wrote as one line of JSON.
//!
//! ```text
//! write_demo OUT_DIR [--messages N] [--period-ns P] [--start-ns T]
//!                    [--compression zstd|none] [--stall-after K]
//! ```
//!
//! `--messages`: messages per topic (default 100); `--period-ns`: log-time step between
//! messages of one topic (default 10 ms); `--stall-after K`: after K messages, print the
//! JSON and then hang without finishing (so that a test can SIGKILL it).

mod support;

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use ema_bag::{BagWriter, ChunkCompression, QosProfile, TopicInfo, WriterOptions};
use serde_json::{json, Value};
use support::{encode_float64, encode_joint_state, JointState};

struct Args {
    out: PathBuf,
    messages: u64,
    period_ns: u64,
    start_ns: u64,
    compression: ChunkCompression,
    stall_after: Option<u64>,
}

fn parse_args() -> Result<Args, String> {
    let mut it = std::env::args().skip(1);
    let mut args = Args {
        out: PathBuf::new(),
        messages: 100,
        period_ns: 10_000_000,
        start_ns: 1_700_000_000_000_000_000,
        compression: ChunkCompression::Zstd,
        stall_after: None,
    };
    let mut out = None;
    while let Some(a) = it.next() {
        let mut value = |name: &str| it.next().ok_or(format!("{name} needs a value"));
        let num = |s: String| s.parse::<u64>().map_err(|e| format!("{s:?}: {e}"));
        match a.as_str() {
            "--messages" => args.messages = num(value("--messages")?)?,
            "--period-ns" => args.period_ns = num(value("--period-ns")?)?,
            "--start-ns" => args.start_ns = num(value("--start-ns")?)?,
            "--stall-after" => args.stall_after = Some(num(value("--stall-after")?)?),
            "--compression" => {
                args.compression = match value("--compression")?.as_str() {
                    "zstd" => ChunkCompression::Zstd,
                    "none" => ChunkCompression::None,
                    other => return Err(format!("unknown compression {other:?}")),
                }
            }
            s if s.starts_with("--") => return Err(format!("unknown option {s}")),
            s => out = Some(PathBuf::from(s)),
        }
    }
    args.out = out.ok_or("usage: write_demo OUT_DIR [options]")?;
    Ok(args)
}

fn run(args: Args) -> Result<(), String> {
    let opts = WriterOptions {
        compression: args.compression,
        ..WriterOptions::default()
    };
    let mut bag = BagWriter::create(&args.out, opts).map_err(|e| e.to_string())?;
    let flap = bag
        .add_topic(TopicInfo {
            name: "/ema/flap_cmd".into(),
            type_name: "std_msgs/msg/Float64".into(),
            schema_text: support::FLOAT64_SCHEMA.into(),
            type_hash: support::FLOAT64_HASH.into(),
            qos: QosProfile::reliable(10),
        })
        .map_err(|e| e.to_string())?;
    let joints = bag
        .add_topic(TopicInfo {
            name: "/joint_states".into(),
            type_name: "sensor_msgs/msg/JointState".into(),
            schema_text: support::JOINT_STATE_SCHEMA.into(),
            type_hash: support::JOINT_STATE_HASH.into(),
            qos: QosProfile::best_effort(5),
        })
        .map_err(|e| e.to_string())?;
    let mut written: Vec<Value> = Vec::new();
    for i in 0..args.messages {
        let t = args.start_ns + i * args.period_ns;
        let angle = 0.2 * (i as f64 * 0.05).sin();
        bag.write(flap, t, t - 1_000, &encode_float64(angle))
            .map_err(|e| e.to_string())?;
        written.push(json!({"topic": "/ema/flap_cmd", "log_time": t,
            "publish_time": t - 1_000, "value": {"data": angle}}));
        let js = JointState {
            stamp_sec: (t / 1_000_000_000) as i32,
            stamp_nanosec: (t % 1_000_000_000) as u32,
            frame_id: String::new(),
            name: vec!["ema_motor".into(), "ema_output".into()],
            position: vec![angle * 120.0, angle],
            velocity: vec![i as f64 * 0.5, i as f64 * 0.5 / 120.0],
            effort: vec![0.01 * i as f64, -1.5],
        };
        let tj = t + args.period_ns / 2;
        bag.write(joints, tj, tj - 2_000, &encode_joint_state(&js))
            .map_err(|e| e.to_string())?;
        written.push(json!({"topic": "/joint_states", "log_time": tj,
            "publish_time": tj - 2_000, "value": {
                "stamp_sec": js.stamp_sec, "stamp_nanosec": js.stamp_nanosec,
                "frame_id": js.frame_id, "name": js.name, "position": js.position,
                "velocity": js.velocity, "effort": js.effort}}));
        if args.stall_after.is_some_and(|k| written.len() as u64 >= k) {
            let _ = writeln!(
                std::io::stdout(),
                "{}",
                json!({"dir": args.out, "messages": written})
            );
            loop {
                std::thread::sleep(std::time::Duration::from_secs(3600));
            }
        }
    }
    let summary = bag.finish().map_err(|e| e.to_string())?;
    let _ = writeln!(
        std::io::stdout(),
        "{}",
        json!({"dir": args.out, "mcap": summary.mcap_path, "chunks": summary.chunk_count,
            "messages": written})
    );
    Ok(())
}

fn main() -> ExitCode {
    match parse_args().and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("write_demo: {e}");
            ExitCode::from(2)
        }
    }
}
