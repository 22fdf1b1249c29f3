//! Why the node could not start (one line each; the CLI prints it and exits non-zero).

use crate::engine::EngineError;
use crate::params::ParamsError;
use crate::params::names::NameError;
use crate::params::ros_args::RosArgsError;
use crate::replay::floorplan_file::FloorplanFileError;
use thiserror::Error;

/// An error of [`super::run`].
#[derive(Debug, Error)]
pub enum NodeError {
    /// The `--ros-args` are malformed.
    #[error(transparent)]
    RosArgs(#[from] RosArgsError),
    /// An argument outside `--ros-args`.
    #[error("unexpected argument `{argument}` (node options go after --ros-args)")]
    UnexpectedArgument {
        /// The argument.
        argument: String,
    },
    /// A node, namespace or topic name is invalid.
    #[error(transparent)]
    Name(#[from] NameError),
    /// The parameters do not load or validate.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// The engine refuses the parameters.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// A model or ONNX Runtime could not be loaded.
    #[error(transparent)]
    Models(#[from] crate::onnx::OnnxError),
    /// `floorplan.path` could not be read.
    #[error(transparent)]
    FloorplanFile(#[from] FloorplanFileError),
    /// DDS or ROS entities could not be made.
    #[error("DDS: {what}: {reason}")]
    Dds {
        /// What was being made.
        what: String,
        /// The middleware's reason.
        reason: String,
    },
    /// The async runtime could not start.
    #[error("runtime: {0}")]
    Runtime(#[source] std::io::Error),
}

impl NodeError {
    /// A DDS error about `what`.
    pub fn dds(what: impl Into<String>, reason: impl std::fmt::Debug) -> Self {
        Self::Dds {
            what: what.into(),
            reason: format!("{reason:?}"),
        }
    }
}
