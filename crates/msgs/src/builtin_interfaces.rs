//! `builtin_interfaces`: time points and durations as ROS 2 stamps them (seconds and
//! nanoseconds), with conversions to the signed nanosecond counts the rest of the crate uses
//! (STYLE: `stamp_nanos: i64`).

use super::ros_message;
use serde::{Deserialize, Serialize};

const NANOS_PER_SEC: i64 = 1_000_000_000;

/// `builtin_interfaces/msg/Time`.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Time {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds in `[0, 1e9)`.
    pub nanosec: u32,
}
ros_message!(Time, "builtin_interfaces", "Time");

/// `builtin_interfaces/msg/Duration`.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct Duration {
    /// Seconds (negative for negative durations).
    pub sec: i32,
    /// Nanoseconds in `[0, 1e9)`, added to `sec`.
    pub nanosec: u32,
}
ros_message!(Duration, "builtin_interfaces", "Duration");

/// Splits nanoseconds into (seconds, nanoseconds in [0, 1e9)), saturating at the i32 range.
fn split_nanos(nanos: i64) -> (i32, u32) {
    let sec = nanos.div_euclid(NANOS_PER_SEC);
    let nanosec = nanos.rem_euclid(NANOS_PER_SEC);
    match i32::try_from(sec) {
        Ok(sec) => (sec, u32::try_from(nanosec).unwrap_or_default()),
        Err(_) if sec < 0 => (i32::MIN, 0),
        Err(_) => (i32::MAX, 999_999_999),
    }
}

impl Time {
    /// The time `nanos` nanoseconds after the epoch (saturating outside the i32 seconds range).
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// Nanoseconds since the epoch.
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }
}

impl Duration {
    /// A duration of `nanos` nanoseconds (saturating outside the i32 seconds range).
    pub fn from_nanos(nanos: i64) -> Self {
        let (sec, nanosec) = split_nanos(nanos);
        Self { sec, nanosec }
    }

    /// The duration in nanoseconds.
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * NANOS_PER_SEC + i64::from(self.nanosec)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn negative_durations_borrow_a_second() {
        let d = Duration::from_nanos(-1);
        assert_eq!((d.sec, d.nanosec), (-1, 999_999_999));
        assert_eq!(d.as_nanos(), -1);
    }

    #[test]
    fn out_of_range_saturates() {
        assert_eq!(Time::from_nanos(i64::MAX).sec, i32::MAX);
        assert_eq!(
            Time::from_nanos(i64::MIN),
            Time {
                sec: i32::MIN,
                nanosec: 0
            }
        );
    }

    proptest! {
        #[test]
        fn nanos_round_trip(nanos in -(1i64 << 61)..(1i64 << 61)) {
            let nanos = nanos / 4; // inside the i32 seconds range
            prop_assert_eq!(Time::from_nanos(nanos).as_nanos(), nanos);
            prop_assert!(Time::from_nanos(nanos).nanosec < 1_000_000_000);
        }
    }
}
