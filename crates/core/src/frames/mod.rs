//! Frames and transforms: Sim(2) between 2D maps, rigid 3D poses.
//!
//! Every transform is named `target_from_source` and composes right to left.

pub mod rigid;
pub mod sim2;

pub use rigid::{Rigid3, RigidError, nearest_rotation, planar, rigid_from_matrix, yaw_of};
pub use sim2::{Sim2, Sim2Error, wrap_angle};
