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
    /// The chunker configuration is invalid.
    #[error("chunker: {0}")]
    Chunker(#[from] ChunkerError),
    /// The matcher could not be made.
    #[error("matcher: {0}")]
    Matcher(#[from] crate::matcher::MatcherError),
    /// The TF buffer configuration is invalid.
    #[error("TF buffer: {0}")]
    Tf(#[from] TfError),
}
