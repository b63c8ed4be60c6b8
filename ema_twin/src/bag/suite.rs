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
pub fn topic_info(
    name: &str,
    type_name: &str,
    qos: BagQos,
) -> Result<TopicInfo, ema_msgs::registry::RegistryError> {
    let schema_text = ema_msgs::registry::ros2msg_schema(type_name)?;
    let type_hash = ema_msgs::registry::type_hash(type_name)?;
    Ok(TopicInfo {
        name: name.to_owned(),
        type_name: type_name.to_owned(),
        schema_text,
        type_hash,
        qos,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
