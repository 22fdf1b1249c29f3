//! Localization over time: hypotheses of `map <- odom` chained across chunks by odometry
//! ([`tracker`]), fed with each chunk's candidate alignments ([`candidate`]) weighed by a
//! calibration of the matcher's scores ([`calibration`]); [`localization`] decides what the
//! robot may act on. Pure: no ROS, DDS, async runtime, files or clock.
#![deny(missing_docs)]

pub mod belief;
pub mod calibration;
pub mod candidate;
pub mod evidence;
pub mod localization;
pub mod params;
pub mod tracker;

pub use candidate::SceneCandidate;
pub use params::TrackingParams;
