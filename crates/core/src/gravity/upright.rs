//! Upright-photo consensus: gravity from camera orientations alone (method.md §1.2).
//!
//! People hold cameras roughly upright, so each camera's +y axis (its "down" in OpenCV axes)
//! expressed in the reference frame is a noisy vote for gravity. The consensus follows COLMAP's
//! `EstimateGravityVectorFromImageOrientation` / `FindBestConsensusAxis`
//! (`colmap/estimators/coordinate_frame.cc`):
//! 1. every axis in turn is a candidate; its inliers are the axes within the angle threshold
//!    (COLMAP: cosine distance `1 - a . b <= 0.05`, i.e. about 18.2 degrees, our default);
//!    the candidate with the most inliers wins, ties going to the smaller sum of cosine
//!    distances, then to the first index;
//! 2. the estimate is the normalised mean of the winner's inliers (COLMAP stops here);
//! 3. our addition: re-select the inliers around the current mean and re-average, until the
//!    inlier set stops changing or `max_refinements` is reached. This removes the bias of
//!    step 1's centre being an input rather than the cluster's centre.

use super::{GravityError, unit_from_input};
use nalgebra::{Rotation3, UnitVector3, Vector3};

/// Parameters of the upright-photo consensus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UprightParams {
    /// Largest angle between an inlier axis and the consensus, degrees, in (0, 90).
    pub inlier_angle_deg: f64,
    /// Maximum number of re-selection rounds after COLMAP's estimate (0 = COLMAP exactly).
    pub max_refinements: usize,
}

impl Default for UprightParams {
    /// COLMAP's `max_axis_distance = 0.05` as an angle, and 10 refinement rounds.
    fn default() -> Self {
        Self {
            inlier_angle_deg: (1.0f64 - 0.05).acos().to_degrees(),
            max_refinements: 10,
        }
    }
}

impl UprightParams {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), GravityError> {
        let a = self.inlier_angle_deg;
        if !(a.is_finite() && a > 0.0 && a < 90.0) {
            return Err(GravityError::InvalidParameter {
                name: "inlier_angle_deg",
                value: a,
                reason: "must lie in (0, 90) degrees",
            });
        }
        Ok(())
    }
}

/// Down direction from the orientations `reference_from_camera` of upright photos.
pub fn down_from_upright_cameras(
    reference_from_cameras: &[Rotation3<f64>],
    params: &UprightParams,
) -> Result<UnitVector3<f64>, GravityError> {
    params.validate()?;
    let axes = reference_from_cameras
        .iter()
        .enumerate()
        .map(|(i, r)| unit_from_input(&(r * Vector3::y()), i))
        .collect::<Result<Vec<_>, _>>()?;
    let max_distance = 1.0 - params.inlier_angle_deg.to_radians().cos();
    let seed =
        best_consensus_axis(&axes, max_distance).ok_or(GravityError::Empty { what: "cameras" })?;
    let mut inliers = inliers_of(&axes, &seed, max_distance);
    let mut down = mean_direction(&axes, &inliers).unwrap_or(seed);
    for _ in 0..params.max_refinements {
        let next = inliers_of(&axes, &down, max_distance);
        if next == inliers || next.is_empty() {
            break;
        }
        inliers = next;
        down = mean_direction(&axes, &inliers).unwrap_or(down);
    }
    Ok(down)
}

/// COLMAP's candidate selection: the input axis with the most inliers (then the smallest sum
/// of cosine distances, then the first index). `None` for no axes.
fn best_consensus_axis(axes: &[UnitVector3<f64>], max_distance: f64) -> Option<UnitVector3<f64>> {
    let mut best: Option<(usize, f64, UnitVector3<f64>)> = None;
    for candidate in axes {
        let distances = axes
            .iter()
            .map(|a| 1.0 - candidate.dot(a))
            .filter(|d| *d <= max_distance);
        let (count, sum) = distances.fold((0usize, 0.0), |(c, s), d| (c + 1, s + d));
        let better = best.is_none_or(|(best_count, best_sum, _)| {
            count > best_count || (count == best_count && sum < best_sum)
        });
        if better {
            best = Some((count, sum, *candidate));
        }
    }
    best.map(|(_, _, axis)| axis)
}

/// Indices of the axes within `max_distance` (cosine distance) of `centre`.
fn inliers_of(
    axes: &[UnitVector3<f64>],
    centre: &UnitVector3<f64>,
    max_distance: f64,
) -> Vec<usize> {
    axes.iter()
        .enumerate()
        .filter(|(_, a)| 1.0 - centre.dot(a) <= max_distance)
        .map(|(i, _)| i)
        .collect()
}

/// Normalised mean of the selected axes; `None` when it vanishes.
fn mean_direction(axes: &[UnitVector3<f64>], selected: &[usize]) -> Option<UnitVector3<f64>> {
    let sum: Vector3<f64> = selected
        .iter()
        .filter_map(|&i| axes.get(i))
        .map(|a| a.into_inner())
        .sum();
    UnitVector3::try_new(sum, 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A camera whose "down" (+y) is `down` tilted by small random pitch/roll and any yaw.
    fn camera(rng: &mut ChaCha8Rng, tilt_rad: f64) -> Rotation3<f64> {
        let yaw = Rotation3::from_axis_angle(&Vector3::y_axis(), rng.random_range(-3.0..3.0));
        let pitch =
            Rotation3::from_axis_angle(&Vector3::x_axis(), rng.random_range(-tilt_rad..tilt_rad));
        let roll =
            Rotation3::from_axis_angle(&Vector3::z_axis(), rng.random_range(-tilt_rad..tilt_rad));
        yaw * pitch * roll
    }

    #[test]
    fn consensus_recovers_down_despite_rotated_photos() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let world = Rotation3::from_euler_angles(0.2, -0.1, 0.4);
        let mut cams: Vec<_> = (0..30).map(|_| world * camera(&mut rng, 0.08)).collect();
        // Portrait photos stored sideways: their +y is horizontal.
        let sideways = Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
        for c in cams.iter_mut().take(8) {
            *c *= sideways;
        }
        let truth = world * Vector3::y();
        let g = down_from_upright_cameras(&cams, &UprightParams::default()).unwrap();
        let error_deg = g.dot(&truth).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(error_deg < 1.5, "error {error_deg} deg");
        // The refinement must not be worse than COLMAP's single step.
        let colmap = UprightParams {
            max_refinements: 0,
            ..UprightParams::default()
        };
        let g0 = down_from_upright_cameras(&cams, &colmap).unwrap();
        let error0_deg = g0.dot(&truth).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(error_deg <= error0_deg + 0.5, "{error_deg} vs {error0_deg}");
    }

    #[test]
    fn single_camera_gives_its_y_axis() {
        let r = Rotation3::from_euler_angles(0.3, 0.2, 0.1);
        let g = down_from_upright_cameras(&[r], &UprightParams::default()).unwrap();
        assert!((g.into_inner() - r * Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn rejects_empty_nan_and_bad_threshold() {
        assert_eq!(
            down_from_upright_cameras(&[], &UprightParams::default()),
            Err(GravityError::Empty { what: "cameras" })
        );
        let nan = Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_element(f64::NAN));
        assert_eq!(
            down_from_upright_cameras(&[Rotation3::identity(), nan], &UprightParams::default()),
            Err(GravityError::NonFinite { index: 1 })
        );
        let bad = UprightParams {
            inlier_angle_deg: 95.0,
            ..UprightParams::default()
        };
        assert!(matches!(
            down_from_upright_cameras(&[Rotation3::identity()], &bad),
            Err(GravityError::InvalidParameter { .. })
        ));
    }
}
