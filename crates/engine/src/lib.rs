//! The message-driven engine that the live node and the bag replayer share (STYLE: "the node,
//! the bag replayer and the CLI feed the same message-driven engine"; method.md §3).
//!
//! - [`Engine`] ([`mod@engine`]): typed [`Input`]s in, [`Output`]s out, one call per message;
//! - [`inputs`], [`outputs`], [`input_topics`]: the messages and the topics they travel on;
//! - [`view_intake`]: depth image + CameraInfo + TF (or a photo) -> view, waiting briefly for
//!   transforms;
//! - [`chunker`]: groups views into the chunks the method reconstructs (method.md §1.1);
//! - [`pipeline`]: one chunk through reconstruction, gravity, density map, matcher, RANSAC
//!   and the pose chain; [`publish`] turns its outcome into the messages of method.md §3.2;
//! - [`tf_buffer`]: the transform tree of `/tf` and `/tf_static`, looked up at message stamps;
//! - [`floorplan_store`], [`gravity_step`], [`covariance`], [`diagnostics`], [`warnings`],
//!   [`stamped_buffer`], [`seeds`], [`convert`]: the pieces those use;
//! - [`sensor_decode`]: depth `Image` and `CameraInfo` -> the reconstruction's typed inputs;
//! - [`models`]: the networks of the learned backends, loaded by the caller;
//! - [`live_hooks`]: what the live node changes at run time (parameters, a clock reset).
//!
//! Like [`fpl_core`], nothing here touches DDS, async runtimes, files or the wall clock:
//! time comes from message stamps and the receive times the caller passes in.
#![deny(missing_docs)]

pub mod alignment;
pub mod belief_step;
pub mod chunker;
pub mod convert;
pub mod covariance;
pub mod diagnostics;
#[allow(clippy::module_inception)]
pub mod engine;
pub mod error;
pub mod floorplan_store;
pub mod gravity_step;
pub mod input_topics;
pub mod inputs;
pub mod live_hooks;
pub mod models;
pub mod outputs;
pub mod params;
pub mod pipeline;
pub mod publish;
pub mod rejection;
pub mod seeds;
pub mod sensor_decode;
pub mod stamped_buffer;
pub mod submap;
pub mod tf_buffer;
pub mod view_intake;
pub mod warnings;
pub mod yaml;

pub use chunker::{Chunk, ChunkEvent, Chunker, ChunkerConfig, View};
pub use engine::Engine;
pub use error::EngineError;
pub use input_topics::{InputTopic, InputTopics};
pub use inputs::{FloorplanFile, Input};
pub use models::{GravityNet, Models};
pub use outputs::{
    BeliefTop, ChunkDetail, ChunkVolume, LogLevel, NODE_NAME, Output, OutputTopic, OutputTopics,
    TruthEvidence,
};
pub use rejection::ChunkRejection;
pub use tf_buffer::{TfBuffer, TfBufferConfig, TfError, TfKind};
