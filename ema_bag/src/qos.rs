//! QoS profiles as rosbag2 (Jazzy, metadata version 9) stores them.
//!
//! rosbag2 records, for each topic, the list of QoS profiles offered by its
//! publishers. In the MCAP channel metadata (`offered_qos_profiles`) the list
//! is a YAML text; in `metadata.yaml` (version 9) it is the same YAML nested
//! as a sequence. Policies are written by name (`keep_last`, `reliable`,
//! `volatile`, `automatic`, ...); version 8 and older wrote the rmw enum
//! integers, which [`parse_qos_list`] also accepts.

use std::fmt;

use serde_yaml::Value;

use crate::error::QosError;

/// A duration as rmw stores it: whole seconds plus nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct RmwDuration {
    /// Seconds [s].
    pub sec: u64,
    /// Nanoseconds [ns], below 1e9 for a canonical value.
    pub nsec: u64,
}

impl RmwDuration {
    /// `RMW_DURATION_INFINITE`, what rmw reports for "no deadline / lifespan / lease".
    pub const INFINITE: RmwDuration = RmwDuration {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
    /// `RMW_DURATION_UNSPECIFIED` (0 s, 0 ns): use the implementation's default.
    pub const UNSPECIFIED: RmwDuration = RmwDuration { sec: 0, nsec: 0 };
}

macro_rules! policy_enum {
    ($(#[$doc:meta])* $name:ident { $($(#[$vdoc:meta])* $variant:ident = $int:expr, $text:expr;)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $($(#[$vdoc])* $variant,)*
        }

        impl $name {
            /// The name rosbag2 (metadata version 9) writes, e.g. `"reliable"`.
            pub fn as_str(self) -> &'static str {
                match self { $($name::$variant => $text,)* }
            }

            /// The rmw enum value older rosbag2 versions (≤ 8) wrote.
            pub fn as_rmw_int(self) -> i64 {
                match self { $($name::$variant => $int,)* }
            }

            fn from_value(v: &Value) -> Option<Self> {
                if let Some(s) = v.as_str() {
                    return match s { $($text => Some($name::$variant),)* _ => None };
                }
                match v.as_i64()? { $($int => Some($name::$variant),)* _ => None }
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

policy_enum!(
    /// History policy.
    History {
        /// Implementation default.
        SystemDefault = 0, "system_default";
        /// Keep the last `depth` samples.
        KeepLast = 1, "keep_last";
        /// Keep all samples.
        KeepAll = 2, "keep_all";
        /// Not known (what the ROS graph reports for a remote publisher).
        Unknown = 3, "unknown";
    }
);

policy_enum!(
    /// Reliability policy.
    Reliability {
        /// Implementation default.
        SystemDefault = 0, "system_default";
        /// Reliable delivery.
        Reliable = 1, "reliable";
        /// Best effort.
        BestEffort = 2, "best_effort";
        /// Not known.
        Unknown = 3, "unknown";
        /// Match the publishers.
        BestAvailable = 4, "best_available";
    }
);

policy_enum!(
    /// Durability policy.
    Durability {
        /// Implementation default.
        SystemDefault = 0, "system_default";
        /// Late joiners get the last samples.
        TransientLocal = 1, "transient_local";
        /// No samples for late joiners.
        Volatile = 2, "volatile";
        /// Not known.
        Unknown = 3, "unknown";
        /// Match the publishers.
        BestAvailable = 4, "best_available";
    }
);

policy_enum!(
    /// Liveliness policy.
    Liveliness {
        /// Implementation default.
        SystemDefault = 0, "system_default";
        /// Asserted by the middleware.
        Automatic = 1, "automatic";
        /// Asserted by the node (deprecated in ROS 2).
        ManualByNode = 2, "manual_by_node";
        /// Asserted by the publisher.
        ManualByTopic = 3, "manual_by_topic";
        /// Not known.
        Unknown = 4, "unknown";
        /// Match the publishers.
        BestAvailable = 5, "best_available";
    }
);

/// One offered QoS profile, with every field rosbag2 records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct QosProfile {
    /// History policy.
    pub history: History,
    /// History depth [samples] (meaningful for `keep_last`).
    pub depth: u32,
    /// Reliability policy.
    pub reliability: Reliability,
    /// Durability policy.
    pub durability: Durability,
    /// Deadline period.
    pub deadline: RmwDuration,
    /// Sample lifespan.
    pub lifespan: RmwDuration,
    /// Liveliness policy.
    pub liveliness: Liveliness,
    /// Liveliness lease duration.
    pub liveliness_lease_duration: RmwDuration,
    /// `avoid_ros_namespace_conventions`.
    pub avoid_ros_namespace_conventions: bool,
}

impl Default for QosProfile {
    /// Reliable, keep-last 10, volatile: the ROS 2 default publisher profile, with the
    /// infinite deadline / lifespan / lease a ROS 2 Jazzy rmw reports for it.
    fn default() -> Self {
        QosProfile::reliable(10)
    }
}

impl QosProfile {
    /// Reliable, keep-last `depth`, volatile, automatic liveliness, infinite durations.
    pub fn reliable(depth: u32) -> Self {
        QosProfile {
            history: History::KeepLast,
            depth,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            deadline: RmwDuration::INFINITE,
            lifespan: RmwDuration::INFINITE,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: RmwDuration::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }

    /// Like [`QosProfile::reliable`] but best effort.
    pub fn best_effort(depth: u32) -> Self {
        QosProfile {
            reliability: Reliability::BestEffort,
            ..QosProfile::reliable(depth)
        }
    }

    /// The same profile with transient-local durability (latched topics).
    pub fn transient_local(self) -> Self {
        QosProfile {
            durability: Durability::TransientLocal,
            ..self
        }
    }

    /// Appends this profile as one YAML sequence item, each line prefixed by `indent`.
    pub(crate) fn write_yaml_item(&self, out: &mut String, indent: &str) {
        let dur = |out: &mut String, key: &str, d: RmwDuration| {
            out.push_str(&format!(
                "{indent}  {key}:\n{indent}    sec: {}\n{indent}    nsec: {}\n",
                d.sec, d.nsec
            ));
        };
        out.push_str(&format!("{indent}- history: {}\n", self.history));
        out.push_str(&format!("{indent}  depth: {}\n", self.depth));
        out.push_str(&format!("{indent}  reliability: {}\n", self.reliability));
        out.push_str(&format!("{indent}  durability: {}\n", self.durability));
        dur(out, "deadline", self.deadline);
        dur(out, "lifespan", self.lifespan);
        out.push_str(&format!("{indent}  liveliness: {}\n", self.liveliness));
        dur(
            out,
            "liveliness_lease_duration",
            self.liveliness_lease_duration,
        );
        out.push_str(&format!(
            "{indent}  avoid_ros_namespace_conventions: {}\n",
            self.avoid_ros_namespace_conventions
        ));
    }

    fn from_yaml(v: &Value) -> Result<Self, QosError> {
        let map = v.as_mapping().ok_or(QosError::NotMapping)?;
        let get = |key: &str| {
            map.get(key)
                .ok_or_else(|| QosError::Missing { key: key.into() })
        };
        let bad = |key: &str| QosError::Bad {
            key: key.into(),
            value: format!("{:?}", map.get(key)),
        };
        let duration = |key: &str| -> Result<RmwDuration, QosError> {
            let d = get(key)?;
            let field = |f: &str| d.get(f).and_then(Value::as_u64);
            match (field("sec"), field("nsec")) {
                (Some(sec), Some(nsec)) => Ok(RmwDuration { sec, nsec }),
                _ => Err(bad(key)),
            }
        };
        let history = History::from_value(get("history")?).ok_or_else(|| bad("history"))?;
        let reliability =
            Reliability::from_value(get("reliability")?).ok_or_else(|| bad("reliability"))?;
        let durability =
            Durability::from_value(get("durability")?).ok_or_else(|| bad("durability"))?;
        let liveliness =
            Liveliness::from_value(get("liveliness")?).ok_or_else(|| bad("liveliness"))?;
        let depth = get("depth")?
            .as_u64()
            .and_then(|d| u32::try_from(d).ok())
            .ok_or_else(|| bad("depth"))?;
        let avoid = map
            .get("avoid_ros_namespace_conventions")
            .map(|v| v.as_bool().unwrap_or(false))
            .unwrap_or(false);
        Ok(QosProfile {
            history,
            depth,
            reliability,
            durability,
            deadline: duration("deadline")?,
            lifespan: duration("lifespan")?,
            liveliness,
            liveliness_lease_duration: duration("liveliness_lease_duration")?,
            avoid_ros_namespace_conventions: avoid,
        })
    }
}

/// Serializes a list of offered profiles as rosbag2 Jazzy writes it into the MCAP
/// channel metadata `offered_qos_profiles`: a YAML block sequence, no trailing newline
/// (`[]` for an empty list, as yaml-cpp dumps it).
pub fn qos_list_to_yaml(profiles: &[QosProfile]) -> String {
    if profiles.is_empty() {
        return "[]".to_string();
    }
    let mut out = String::new();
    for p in profiles {
        p.write_yaml_item(&mut out, "");
    }
    out.truncate(out.trim_end().len());
    out
}

/// Parses an `offered_qos_profiles` text (metadata version 9 names or ≤ 8 integers).
/// An empty text is an empty list.
pub fn parse_qos_list(text: &str) -> Result<Vec<QosProfile>, QosError> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let value: Value = serde_yaml::from_str(text).map_err(|e| QosError::Yaml(e.to_string()))?;
    qos_list_from_value(&value)
}

/// Parses an already-loaded YAML value holding a list of QoS profiles.
pub(crate) fn qos_list_from_value(value: &Value) -> Result<Vec<QosProfile>, QosError> {
    match value {
        Value::Null => Ok(Vec::new()),
        Value::String(s) => parse_qos_list(s),
        Value::Sequence(items) => items.iter().map(QosProfile::from_yaml).collect(),
        other => Err(QosError::NotAList(format!("{other:?}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaml_matches_rosbag2_jazzy_layout() {
        let text = qos_list_to_yaml(&[QosProfile::reliable(10)]);
        let expected = "- history: keep_last\n  depth: 10\n  reliability: reliable\n  \
            durability: volatile\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  \
            lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: automatic\n  \
            liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  \
            avoid_ros_namespace_conventions: false";
        assert_eq!(text, expected);
        assert_eq!(qos_list_to_yaml(&[]), "[]");
    }

    #[test]
    fn round_trip_and_v8_integers() {
        let profiles = vec![
            QosProfile::best_effort(5).transient_local(),
            QosProfile::reliable(1),
        ];
        assert_eq!(
            parse_qos_list(&qos_list_to_yaml(&profiles)).unwrap(),
            profiles
        );
        let v8 = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    \
            sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: 1\n  \
            liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
        let p = parse_qos_list(v8).unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].history, History::Unknown);
        assert_eq!(p[0].reliability, Reliability::Reliable);
        assert_eq!(p[0].durability, Durability::Volatile);
        assert_eq!(p[0].deadline, RmwDuration::UNSPECIFIED);
    }

    #[test]
    fn bad_qos_is_an_error_not_a_panic() {
        assert!(matches!(
            parse_qos_list("- history: sometimes"),
            Err(QosError::Bad { key, .. }) if key == "history"
        ));
        assert!(matches!(parse_qos_list("{{{"), Err(QosError::Yaml(_))));
        assert!(matches!(parse_qos_list("42"), Err(QosError::NotAList(_))));
        assert_eq!(parse_qos_list("").unwrap(), vec![]);
    }
}
