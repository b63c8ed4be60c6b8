//! Serialized messages as they travel: DDS readers and writers of raw CDR
//! bytes, so the recorder stores exactly what the publisher sent and the
//! player sends exactly what the bag holds (no re-serialisation, any type).
//!
//! A [`RawCdr`] is the serialized message *with* its 4-byte encapsulation
//! header (`00 01 00 00` for little-endian CDR), the form rosbag2 stores.
//! RustDDS hands a reader the payload after the header plus its
//! representation identifier; [`RawCdrAdapter`] puts the header back (the
//! two option bytes, unused by classic CDR, are written as zero). Writing
//! strips it again and passes the identifier on.
//!
//! These entities are made directly on the context's DDS participant, so
//! they match any ROS 2 peer but are not listed under the node's name in
//! the ROS graph (`ros_discovery_info`), which `ros2-client` only offers for
//! its typed entities. Like the nodes' endpoints they announce their type's
//! RIHS01 hash in USER_DATA (`typehash=RIHS01_…;`) where the `ema_msgs`
//! registry knows the type.

use ros2_client::{Context, MessageTypeName, Name, Node, QosProfile};
use rustdds::no_key::{DataWriter, DeserializerAdapter, SerializerAdapter, SimpleDataReader};
use rustdds::{QosPolicies, RepresentationIdentifier};

/// A serialized CDR message including its encapsulation header.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawCdr(pub Vec<u8>);

/// Why raw bytes are not a CDR message.
#[derive(Debug, thiserror::Error)]
pub enum RawError {
    /// Shorter than the header.
    #[error("a serialized message has at least a 4-byte CDR header, got {0} bytes")]
    Short(usize),
    /// Not plain CDR.
    #[error("encapsulation {0:02x?} is not CDR_BE (00 00) or CDR_LE (00 01)")]
    Encoding([u8; 2]),
}

/// Why a raw reader or writer cannot be made.
#[derive(Debug, thiserror::Error)]
pub enum RawEntityError {
    /// The type name is not `pkg/msg/Type`.
    #[error("type {0:?} is not pkg/msg/Type")]
    TypeName(String),
    /// The topic name is not a ROS name.
    #[error("topic name {name:?}: {reason}")]
    TopicName {
        /// The name.
        name: String,
        /// What `ros2-client` said.
        reason: String,
    },
    /// DDS refused an entity.
    #[error("{entity} for {name} [{type_name}]: {reason}")]
    Dds {
        /// Which entity: topic, subscriber, reader, publisher, writer.
        entity: &'static str,
        /// The topic.
        name: String,
        /// Its type.
        type_name: String,
        /// What RustDDS said.
        reason: String,
    },
}

const CDR_LE: [u8; 2] = [0x00, 0x01];
const CDR_BE: [u8; 2] = [0x00, 0x00];

/// The adapter between RustDDS and [`RawCdr`].
pub struct RawCdrAdapter;

impl DeserializerAdapter<RawCdr> for RawCdrAdapter {
    type Error = RawError;
    type Decoded = RawCdr;

    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }

    fn transform_decoded(decoded: RawCdr) -> RawCdr {
        decoded
    }
}

impl rustdds::no_key::DefaultDecoder<RawCdr> for RawCdrAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

/// Copies the payload behind a rebuilt encapsulation header.
#[derive(Debug, Clone, Copy)]
pub struct RawDecoder;

impl<'de> rustdds::no_key::Decode<'de, RawCdr> for RawDecoder {
    type Error = RawError;

    fn decode_bytes(
        self,
        input_bytes: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> Result<RawCdr, RawError> {
        let mut v = Vec::with_capacity(4 + input_bytes.len());
        v.extend_from_slice(&encoding.to_bytes());
        v.extend_from_slice(&[0, 0]);
        v.extend_from_slice(input_bytes);
        Ok(RawCdr(v))
    }
}

impl SerializerAdapter<RawCdr> for RawCdrAdapter {
    type Error = RawError;

    fn output_encoding() -> RepresentationIdentifier {
        // Only used for the writer's announced default; each sample keeps its own.
        RepresentationIdentifier::CDR_LE
    }

    fn to_bytes(value: &RawCdr) -> Result<rustdds::bytes::Bytes, RawError> {
        check(&value.0)?;
        Ok(rustdds::bytes::Bytes::copy_from_slice(&value.0[4..]))
    }
}

/// Checks that `bytes` start with a plain CDR header; returns whether it is
/// little-endian.
pub fn check(bytes: &[u8]) -> Result<bool, RawError> {
    if bytes.len() < 4 {
        return Err(RawError::Short(bytes.len()));
    }
    match [bytes[0], bytes[1]] {
        CDR_LE => Ok(true),
        CDR_BE => Ok(false),
        other => Err(RawError::Encoding(other)),
    }
}

/// A raw reader of one topic.
pub type RawReader = SimpleDataReader<RawCdr, RawCdrAdapter>;
/// A raw writer of one topic.
pub type RawWriter = DataWriter<RawCdr, RawCdrAdapter>;

/// The DDS topic of ROS topic `name` (fully qualified) and type `pkg/msg/Type`.
fn dds_topic(
    node: &Node,
    name: &str,
    type_name: &str,
    qos: &QosProfile,
) -> Result<rustdds::Topic, RawEntityError> {
    let mut parts = type_name.split('/');
    let (pkg, base) = match (parts.next(), parts.next(), parts.next(), parts.next()) {
        (Some(p), Some("msg"), Some(b), None) => (p, b),
        _ => return Err(RawEntityError::TypeName(type_name.to_owned())),
    };
    let ros_name = Name::parse(name).map_err(|e| RawEntityError::TopicName {
        name: name.to_owned(),
        reason: e.to_string(),
    })?;
    // The RIHS01 hash, announced in discovery as the nodes' endpoints do,
    // where the `ema_msgs` registry knows the type (its own and the std
    // types of the suite); other types go without, as before.
    let ros_type = crate::node::message_type_name_of(type_name)
        .unwrap_or_else(|_| MessageTypeName::new(pkg, base));
    node.create_topic(&ros_name, ros_type, qos)
        .map_err(|e| dds_error("topic", name, type_name, e))
}

fn dds_error(
    entity: &'static str,
    name: &str,
    type_name: &str,
    e: impl std::fmt::Display,
) -> RawEntityError {
    RawEntityError::Dds {
        entity,
        name: name.to_owned(),
        type_name: type_name.to_owned(),
        reason: e.to_string(),
    }
}

/// A raw reader of `name` (of type `type_name`) with `qos`.
pub fn reader(
    context: &Context,
    node: &Node,
    name: &str,
    type_name: &str,
    qos: &QosProfile,
) -> Result<RawReader, RawEntityError> {
    let topic = dds_topic(node, name, type_name, qos)?;
    let policies = QosPolicies::from(qos);
    let sub = context
        .domain_participant()
        .create_subscriber(&policies)
        .map_err(|e| dds_error("subscriber", name, type_name, e))?;
    sub.create_simple_datareader_no_key::<RawCdr, RawCdrAdapter>(&topic, Some(policies))
        .map_err(|e| dds_error("reader", name, type_name, e))
}

/// A raw writer of `name` (of type `type_name`) with `qos`.
pub fn writer(
    context: &Context,
    node: &Node,
    name: &str,
    type_name: &str,
    qos: &QosProfile,
) -> Result<RawWriter, RawEntityError> {
    let topic = dds_topic(node, name, type_name, qos)?;
    let policies = QosPolicies::from(qos);
    let publisher = context
        .domain_participant()
        .create_publisher(&policies)
        .map_err(|e| dds_error("publisher", name, type_name, e))?;
    publisher
        .create_datawriter_no_key::<RawCdr, RawCdrAdapter>(&topic, Some(policies))
        .map_err(|e| dds_error("writer", name, type_name, e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rustdds::no_key::Decode as _;

    #[test]
    fn header_is_rebuilt_and_stripped() {
        let raw = RawDecoder
            .decode_bytes(&[1, 2, 3, 4], RepresentationIdentifier::CDR_LE)
            .unwrap();
        assert_eq!(raw.0, [0, 1, 0, 0, 1, 2, 3, 4]);
        let bytes = RawCdrAdapter::to_bytes(&raw).unwrap();
        assert_eq!(&bytes[..], [1, 2, 3, 4]);
        assert!(check(&[0, 1]).is_err());
        assert!(matches!(check(&[0, 2, 0, 0]), Err(RawError::Encoding(_))));
        assert!(!check(&[0, 0, 0, 0]).unwrap());
    }
}
