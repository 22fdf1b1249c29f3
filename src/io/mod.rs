//! File formats read and written at the edge of the library: PLY point clouds, and YAML with
//! alias replay bounded by the text.

pub mod ply;
pub mod yaml;
