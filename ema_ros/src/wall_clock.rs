//! The wall clock as ROS time: nanoseconds since the Unix epoch, the
//! `builtin_interfaces/Time` of `RCL_SYSTEM_TIME`.

use std::time::{SystemTime, UNIX_EPOCH};

/// Now on the system clock [ns since the Unix epoch]; 0 for a clock set
/// before the epoch, `i64::MAX` past the year 2262.
pub fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn is_after_2020_and_does_not_go_back() {
        let a = super::wall_ns();
        assert!(a > 1_577_836_800_000_000_000, "{a}");
        assert!(super::wall_ns() >= a);
    }
}
