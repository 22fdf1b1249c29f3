//! The error type of the metrics.

use thiserror::Error;

/// Why the metrics could not be computed.
#[derive(Debug, Error, PartialEq)]
pub enum MetricsError {
    /// The input has no scene.
    #[error("no scenes given")]
    NoScenes,
    /// A scene has no view: its recalls are undefined.
    #[error("scene {scene_index}: no views")]
    EmptyScene {
        /// Index of the scene.
        scene_index: usize,
    },
    /// The plan width or height is zero.
    #[error("scene {scene_index}: plan size {width_px} x {height_px} px must be positive")]
    InvalidPlanSize {
        /// Index of the scene.
        scene_index: usize,
        /// Given width.
        width_px: u32,
        /// Given height.
        height_px: u32,
    },
    /// The resolution is negative or not finite.
    #[error(
        "scene {scene_index}: resolution {value} m/px must be finite and >= 0 (0 or null = unknown)"
    )]
    InvalidResolution {
        /// Index of the scene.
        scene_index: usize,
        /// Given value.
        value: f64,
    },
    /// Positions are in metres but the resolution, needed for the plan diagonal, is unknown.
    #[error("scene {scene_index}: positions in map_m need a known resolution_m_per_px")]
    ResolutionRequired {
        /// Index of the scene.
        scene_index: usize,
    },
    /// A pose is malformed.
    #[error("scene {scene_index} view {view_index}: {which} pose {reason}")]
    InvalidPose {
        /// Index of the scene.
        scene_index: usize,
        /// Index of the view in the scene.
        view_index: usize,
        /// "truth" or "predicted".
        which: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
    /// A correspondence has a NaN or infinite coordinate.
    #[error("scene {scene_index} correspondence {index}: non-finite coordinate")]
    NonFiniteCorrespondence {
        /// Index of the scene.
        scene_index: usize,
        /// Index of the correspondence.
        index: usize,
    },
    /// A metric parameter is out of range.
    #[error("invalid metric parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
}
