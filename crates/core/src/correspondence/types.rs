//! The correspondence type shared by matchers and the Sim(2) RANSAC.

use nalgebra::Point2;
use serde::{Deserialize, Serialize};

/// One putative match from a density-map pixel to a floorplan pixel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Correspondence {
    /// Continuous density-map pixel coordinates (u right, v down).
    pub source: Point2<f64>,
    /// Continuous floorplan pixel coordinates (u right, v down).
    pub target: Point2<f64>,
    /// Matcher confidence in [0, 1]; 1 when the matcher gives none.
    pub confidence: f64,
}
