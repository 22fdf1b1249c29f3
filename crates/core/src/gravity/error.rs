//! The error type of the gravity estimators.

use thiserror::Error;

/// Why a down direction could not be estimated.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum GravityError {
    /// No input direction, camera or sample was given.
    #[error("no {what} given: at least one is required")]
    Empty {
        /// What was missing ("directions", "cameras", "IMU samples").
        what: &'static str,
    },
    /// An input vector or rotation has a NaN or infinite entry.
    #[error("input {index} has a non-finite entry")]
    NonFinite {
        /// Index of the offending input.
        index: usize,
    },
    /// An input vector is (numerically) zero and has no direction.
    #[error("input {index} is a zero vector (norm {norm:.3e})")]
    ZeroVector {
        /// Index of the offending input.
        index: usize,
        /// Its norm.
        norm: f64,
    },
    /// The mean accelerometer reading is not close to gravity: the sensor moved, is
    /// miscalibrated, or reports in other units.
    #[error(
        "mean specific force {magnitude_mps2:.3} m/s^2 is outside {min_mps2:.3}..{max_mps2:.3} m/s^2"
    )]
    ImplausibleMagnitude {
        /// Norm of the mean accelerometer sample.
        magnitude_mps2: f64,
        /// Smallest accepted norm.
        min_mps2: f64,
        /// Largest accepted norm.
        max_mps2: f64,
    },
    /// An input has the wrong number of elements.
    #[error("{what} has {actual} elements, expected {expected}")]
    ShapeMismatch {
        /// Which input.
        what: &'static str,
        /// The number its shape requires.
        expected: usize,
        /// The number given.
        actual: usize,
    },
    /// No pixel has a finite observation with a positive confidence.
    #[error("no pixel has a positive confidence ({valid} finite observations, all weightless)")]
    NoConfidentPixels {
        /// Number of finite observations (up and latitude) found.
        valid: usize,
    },
    /// An iterative estimate became NaN or infinite.
    #[error("the {what} became non-finite")]
    NonFiniteEstimate {
        /// What became non-finite ("cost", "step", "estimate").
        what: &'static str,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
}
