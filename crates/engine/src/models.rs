//! The networks the learned backends need, handed to the engine by whoever loaded them (the
//! ONNX adapter, `fpl_onnx`): the engine itself never opens a model file.
//!
//! - `reconstruction.backend: pi3 | vggt` needs a [`ViewModel`];
//! - `matcher.backend: learned` needs a [`PatchEncoder`];
//! - `gravity.source: geocalib` needs a [`GravityNet`].

use fpl_core::tensor::{ModelError, NamedTensors, TensorF32};
use fpl_matcher::PatchEncoder;
use fpl_reconstruction::learned::ViewModel;

/// GeoCalib's network: `image` [1, 3, h, w] in, the perspective fields out (docs/models.md).
pub trait GravityNet: Send {
    /// Runs the network; `seed` fills any random input the export turned into a graph input.
    fn run(&mut self, image: &TensorF32, seed: u64) -> Result<NamedTensors, ModelError>;
}

/// Loaded networks; each is `None` unless a parameter asks for it.
#[derive(Default)]
pub struct Models {
    /// The reconstruction network.
    pub view_model: Option<Box<dyn ViewModel>>,
    /// The matcher's encoder.
    pub encoder: Option<Box<dyn PatchEncoder>>,
    /// GeoCalib's network.
    pub gravity_net: Option<Box<dyn GravityNet>>,
}

impl std::fmt::Debug for Models {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Models")
            .field("view_model", &self.view_model.as_ref().map(|m| m.kind()))
            .field("encoder", &self.encoder.is_some())
            .field("gravity_net", &self.gravity_net.is_some())
            .finish()
    }
}
