//! Localization over time inside the engine: each chunk's candidate alignments and the
//! odometry travelled since the previous chunk go into the [`Tracker`]; what comes out is a
//! [`Decision`]: the tracker's state, and the `map <- odom` to publish only when the robot
//! may act on it.
//!
//! - Candidates: every [`SceneCandidate`] (the RANSAC-fitted best and the matcher's
//!   alternatives) becomes the `map <- odom` its views imply
//!   ([`implied_map_from_odom`]) with the calibrated probability of its rank and score
//!   ([`super::calibration`]). Its covariance is the alignment's uncertainty at the robot
//!   ([`CANDIDATE_SIGMA_M`], [`CANDIDATE_SIGMA_RAD`]) carried to `map <- odom`: a yaw error
//!   turns the odom origin about the robot, so it moves the translation by the lever arm.
//! - Odometry: the path length and the turning of the views' cameras in odom since the last
//!   chunk drive [`Tracker::predict`].
//! - Publish gate: LOCALIZED, at least `tracker.min_travel_m` of travel since the tracker
//!   (re)started, and, once a leader has been published, a different leader only after it led
//!   `tracker.switch_chunks` consecutive chunks (hysteresis).

use super::calibration;
use super::tracker::{
    Candidate, Pose2, Tracker, TrackerError, TrackerParams, TrackerState, TrackerStatus,
    implied_map_from_odom,
};
use crate::candidate::SceneCandidate;
use crate::params::TrackingParams;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::frames::yaw_of;
use nalgebra::{Matrix2, Matrix3, Translation3, UnitQuaternion, Vector2, Vector3};
use std::fmt;

/// Standard deviation of a candidate's robot position in the map, metres.
pub const CANDIDATE_SIGMA_M: f64 = 0.3;
/// Standard deviation of a candidate's robot heading in the map, radians (about 3 degrees).
pub const CANDIDATE_SIGMA_RAD: f64 = 0.05;
/// Share of the mass an operator's initial pose takes when it arrives.
pub const INITIAL_POSE_WEIGHT: f64 = 0.8;

impl fmt::Display for TrackerState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use fpl_msgs::floorplan_localizer as names;
        f.write_str(match self {
            TrackerState::NotLocalized => names::STATE_NOT_LOCALIZED,
            TrackerState::Ambiguous => names::STATE_AMBIGUOUS,
            TrackerState::Localized => names::STATE_LOCALIZED,
            TrackerState::Lost => names::STATE_LOST,
            TrackerState::FloorplanMismatch => names::STATE_FLOORPLAN_MISMATCH,
        })
    }
}

/// What the tracker made of a chunk.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The state and the leader after the chunk.
    pub status: TrackerStatus,
    /// The `map <- odom` to publish, when the robot may act on it.
    pub publish: Option<Pose2>,
    /// Why nothing is published (empty when something is).
    pub reason: String,
    /// Covariance of the whole mixture about the published pose (x, y, yaw of `map <- odom`).
    pub covariance: Matrix3<f64>,
    /// Every hypothesis' `map <- odom`, most probable first.
    pub hypotheses: Vec<Pose2>,
}

/// The tracker and the bookkeeping around it.
#[derive(Debug, Clone)]
pub struct Localization {
    tracker: Tracker,
    min_travel_m: f64,
    switch_chunks: usize,
    last_camera: Option<Rigid3>,
    travelled_m: f64,
    published_leader: Option<u64>,
    challenger: Option<(u64, usize)>,
    last_state: Option<TrackerState>,
}

/// The planar pose of a z-up rigid transform: x, y and the yaw about z.
pub fn pose2_of(t: &Rigid3) -> Pose2 {
    Pose2::new(
        t.translation.vector.x,
        t.translation.vector.y,
        yaw_of(&t.rotation),
    )
}

/// A planar pose as a rigid transform (z = 0, yaw about z).
pub fn rigid_of(p: &Pose2) -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(p.x, p.y, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw),
    )
}

/// d(R(yaw) p)/d(yaw).
fn rotated_derivative(yaw: f64, p: &Vector2<f64>) -> Vector2<f64> {
    let (s, c) = yaw.sin_cos();
    Matrix2::new(-s, -c, c, -s) * p
}

/// The covariance of `map <- odom` for a robot pose in the map known to `cov_robot` (x, y,
/// yaw), the robot being at `robot_in_odom`: `t = p_map - R(yaw) p_odom`.
pub fn map_from_odom_covariance(
    map_from_odom: &Pose2,
    robot_in_odom: &Vector2<f64>,
    cov_robot: &Matrix3<f64>,
) -> Matrix3<f64> {
    let d = -rotated_derivative(map_from_odom.yaw, robot_in_odom);
    let j = Matrix3::new(1.0, 0.0, d.x, 0.0, 1.0, d.y, 0.0, 0.0, 1.0);
    j * cov_robot * j.transpose()
}

/// The covariance of the robot's pose in the map (x, y, yaw) given `map <- odom`'s: `p_map =
/// R(yaw) p_odom + t`.
pub fn robot_covariance(
    map_from_odom: &Pose2,
    robot_in_odom: &Vector2<f64>,
    cov_map_from_odom: &Matrix3<f64>,
) -> Matrix3<f64> {
    let d = rotated_derivative(map_from_odom.yaw, robot_in_odom);
    let j = Matrix3::new(1.0, 0.0, d.x, 0.0, 1.0, d.y, 0.0, 0.0, 1.0);
    j * cov_map_from_odom * j.transpose()
}

/// The heading of a camera's optical axis in odom (about z).
fn heading(camera: &Rigid3) -> f64 {
    let z = camera.rotation * Vector3::z();
    z.y.atan2(z.x)
}

/// Path length and absolute turning through `cameras`, starting from `from`.
fn travel(from: Option<&Rigid3>, cameras: &[Rigid3]) -> (f64, f64) {
    let mut prev = from;
    let (mut metres, mut turned) = (0.0, 0.0);
    for c in cameras {
        if let Some(p) = prev {
            let d = c.translation.vector - p.translation.vector;
            metres += d.xy().norm();
            let w = heading(c) - heading(p);
            turned += w.sin().atan2(w.cos()).abs();
        }
        prev = Some(c);
    }
    (metres, turned)
}

impl Localization {
    /// A tracker from `tracker.*` for a map of `map_area` square map units.
    pub fn new(params: &TrackingParams, map_area: f64) -> Result<Self, TrackerError> {
        let tracker = Tracker::new(TrackerParams {
            map_area,
            ..TrackerParams::from(params)
        })?;
        Ok(Self {
            tracker,
            min_travel_m: params.min_travel_m,
            switch_chunks: params.switch_chunks,
            last_camera: None,
            travelled_m: 0.0,
            published_leader: None,
            challenger: None,
            last_state: None,
        })
    }

    /// The state after the latest chunk, if any was seen.
    pub fn state(&self) -> Option<TrackerState> {
        self.last_state
    }

    /// Forgets every hypothesis and the travel so far.
    pub fn reset(&mut self) {
        self.tracker.reset();
        self.travelled_m = 0.0;
        self.published_leader = None;
        self.challenger = None;
        self.last_state = None;
    }

    /// An operator's pose of the robot in the map (x, y, yaw, with its covariance) at a time
    /// the robot was at `odom_from_robot`.
    pub fn initial_pose(
        &mut self,
        map_from_robot: &Rigid3,
        cov_robot: &Matrix3<f64>,
        odom_from_robot: &Rigid3,
    ) -> Result<(), TrackerError> {
        let map_from_odom = pose2_of(&(map_from_robot * odom_from_robot.inverse()));
        let robot = odom_from_robot.translation.vector.xy();
        let covariance = map_from_odom_covariance(&map_from_odom, &robot, cov_robot);
        self.published_leader = None;
        self.challenger = None;
        self.tracker.apply_prior(&Candidate {
            map_from_odom,
            covariance,
            probability: INITIAL_POSE_WEIGHT,
        })
    }

    /// The candidates of a chunk whose views stood at `odom_from_cameras`.
    pub fn candidates(
        candidates: &[SceneCandidate],
        odom_from_cameras: &[Rigid3],
    ) -> Vec<Candidate> {
        let n = odom_from_cameras.len().max(1) as f64;
        let robot: Vector2<f64> = odom_from_cameras
            .iter()
            .map(|c| c.translation.vector.xy())
            .sum::<Vector2<f64>>()
            / n;
        let cov_robot = Matrix3::from_diagonal(&Vector3::new(
            CANDIDATE_SIGMA_M * CANDIDATE_SIGMA_M,
            CANDIDATE_SIGMA_M * CANDIDATE_SIGMA_M,
            CANDIDATE_SIGMA_RAD * CANDIDATE_SIGMA_RAD,
        ));
        candidates
            .iter()
            .filter_map(|c| {
                let map_from_odom = implied_map_from_odom(&c.map_from_cameras, odom_from_cameras)?;
                Some(Candidate {
                    map_from_odom,
                    covariance: map_from_odom_covariance(&map_from_odom, &robot, &cov_robot),
                    probability: calibration::probability(c.rank, c.score),
                })
            })
            .collect()
    }

    /// One chunk: views at `odom_from_cameras`, its candidates (empty when it was rejected
    /// before the matcher or RANSAC found anything), and the candidates of the accumulated
    /// submap whose views stood at `submap_cameras` (both empty without a submap).
    pub fn on_chunk(
        &mut self,
        odom_from_cameras: &[Rigid3],
        candidates: &[SceneCandidate],
        submap_candidates: &[SceneCandidate],
        submap_cameras: &[Rigid3],
    ) -> Result<Decision, TrackerError> {
        let (metres, turned) = travel(self.last_camera.as_ref(), odom_from_cameras);
        if let Some(last) = odom_from_cameras.last() {
            self.last_camera = Some(*last);
        }
        self.travelled_m += metres;
        self.tracker.predict(metres, turned)?;
        let candidates = Self::candidates(candidates, odom_from_cameras);
        self.tracker.update(&candidates)?;
        if !submap_candidates.is_empty() {
            let verify = Self::candidates(submap_candidates, submap_cameras);
            self.tracker.verify(&verify)?;
        }
        let status = self.tracker.status();
        self.last_state = Some(status.state);
        let hypotheses = self
            .tracker
            .hypotheses()
            .iter()
            .map(|h| h.map_from_odom)
            .collect();
        let (publish, reason) = self.gate(&status);
        let about = publish.or(status.leader.map(|l| l.map_from_odom));
        let covariance = about
            .and_then(|p| self.tracker.mixture_covariance(&p))
            .unwrap_or_else(Matrix3::zeros);
        Ok(Decision {
            status,
            publish,
            reason,
            covariance,
            hypotheses,
        })
    }

    /// The publish gate (module doc).
    fn gate(&mut self, status: &TrackerStatus) -> (Option<Pose2>, String) {
        let Some(leader) = status.leader else {
            self.challenger = None;
            return (None, format!("{}: no hypothesis yet", status.state));
        };
        if status.state != TrackerState::Localized {
            self.challenger = None;
            if matches!(
                status.state,
                TrackerState::Lost | TrackerState::FloorplanMismatch
            ) {
                self.published_leader = None;
            }
            return (
                None,
                format!(
                    "{}: leading hypothesis {:.2} probable ({} hypotheses, no hypothesis {:.2})",
                    status.state, leader.probability, status.hypotheses, status.null_probability
                ),
            );
        }
        if self.travelled_m < self.min_travel_m {
            return (
                None,
                format!(
                    "{}: waiting for motion ({:.2} m of {:.2} m travelled)",
                    status.state, self.travelled_m, self.min_travel_m
                ),
            );
        }
        match self.published_leader {
            Some(id) if id != leader.id => {
                let count = match self.challenger {
                    Some((c, n)) if c == leader.id => n + 1,
                    _ => 1,
                };
                self.challenger = Some((leader.id, count));
                if count < self.switch_chunks {
                    return (
                        None,
                        format!(
                            "{}: new leading hypothesis, {count} of {} chunks before switching",
                            status.state, self.switch_chunks
                        ),
                    );
                }
            }
            _ => {}
        }
        self.published_leader = Some(leader.id);
        self.challenger = None;
        (Some(leader.map_from_odom), String::new())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_core::frames::Sim2;

    fn camera(x: f64, y: f64, yaw: f64) -> Rigid3 {
        // Optical frame looking along `yaw` in a z-up frame.
        let optical = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix(
            &Matrix3::new(0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0),
        ));
        Rigid3::from_parts(
            Translation3::new(x, y, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * optical,
        )
    }

    fn candidate(
        rank: usize,
        score: f64,
        map_from_odom: &Rigid3,
        odom: &[Rigid3],
    ) -> SceneCandidate {
        SceneCandidate {
            rank,
            score,
            plan_from_density: Sim2::identity(),
            map_from_cameras: odom.iter().map(|c| map_from_odom * c).collect(),
        }
    }

    #[test]
    fn heading_and_travel_follow_the_cameras() {
        assert!((heading(&camera(0.0, 0.0, 0.4)) - 0.4).abs() < 1e-12);
        let cams = [
            camera(0.0, 0.0, 0.0),
            camera(3.0, 4.0, 0.5),
            camera(3.0, 4.0, -0.5),
        ];
        let (m, t) = travel(None, &cams);
        assert!(
            (m - 5.0).abs() < 1e-12 && (t - 1.5).abs() < 1e-12,
            "{m} {t}"
        );
        let (m, _) = travel(Some(&camera(-1.0, 0.0, 0.0)), &cams[..1]);
        assert!((m - 1.0).abs() < 1e-12);
    }

    #[test]
    fn covariances_carry_the_yaw_lever_arm_both_ways() {
        let p = Pose2::new(1.0, 2.0, 0.3);
        let robot = Vector2::new(10.0, 0.0);
        let cov = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.0025));
        let c = map_from_odom_covariance(&p, &robot, &cov);
        // 10 m lever arm, 0.05 rad: 0.5 m of translation spread.
        assert!((c[(0, 0)] + c[(1, 1)] - 0.02 - 0.25).abs() < 1e-9, "{c}");
        let back = robot_covariance(&p, &robot, &c);
        assert!((back - cov).abs().max() < 1e-12, "{back}");
    }

    #[test]
    fn consistent_chunks_publish_after_motion_and_a_wrong_one_does_not_switch() {
        let params = TrackingParams::default();
        let mut loc = Localization::new(&params, 2500.0).unwrap();
        let truth = rigid_of(&Pose2::new(4.0, -2.0, 0.6));
        let wrong = rigid_of(&Pose2::new(-15.0, 9.0, 2.0));
        let mut published = Vec::new();
        for k in 0..6 {
            let x = f64::from(k) * 2.0;
            let odom: Vec<Rigid3> = (0..5)
                .map(|i| {
                    camera(
                        x + 0.4 * f64::from(i),
                        0.1 * f64::from(i),
                        0.05 * f64::from(i),
                    )
                })
                .collect();
            let mut cands = vec![candidate(0, 0.9, &truth, &odom)];
            if k == 4 {
                // A confident wrong chunk: the leader must not jump to it.
                cands = vec![candidate(0, 0.95, &wrong, &odom)];
            }
            let d = loc.on_chunk(&odom, &cands, &[], &[]).unwrap();
            published.push(d.publish);
            if let Some(p) = d.publish {
                let t = pose2_of(&truth);
                assert!(p.minus(&t).norm() < 0.05, "chunk {k}: {p:?}");
                assert!(d.reason.is_empty());
            } else {
                assert!(!d.reason.is_empty());
            }
        }
        assert!(published[0].is_none(), "one chunk is never enough");
        assert!(published[5].is_some(), "{published:?}");
        assert_eq!(loc.state(), Some(TrackerState::Localized));
        loc.reset();
        assert_eq!(loc.state(), None);
    }

    #[test]
    fn an_initial_pose_then_one_agreeing_chunk_localizes() {
        let params = TrackingParams::default();
        let mut loc = Localization::new(&params, 2500.0).unwrap();
        let truth = rigid_of(&Pose2::new(4.0, -2.0, 0.6));
        let odom_robot = rigid_of(&Pose2::new(1.0, 0.0, 0.0));
        let map_robot = truth * odom_robot;
        let cov = Matrix3::from_diagonal(&Vector3::new(0.25, 0.25, 0.07));
        loc.initial_pose(&map_robot, &cov, &odom_robot).unwrap();
        let odom: Vec<Rigid3> = (0..5)
            .map(|i| camera(1.0 + 0.4 * f64::from(i), 0.0, 0.0))
            .collect();
        let d = loc
            .on_chunk(&odom, &[candidate(0, 0.8, &truth, &odom)], &[], &[])
            .unwrap();
        assert_eq!(d.status.state, TrackerState::Localized, "{d:?}");
        assert!(d.publish.is_some());
    }
}
