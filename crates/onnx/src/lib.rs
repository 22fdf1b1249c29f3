//! The ONNX Runtime adapter of the learned backends (docs/models.md): finds and loads the
//! runtime library, opens model files, checks them against their manifests and contracts, and
//! implements the pure layers' model traits:
//! - [`OnnxViewModel`]: [`ViewModel`](fpl_reconstruction::learned::ViewModel) for pi3 / VGGT;
//! - [`OnnxEncoder`]: [`PatchEncoder`](fpl_matcher::PatchEncoder) for the DINOv3 encoder;
//! - [`OnnxGravityNet`]: [`GravityNet`](fpl_engine::GravityNet) for GeoCalib's network.
//!
//! [`load_models`] opens what the parameters ask for; [`engine_with_models`] is the one call
//! the node, `replay` and the CLI make. Nothing here runs unless a parameter names a learned
//! backend: the default pipeline never loads ONNX Runtime.
#![deny(missing_docs)]

mod backends;
mod manifest;
mod runtime;
mod session;

pub use backends::{OnnxEncoder, OnnxGravityNet, OnnxViewModel, engine_with_models, load_models};
pub use manifest::{MANIFEST_FORMAT, Manifest, ModelKind, manifest_path, sha256_file};
pub use runtime::{OnnxError, RUNTIME_DIR, SETUP_SCRIPT, find_runtime_library, init_runtime};
pub use session::{ModelSession, SessionOptions};
