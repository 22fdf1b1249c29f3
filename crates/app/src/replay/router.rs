//! Bag records to engine inputs: the topic names of `params.topics` (resolved for the node
//! `floorplan_localizer` in the root namespace; `/initialpose` included) and the fixed `/tf`,
//! `/tf_static`, `/clock`
//! pick the input; the record's type picks the decoder (STYLE: "parse at the edge", through
//! [`fpl_msgs`], the same decoder the live node uses). A record on another topic is
//! ignored; a record whose type does not fit its topic, or whose payload does not decode, is
//! reported with topic and log time and skipped.

use fpl_engine::{Input, InputTopic, InputTopics};
use fpl_io::bag::BagRecord;
use fpl_msgs::RosMessage;
use fpl_msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use fpl_msgs::nav_msgs::OccupancyGrid;
use fpl_msgs::rosgraph_msgs::Clock;
use fpl_msgs::sensor_msgs::{CameraInfo, CompressedImage, Image, Imu};
use fpl_msgs::tf2_msgs::TFMessage;

/// What became of a record.
#[derive(Debug, Clone, PartialEq)]
pub enum Routed {
    /// An input for the engine.
    Input(Box<Input>),
    /// Not a topic the node reads (or one it reads no more: the floorplan topic when
    /// `floorplan.path` is set).
    Ignored,
    /// Skipped, with a one-line reason naming topic and log time.
    Skipped {
        /// Stable reason for counting (`decode`, `type`).
        kind: &'static str,
        /// The line to log.
        message: String,
    },
}

/// Routes records by topic.
#[derive(Debug, Clone)]
pub struct Router {
    topics: InputTopics,
    floorplan_topic_enabled: bool,
}

/// Decodes `record` as `M` (checking the stored type name when there is one).
fn decode<M: RosMessage>(record: &BagRecord) -> Result<M, Routed> {
    let at = record.log_time_ns as f64 / 1e9;
    if !record.type_name.is_empty() && record.type_name != M::ROS_NAME {
        return Err(Routed::Skipped {
            kind: "type",
            message: format!(
                "{} at log time {at:.9} s: type {} is not the expected {}; skipped",
                record.topic,
                record.type_name,
                M::ROS_NAME
            ),
        });
    }
    M::from_cdr(&record.data).map_err(|e| Routed::Skipped {
        kind: "decode",
        message: format!(
            "{} at log time {at:.9} s: cannot decode {}: {e}; skipped",
            record.topic,
            M::ROS_NAME
        ),
    })
}

/// The input of `M` made by `wrap`, or the skip.
fn input<M: RosMessage>(record: &BagRecord, wrap: fn(M) -> Input) -> Routed {
    match decode::<M>(record) {
        Ok(msg) => Routed::Input(Box::new(wrap(msg))),
        Err(skipped) => skipped,
    }
}

impl Router {
    /// A router for `topics`; `floorplan_topic_enabled` is false when `floorplan.path` is set.
    pub fn new(topics: InputTopics, floorplan_topic_enabled: bool) -> Self {
        Self {
            topics,
            floorplan_topic_enabled,
        }
    }

    /// Routes one record.
    pub fn route(&self, record: &BagRecord) -> Routed {
        let Some(kind) = self.topics.kind_of(&record.topic) else {
            return Routed::Ignored;
        };
        match kind {
            InputTopic::Image if record.type_name == CompressedImage::ROS_NAME => {
                input::<CompressedImage>(record, Input::CompressedImage)
            }
            InputTopic::Image => input::<Image>(record, Input::Image),
            InputTopic::Depth => input::<Image>(record, Input::Depth),
            InputTopic::CameraInfo => input::<CameraInfo>(record, Input::CameraInfo),
            InputTopic::Floorplan if !self.floorplan_topic_enabled => Routed::Ignored,
            InputTopic::Floorplan if record.type_name == OccupancyGrid::ROS_NAME => {
                input::<OccupancyGrid>(record, Input::FloorplanGrid)
            }
            InputTopic::Floorplan => input::<Image>(record, Input::Floorplan),
            InputTopic::Imu => input::<Imu>(record, Input::Imu),
            InputTopic::GroundTruth => input::<PoseStamped>(record, Input::GroundTruth),
            InputTopic::InitialPose => {
                input::<PoseWithCovarianceStamped>(record, Input::InitialPose)
            }
            InputTopic::Tf => input::<TFMessage>(record, Input::Tf),
            InputTopic::TfStatic => input::<TFMessage>(record, Input::TfStatic),
            InputTopic::Clock => input::<Clock>(record, Input::Clock),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_engine::params::TopicParams;
    use fpl_engine::params::names::NodeIdentity;

    fn router(floorplan: bool) -> Router {
        let node = NodeIdentity::new("floorplan_localizer", "/").unwrap();
        Router::new(
            InputTopics::resolve(&TopicParams::default(), &node, &[]).unwrap(),
            floorplan,
        )
    }

    fn record<M: RosMessage>(topic: &str, msg: &M) -> BagRecord {
        BagRecord {
            topic: topic.into(),
            type_name: M::ROS_NAME.into(),
            log_time_ns: 1_500_000_000,
            data: msg.to_cdr().unwrap(),
        }
    }

    #[test]
    fn routes_by_topic_and_type() {
        let r = router(true);
        let depth = record("/camera/depth/image_raw", &Image::default());
        assert!(matches!(r.route(&depth), Routed::Input(i) if matches!(*i, Input::Depth(_))));
        let grid = record("/floorplan", &OccupancyGrid::default());
        assert!(
            matches!(r.route(&grid), Routed::Input(i) if matches!(*i, Input::FloorplanGrid(_)))
        );
        let plan = record("/floorplan", &Image::default());
        assert!(matches!(r.route(&plan), Routed::Input(i) if matches!(*i, Input::Floorplan(_))));
        assert_eq!(router(false).route(&plan), Routed::Ignored);
        let other = record("/elsewhere", &Image::default());
        assert_eq!(r.route(&other), Routed::Ignored);
        let prior = record("/initialpose", &PoseWithCovarianceStamped::default());
        assert!(matches!(r.route(&prior), Routed::Input(i) if matches!(*i, Input::InitialPose(_))));
        let wrong = record("/initialpose", &PoseStamped::default());
        assert!(matches!(
            r.route(&wrong),
            Routed::Skipped { kind: "type", .. }
        ));
    }

    #[test]
    fn wrong_type_and_bad_payload_are_skipped_with_topic_and_time() {
        let r = router(true);
        let wrong = record("/camera/camera_info", &Image::default());
        match r.route(&wrong) {
            Routed::Skipped { kind, message } => {
                assert_eq!(kind, "type");
                assert!(message.contains("/camera/camera_info") && message.contains("1.5"));
            }
            other => panic!("{other:?}"),
        }
        let mut bad = record("/tf", &TFMessage::default());
        bad.data.truncate(2);
        assert!(matches!(
            r.route(&bad),
            Routed::Skipped { kind: "decode", .. }
        ));
    }
}
