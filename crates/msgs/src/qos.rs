//! The QoS choices a topic is published with (method.md §3.1, 3.2): reliability, durability and
//! depth. The live node turns them into DDS QoS, the bag writer into rosbag2's recorded
//! profiles, and the engine names them for each output.

/// The QoS choices a writer needs: reliability, durability and depth (method.md §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicQos {
    /// Reliable (true) or best effort.
    pub reliable: bool,
    /// Transient local (latched) or volatile.
    pub transient_local: bool,
    /// Keep-last depth.
    pub depth: u32,
}

impl Default for TopicQos {
    /// rclcpp's default: reliable, volatile, depth 10.
    fn default() -> Self {
        Self {
            reliable: true,
            transient_local: false,
            depth: 10,
        }
    }
}

impl TopicQos {
    /// Reliable + transient local, depth 1: latched topics (`floorplan_pose`, `/tf_static`).
    pub fn latched() -> Self {
        Self {
            reliable: true,
            transient_local: true,
            depth: 1,
        }
    }

    /// Best effort, volatile: sensor data.
    pub fn sensor_data(depth: u32) -> Self {
        Self {
            reliable: false,
            transient_local: false,
            depth,
        }
    }
}
