//! Why an engine could not be made: invalid parameters, or a backend that does not exist yet.

use super::chunker::ChunkerError;
use super::tf_buffer::TfError;
use crate::params::ParamsError;
use thiserror::Error;

/// An error of [`super::Engine::new`].
#[derive(Debug, Error)]
pub enum EngineError {
    /// The parameters do not validate.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// A backend the parameters name is not implemented yet.
    #[error("{parameter}: `{value}` is not implemented yet (available: {available})")]
    NotImplemented {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: String,
        /// The values that work today.
        available: &'static str,
    },
    /// A backend needs a network that was not loaded.
    #[error("{parameter}: `{value}` needs a model, and none was given to the engine ({hint})")]
    ModelMissing {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: String,
        /// Who loads it.
        hint: &'static str,
    },
    /// The network given follows another contract.
    #[error("{parameter}: `{value}` was given a {got} model")]
    ModelKind {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: String,
        /// The model's kind.
        got: &'static str,
    },
    /// A source needs photos, which only the learned reconstruction backends take.
    #[error(
        "{parameter}: `{value}` needs camera photos: set reconstruction.backend to pi3 or vggt"
    )]
    NeedsPhotos {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: String,
    },
    /// The chunker configuration is invalid.
    #[error("chunker: {0}")]
    Chunker(#[from] ChunkerError),
    /// The matcher could not be made.
    #[error("matcher: {0}")]
    Matcher(#[from] fpl_matcher::MatcherError),
    /// The TF buffer configuration is invalid.
    #[error("TF buffer: {0}")]
    Tf(#[from] TfError),
}
