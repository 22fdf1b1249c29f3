//! Errors of bag reading and writing. Each names the file; storage errors also say where
//! (byte offset for MCAP, message index for sqlite3), after the records that read well.

use std::path::PathBuf;
use thiserror::Error;

/// Errors of [`crate::bag`].
#[derive(Debug, Error)]
pub enum BagError {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The path is neither a rosbag2 directory nor a `.mcap` / `.db3` file.
    #[error("{}: not a rosbag2 bag ({reason})", path.display())]
    NotABag {
        /// The path given.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// `metadata.yaml` could not be read as rosbag2 metadata.
    #[error("{}: bad rosbag2 metadata: {reason}", path.display())]
    Metadata {
        /// The metadata file.
        path: PathBuf,
        /// The parser's reason.
        reason: String,
    },
    /// An MCAP file is corrupt or truncated.
    #[error(
        "{}: corrupt or truncated MCAP near byte offset {offset} (after {messages_read} messages): {source}",
        path.display()
    )]
    Mcap {
        /// The file.
        path: PathBuf,
        /// Bytes of the file consumed when the problem surfaced.
        offset: u64,
        /// Messages of this file delivered before it.
        messages_read: u64,
        /// The MCAP reader's reason.
        source: mcap::McapError,
    },
    /// A sqlite3 bag is corrupt or truncated, or is not a rosbag2 database.
    #[error(
        "{}: corrupt or unreadable sqlite3 bag at message index {message_index}: {source}",
        path.display()
    )]
    Sqlite {
        /// The file.
        path: PathBuf,
        /// Messages of this file delivered before it.
        message_index: u64,
        /// The sqlite error.
        source: rusqlite::Error,
    },
    /// Writing the MCAP file failed.
    #[error("{}: cannot write MCAP: {source}", path.display())]
    McapWrite {
        /// The file.
        path: PathBuf,
        /// The MCAP writer's reason.
        source: mcap::McapError,
    },
    /// The writer was used against its contract.
    #[error("{}: {reason}", path.display())]
    Writer {
        /// The bag directory.
        path: PathBuf,
        /// What was wrong.
        reason: String,
    },
}
