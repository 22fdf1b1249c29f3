//! `rosgraph_msgs`: the `/clock` message of simulated time. ros2-client listens to `/clock`
//! with the wrong type (method.md §5), so this crate handles sim time with this type.

use super::builtin_interfaces::Time;
use super::ros_message;
use serde::{Deserialize, Serialize};

/// `rosgraph_msgs/msg/Clock`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Clock {
    /// The current simulated time.
    pub clock: Time,
}
ros_message!(Clock, "rosgraph_msgs", "Clock");
