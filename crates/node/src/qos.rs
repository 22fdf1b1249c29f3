//! The QoS of every subscription and publication (method.md §3.1, 3.2), set explicitly because
//! ros2-client's defaults differ from rclcpp's (method.md §5): sensor streams best effort (they
//! match reliable and best-effort publishers alike, as rclcpp's `SensorDataQoS`), the
//! floorplan reliable + transient local depth 1 (a latched map, as map_server), `/tf` reliable
//! (tf2's listener, depth 100), `/tf_static` reliable + transient local (tf2's static
//! listener), `/clock` best effort (rclcpp's `ClockQoS`), `/initialpose` reliable + volatile
//! (RViz's publisher, amcl's subscription). Outputs follow
//! [`OutputTopic::qos`]: `floorplan_pose` reliable + transient local depth 1.

use fpl_engine::{InputTopic, OutputTopic};
use fpl_msgs::qos::TopicQos;
use ros2_client::QosProfile;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};

/// Depth of the TF subscriptions (tf2_ros `DynamicListenerQoS` / `StaticListenerQoS`).
pub const TF_DEPTH: u32 = 100;

/// Depth of the `/initialpose` subscription (rclcpp's default depth).
pub const INITIAL_POSE_DEPTH: u32 = 10;

/// The QoS this node expects of a subscribed topic, `sensor_depth` deep for sensor streams.
pub fn input_qos(topic: InputTopic, sensor_depth: u32) -> TopicQos {
    let best_effort = |depth: u32| TopicQos {
        reliable: false,
        transient_local: false,
        depth,
    };
    match topic {
        InputTopic::Image
        | InputTopic::Depth
        | InputTopic::CameraInfo
        | InputTopic::Imu
        | InputTopic::GroundTruth => best_effort(sensor_depth),
        InputTopic::Clock => best_effort(1),
        InputTopic::Floorplan => TopicQos::latched(),
        InputTopic::Tf => TopicQos {
            reliable: true,
            transient_local: false,
            depth: TF_DEPTH,
        },
        InputTopic::TfStatic => TopicQos {
            reliable: true,
            transient_local: true,
            depth: TF_DEPTH,
        },
        InputTopic::InitialPose => TopicQos {
            reliable: true,
            transient_local: false,
            depth: INITIAL_POSE_DEPTH,
        },
    }
}

/// The QoS of a published topic (`/tf_static` is not published).
pub fn output_qos(topic: OutputTopic) -> TopicQos {
    topic.qos()
}

/// A ros2-client profile for `qos`; a reliable writer waits up to 100 ms for room.
pub fn profile(qos: &TopicQos) -> QosProfile {
    let base = QosProfile::publisher_default();
    QosProfile {
        reliability: if qos.reliable {
            Reliability::Reliable {
                when_full: WhenFull::DEFAULT,
            }
        } else {
            Reliability::BestEffort
        },
        durability: if qos.transient_local {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        },
        history: History::KeepLast {
            depth: usize::try_from(qos.depth.max(1)).unwrap_or(1),
        },
        ..base
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_qos_table_of_spec_3() {
        let sensor = input_qos(InputTopic::Depth, 5);
        assert!(!sensor.reliable && !sensor.transient_local);
        assert_eq!(sensor.depth, 5);
        let plan = input_qos(InputTopic::Floorplan, 5);
        assert!(plan.reliable && plan.transient_local);
        assert_eq!(plan.depth, 1);
        let tf_static = input_qos(InputTopic::TfStatic, 5);
        assert!(tf_static.reliable && tf_static.transient_local);
        assert!(!input_qos(InputTopic::Tf, 5).transient_local);
        assert!(!input_qos(InputTopic::Clock, 5).reliable);
        let prior = input_qos(InputTopic::InitialPose, 5);
        assert!(prior.reliable && !prior.transient_local);
        let pose = output_qos(OutputTopic::FloorplanPose);
        assert!(pose.reliable && pose.transient_local && pose.depth == 1);
    }

    #[test]
    fn profiles_carry_reliability_durability_and_depth() {
        let p = profile(&TopicQos::latched());
        assert!(matches!(p.reliability, Reliability::Reliable { .. }));
        assert_eq!(p.durability, Durability::TransientLocal);
        assert_eq!(p.history, History::KeepLast { depth: 1 });
        let p = profile(&input_qos(InputTopic::Image, 0));
        assert_eq!(p.reliability, Reliability::BestEffort);
        assert_eq!(p.history, History::KeepLast { depth: 1 });
    }
}
