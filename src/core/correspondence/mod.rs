//! Correspondences between density-map pixels and floorplan pixels.

pub mod types;

pub use types::Correspondence;
