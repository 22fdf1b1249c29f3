//! The learned reconstruction backends (`reconstruction.backend: pi3 | vggt`; method.md §1.1, 2):
//! photos in, a [`Reconstruction`] in camera 0's frame out.
//!
//! The network runs behind [`ViewModel`] (the ONNX adapter implements it outside the pure
//! layers); this module prepares its input ([`preprocess`]) and decodes its outputs
//! ([`decode`]). A reconstruction takes at most [`ViewModel::max_views`] photos at once:
//! attention over N views grows with N squared.

pub mod decode;
pub mod preprocess;

pub use decode::{decode_pi3, decode_vggt, rotation_from_raw, vggt_camera};
pub use preprocess::{PATCH_PX, Placement, photos_to_tensor};

use super::Reconstruction;
use fpl_core::tensor::{ModelError, NamedTensors, TensorF32};
use image::RgbImage;

/// Which network's contract a [`ViewModel`] follows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewModelKind {
    /// pi3: `local_points`, `conf`, camera poses (docs/models.md).
    Pi3,
    /// VGGT: `pose_enc`, `depth`, `depth_conf`.
    Vggt,
}

impl ViewModelKind {
    /// The name `reconstruction.backend` uses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Pi3 => "pi3",
            Self::Vggt => "vggt",
        }
    }
}

/// A multi-view reconstruction network.
pub trait ViewModel: Send {
    /// The contract its outputs follow.
    fn kind(&self) -> ViewModelKind;
    /// The side of its square input, pixels (a multiple of 14; 518 for pi3 and VGGT).
    fn input_side(&self) -> u32;
    /// Runs the network on `images` ([1, N, 3, side, side], RGB in [0, 1]).
    fn run(&mut self, images: &TensorF32) -> Result<NamedTensors, ModelError>;
}

/// Reconstructs one chunk of photos with `model`; `stride_px` keeps every n-th pixel.
pub fn reconstruct_photos(
    model: &mut dyn ViewModel,
    photos: &[&RgbImage],
    stride_px: u32,
) -> Result<Reconstruction, ModelError> {
    let (tensor, placements) = photos_to_tensor(photos, model.input_side())?;
    let outputs = model.run(&tensor)?;
    match model.kind() {
        ViewModelKind::Pi3 => decode_pi3(&outputs, &placements, stride_px),
        ViewModelKind::Vggt => decode_vggt(&outputs, &placements, stride_px),
    }
}
