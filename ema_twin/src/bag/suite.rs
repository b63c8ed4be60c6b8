//! The suite's topics as the recorder and player know them: name (relative
//! to the node's namespace, except `/clock`), type, QoS, and the rosbag2
//! topic description (schema with dependencies, RIHS01 hash, offered QoS)
//! from the `ema_msgs` registry.

use ema_bag::{QosProfile as BagQos, TopicInfo};

pub use ema_msgs::topics::Topic as SuiteTopic;

/// Every topic of the suite, in recording order (docs/interface.md): the
/// twin's, `/clock`, then the monitor node's (`~/monitor_flags` of a node
/// named `ema_monitor`; a monitor run under another name is recorded by
/// naming its topic). The table is `ema_msgs::topics`.
pub const SUITE_TOPICS: [SuiteTopic; 9] = ema_msgs::topics::RECORDED;

/// The monitor node's flags topic, relative: `~/monitor_flags` of a node
/// named `ema_monitor` in the recorder's namespace.
pub const MONITOR_FLAGS: &str = ema_msgs::topics::MONITOR_NODE_FLAGS_RECORDED.name;

/// The QoS the suite's publishers offer: reliable, volatile, keep-last 10.
pub fn offered_qos() -> BagQos {
    BagQos::reliable(ema_ros::qos::DEFAULT_DEPTH as u32)
}

/// The rosbag2 description of topic `name` (fully qualified) of type
/// `type_name`: its full `ros2msg` definition and RIHS01 hash from the
/// `ema_msgs` registry.
pub fn topic_info(name: &str, type_name: &str, qos: BagQos) -> Result<TopicInfo, String> {
    let schema_text = ema_msgs::registry::ros2msg_schema(type_name).map_err(|e| e.to_string())?;
    let type_hash = ema_msgs::registry::type_hash(type_name).map_err(|e| e.to_string())?;
    Ok(TopicInfo {
        name: name.to_owned(),
        type_name: type_name.to_owned(),
        schema_text,
        type_hash,
        qos,
    })
}

/// The ROS type name of a DDS type name `pkg::msg::dds_::Type_`.
pub fn ros_type_of_dds(dds: &str) -> Option<String> {
    let (pkg, rest) = dds.split_once("::msg::dds_::")?;
    let base = rest.strip_suffix('_')?;
    (!pkg.is_empty() && !base.is_empty()).then(|| format!("{pkg}/msg/{base}"))
}

/// Serialises `m` as little-endian CDR with its encapsulation header, the
/// bytes a ROS 2 publisher puts on the wire and rosbag2 stores.
pub fn to_cdr<M: serde::Serialize>(m: &M) -> Result<Vec<u8>, String> {
    let body = rustdds::cdr_encoding::to_vec::<M, byteorder::LittleEndian>(m)
        .map_err(|e| e.to_string())?;
    let mut v = Vec::with_capacity(4 + body.len());
    v.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    v.extend_from_slice(&body);
    Ok(v)
}

/// Deserialises a message of type `M` from CDR bytes with their
/// encapsulation header (little or big endian, as the header says).
pub fn from_cdr<M: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<M, String> {
    let little = super::raw::check(bytes).map_err(|e| e.to_string())?;
    let body = &bytes[4..];
    let decoded = if little {
        rustdds::cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body)
    } else {
        rustdds::cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body)
    };
    decoded.map(|(m, _)| m).map_err(|e| e.to_string())
}

/// Reads a `std_msgs/msg/Float64` from CDR bytes (with header); the exact
/// size is checked (header + 8 bytes; trailing alignment padding allowed).
pub fn float64_from_cdr(bytes: &[u8]) -> Result<f64, String> {
    let little = super::raw::check(bytes).map_err(|e| e.to_string())?;
    if bytes.len() < 12 || bytes.len() > 16 {
        return Err(format!(
            "{} bytes is not a std_msgs/msg/Float64 (4-byte header + 8-byte float64)",
            bytes.len()
        ));
    }
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[4..12]);
    Ok(if little {
        f64::from_le_bytes(b)
    } else {
        f64::from_be_bytes(b)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_msgs::std_types::Float64;

    #[test]
    fn every_suite_type_has_a_schema_and_hash() {
        for t in SUITE_TOPICS {
            let info = topic_info("/x", t.type_name, offered_qos()).unwrap();
            assert!(info.type_hash.starts_with("RIHS01_"), "{}", t.type_name);
            assert!(!info.schema_text.is_empty());
        }
        assert!(topic_info("/x", "nope_msgs/msg/Nothing", offered_qos()).is_err());
    }

    #[test]
    fn the_monitor_nodes_flags_are_a_suite_topic() {
        let t = SUITE_TOPICS
            .iter()
            .find(|t| t.name == MONITOR_FLAGS)
            .expect("the monitor's flags topic");
        assert_eq!(t.type_name, "ema_msgs/msg/MonitorFlags");
        // the twin's own flags stay in as well
        assert!(SUITE_TOPICS.iter().any(|t| t.name == "ema/monitor_flags"));
    }

    #[test]
    fn float64_round_trips_through_cdr() {
        let b = to_cdr(&Float64 { data: -0.125 }).unwrap();
        assert_eq!(b.len(), 12);
        assert_eq!(float64_from_cdr(&b).unwrap(), -0.125);
        assert!(float64_from_cdr(&b[..10]).is_err());
        assert_eq!(
            ros_type_of_dds("sensor_msgs::msg::dds_::JointState_").as_deref(),
            Some("sensor_msgs/msg/JointState")
        );
        assert_eq!(ros_type_of_dds("Foo"), None);
    }
}
