//! floorplan_localizer: localize camera views, robots and photo collections on a floorplan
//! drawing, after "SceneAligner: 3D-Grounded Floorplan Localization in the Wild".
//!
//! - [`core`]: the method, pure and deterministic (no ROS, DDS, async or ONNX).
//! - [`io`]: file formats at the edge (PLY point clouds).
#![deny(missing_docs)]

pub mod core;
pub mod io;
