//! rosbag2 bags: reading MCAP and sqlite3 storage, writing MCAP, as ROS 2 Jazzy does.
//!
//! method.md §3.4 (`replay BAG ... --output OUT`) and method.md §5 (rosbag2 facts): a bag is a
//! directory with `metadata.yaml` and one or more storage files, or a bare `.mcap` / `.db3`.
//! Records carry raw CDR payloads; [`fpl_msgs`] turns them into typed messages, so a
//! replayed bag and a live topic are parsed by the same code.
//!
//! - [`reader`]: [`BagReader`] yields records in log-time order across files (a k-way merge
//!   over streaming per-file readers), then the first error, if any;
//! - [`writer`]: [`BagWriter`] writes a deterministic MCAP rosbag2 directory;
//! - [`metadata`]: `metadata.yaml` and QoS profiles.
//!
//! Verified against the independent `rosbags` package in `tests/python/test_bag_interop.py`.

pub mod error;
mod mcap_source;
pub mod metadata;
pub mod reader;
mod sqlite_source;
pub mod writer;

pub use error::BagError;
pub use metadata::TopicQos;
pub use reader::BagReader;
pub use writer::{BagWriter, TopicId, WriterOptions};

/// One message as stored in a bag.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BagRecord {
    /// Topic name.
    pub topic: String,
    /// Type name, `pkg/msg/Type` (empty when the storage does not say).
    pub type_name: String,
    /// Receive (log) time in nanoseconds since the epoch.
    pub log_time_ns: i64,
    /// The serialized payload: CDR encapsulation header and body.
    pub data: Vec<u8>,
}

/// A topic of a bag, known before any record is read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Topic name.
    pub name: String,
    /// Type name, `pkg/msg/Type`.
    pub type_name: String,
    /// Payload encoding (`cdr`).
    pub serialization_format: String,
    /// The `offered_qos_profiles` YAML text as stored (may be empty).
    pub offered_qos_profiles: String,
    /// Messages on the topic when the storage or metadata says.
    pub message_count: Option<u64>,
}
