//! Reads a rosbag2 MCAP bag with `ema_bag` and prints what it read as JSON: topics
//! (type, schema, QoS, type hash, count), every message (times, sequence, CDR bytes
//! as hex, and the decoded value for std_msgs/msg/Float64 and
//! sensor_msgs/msg/JointState) and, in recover mode, the recovery report.
//!
//! ```text
//! bag_dump PATH [--recover] [--topic NAME]...
//! ```
//!
//! On an error it prints `bag_dump: <error>` to stderr and exits with status 2.

mod support;

use std::io::Write;
use std::process::ExitCode;

use ema_bag::{BagError, BagReader};
use serde_json::{json, Value};

fn decode(type_name: &str, cdr: &[u8]) -> Value {
    match type_name {
        "std_msgs/msg/Float64" => match support::decode_float64(cdr) {
            Ok(v) => json!({"data": v}),
            Err(e) => json!({"decode_error": e}),
        },
        "sensor_msgs/msg/JointState" => match support::decode_joint_state(cdr) {
            Ok(m) => json!({"stamp_sec": m.stamp_sec, "stamp_nanosec": m.stamp_nanosec,
                "frame_id": m.frame_id, "name": m.name, "position": m.position,
                "velocity": m.velocity, "effort": m.effort}),
            Err(e) => json!({"decode_error": e}),
        },
        _ => Value::Null,
    }
}

fn run() -> Result<Value, String> {
    let mut path = None;
    let mut recover = false;
    let mut topics: Vec<String> = Vec::new();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--recover" => recover = true,
            "--topic" => topics.push(it.next().ok_or("--topic needs a value")?),
            s if s.starts_with("--") => return Err(format!("unknown option {s}")),
            s => path = Some(s.to_string()),
        }
    }
    let path = path.ok_or("usage: bag_dump PATH [--recover] [--topic NAME]...")?;
    let err = |e: BagError| e.to_string();
    let reader = if recover {
        BagReader::recover(&path).map_err(err)?
    } else {
        BagReader::open(&path).map_err(err)?
    };
    let messages = if topics.is_empty() {
        reader.messages()
    } else {
        reader.messages_on(&topics).map_err(err)?
    };
    let mut out_msgs = Vec::new();
    for m in messages {
        let m = m.map_err(err)?;
        let type_name = reader
            .topic(&m.topic)
            .map(|t| t.type_name.as_str())
            .unwrap_or("");
        out_msgs.push(json!({"topic": &*m.topic, "log_time": m.log_time_ns,
            "publish_time": m.publish_time_ns, "sequence": m.sequence,
            "cdr_hex": support::hex(&m.data), "value": decode(type_name, &m.data)}));
    }
    let topics: Vec<Value> = reader
        .topics()
        .iter()
        .map(|t| {
            let qos: Vec<Value> = t
                .qos_profiles()
                .unwrap_or_default()
                .iter()
                .map(|q| {
                    json!({"history": q.history.as_str(), "depth": q.depth,
                    "reliability": q.reliability.as_str(), "durability": q.durability.as_str()})
                })
                .collect();
            json!({"name": t.name, "type": t.type_name, "schema_encoding": t.schema_encoding,
                "schema_text": t.schema_text, "offered_qos_profiles": t.offered_qos_profiles,
                "qos": qos, "type_hash": t.type_hash, "message_count": t.message_count})
        })
        .collect();
    let recovery = reader.recovery().map(|r| {
        let files: Vec<Value> = r
            .files
            .iter()
            .map(|f| {
                json!({"path": f.path, "file_len": f.file_len, "finished": f.finished,
                "valid_until": f.valid_until, "tail_bytes": f.tail_bytes, "tail": f.tail,
                "complete_chunks": f.complete_chunks, "messages": f.messages,
                "corrupt_chunks": f.corrupt_chunks.len(), "orphan_messages": f.orphan_messages})
            })
            .collect();
        json!({"messages": r.messages(), "tail_bytes": r.tail_bytes(), "files": files})
    });
    Ok(json!({"library": reader.library(), "files": reader.files(),
        "message_count": reader.message_count(), "start_ns": reader.start_time_ns(),
        "end_ns": reader.end_time_ns(), "topics": topics, "messages": out_msgs,
        "recovery": recovery}))
}

fn main() -> ExitCode {
    match run() {
        Ok(v) => {
            let _ = writeln!(std::io::stdout(), "{v}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("bag_dump: {e}");
            ExitCode::from(2)
        }
    }
}
