//! The errors of the TF buffer: each says which frames, which stamps and by how much.

use thiserror::Error;

const NANOS_PER_SEC: f64 = 1e9;

/// Seconds of a nanosecond stamp, for messages.
fn secs(nanos: i64) -> f64 {
    nanos as f64 / NANOS_PER_SEC
}

/// What went wrong inserting into or looking up the TF buffer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TfError {
    /// A frame id is empty (after removing a leading `/`).
    #[error("transform with an empty {which} frame id")]
    EmptyFrameId {
        /// `parent` or `child`.
        which: &'static str,
    },
    /// A frame cannot be its own parent.
    #[error("transform from `{frame}` to itself")]
    SelfTransform {
        /// The frame.
        frame: String,
    },
    /// A non-finite translation or a quaternion that is not unit length.
    #[error("invalid transform `{parent}` -> `{child}`: {reason}")]
    InvalidTransform {
        /// Parent frame.
        parent: String,
        /// Child frame.
        child: String,
        /// What is wrong.
        reason: String,
    },
    /// The buffer holds its maximum number of frames.
    #[error("TF buffer full: {limit} frames; transform for `{child}` ignored")]
    TooManyFrames {
        /// The limit.
        limit: usize,
        /// The frame refused.
        child: String,
    },
    /// No transform mentions the frame.
    #[error("unknown frame `{frame}`")]
    UnknownFrame {
        /// The frame.
        frame: String,
    },
    /// The frames are in different trees.
    #[error(
        "no path from `{source_frame}` (tree root `{source_root}`) to `{target}` (tree root `{target_root}`)"
    )]
    NoPath {
        /// Target frame.
        target: String,
        /// Root of the target's tree.
        target_root: String,
        /// Source frame.
        source_frame: String,
        /// Root of the source's tree.
        source_root: String,
    },
    /// The parent links form a cycle.
    #[error("the TF tree has a loop through `{frame}`")]
    Loop {
        /// A frame on the loop.
        frame: String,
    },
    /// The stamp is older than the edge's oldest sample by more than the tolerance.
    #[error("lookup `{parent}` -> `{child}` at {:.9} s extrapolates {:.3} s into the past (oldest {:.9} s)", secs(*.requested_ns), secs(*.by_ns), secs(*.oldest_ns))]
    ExtrapolationPast {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// The stamp asked for.
        requested_ns: i64,
        /// The edge's oldest stamp.
        oldest_ns: i64,
        /// How far before it.
        by_ns: i64,
    },
    /// The stamp is newer than the edge's newest sample by more than the tolerance.
    #[error("lookup `{parent}` -> `{child}` at {:.9} s extrapolates {:.3} s into the future (newest {:.9} s)", secs(*.requested_ns), secs(*.by_ns), secs(*.newest_ns))]
    ExtrapolationFuture {
        /// Parent frame of the edge.
        parent: String,
        /// Child frame of the edge.
        child: String,
        /// The stamp asked for.
        requested_ns: i64,
        /// The edge's newest stamp.
        newest_ns: i64,
        /// How far after it.
        by_ns: i64,
    },
    /// The configuration is out of range.
    #[error("invalid TF buffer configuration: {reason}")]
    InvalidConfig {
        /// What is wrong.
        reason: String,
    },
}
