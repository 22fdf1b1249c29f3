//! The resolved names of the subscribed topics (method.md §3.1): the `topics.*` parameters expanded
//! in the node's namespace and remapped (`topics.initial_pose` included), plus the fixed
//! `/tf`, `/tf_static` and `/clock`. The
//! replayer routes bag records by these names; the live node subscribes to them.

use crate::params::TopicParams;
use crate::params::names::{NameError, NodeIdentity, RemapKind, RemapRule, resolve_name};

/// What a subscribed topic carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InputTopic {
    /// `topics.image`.
    Image,
    /// `topics.depth`.
    Depth,
    /// `topics.camera_info`.
    CameraInfo,
    /// `topics.floorplan`.
    Floorplan,
    /// `topics.imu`.
    Imu,
    /// `topics.ground_truth`.
    GroundTruth,
    /// `topics.initial_pose` (`/initialpose`, RViz "2D Pose Estimate").
    InitialPose,
    /// `/tf`.
    Tf,
    /// `/tf_static`.
    TfStatic,
    /// `/clock`.
    Clock,
}

impl InputTopic {
    /// Whether the engine reads this topic under `params`, so the live node subscribes to it:
    /// photos only for a learned reconstruction, depth and CameraInfo only for the depth
    /// backend, the IMU only for `gravity.source: imu`, the ground truth only for the
    /// `ground_truth` test instrument, the floorplan topic only without `floorplan.path`,
    /// `/clock` only with `use_sim_time`. `/initialpose` is always read: without localization
    /// over time the engine says why it cannot use one.
    pub fn is_read(self, params: &crate::params::Params) -> bool {
        use crate::params::{GravitySource, MatcherBackend, ReconstructionBackend};
        let photos = params.reconstruction.backend != ReconstructionBackend::Depth;
        match self {
            Self::Image => photos,
            Self::Depth | Self::CameraInfo => !photos,
            Self::Floorplan => params.floorplan.path.is_empty(),
            Self::Imu => params.gravity.source == GravitySource::Imu,
            Self::GroundTruth => params.matcher.backend == MatcherBackend::GroundTruth,
            Self::InitialPose => true,
            Self::Tf | Self::TfStatic => true,
            Self::Clock => params.use_sim_time,
        }
    }
}

/// The resolved name of each subscribed topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputTopics {
    /// `(kind, fully qualified name)`, in [`InputTopic`] order.
    pub names: Vec<(InputTopic, String)>,
}

impl InputTopics {
    /// The names of `topics` for `node` after the remap `rules`.
    pub fn resolve(
        topics: &TopicParams,
        node: &NodeIdentity,
        rules: &[RemapRule],
    ) -> Result<Self, NameError> {
        let entries = [
            (InputTopic::Image, topics.image.as_str()),
            (InputTopic::Depth, topics.depth.as_str()),
            (InputTopic::CameraInfo, topics.camera_info.as_str()),
            (InputTopic::Floorplan, topics.floorplan.as_str()),
            (InputTopic::Imu, topics.imu.as_str()),
            (InputTopic::GroundTruth, topics.ground_truth.as_str()),
            (InputTopic::InitialPose, topics.initial_pose.as_str()),
            (InputTopic::Tf, "/tf"),
            (InputTopic::TfStatic, "/tf_static"),
            (InputTopic::Clock, "/clock"),
        ];
        let names = entries
            .into_iter()
            .map(|(kind, name)| Ok((kind, resolve_name(name, node, rules, RemapKind::Topic)?)))
            .collect::<Result<Vec<_>, NameError>>()?;
        Ok(Self { names })
    }

    /// What `topic` carries; `None` for a topic the node does not subscribe to. When two
    /// parameters resolve to one name, the first in [`InputTopic`] order wins.
    pub fn kind_of(&self, topic: &str) -> Option<InputTopic> {
        self.names
            .iter()
            .find(|(_, name)| name == topic)
            .map(|(kind, _)| *kind)
    }

    /// The resolved name of `kind`.
    pub fn name(&self, kind: InputTopic) -> &str {
        self.names
            .iter()
            .find(|(k, _)| *k == kind)
            .map_or("", |(_, name)| name.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_resolve_in_the_root_namespace() {
        let node = NodeIdentity::new("floorplan_localizer", "/").unwrap();
        let topics = InputTopics::resolve(&TopicParams::default(), &node, &[]).unwrap();
        assert_eq!(
            topics.kind_of("/camera/depth/image_raw"),
            Some(InputTopic::Depth)
        );
        assert_eq!(topics.kind_of("/tf_static"), Some(InputTopic::TfStatic));
        assert_eq!(topics.kind_of("camera/depth/image_raw"), None);
        assert_eq!(topics.name(InputTopic::Floorplan), "/floorplan");
        assert_eq!(
            topics.kind_of("/initialpose"),
            Some(InputTopic::InitialPose)
        );
    }

    #[test]
    fn only_the_topics_the_engine_reads_are_read() {
        use crate::params::{MatcherBackend, Params, ReconstructionBackend};
        let depth = Params::default();
        let read = |p: &Params| -> Vec<InputTopic> {
            [
                InputTopic::Image,
                InputTopic::Depth,
                InputTopic::CameraInfo,
                InputTopic::Floorplan,
                InputTopic::Imu,
                InputTopic::GroundTruth,
                InputTopic::InitialPose,
                InputTopic::Tf,
                InputTopic::TfStatic,
                InputTopic::Clock,
            ]
            .into_iter()
            .filter(|t| t.is_read(p))
            .collect()
        };
        assert_eq!(
            read(&depth),
            [
                InputTopic::Depth,
                InputTopic::CameraInfo,
                InputTopic::Floorplan,
                InputTopic::InitialPose,
                InputTopic::Tf,
                InputTopic::TfStatic
            ]
        );
        let mut photos = Params::default();
        photos.reconstruction.backend = ReconstructionBackend::Pi3;
        photos.matcher.backend = MatcherBackend::GroundTruth;
        photos.floorplan.path = "plan.png".into();
        photos.use_sim_time = true;
        let r = read(&photos);
        assert!(r.contains(&InputTopic::Image) && r.contains(&InputTopic::GroundTruth));
        assert!(r.contains(&InputTopic::Clock) && !r.contains(&InputTopic::Depth));
        assert!(!r.contains(&InputTopic::Floorplan));
    }

    #[test]
    fn namespaced_and_remapped() {
        let node = NodeIdentity::new("floorplan_localizer", "/robot1").unwrap();
        let rules = vec![RemapRule {
            node: None,
            from: "camera/camera_info".into(),
            to: "/cam/info".into(),
            kind: RemapKind::Topic,
        }];
        let topics = InputTopics::resolve(&TopicParams::default(), &node, &rules).unwrap();
        assert_eq!(
            topics.name(InputTopic::Depth),
            "/robot1/camera/depth/image_raw"
        );
        assert_eq!(topics.kind_of("/cam/info"), Some(InputTopic::CameraInfo));
        assert_eq!(topics.name(InputTopic::Tf), "/tf");
        // The default `/initialpose` is absolute: the namespace does not apply, remaps do.
        assert_eq!(topics.name(InputTopic::InitialPose), "/initialpose");
        let rules = vec![RemapRule {
            node: None,
            from: "/initialpose".into(),
            to: "initialpose".into(),
            kind: RemapKind::Topic,
        }];
        let topics = InputTopics::resolve(&TopicParams::default(), &node, &rules).unwrap();
        assert_eq!(topics.name(InputTopic::InitialPose), "/robot1/initialpose");
        let relative = TopicParams {
            initial_pose: "initialpose".into(),
            ..TopicParams::default()
        };
        let topics = InputTopics::resolve(&relative, &node, &[]).unwrap();
        assert_eq!(
            topics.kind_of("/robot1/initialpose"),
            Some(InputTopic::InitialPose)
        );
    }
}
