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
    /// The chunk's own evidence at the true place and elsewhere, once an evaluation that
    /// knows the truth has read the volume ([`ChunkVolume::evidence_at`]).
    pub truth_evidence: Option<TruthEvidence>,
}

impl ChunkDetail {
    /// The views' cameras in the map as the chunk placed them: in robot mode the published
    /// `map <- odom` times each view's odometry (none when nothing was published), else the
    /// fitted alignment's (the first candidate).
    pub fn map_from_cameras(&self) -> Vec<fpl_core::frames::rigid::Rigid3> {
        match &self.decision {
            Some(d) => d.publish.map_or_else(Vec::new, |p| {
                let map_from_odom = fpl_tracking::rigid_of(&p);
                self.odom_from_cameras
                    .iter()
                    .map(|c| map_from_odom * c)
                    .collect()
            }),
            None => self
                .candidates
                .first()
                .map_or_else(Vec::new, |c| c.map_from_cameras.clone()),
        }
    }
}

/// A chunk's calibrated evidence (log-likelihood ratio, right vs wrong) at the true place and
/// at the best place away from it: does the chunk alone point at the truth?
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthEvidence {
    /// The best scored cell within the radius of the truth (`None`: none there was scored).
    pub at_truth: Option<f32>,
    /// The best scored cell beyond it (`None`: none there was scored).
    pub elsewhere: Option<f32>,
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
    /// The drawing's geometry the query's grid lies on.
    pub geometry: fpl_core::poses::MapGeometry,
    /// The calibration that turns the scores into evidence.
    pub calibration: fpl_tracking::evidence::ScoreCalibration,
}

impl ChunkVolume {
    /// The volume's evidence within `radius_m` and `radius_deg` of the true `map <- odom`
    /// (at the query's anchor) and beyond them.
    pub fn evidence_at(
        &self,
        truth: &fpl_tracking::Pose2,
        radius_m: f64,
        radius_deg: f64,
    ) -> TruthEvidence {
        let q = &self.query;
        let g = q.grid;
        let a = truth.apply(&q.anchor_odom);
        let truth_at = nalgebra::Point2::new(a.x, a.y);
        let mut best = TruthEvidence {
            at_truth: None,
            elsewhere: None,
        };
        let keep = |slot: &mut Option<f32>, v: f32| {
            if slot.is_none_or(|b| v > b) {
                *slot = Some(v);
            }
        };
        // The cells' map positions, once for every rotation.
        let near_cell: Vec<bool> = (0..g.height)
            .flat_map(|j| (0..g.width).map(move |i| (i, j)))
            .map(|(i, j)| {
                let (u, v) = g.centre_px(i, j);
                (self.geometry.plan_px_to_map(u, v) - truth_at).norm() <= radius_m
            })
            .collect();
        for (r, &(_, yaw)) in q.bins.iter().enumerate() {
            let d = yaw - truth.yaw;
            let near_yaw = d.sin().atan2(d.cos()).abs().to_degrees() <= radius_deg;
            let slice = g.slice_len();
            let Some(scores) = self.volume.scores.get(r * slice..(r + 1) * slice) else {
                continue;
            };
            for (&s, &near) in scores.iter().zip(&near_cell) {
                if s.is_nan() {
                    continue;
                }
                let llr = self.calibration.llr_of(s);
                if near && near_yaw {
                    keep(&mut best.at_truth, llr);
                } else {
                    keep(&mut best.elsewhere, llr);
                }
            }
        }
        best
    }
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
    fn the_evidence_at_the_truth_is_read_where_the_truth_puts_the_anchor() {
        // A 100 x 100 px drawing at 0.1 m/px (10 x 10 m), 1 m cells, 4 yaw bins; the anchor at
        // odom (1, 0).
        let geometry = fpl_core::poses::MapGeometry {
            width_px: 100,
            height_px: 100,
            resolution_m_per_px: 0.1,
            origin: [0.0, 0.0, 0.0],
        };
        let grid = fpl_tracking::belief::grid::BeliefGrid::new(100, 100, 10.0, 4).unwrap();
        let bins: Vec<(usize, f64)> = (0..4).map(|b| (b, grid.yaw_of(b))).collect();
        let query = fpl_tracking::localization::EvidenceQuery {
            grid,
            anchor_odom: nalgebra::Vector2::new(1.0, 0.0),
            bins: bins.clone(),
            window: None,
        };
        // The truth: map <- odom = (2.5, 7.5, yaw of bin 1) puts the anchor at map
        // (2.5 + cos, 7.5 + sin) ...
        let yaw = bins[1].1;
        let truth = fpl_tracking::Pose2::new(2.5, 7.5, yaw);
        let at = truth.apply(&query.anchor_odom);
        // ... which is cell (i, j) with row 0 at the top (map y up).
        let (i, j) = (at.x.floor() as usize, (10.0 - at.y).floor() as usize);
        let slice = 100;
        let mut scores = vec![0.2f32; 4 * slice];
        scores[slice + j * 10 + i] = 0.9; // the truth
        scores[3 * slice + 5] = 0.6; // another place, another yaw
        scores[2 * slice + 7] = f32::NAN; // not scored
        let calibration = fpl_tracking::evidence::ScoreCalibration {
            lo: 0.0,
            hi: 1.0,
            llr: vec![-1.0, 9.0],
        };
        let volume = ChunkVolume {
            chunk_id: 0,
            query,
            volume: fpl_matcher::ScoreVolume {
                width: 10,
                height: 10,
                rotations: 4,
                scores: scores.clone(),
            },
            geometry,
            calibration: calibration.clone(),
        };
        let e = volume.evidence_at(&truth, 0.6, 15.0);
        let close = |a: Option<f32>, b: f32| a.is_some_and(|a| (a - b).abs() < 1e-5);
        assert!(close(e.at_truth, 8.0), "{e:?}");
        assert!(close(e.elsewhere, 5.0), "{e:?}");
        // Half a turn off, the truth's cell is "elsewhere" and nothing near it scores 0.9.
        let flipped = fpl_tracking::Pose2::new(2.5, 7.5, yaw + std::f64::consts::PI);
        let e = volume.evidence_at(&flipped, 0.6, 15.0);
        assert!(close(e.elsewhere, 8.0) && e.at_truth.is_some(), "{e:?}");
        // Nothing scored near the truth: no value there.
        let mut sparse = volume.clone();
        sparse.volume.scores = vec![f32::NAN; 4 * slice];
        sparse.volume.scores[3 * slice + 5] = 0.6;
        let e = sparse.evidence_at(&truth, 0.6, 15.0);
        assert_eq!(e.at_truth, None);
        assert!(close(e.elsewhere, 5.0));
    }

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
