//! The ROS context (one DDS participant per process) and its domain id.
//!
//! `ros2-client`'s `Context::new()` always uses domain 0; [`make_context`]
//! honours `ROS_DOMAIN_ID` like every ROS 2 tool does.

use ros2_client::{Context, ContextOptions};

use crate::error::RosError;

/// Largest domain id accepted. DDS maps domain `d` to UDP port
/// `7400 + 250 d`, so 232 is the last that fits; ROS recommends 0 to 101.
pub const MAX_DOMAIN_ID: u16 = 232;

/// The domain id a `ROS_DOMAIN_ID` value means: unset or empty is 0 (as in
/// rcl), otherwise a decimal integer up to [`MAX_DOMAIN_ID`].
pub fn parse_domain_id(value: Option<&str>) -> Result<u16, RosError> {
    let Some(text) = value.map(str::trim).filter(|t| !t.is_empty()) else {
        return Ok(0);
    };
    match text.parse::<u16>() {
        Ok(id) if id <= MAX_DOMAIN_ID => Ok(id),
        _ => Err(RosError::BadDomainId {
            value: text.to_owned(),
            max: MAX_DOMAIN_ID,
        }),
    }
}

/// The domain id from this process's `ROS_DOMAIN_ID`.
pub fn domain_id_from_env() -> Result<u16, RosError> {
    let value = std::env::var("ROS_DOMAIN_ID").ok();
    parse_domain_id(value.as_deref())
}

/// A context on the given domain.
pub fn make_context_on(domain: u16) -> Result<Context, RosError> {
    Context::with_options(ContextOptions::new().domain_id(domain))
        .map_err(|source| RosError::Context { domain, source })
}

/// A context on the domain `ROS_DOMAIN_ID` names (0 if unset).
pub fn make_context() -> Result<Context, RosError> {
    make_context_on(domain_id_from_env()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn domain_ids_parse_like_rcl() {
        assert_eq!(parse_domain_id(None).unwrap(), 0);
        assert_eq!(parse_domain_id(Some("")).unwrap(), 0);
        assert_eq!(parse_domain_id(Some("42")).unwrap(), 42);
        assert_eq!(parse_domain_id(Some(" 7 ")).unwrap(), 7);
        assert_eq!(parse_domain_id(Some("232")).unwrap(), 232);
        for bad in ["233", "-1", "abc", "1.5", "70000"] {
            let e = parse_domain_id(Some(bad)).unwrap_err();
            assert!(e.to_string().contains(bad), "{e}");
        }
    }
}
