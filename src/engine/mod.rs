//! The pure parts of the message-driven engine that the live node and the bag replayer share
//! (STYLE: "the node, the bag replayer and the CLI feed the same message-driven engine").
//!
//! - [`tf_buffer`]: the transform tree of `/tf` and `/tf_static`, looked up at message stamps.
//! - [`chunker`]: groups views into the chunks the method reconstructs (SPEC 1.1).
//!
//! Like [`crate::core`], nothing here touches DDS, async runtimes, files or the wall clock:
//! time comes from message stamps.

pub mod chunker;
pub mod tf_buffer;

pub use chunker::{Chunk, ChunkEvent, Chunker, ChunkerConfig, View};
pub use tf_buffer::{TfBuffer, TfBufferConfig, TfError, TfKind};
