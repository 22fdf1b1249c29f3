//! Gravity: the "down" direction of a reconstruction, in its reference frame (camera 0).
//!
//! SceneAligner levels every reconstruction with gravity before projecting it to a top-down
//! density map (paper Sec. 3.2; method.md §1.2). The authors take, per photo, GeoCalib's *up* vector,
//! negate it, rotate it into camera 0 and keep the spherical medoid. This module implements that
//! procedure exactly ([`spherical_medoid`], [`down_from_geocalib`]) and the weight-free sources
//! method.md §1.2 asks for: the odometry frame's -z ([`down_from_odometry`]), an IMU's accelerometer
//! ([`down_from_imu`]) and the upright-photo consensus ([`down_from_upright_cameras`], after
//! COLMAP's image-orientation aligner). [`solve_geocalib`] is GeoCalib's own calibration
//! (roll, pitch, focal) from the perspective fields its network predicts.
//!
//! Every function returns a unit vector pointing DOWN (along gravity) in the reference frame;
//! the ground frame (method.md §1.3) takes it as its +Y axis.

mod error;
mod geocalib;
mod medoid;
mod sensors;
mod upright;

pub use error::GravityError;
pub use geocalib::{
    FieldCamera, GEOCALIB_MULTIPLE, GEOCALIB_SHORT_SIDE, GeoCalibEstimate, GeoCalibFields,
    GeoCalibInputSize, GeoCalibParams, GeoCalibStop, PixelField, PixelFieldJacobian,
    RenderedFields, geocalib_input_size, pixel_field, pixel_field_jacobian,
    render_perspective_fields, roll_pitch_from_up, solve_geocalib, up_from_roll_pitch,
};
pub use medoid::{CameraUp, down_from_geocalib, down_from_geocalib_estimates, spherical_medoid};
pub use sensors::{ImuParams, STANDARD_GRAVITY_MPS2, down_from_imu, down_from_odometry};
pub use upright::{UprightParams, down_from_upright_cameras};

use nalgebra::{UnitVector3, Vector3};

/// Checks that `v` is finite and not (numerically) zero, and normalises it.
///
/// `index` names the offending input in the error.
fn unit_from_input(v: &Vector3<f64>, index: usize) -> Result<UnitVector3<f64>, GravityError> {
    if v.iter().any(|x| !x.is_finite()) {
        return Err(GravityError::NonFinite { index });
    }
    let norm = v.norm();
    if norm <= MIN_NORM {
        return Err(GravityError::ZeroVector { index, norm });
    }
    Ok(UnitVector3::new_unchecked(v / norm))
}

/// Vectors shorter than this cannot be normalised meaningfully.
const MIN_NORM: f64 = 1e-12;
