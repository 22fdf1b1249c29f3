//! Floorplan-frame poses: from the ground frame of a reconstruction to the map frame.
//!
//! SceneAligner aligns the density map to the floorplan with a Sim(2) and applies it to every
//! point and camera (paper Sec. 3.3; method.md §1.6). This module composes the chain
//! ground `(x, z)` -> density pixels -> floorplan pixels -> map metres (method.md §3.3's map_server
//! convention) into the single proper similarity `map_from_ground` that `ChunkAlignment`
//! publishes (method.md §3.2), lifts it to 3D (the ground frame's +Y points down, the map's Z up) and
//! maps camera poses and their yaw.
//!
//! Two axis flips happen along the chain (`(x, z) -> (u, v)` has v = -z, and
//! `(u, v) -> (x, y)` has y = H - v); each is stored as a [`Sim2`](crate::frames::Sim2) on
//! the flipped point ([`flip_y`](crate::flip_y)), and they cancel: the composition is
//! orientation preserving, with the plan-pixel rotation entering with a negated sign.

mod camera;
mod error;
mod map_from_ground;
mod map_geometry;

pub use camera::{camera_heading, camera_yaw_rad};
pub use error::PoseError;
pub use map_from_ground::{MapFromGround, conjugate_by_flip, ground_to_map_rotation};
pub use map_geometry::MapGeometry;
