//! CDR as the suite's messages travel and rosbag2 stores them: serialising
//! an `ema_msgs` type with its 4-byte encapsulation header, deserialising
//! one (either byte order, as the header says), and the DDS ↔ ROS type
//! names.

use crate::raw::{check, RawError};

/// Why bytes are not the message asked for.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// No plain CDR encapsulation header.
    #[error(transparent)]
    Header(#[from] RawError),
    /// The message cannot be serialised.
    #[error("cannot serialise as CDR: {0}")]
    Encode(String),
    /// The bytes do not decode as the type.
    #[error("not a valid message of this type: {0}")]
    Decode(String),
    /// The wrong size for a `std_msgs/msg/Float64`.
    #[error("{0} bytes is not a std_msgs/msg/Float64 (4-byte header + 8-byte float64)")]
    Float64Size(usize),
}

/// Serialises `m` as little-endian CDR with its encapsulation header, the
/// bytes a ROS 2 publisher puts on the wire and rosbag2 stores.
pub fn to_cdr<M: serde::Serialize>(m: &M) -> Result<Vec<u8>, CdrError> {
    let body = rustdds::cdr_encoding::to_vec::<M, byteorder::LittleEndian>(m)
        .map_err(|e| CdrError::Encode(e.to_string()))?;
    let mut v = Vec::with_capacity(4 + body.len());
    v.extend_from_slice(&[0x00, 0x01, 0x00, 0x00]);
    v.extend_from_slice(&body);
    Ok(v)
}

/// Deserialises a message of type `M` from CDR bytes with their
/// encapsulation header (little or big endian, as the header says).
pub fn from_cdr<M: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<M, CdrError> {
    let little = check(bytes)?;
    let body = &bytes[4..];
    let decoded = if little {
        rustdds::cdr_encoding::from_bytes::<M, byteorder::LittleEndian>(body)
    } else {
        rustdds::cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body)
    };
    decoded
        .map(|(m, _)| m)
        .map_err(|e| CdrError::Decode(e.to_string()))
}

/// Reads a `std_msgs/msg/Float64` from CDR bytes (with header); the exact
/// size is checked (header + 8 bytes; trailing alignment padding allowed).
pub fn float64_from_cdr(bytes: &[u8]) -> Result<f64, CdrError> {
    let little = check(bytes)?;
    if bytes.len() < 12 || bytes.len() > 16 {
        return Err(CdrError::Float64Size(bytes.len()));
    }
    let mut b = [0u8; 8];
    b.copy_from_slice(&bytes[4..12]);
    Ok(if little {
        f64::from_le_bytes(b)
    } else {
        f64::from_be_bytes(b)
    })
}

/// The ROS type name of a DDS type name `pkg::msg::dds_::Type_`.
pub fn ros_type_of_dds(dds: &str) -> Option<String> {
    let (pkg, rest) = dds.split_once("::msg::dds_::")?;
    let base = rest.strip_suffix('_')?;
    (!pkg.is_empty() && !base.is_empty()).then(|| format!("{pkg}/msg/{base}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ema_msgs::std_types::Float64;

    #[test]
    fn float64_round_trips_through_cdr() {
        let b = to_cdr(&Float64 { data: -0.125 }).unwrap();
        assert_eq!(b.len(), 12);
        assert_eq!(float64_from_cdr(&b).unwrap(), -0.125);
        assert!(matches!(
            float64_from_cdr(&b[..10]),
            Err(CdrError::Float64Size(10))
        ));
        assert!(matches!(
            from_cdr::<Float64>(&[0, 1, 0, 0, 1]),
            Err(CdrError::Decode(_))
        ));
        assert_eq!(
            ros_type_of_dds("sensor_msgs::msg::dds_::JointState_").as_deref(),
            Some("sensor_msgs/msg/JointState")
        );
        assert_eq!(ros_type_of_dds("Foo"), None);
    }
}
