//! The transform the node broadcasts (REP-105; nav2_amcl's conventions).
//!
//! - `tf_mode: map_odom`: map -> odom from each accepted chunk (the engine computes it),
//!   future-dated by `transform_tolerance` as amcl does, so that lookups at the newest sensor
//!   stamps succeed until the next chunk; between chunks the latest transform is republished
//!   every `1 / tf_publish_rate` s, stamped with the newest sensor stamp seen plus the
//!   tolerance. A republish only happens when that stamp moved on (tf2 warns about repeated
//!   stamps, `TF_REPEATED_DATA`), so stamps stay sensor time, never the wall clock.
//! - global localization reinitialized: the transform is forgotten ([`TfRepublisher::forget`])
//!   and nothing is broadcast until the engine sends a new one; stamps never go back.
//! - `tf_mode: none`: nothing (robot_localization fuses `floorplan_pose`).
//! - `tf_mode: map_base`: map -> `frames.base` from `floorplan_pose`, for robots without
//!   odometry only (REP-105 otherwise forbids it).

use fpl_engine::params::TfMode;
use fpl_msgs::builtin_interfaces::Time;
use fpl_msgs::geometry_msgs::{PoseWithCovarianceStamped, Transform, TransformStamped, Vector3};
use fpl_msgs::tf2_msgs::TFMessage;

/// The latest broadcast transform and when to send it again.
#[derive(Debug, Clone)]
pub struct TfRepublisher {
    mode: TfMode,
    tolerance_ns: i64,
    base_frame: String,
    latest: Option<TransformStamped>,
    latest_source_ns: i64,
    last_sent_ns: Option<i64>,
}

/// Seconds to nanoseconds.
pub fn seconds_to_ns(seconds: f64) -> i64 {
    (seconds * 1e9).round() as i64
}

impl TfRepublisher {
    /// A republisher for `mode`, future-dating by `transform_tolerance_s`.
    pub fn new(mode: TfMode, transform_tolerance_s: f64, base_frame: &str) -> Self {
        Self {
            mode,
            tolerance_ns: seconds_to_ns(transform_tolerance_s),
            base_frame: base_frame.to_string(),
            latest: None,
            latest_source_ns: 0,
            last_sent_ns: None,
        }
    }

    /// Changes the tolerance (a runtime parameter).
    pub fn set_tolerance(&mut self, transform_tolerance_s: f64) {
        self.tolerance_ns = seconds_to_ns(transform_tolerance_s);
    }

    /// The mode.
    pub fn mode(&self) -> TfMode {
        self.mode
    }

    /// The engine's map -> odom of a chunk: what to send now, if the mode sends it.
    pub fn on_map_odom(&mut self, msg: &TFMessage) -> Option<TFMessage> {
        if self.mode != TfMode::MapOdom {
            return None;
        }
        let tf = msg.transforms.last()?.clone();
        self.remember_and_send(tf)
    }

    /// A `floorplan_pose`: in `map_base` mode, map -> base to send now.
    pub fn on_pose(&mut self, pose: &PoseWithCovarianceStamped) -> Option<TFMessage> {
        if self.mode != TfMode::MapBase {
            return None;
        }
        let p = &pose.pose.pose;
        let tf = TransformStamped {
            header: pose.header.clone(),
            child_frame_id: self.base_frame.clone(),
            transform: Transform {
                translation: Vector3 {
                    x: p.position.x,
                    y: p.position.y,
                    z: p.position.z,
                },
                rotation: p.orientation,
            },
        };
        self.remember_and_send(tf)
    }

    fn remember_and_send(&mut self, tf: TransformStamped) -> Option<TFMessage> {
        self.latest_source_ns = tf.header.stamp.as_nanos();
        self.latest = Some(tf);
        self.message_at(self.latest_source_ns)
    }

    /// The periodic republish with the newest sensor stamp seen, if the stamp moved on.
    pub fn tick(&mut self, newest_sensor_ns: i64) -> Option<TFMessage> {
        self.latest.as_ref()?;
        self.message_at(newest_sensor_ns.max(self.latest_source_ns))
    }

    /// The latest transform stamped `base_ns + tolerance`, unless that stamp was sent.
    fn message_at(&mut self, base_ns: i64) -> Option<TFMessage> {
        let stamp_ns = base_ns.saturating_add(self.tolerance_ns);
        if self.last_sent_ns.is_some_and(|sent| stamp_ns <= sent) {
            return None;
        }
        let mut tf = self.latest.clone()?;
        tf.header.stamp = Time::from_nanos(stamp_ns);
        self.last_sent_ns = Some(stamp_ns);
        Some(TFMessage {
            transforms: vec![tf],
        })
    }

    /// The localization was reinitialized: forget the transform so that it is not
    /// republished. The last stamp sent is kept: a new transform is still sent only with a
    /// newer stamp (tf2 refuses repeated ones).
    pub fn forget(&mut self) {
        self.latest = None;
        self.latest_source_ns = 0;
    }

    /// Time jumped back: forget the transform (its stamps belong to the old timeline).
    pub fn reset(&mut self) {
        self.latest = None;
        self.last_sent_ns = None;
        self.latest_source_ns = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fpl_msgs::geometry_msgs::{Point, Pose, PoseWithCovariance, Quaternion};
    use fpl_msgs::std_msgs::Header;

    const S: i64 = 1_000_000_000;

    fn map_odom(stamp_ns: i64) -> TFMessage {
        TFMessage {
            transforms: vec![TransformStamped {
                header: Header {
                    stamp: Time::from_nanos(stamp_ns),
                    frame_id: "map".into(),
                },
                child_frame_id: "odom".into(),
                transform: Transform::default(),
            }],
        }
    }

    fn stamp(msg: &TFMessage) -> i64 {
        msg.transforms[0].header.stamp.as_nanos()
    }

    #[test]
    fn map_odom_is_future_dated_and_republished_only_with_newer_stamps() {
        let mut r = TfRepublisher::new(TfMode::MapOdom, 0.1, "base_link");
        assert!(r.tick(5 * S).is_none(), "nothing before the first chunk");
        let sent = r.on_map_odom(&map_odom(10 * S)).unwrap();
        assert_eq!(stamp(&sent), 10 * S + S / 10);
        assert!(r.tick(10 * S).is_none(), "same stamp again: not sent");
        let again = r.tick(11 * S).unwrap();
        assert_eq!(stamp(&again), 11 * S + S / 10);
        assert_eq!(again.transforms[0].child_frame_id, "odom");
        assert!(r.tick(11 * S).is_none());
        r.reset();
        assert!(r.tick(12 * S).is_none());
    }

    #[test]
    fn a_forgotten_transform_is_not_republished_and_a_new_one_is_sent() {
        let mut r = TfRepublisher::new(TfMode::MapOdom, 0.1, "base_link");
        r.on_map_odom(&map_odom(10 * S)).unwrap();
        assert!(r.tick(11 * S).is_some());
        r.forget();
        assert!(r.tick(12 * S).is_none(), "forgotten: nothing to republish");
        assert!(r.tick(13 * S).is_none());
        let fresh = r.on_map_odom(&map_odom(14 * S)).unwrap();
        assert_eq!(stamp(&fresh), 14 * S + S / 10);
        assert_eq!(stamp(&r.tick(15 * S).unwrap()), 15 * S + S / 10);
        // A new transform older than what was sent waits for the next newer stamp.
        r.forget();
        assert!(r.on_map_odom(&map_odom(12 * S)).is_none());
        assert_eq!(stamp(&r.tick(16 * S).unwrap()), 16 * S + S / 10);
    }

    #[test]
    fn modes_none_and_map_base() {
        let mut none = TfRepublisher::new(TfMode::None, 0.1, "base_link");
        assert!(none.on_map_odom(&map_odom(S)).is_none());
        assert!(none.tick(2 * S).is_none());
        let mut base = TfRepublisher::new(TfMode::MapBase, 0.0, "base_footprint");
        assert!(base.on_map_odom(&map_odom(S)).is_none());
        let pose = PoseWithCovarianceStamped {
            header: Header {
                stamp: Time::from_nanos(3 * S),
                frame_id: "map".into(),
            },
            pose: PoseWithCovariance {
                pose: Pose {
                    position: Point {
                        x: 1.0,
                        y: 2.0,
                        z: 0.0,
                    },
                    orientation: Quaternion::default(),
                },
                covariance: [0.0; 36],
            },
        };
        let sent = base.on_pose(&pose).unwrap();
        let tf = &sent.transforms[0];
        assert_eq!(tf.child_frame_id, "base_footprint");
        assert_eq!(tf.header.frame_id, "map");
        assert_eq!(tf.transform.translation.y, 2.0);
        assert_eq!(stamp(&sent), 3 * S);
    }
}
