//! Files at the edge: rosbag2 bags ([`bag`]), floorplan drawings and map_server YAML
//! ([`drawing`]), DXF vector floorplans ([`vector`]), PLY point clouds ([`ply`]), and YAML with alias replay bounded by the text
//! ([`yaml`]).
#![deny(missing_docs)]

pub mod bag;
pub mod drawing;
pub mod hatch;
pub mod ply;
pub mod svg;
pub mod vector;
pub use fpl_engine::yaml;
