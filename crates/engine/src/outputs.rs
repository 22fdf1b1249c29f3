//! What the engine publishes (method.md §3.2) and on which topic: [`Output`] is one message for one
//! topic, [`OutputTopics`] the resolved topic names, so the live node and the replayer write
//! the same messages to the same names.

use crate::params::names::{NameError, NodeIdentity, RemapKind, RemapRule, resolve_name};
use fpl_core::density::DensityMap;
use fpl_core::frames::Sim2;
use fpl_msgs::diagnostic_msgs::DiagnosticArray;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{PoseArray, PoseWithCovarianceStamped};
use fpl_msgs::qos::TopicQos;
use fpl_msgs::sensor_msgs::Image;
use fpl_msgs::tf2_msgs::TFMessage;
use std::fmt;

/// The node name of method.md §3.
pub const NODE_NAME: &str = "floorplan_localizer";

/// Severity of a [`Output::Log`] line (rcl's levels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LogLevel {
    /// Debug detail.
    Debug,
    /// Normal operation.
    Info,
    /// Something was skipped or degraded.
    Warn,
    /// Something failed.
    Error,
}

impl fmt::Display for LogLevel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Debug => "DEBUG",
            Self::Info => "INFO",
            Self::Warn => "WARN",
            Self::Error => "ERROR",
        })
    }
}

/// One thing the engine publishes or logs.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// `~/alignment`: one per chunk, rejected ones included.
    Alignment(ChunkAlignment),
    /// `floorplan_pose`: `frames.base` (or the camera) in `frames.map`.
    FloorplanPose(PoseWithCovarianceStamped),
    /// `~/density_map`: the chunk's density map (mono8) as matched.
    DensityMap(Image),
    /// `/tf`: map -> odom.
    Tf(TFMessage),
    /// `~/hypotheses`: the tracker's hypotheses of the base pose in `frames.map`, best first,
    /// with each one's probability mass (same order; the node draws them as markers).
    Hypotheses(PoseArray, Vec<f64>),
    /// `/diagnostics`.
    Diagnostics(DiagnosticArray),
    /// A log line (the node's logger; the replayer prints it).
    Log {
        /// Severity.
        level: LogLevel,
        /// One line.
        message: String,
    },
}

/// What a chunk produced that is not published (method.md §3.2 has no topic for
/// `plan_from_density`): kept by the engine only after [`crate::Engine::keep_chunk_details`],
/// for the demo's overlays and the suites; the bag writer never sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkDetail {
    /// The chunk id (as in `~/alignment`).
    pub chunk_id: u32,
    /// Number of views.
    pub num_views: usize,
    /// The density map, when it was made.
    pub density: Option<DensityMap>,
    /// Density px -> original floorplan px, for an accepted chunk.
    pub plan_from_density: Option<Sim2>,
    /// `"ok"` or the rejection reason.
    pub status: String,
    /// The matcher's score of the chunk's best hypothesis.
    pub score: f64,
    /// The views' image stamps.
    pub stamps_ns: Vec<i64>,
    /// The views' cameras in odom.
    pub odom_from_cameras: Vec<fpl_core::frames::rigid::Rigid3>,
    /// The fitted alignment and the matcher's alternatives, best first.
    pub candidates: Vec<crate::alignment::SceneCandidate>,
    /// The score volume localization over time asked for (robot mode), with its query.
    pub volume: Option<ChunkVolume>,
    /// Localization's decision on the chunk (robot mode): its places, null mass and state.
    pub decision: Option<fpl_tracking::localization::Decision>,
    /// The belief after the chunk seen from above (robot mode).
    pub belief_top: Option<BeliefTop>,
}

/// The belief seen from above: where the robot is, one pixel per cell, 255 at the most
/// probable cell (square-root scaled), cell `(i, j)` covering floorplan pixels
/// `[i, i + 1) * cell_px` x `[j, j + 1) * cell_px`.
#[derive(Debug, Clone, PartialEq)]
pub struct BeliefTop {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Cell side, floorplan pixels.
    pub cell_px: f64,
    /// One value per cell, row-major.
    pub pixels: Vec<u8>,
}

/// A chunk's score volume and the belief query it answered.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkVolume {
    /// The chunk id.
    pub chunk_id: u32,
    /// What was scored: the belief's grid, anchor, yaw bins and window.
    pub query: fpl_tracking::localization::EvidenceQuery,
    /// The matcher's raw scores.
    pub volume: fpl_matcher::ScoreVolume,
}

/// Which published topic an output goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OutputTopic {
    /// `floorplan_pose`.
    FloorplanPose,
    /// `~/alignment`.
    Alignment,
    /// `~/density_map`.
    DensityMap,
    /// `/tf`.
    Tf,
    /// `/diagnostics`.
    Diagnostics,
    /// `~/hypotheses`.
    Hypotheses,
}

impl OutputTopic {
    /// Every published topic.
    pub const ALL: [OutputTopic; 6] = [
        Self::FloorplanPose,
        Self::Alignment,
        Self::DensityMap,
        Self::Tf,
        Self::Diagnostics,
        Self::Hypotheses,
    ];

    /// The unresolved name of method.md §3.2.
    pub fn default_name(self) -> &'static str {
        match self {
            Self::FloorplanPose => "floorplan_pose",
            Self::Alignment => "~/alignment",
            Self::DensityMap => "~/density_map",
            Self::Tf => "/tf",
            Self::Diagnostics => "/diagnostics",
            Self::Hypotheses => "~/hypotheses",
        }
    }

    /// The publisher QoS of method.md §3.2: `floorplan_pose` reliable + transient local depth 1,
    /// the rest reliable and volatile (`/tf` depth 100 as tf2's broadcaster).
    pub fn qos(self) -> TopicQos {
        match self {
            Self::FloorplanPose => TopicQos::latched(),
            Self::Tf => TopicQos {
                depth: 100,
                ..TopicQos::default()
            },
            Self::Alignment | Self::DensityMap | Self::Diagnostics | Self::Hypotheses => {
                TopicQos::default()
            }
        }
    }
}

impl Output {
    /// The topic of a publishable output; `None` for a log line.
    pub fn topic(&self) -> Option<OutputTopic> {
        match self {
            Self::Alignment(_) => Some(OutputTopic::Alignment),
            Self::FloorplanPose(_) => Some(OutputTopic::FloorplanPose),
            Self::DensityMap(_) => Some(OutputTopic::DensityMap),
            Self::Tf(_) => Some(OutputTopic::Tf),
            Self::Diagnostics(_) => Some(OutputTopic::Diagnostics),
            Self::Hypotheses(..) => Some(OutputTopic::Hypotheses),
            Self::Log { .. } => None,
        }
    }
}

/// The resolved names of the published topics.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputTopics {
    /// `floorplan_pose`.
    pub floorplan_pose: String,
    /// `~/alignment`.
    pub alignment: String,
    /// `~/density_map`.
    pub density_map: String,
    /// `/tf`.
    pub tf: String,
    /// `/diagnostics`.
    pub diagnostics: String,
    /// `~/hypotheses`.
    pub hypotheses: String,
}

impl OutputTopics {
    /// The names for `node` after the remap `rules` (rcl's resolution).
    pub fn resolve(node: &NodeIdentity, rules: &[RemapRule]) -> Result<Self, NameError> {
        let r = |t: OutputTopic| resolve_name(t.default_name(), node, rules, RemapKind::Topic);
        Ok(Self {
            floorplan_pose: r(OutputTopic::FloorplanPose)?,
            alignment: r(OutputTopic::Alignment)?,
            density_map: r(OutputTopic::DensityMap)?,
            tf: r(OutputTopic::Tf)?,
            diagnostics: r(OutputTopic::Diagnostics)?,
            hypotheses: r(OutputTopic::Hypotheses)?,
        })
    }

    /// The names of the node `floorplan_localizer` in the root namespace, without remaps.
    pub fn root() -> Self {
        let names = |t: OutputTopic| match t {
            OutputTopic::FloorplanPose => "/floorplan_pose",
            OutputTopic::Alignment => "/floorplan_localizer/alignment",
            OutputTopic::DensityMap => "/floorplan_localizer/density_map",
            OutputTopic::Tf => "/tf",
            OutputTopic::Diagnostics => "/diagnostics",
            OutputTopic::Hypotheses => "/floorplan_localizer/hypotheses",
        };
        Self {
            floorplan_pose: names(OutputTopic::FloorplanPose).into(),
            alignment: names(OutputTopic::Alignment).into(),
            density_map: names(OutputTopic::DensityMap).into(),
            tf: names(OutputTopic::Tf).into(),
            diagnostics: names(OutputTopic::Diagnostics).into(),
            hypotheses: names(OutputTopic::Hypotheses).into(),
        }
    }

    /// The resolved name of `topic`.
    pub fn name(&self, topic: OutputTopic) -> &str {
        match topic {
            OutputTopic::FloorplanPose => &self.floorplan_pose,
            OutputTopic::Alignment => &self.alignment,
            OutputTopic::DensityMap => &self.density_map,
            OutputTopic::Tf => &self.tf,
            OutputTopic::Diagnostics => &self.diagnostics,
            OutputTopic::Hypotheses => &self.hypotheses,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn root_names_equal_the_resolved_defaults() {
        let node = NodeIdentity::new(NODE_NAME, "/").unwrap();
        assert_eq!(
            OutputTopics::resolve(&node, &[]).unwrap(),
            OutputTopics::root()
        );
    }

    #[test]
    fn namespace_and_remaps_apply() {
        let node = NodeIdentity::new(NODE_NAME, "/robot1").unwrap();
        let rules = vec![RemapRule {
            node: None,
            from: "floorplan_pose".into(),
            to: "/global_pose".into(),
            kind: RemapKind::Any,
        }];
        let topics = OutputTopics::resolve(&node, &rules).unwrap();
        assert_eq!(topics.floorplan_pose, "/global_pose");
        assert_eq!(topics.alignment, "/robot1/floorplan_localizer/alignment");
        assert_eq!(topics.tf, "/tf");
        assert_eq!(topics.name(OutputTopic::Diagnostics), "/diagnostics");
    }

    #[test]
    fn floorplan_pose_is_latched() {
        let qos = OutputTopic::FloorplanPose.qos();
        assert!(qos.reliable && qos.transient_local);
        assert_eq!(qos.depth, 1);
        assert!(!OutputTopic::Alignment.qos().transient_local);
        let log = Output::Log {
            level: LogLevel::Warn,
            message: "x".into(),
        };
        assert_eq!(log.topic(), None);
    }
}
