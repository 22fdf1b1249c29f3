//! Reconstruction backends: a chunk of views to a 3D point cloud in the reference frame.
//!
//! SceneAligner reconstructs each chunk of photos with pi3 (paper Sec. 3.1; method.md §1.1) and
//! re-expresses everything in camera 0's frame. Robots with a depth camera and odometry need no
//! network for this step: the `depth` backend ([`reconstruct_depth`]) back-projects registered
//! depth images (REP-118 encodings) through the pinhole intrinsics of their `CameraInfo` and
//! chains the odometry poses into camera 0's frame, producing the same [`Reconstruction`] a
//! learned backend (`pi3`, `vggt`) will. Pure: typed inputs (the engine decodes the sensor
//! messages, `fpl_engine::sensor_decode`), no I/O.
//!
//! - [`intrinsics`]: the pinhole camera model, [`PinholeIntrinsics`].
//! - [`depth_image`]: depth images in metres, [`DepthImage`].
//! - [`view`]: [`DepthView`], one image with its calibration and pose.
//! - [`params`]: the stride and depth range ([`ReconstructionParams`]).
//! - [`backproject`]: [`reconstruct_depth`] and [`Reconstruction`].
//! - [`learned`]: the `pi3` and `vggt` backends' input preparation and output decoding around
//!   a [`learned::ViewModel`] (the network itself runs in the ONNX adapter).
#![deny(missing_docs)]

pub mod backproject;
pub mod depth_image;
mod error;
pub mod intrinsics;
pub mod learned;
pub mod params;
pub mod view;

pub mod synthetic;

pub use backproject::{Reconstruction, reconstruct_depth};
pub use depth_image::DepthImage;
pub use error::{ReconstructionError, SUPPORTED_DEPTH_ENCODINGS};
pub use intrinsics::PinholeIntrinsics;
pub use params::{ReconstructionBackend, ReconstructionParams};
pub use view::DepthView;
