//! The SceneAligner method as a pure library: no ROS, DDS, async runtime, ONNX or file I/O.
//!
//! Data flows one way (SceneAligner Sec. 3; method.md §1):
//! gravity -> ground frame -> density map -> correspondences -> Sim(2) RANSAC -> poses -> metrics.
//!
//! # Conventions shared by every module
//! - Transforms are named `target_from_source` and compose right to left.
//! - The *ground frame* (method.md §1.3) is a rotation of the reconstruction's reference frame
//!   (camera 0): +Y points down along gravity, X and Z span the horizontal plane.
//!   Its horizontal coordinates are written `(x, z)`.
//! - 2D image-like frames (density pixels, floorplan pixels) have u to the right and v down,
//!   continuous coordinates with the centre of integer pixel `(i, j)` at `(i + 0.5, j + 0.5)`.
//! - Seen from above, `(x, z) -> (u, v)` flips one axis (v = -z up to scale and offset), and so
//!   does floorplan pixels -> map metres (y = H - v). Such a map is stored as a [`frames::Sim2`]
//!   applied to the flipped point `(a, -b)`; [`flip_y`] is that flip.
//! - The map frame follows REP-103 (x, y horizontal, z up), metres, radians.
#![deny(missing_docs)]

pub mod cloud;
pub mod correspondence;
pub mod density;
pub mod floorplan;
pub mod frames;
pub mod gravity;
pub mod ground_frame;
pub mod metrics;
pub mod named_enum;
pub mod params;
pub mod poses;
pub mod ransac;
pub mod stats;
pub mod tensor;

use nalgebra::Point2;

/// Side of the square canvas of the method (method.md §1.3, 1.4): the density map, the letterboxed
/// floorplan, and the frame RANSAC's threshold and the PCK metric are measured in.
pub const CANVAS_PX: u32 = 512;

/// Flips the second coordinate: `(a, b) -> (a, -b)`.
pub fn flip_y(p: &Point2<f64>) -> Point2<f64> {
    Point2::new(p.x, -p.y)
}
