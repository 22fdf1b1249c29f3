//! Why the node could not start (one line each; the CLI prints it and exits non-zero).

use crate::ros_args::RosArgsError;
use fpl_app::SetupError;
use fpl_engine::params::names::NameError;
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
    /// The parameters, the floorplan file, the models or the engine did not load.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// DDS or ROS entities could not be made.
    #[error("DDS: {what}: {reason}")]
    Dds {
        /// What was being made.
        what: String,
        /// The middleware's reason.
        reason: String,
    },
    /// Parameters set at run time do not validate.
    #[error("{0}")]
    Params(#[from] fpl_engine::params::ParamsError),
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
