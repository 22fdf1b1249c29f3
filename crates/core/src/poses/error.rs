//! The error type of the pose conversions.

use thiserror::Error;

/// Why a pose conversion failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum PoseError {
    /// A field of the floorplan geometry is out of range.
    #[error("invalid map geometry: {field} = {value} ({reason})")]
    InvalidGeometry {
        /// Field name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// A transform of the chain has a non-finite parameter or a non-positive scale.
    #[error("transform {name} is not a valid similarity (scale {scale})")]
    InvalidTransform {
        /// Which transform (`density_from_ground_flipped`, ...).
        name: &'static str,
        /// Its scale.
        scale: f64,
    },
    /// The floor height is NaN or infinite.
    #[error("floor height y = {floor_y} is not finite")]
    NonFiniteFloor {
        /// The given floor height.
        floor_y: f64,
    },
    /// The camera looks straight up or down: its yaw is undefined.
    #[error("optical axis is vertical (horizontal component {horizontal_norm:.3e}): yaw undefined")]
    VerticalOpticalAxis {
        /// Norm of the optical axis' horizontal part.
        horizontal_norm: f64,
    },
}
