//! The parameters of localization over time (`tracker.*`), declared once with their ranges.

use fpl_core::param_group;
use fpl_core::params::Range;

/// Largest accepted odometry drift rate (per metre or per radian): 100 %.
pub const MAX_DRIFT: f64 = 1.0;
/// Largest standard deviation of a pose prior's position, metres (parameters and
/// `/initialpose` alike: larger ones overflow the Gaussian's products into NaN poses).
pub const MAX_PRIOR_SIGMA_M: f64 = 1e4;
/// Largest standard deviation of a pose prior's yaw, radians.
pub const MAX_PRIOR_SIGMA_RAD: f64 = 10.0;

param_group! {
    /// Localization over time (`tracker.*`): a dense belief over map <- odom moved by odometry.
    pub struct TrackingParams {
        /// Robot mode: chain chunks by odometry and publish only when LOCALIZED; false = each chunk on its own.
        enabled: bool = true,
        /// Odometry translation drift, standard deviation per metre travelled.
        drift_m_per_m: f64 = 0.05 => Range::closed(0.0, MAX_DRIFT),
        /// Odometry yaw drift, standard deviation per radian turned.
        drift_rad_per_rad: f64 = 0.05 => Range::closed(0.0, MAX_DRIFT),
        /// Odometry yaw drift, standard deviation (rad) per metre travelled.
        drift_rad_per_m: f64 = 0.01 => Range::closed(0.0, MAX_DRIFT),
        /// Cell side of the belief on the drawing, metres.
        cell_m: f64 = 0.2 => Range::closed(0.05, 2.0),
        /// Yaw bins of the belief over the full circle.
        yaw_bins: usize = 72 => Range::closed(8.0, 360.0),
        /// Probability per metre that the robot was carried elsewhere (mass spread over the drawing).
        kidnap_per_m: f64 = 0.01 => Range::closed(0.0, 1.0),
        /// Probability per metre that the drawing stops explaining the views (mass to "no place").
        null_per_m: f64 = 0.005 => Range::closed(0.0, 1.0),
        /// Mass of "no place on this drawing" at the start.
        null_prior: f64 = 0.2 => Range::closed(0.0, 0.99),
        /// Weight of a chunk's calibrated evidence (1 = as calibrated on the training split).
        evidence_weight: f64 = 1.0 => Range::above(0.0, 1.0),
        /// LOCALIZED needs the leading place to hold at least this much of the probability.
        localized_probability: f64 = 0.95 => Range::above(0.0, 1.0),
        /// LOCALIZED needs the leading place supported by the evidence of at least this many chunks.
        min_support: usize = 2 => Range::closed(1.0, 1000.0),
        /// LOCALIZED needs the chunks since localization started to span at least this much travel (m).
        min_travel_m: f64 = 1.0 => Range::closed(0.0, 1e4),
        /// A new leading place must lead this many consecutive chunks before poses switch to it.
        switch_chunks: usize = 2 => Range::closed(1.0, 1000.0),
        /// A place is the belief's mass within this distance of its centre (m).
        mode_radius_m: f64 = 1.0 => Range::above(0.0, 100.0),
        /// ... and within this yaw (deg).
        mode_radius_deg: f64 = 15.0 => Range::above(0.0, 180.0),
        /// While LOCALIZED a chunk is scored within this distance of the fix (m); else everywhere.
        window_m: f64 = 5.0 => Range::above(0.0, 1e4),
        /// ... and within this yaw of it (deg).
        window_deg: f64 = 20.0 => Range::above(0.0, 180.0),
        /// Chunks merged in odom into the submap that refines the fix (0 or 1 = the chunk alone).
        submap_chunks: usize = 3 => Range::closed(0.0, 20.0),
        /// Most places reported (~/hypotheses).
        max_hypotheses: usize = 20 => Range::closed(1.0, 1000.0),
        /// Start from tracker.initial_pose instead of global localization.
        set_initial_pose: bool = false,
        /// [x, y, yaw] of frames.base in frames.map used when set_initial_pose is true.
        initial_pose: [f64; 3] = [0.0, 0.0, 0.0] => Range::closed(-1e7, 1e7),
        /// Standard deviation of the initial pose's x and y (m).
        initial_pose_sigma_m: f64 = 0.5 => Range::above(0.0, MAX_PRIOR_SIGMA_M),
        /// Standard deviation of the initial pose's yaw (rad).
        initial_pose_sigma_rad: f64 = 0.26 => Range::above(0.0, MAX_PRIOR_SIGMA_RAD),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_drifts_are_refused_by_name() {
        for value in [1e100, 1e308, f64::INFINITY, f64::NAN, -1e-9] {
            let p = TrackingParams {
                drift_rad_per_m: value,
                ..TrackingParams::default()
            };
            let err = p.validate().unwrap_err();
            assert_eq!(err.field, "drift_rad_per_m", "{value}");
            assert!(err.reason.contains("[0, 1]"), "{err}");
        }
        assert!(TrackingParams::default().validate().is_ok());
    }
}
