//! Localization over time: a dense belief over `map <- odom` on a grid of the drawing
//! ([`belief`]), moved by odometry and fed by each chunk's calibrated evidence ([`evidence`]);
//! [`localization`] reads places off it and decides what the robot may act on ([`state`]).
//! [`calibration`] turns a per-chunk candidate's score into a probability (chunks judged on
//! their own). Pure: no ROS, DDS, async runtime, files or clock.
#![deny(missing_docs)]

pub mod belief;
pub mod calibration;
pub mod candidate;
pub mod evidence;
pub mod localization;
pub mod params;
pub mod pose2;
pub mod state;

pub use candidate::SceneCandidate;
pub use localization::{Decision, Localization};
pub use params::TrackingParams;
pub use pose2::{Pose2, implied_map_from_odom, pose2_of, rigid_of};
pub use state::{TrackerState, Withheld};
