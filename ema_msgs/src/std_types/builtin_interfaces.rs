//! `builtin_interfaces`: the ROS time stamp.

use crate::descriptor::ros_message;

ros_message! {
    /// `builtin_interfaces/msg/Time`: a time as whole seconds plus
    /// nanoseconds in `[0, 1e9)`; -1.7 s is `{sec: -2, nanosec: 300_000_000}`.
    pub struct Time = "builtin_interfaces/msg/Time" {
        /// Seconds, over all `i32` values.
        pub sec: i32,
        /// Nanoseconds to add to `sec`, in `[0, 1e9)`.
        pub nanosec: u32,
    }
}

const NANOS_PER_SEC: i64 = 1_000_000_000;

impl Time {
    /// Builds a time from a total count of nanoseconds (may be negative).
    /// Saturates at the `i32` second range.
    pub fn from_nanos(nanos: i64) -> Self {
        let sec = nanos.div_euclid(NANOS_PER_SEC);
        let nanosec = nanos.rem_euclid(NANOS_PER_SEC);
        if sec > i64::from(i32::MAX) {
            Time {
                sec: i32::MAX,
                nanosec: 999_999_999,
            }
        } else if sec < i64::from(i32::MIN) {
            Time {
                sec: i32::MIN,
                nanosec: 0,
            }
        } else {
            // Both casts are in range: checked above / rem_euclid < 1e9.
            Time {
                sec: sec as i32,
                nanosec: nanosec as u32,
            }
        }
    }

    /// Builds a time from seconds, rounded to the nearest nanosecond.
    /// Non-finite input gives zero; out-of-range input saturates.
    pub fn from_secs_f64(secs: f64) -> Self {
        if !secs.is_finite() {
            return Time::default();
        }
        let nanos = (secs * 1e9).round();
        // `as` saturates for floats out of the i64 range.
        Time::from_nanos(nanos as i64)
    }

    /// Total nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }

    /// Seconds as `f64` (exact to about 0.1 µs over the `i32` range).
    pub fn as_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_time_keeps_nanosec_positive() {
        let t = Time::from_secs_f64(-1.7);
        assert_eq!(
            t,
            Time {
                sec: -2,
                nanosec: 300_000_000
            }
        );
        assert!((t.as_secs_f64() + 1.7).abs() < 1e-12);
    }

    #[test]
    fn nanos_round_trip() {
        for n in [0_i64, 1, 999_999_999, 1_000_000_000, -1, 123_456_789_012] {
            assert_eq!(Time::from_nanos(n).as_nanos(), n);
        }
    }

    #[test]
    fn saturates_and_rejects_non_finite() {
        assert_eq!(Time::from_secs_f64(f64::NAN), Time::default());
        assert_eq!(Time::from_secs_f64(1e30).sec, i32::MAX);
        assert_eq!(Time::from_secs_f64(-1e30).sec, i32::MIN);
    }
}
