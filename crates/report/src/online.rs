//! Localization over time, as a robot would experience it: from what was published, in log
//! order, and the ground truth.
//!
//! - Each view with ground truth gets its FIRST published pose: the first `~/alignment`
//!   message with status `ok` whose `view_poses` holds a pose with the view's stamp (within
//!   [`STAMP_TOLERANCE_NS`]). Later poses of the same view do not count: a robot acts on the
//!   pose it has when it has it.
//! - Online recall: the fraction of all views whose first published pose is within
//!   ([`RECALL_DEG`], [`RECALL_M`]); late recall: the same over the views after the first
//!   third of the run (index >= ceil(n / 3)); online precision: the fraction of views with a
//!   first published pose that is within ([`PRECISION_DEG`], [`PRECISION_M`]).
//! - A chunk's error is the median over its published view poses; a published chunk is
//!   correct within (`RECALL_DEG`, `RECALL_M`) and wrong outside
//!   (`PRECISION_DEG`, `PRECISION_M`). The first correct fix is the first correct chunk:
//!   the views (with ground truth, stamped up to the chunk's stamp), seconds (from the first
//!   view) and metres travelled (camera centres on the floor) until it. A wrong-fix episode
//!   is a maximal run of consecutive chunks that are all published and wrong.
//! - After a kidnapping at a stamp: the chunks stamped at or after it, counted from 1, up to
//!   the first correct one (recovered when at most [`KIDNAP_RECOVERY_CHUNKS`]).
//! - On a wrong floorplan nothing should be published: whether any pose was, and whether a
//!   chunk reported the state `FLOORPLAN_MISMATCH`.
//!
//! Angular errors are between the optical axes projected on the floor (method.md §4, as
//! [`fpl_core::metrics`]); positions are the camera centres' map `(x, y)` times
//! `metres_per_unit` (1 with a known resolution).

use fpl_core::frames::Rigid3;
use fpl_core::metrics::angle_between_deg;
use fpl_core::poses::camera_heading;
use fpl_core::stats::percentile;
use nalgebra::Vector2;

/// Angular bound of a correct pose, degrees.
pub const RECALL_DEG: f64 = fpl_core::metrics::CORRECT_DEG;
/// Position bound of a correct pose, metres.
pub const RECALL_M: f64 = fpl_core::metrics::CORRECT_M;
/// Angular bound of a pose that is not wrong, degrees.
pub const PRECISION_DEG: f64 = fpl_core::metrics::WRONG_BEYOND_DEG;
/// Position bound of a pose that is not wrong, metres.
pub const PRECISION_M: f64 = fpl_core::metrics::WRONG_BEYOND_M;
/// A kidnapping is recovered from within this many chunks.
pub const KIDNAP_RECOVERY_CHUNKS: usize = 3;
/// Ground truth and published stamps this close are one view.
pub const STAMP_TOLERANCE_NS: i64 = 1_000_000;
/// The state a tracker reports when the floorplan does not match the views.
pub const FLOORPLAN_MISMATCH: &str = fpl_msgs::floorplan_localizer::STATE_FLOORPLAN_MISMATCH;

/// One `~/alignment` message, in the order it was published.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineChunk {
    /// `chunk_id`.
    pub chunk_id: u32,
    /// The header stamp (the chunk's newest view), ns.
    pub stamp_ns: i64,
    /// `status` (`ok` when published as the localization).
    pub status: String,
    /// `state` (tracker state or `per_chunk`).
    pub state: String,
    /// `view_poses`: image stamp and camera in the map.
    pub view_poses: Vec<(i64, Rigid3)>,
}

impl OnlineChunk {
    /// True when the chunk's poses are the published localization.
    pub fn published(&self) -> bool {
        self.status.trim() == fpl_msgs::floorplan_localizer::STATUS_OK
    }
}

/// What the online metrics are computed from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OnlineInput {
    /// Ground truth camera poses in the map with their stamps.
    pub truth: Vec<(i64, Rigid3)>,
    /// The alignments in publication order.
    pub chunks: Vec<OnlineChunk>,
    /// The stamp of the first view after a kidnapping.
    pub kidnap_stamp_ns: Option<i64>,
    /// Metres per map unit of the positions.
    pub metres_per_unit: f64,
}

/// The errors of a pose against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseError {
    /// Angle between the optical axes on the floor, degrees.
    pub angular_deg: f64,
    /// Distance between the camera centres on the floor, metres.
    pub position_m: f64,
}

impl PoseError {
    /// Within `(deg, m)`.
    pub fn within(&self, deg: f64, m: f64) -> bool {
        self.angular_deg <= deg && self.position_m <= m
    }
}

/// One view over time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OnlineView {
    /// Its stamp, ns.
    pub stamp_ns: i64,
    /// The chunk that first published a pose for it.
    pub first_chunk_id: Option<u32>,
    /// The error of that first pose.
    pub first_error: Option<PoseError>,
}

/// One chunk over time.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineChunkRow {
    /// `chunk_id`.
    pub chunk_id: u32,
    /// Its stamp, ns.
    pub stamp_ns: i64,
    /// Its state.
    pub state: String,
    /// Published as the localization.
    pub published: bool,
    /// Median error of its published view poses (angle and position separately).
    pub median_error: Option<PoseError>,
    /// Published and correct.
    pub correct: bool,
    /// Published and wrong.
    pub wrong: bool,
}

/// The first correct fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FirstFix {
    /// The chunk.
    pub chunk_id: u32,
    /// Views with ground truth up to it.
    pub views: usize,
    /// Seconds from the first view.
    pub seconds: f64,
    /// Metres the camera travelled until it.
    pub metres: f64,
}

/// Recovery from a kidnapping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KidnapRecovery {
    /// Chunks stamped at or after the kidnapping up to the first correct one (1 = the
    /// first such chunk was correct); `None`: never.
    pub chunks_to_recovery: Option<usize>,
    /// Recovered within [`KIDNAP_RECOVERY_CHUNKS`].
    pub recovered: bool,
    /// Published wrong chunks after the kidnapping.
    pub wrong_chunks_after: usize,
}

/// The online metrics of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct OnlineMetrics {
    /// Views with usable ground truth.
    pub views: usize,
    /// Of those, views with a first published pose.
    pub views_published: usize,
    /// Online recall.
    pub recall: f64,
    /// Online recall over the views after the first third (`None` with under 3 views).
    pub late_recall: Option<f64>,
    /// Online precision (`None` when nothing was published).
    pub precision: Option<f64>,
    /// Chunks processed.
    pub chunks: usize,
    /// Chunks published.
    pub chunks_published: usize,
    /// Published chunks that were wrong.
    pub chunks_wrong: usize,
    /// The first correct fix.
    pub first_fix: Option<FirstFix>,
    /// Wrong-fix episodes.
    pub wrong_episodes: usize,
    /// The longest wrong-fix episode, chunks.
    pub longest_wrong_episode: usize,
    /// After a kidnapping.
    pub kidnap: Option<KidnapRecovery>,
    /// Any pose was published.
    pub published_any: bool,
    /// Some chunk reported [`FLOORPLAN_MISMATCH`].
    pub mismatch_reached: bool,
    /// The state of the last chunk.
    pub final_state: Option<String>,
    /// Per view, in stamp order.
    pub view_rows: Vec<OnlineView>,
    /// Per chunk, in publication order.
    pub chunk_rows: Vec<OnlineChunkRow>,
}

/// A camera's position and heading on the floor.
fn floor_pose(p: &Rigid3, metres_per_unit: f64) -> Option<(Vector2<f64>, Vector2<f64>)> {
    let heading = camera_heading(p).ok()?.into_inner();
    let t = p.translation.vector;
    let c = Vector2::new(t.x, t.y) * metres_per_unit;
    (c.iter().all(|x| x.is_finite()) && heading.iter().all(|x| x.is_finite()))
        .then_some((c, heading))
}

/// The error of `estimate` against `truth`.
pub fn pose_error(estimate: &Rigid3, truth: &Rigid3, metres_per_unit: f64) -> Option<PoseError> {
    let (ce, he) = floor_pose(estimate, metres_per_unit)?;
    let (ct, ht) = floor_pose(truth, metres_per_unit)?;
    Some(PoseError {
        angular_deg: angle_between_deg(&he, &ht),
        position_m: (ce - ct).norm(),
    })
}

/// The truth usable for the metrics, sorted by stamp.
fn usable_truth(input: &OnlineInput) -> Vec<(i64, Rigid3)> {
    let mut t: Vec<(i64, Rigid3)> = input
        .truth
        .iter()
        .filter(|(_, p)| floor_pose(p, input.metres_per_unit).is_some())
        .copied()
        .collect();
    t.sort_by_key(|(s, _)| *s);
    t.dedup_by_key(|(s, _)| *s);
    t
}

/// The index of the truth nearest to `stamp` within the tolerance.
fn truth_index(truth: &[(i64, Rigid3)], stamp: i64) -> Option<usize> {
    let i = truth.partition_point(|(s, _)| *s < stamp);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter(|&j| j < truth.len() && (truth[j].0 - stamp).abs() <= STAMP_TOLERANCE_NS)
        .min_by_key(|&j| (truth[j].0 - stamp).abs())
}

fn median(v: &[f64]) -> Option<f64> {
    percentile(v, 50.0).ok()
}

/// Computes the online metrics (see the module doc).
pub fn online_metrics(input: &OnlineInput) -> OnlineMetrics {
    let truth = usable_truth(input);
    let n = truth.len();
    let mut first: Vec<Option<(u32, PoseError)>> = vec![None; n];
    let mut chunk_rows = Vec::with_capacity(input.chunks.len());
    for c in &input.chunks {
        let published = c.published();
        let mut errors = Vec::new();
        if published {
            for (stamp, pose) in &c.view_poses {
                let Some(j) = truth_index(&truth, *stamp) else {
                    continue;
                };
                let Some(e) = pose_error(pose, &truth[j].1, input.metres_per_unit) else {
                    continue;
                };
                errors.push(e);
                if first[j].is_none() {
                    first[j] = Some((c.chunk_id, e));
                }
            }
        }
        let median_error = match (
            median(&errors.iter().map(|e| e.angular_deg).collect::<Vec<_>>()),
            median(&errors.iter().map(|e| e.position_m).collect::<Vec<_>>()),
        ) {
            (Some(angular_deg), Some(position_m)) => Some(PoseError {
                angular_deg,
                position_m,
            }),
            _ => None,
        };
        chunk_rows.push(OnlineChunkRow {
            chunk_id: c.chunk_id,
            stamp_ns: c.stamp_ns,
            state: c.state.clone(),
            published,
            median_error,
            correct: published && median_error.is_some_and(|e| e.within(RECALL_DEG, RECALL_M)),
            wrong: published && median_error.is_some_and(|e| !e.within(PRECISION_DEG, PRECISION_M)),
        });
    }
    let view_rows: Vec<OnlineView> = truth
        .iter()
        .zip(&first)
        .map(|((stamp_ns, _), f)| OnlineView {
            stamp_ns: *stamp_ns,
            first_chunk_id: f.map(|(c, _)| c),
            first_error: f.map(|(_, e)| e),
        })
        .collect();
    let hit = |v: &OnlineView| {
        v.first_error
            .is_some_and(|e| e.within(RECALL_DEG, RECALL_M))
    };
    let fraction = |num: usize, den: usize| (den > 0).then(|| num as f64 / den as f64);
    let late_start = n.div_ceil(3);
    let late = &view_rows[late_start.min(n)..];
    let views_published = view_rows.iter().filter(|v| v.first_error.is_some()).count();
    let fine = view_rows
        .iter()
        .filter(|v| {
            v.first_error
                .is_some_and(|e| e.within(PRECISION_DEG, PRECISION_M))
        })
        .count();
    let (wrong_episodes, longest_wrong_episode) = episodes(&chunk_rows);
    OnlineMetrics {
        views: n,
        views_published,
        recall: fraction(view_rows.iter().filter(|v| hit(v)).count(), n).unwrap_or(0.0),
        late_recall: (n >= 3)
            .then(|| fraction(late.iter().filter(|v| hit(v)).count(), late.len()))
            .flatten(),
        precision: fraction(fine, views_published),
        chunks: chunk_rows.len(),
        chunks_published: chunk_rows.iter().filter(|c| c.published).count(),
        chunks_wrong: chunk_rows.iter().filter(|c| c.wrong).count(),
        first_fix: first_fix(&truth, &chunk_rows, input.metres_per_unit),
        wrong_episodes,
        longest_wrong_episode,
        kidnap: input
            .kidnap_stamp_ns
            .map(|k| kidnap_recovery(&chunk_rows, k)),
        published_any: input
            .chunks
            .iter()
            .any(|c| c.published() && !c.view_poses.is_empty()),
        mismatch_reached: input
            .chunks
            .iter()
            .any(|c| c.state.trim() == FLOORPLAN_MISMATCH),
        final_state: input.chunks.last().map(|c| c.state.clone()),
        view_rows,
        chunk_rows,
    }
}

/// `(count, longest)` of the maximal runs of published wrong chunks.
fn episodes(rows: &[OnlineChunkRow]) -> (usize, usize) {
    let (mut count, mut longest, mut run) = (0, 0, 0);
    for r in rows {
        if r.wrong {
            run += 1;
            if run == 1 {
                count += 1;
            }
            longest = longest.max(run);
        } else {
            run = 0;
        }
    }
    (count, longest)
}

fn first_fix(truth: &[(i64, Rigid3)], rows: &[OnlineChunkRow], mpu: f64) -> Option<FirstFix> {
    let fix = rows.iter().find(|r| r.correct)?;
    let (t0, _) = truth.first()?;
    let upto: Vec<&(i64, Rigid3)> = truth
        .iter()
        .take_while(|(s, _)| *s <= fix.stamp_ns + STAMP_TOLERANCE_NS)
        .collect();
    let metres = upto
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0].1.translation.vector, w[1].1.translation.vector);
            (b.xy() - a.xy()).norm() * mpu
        })
        .sum();
    Some(FirstFix {
        chunk_id: fix.chunk_id,
        views: upto.len(),
        seconds: (fix.stamp_ns - t0) as f64 * 1e-9,
        metres,
    })
}

fn kidnap_recovery(rows: &[OnlineChunkRow], kidnap_stamp_ns: i64) -> KidnapRecovery {
    let after: Vec<&OnlineChunkRow> = rows
        .iter()
        .filter(|r| r.stamp_ns >= kidnap_stamp_ns)
        .collect();
    let chunks_to_recovery = after.iter().position(|r| r.correct).map(|i| i + 1);
    KidnapRecovery {
        chunks_to_recovery,
        recovered: chunks_to_recovery.is_some_and(|c| c <= KIDNAP_RECOVERY_CHUNKS),
        wrong_chunks_after: after.iter().filter(|r| r.wrong).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_sim::trajectory::camera_mount;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    /// A camera on a robot at `(x, y)` facing `yaw`.
    fn cam(x: f64, y: f64, yaw: f64) -> Rigid3 {
        Rigid3::from_parts(
            Translation3::new(x, y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        ) * camera_mount(1.0, 0.0)
    }

    fn chunk(
        id: u32,
        stamp_s: f64,
        status: &str,
        state: &str,
        poses: Vec<(i64, Rigid3)>,
    ) -> OnlineChunk {
        OnlineChunk {
            chunk_id: id,
            stamp_ns: (stamp_s * 1e9) as i64,
            status: status.into(),
            state: state.into(),
            view_poses: poses,
        }
    }

    /// 9 views along x, 1 m apart, stamps 0..9 s.
    fn truth() -> Vec<(i64, Rigid3)> {
        (0..9)
            .map(|i| (i as i64 * 1_000_000_000, cam(i as f64, 0.0, 0.0)))
            .collect()
    }

    #[test]
    fn errors_are_on_the_floor() {
        let e = pose_error(&cam(3.0, 4.0, 0.0), &cam(0.0, 0.0, 0.0), 1.0).unwrap();
        assert!((e.position_m - 5.0).abs() < 1e-9 && e.angular_deg.abs() < 1e-9);
        // The camera sits 0.1 m ahead of the base: turning the base moves it a little.
        let e = pose_error(&cam(0.0, 0.0, 0.3), &cam(0.0, 0.0, 0.0), 1.0).unwrap();
        assert!((e.angular_deg - 0.3f64.to_degrees()).abs() < 1e-9);
        assert!((e.position_m - 0.2 * 0.15f64.sin()).abs() < 1e-9);
        let e = pose_error(&cam(3.0, 4.0, 0.0), &cam(0.0, 0.0, 0.0), 0.1).unwrap();
        assert!((e.position_m - 0.5).abs() < 1e-9);
    }

    #[test]
    fn first_published_poses_fixes_episodes_and_kidnap() {
        let t = truth();
        let at = |i: usize, dx: f64, yaw: f64| (t[i].0, cam(i as f64 + dx, 0.0, yaw));
        let chunks = vec![
            // Views 0-2: rejected.
            chunk(0, 2.0, "too few inliers", "NOT_LOCALIZED", vec![]),
            // Views 3-4 wrong (5 m off), then 5 wrong again (after a rejected chunk).
            chunk(
                1,
                4.0,
                "ok",
                "LOCALIZED",
                vec![at(3, 5.0, 0.0), at(4, 5.0, 0.0)],
            ),
            chunk(2, 4.5, "ambiguous", "AMBIGUOUS", vec![]),
            chunk(3, 5.0, "ok", "LOCALIZED", vec![at(5, 0.0, 1.0)]),
            // Views 6-8 correct; view 5 re-published correctly does not count.
            chunk(
                4,
                8.0,
                "ok",
                "LOCALIZED",
                vec![
                    at(5, 0.1, 0.0),
                    at(6, 0.1, 0.0),
                    at(7, 0.2, 0.0),
                    at(8, 0.6, 0.0),
                ],
            ),
        ];
        let input = OnlineInput {
            truth: t.clone(),
            chunks,
            kidnap_stamp_ns: Some(t[4].0),
            metres_per_unit: 1.0,
        };
        let m = online_metrics(&input);
        assert_eq!(m.views, 9);
        assert_eq!(m.views_published, 6);
        // Within (10 deg, 0.5 m): views 6, 7 (8 is 0.6 m off).
        assert!((m.recall - 2.0 / 9.0).abs() < 1e-12);
        // Late views 3..9: the same two of six.
        assert!((m.late_recall.unwrap() - 2.0 / 6.0).abs() < 1e-12);
        // Within (20 deg, 1 m): 6, 7, 8 of the six published.
        assert!((m.precision.unwrap() - 0.5).abs() < 1e-12);
        assert_eq!((m.chunks, m.chunks_published, m.chunks_wrong), (5, 3, 2));
        assert_eq!((m.wrong_episodes, m.longest_wrong_episode), (2, 1));
        let fix = m.first_fix.unwrap();
        assert_eq!((fix.chunk_id, fix.views), (4, 9));
        assert!((fix.seconds - 8.0).abs() < 1e-12 && (fix.metres - 8.0).abs() < 1e-9);
        // Chunks stamped from view 4 on: 1 (4 s), 2, 3, 4 -> correct at the 4th.
        let k = m.kidnap.unwrap();
        assert_eq!(k.chunks_to_recovery, Some(4));
        assert!(!k.recovered);
        assert_eq!(k.wrong_chunks_after, 2);
        assert!(m.published_any && !m.mismatch_reached);
        assert_eq!(m.final_state.as_deref(), Some("LOCALIZED"));
        assert_eq!(m.view_rows[5].first_chunk_id, Some(3));
    }

    #[test]
    fn nothing_published_on_a_wrong_floorplan() {
        let input = OnlineInput {
            truth: truth(),
            chunks: vec![
                chunk(0, 4.0, "no match", "NOT_LOCALIZED", vec![]),
                chunk(1, 8.0, "floorplan mismatch", FLOORPLAN_MISMATCH, vec![]),
            ],
            kidnap_stamp_ns: None,
            metres_per_unit: 1.0,
        };
        let m = online_metrics(&input);
        assert!(!m.published_any && m.mismatch_reached);
        assert_eq!(m.recall, 0.0);
        assert_eq!(m.precision, None);
        assert!(m.first_fix.is_none() && m.kidnap.is_none());
        assert_eq!(m.wrong_episodes, 0);
        let empty = online_metrics(&OnlineInput::default());
        assert_eq!((empty.views, empty.late_recall), (0, None));
    }
}
