//! What the node and the replayer share above the engine: the setup ([`setup`]: parameters,
//! paths, the floorplan file, models, the engine) and `replay BAG` ([`replay`]).
#![deny(missing_docs)]

pub mod replay;
pub mod setup;

pub use setup::{ParamSource, Setup, SetupError};
