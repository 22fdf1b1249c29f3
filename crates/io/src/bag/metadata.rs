//! rosbag2's `metadata.yaml` (bag format version 9, ROS 2 Jazzy) and the QoS profile text
//! rosbag2 keeps per topic (`offered_qos_profiles`).
//!
//! Field names and layout follow rosbag2 `rosbag2_storage/yaml.hpp` as read by rosbag2 and by
//! the independent `rosbags` package (its `rosbag2/metadata.py`, version history 1..9). Reading
//! is lenient: only `relative_file_paths` is required, every other field has a default, so
//! bags of older versions (4..8) still open.

use serde::{Deserialize, Serialize};

/// Top level of `metadata.yaml`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct MetadataFile {
    /// The bag description.
    pub rosbag2_bagfile_information: BagInfo,
}

/// `rosbag2_bagfile_information`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BagInfo {
    /// Bag format version (9 for what this crate writes).
    pub version: u32,
    /// `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Storage files relative to the bag directory, in order.
    pub relative_file_paths: Vec<String>,
    /// Log time of the first message.
    pub starting_time: StartingTime,
    /// Last minus first log time.
    pub duration: DurationNanos,
    /// Messages in the bag.
    pub message_count: u64,
    /// Topics and their message counts.
    pub topics_with_message_count: Vec<TopicWithMessageCount>,
    /// Compression format (`""` when none).
    pub compression_format: String,
    /// Compression mode (`""` when none).
    pub compression_mode: String,
    /// Per-file statistics.
    pub files: Vec<FileInfo>,
    /// Free-form user data.
    pub custom_data: Option<std::collections::BTreeMap<String, String>>,
    /// ROS distribution that wrote the bag.
    pub ros_distro: String,
}

/// `{ nanoseconds_since_epoch: N }`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StartingTime {
    /// Nanoseconds since the epoch.
    pub nanoseconds_since_epoch: i64,
}

/// `{ nanoseconds: N }`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct DurationNanos {
    /// Nanoseconds.
    pub nanoseconds: i64,
}

/// One entry of `topics_with_message_count`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TopicWithMessageCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages on it.
    pub message_count: u64,
}

/// `topic_metadata`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TopicMetadata {
    /// Topic name.
    pub name: String,
    /// `pkg/msg/Type`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    /// QoS profiles: a YAML list in version 9, a YAML string before.
    pub offered_qos_profiles: QosProfiles,
    /// RIHS01 type hash (empty when unknown).
    pub type_description_hash: String,
}

/// `offered_qos_profiles`, in either of its two historical forms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum QosProfiles {
    /// Version 9: a list of profiles.
    List(Vec<QosProfile>),
    /// Versions 4..8: the YAML text of the list.
    Text(String),
}

impl Default for QosProfiles {
    fn default() -> Self {
        Self::List(Vec::new())
    }
}

/// One entry of `files`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct FileInfo {
    /// File name relative to the bag directory.
    pub path: String,
    /// First log time in the file.
    pub starting_time: StartingTime,
    /// Last minus first log time in the file.
    pub duration: DurationNanos,
    /// Messages in the file.
    pub message_count: u64,
}

/// A QoS profile as rosbag2 version 9 writes it (enum names in lower case).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosProfile {
    /// `keep_last` | `keep_all` (integers in older bags are kept as text).
    pub history: QosValue,
    /// History depth.
    pub depth: u32,
    /// `reliable` | `best_effort`.
    pub reliability: QosValue,
    /// `volatile` | `transient_local`.
    pub durability: QosValue,
    /// Deadline.
    pub deadline: QosTime,
    /// Lifespan.
    pub lifespan: QosTime,
    /// `automatic` | `manual_by_topic`.
    pub liveliness: QosValue,
    /// Liveliness lease.
    pub liveliness_lease_duration: QosTime,
    /// Whether ROS namespace conventions are bypassed.
    pub avoid_ros_namespace_conventions: bool,
}

/// A QoS enum: a name (version 9) or the number older versions wrote.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum QosValue {
    /// Version 9 name.
    Name(String),
    /// Older numeric value.
    Number(i64),
}

/// `{ sec, nsec }` of a QoS duration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QosTime {
    /// Seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: i64,
}

impl QosTime {
    /// rmw's "infinite" duration as rosbag2 (Jazzy) writes it.
    pub const INFINITE: QosTime = QosTime {
        sec: 9_223_372_036,
        nsec: 854_775_807,
    };
}

pub use fpl_msgs::qos::TopicQos;

impl From<&TopicQos> for QosProfile {
    /// The version 9 profile rosbag2 records for a publisher with this QoS.
    fn from(qos: &TopicQos) -> Self {
        let name = |s: &str| QosValue::Name(s.to_string());
        QosProfile {
            history: name("keep_last"),
            depth: qos.depth,
            reliability: name(if qos.reliable {
                "reliable"
            } else {
                "best_effort"
            }),
            durability: name(if qos.transient_local {
                "transient_local"
            } else {
                "volatile"
            }),
            deadline: QosTime::INFINITE,
            lifespan: QosTime::INFINITE,
            liveliness: name("automatic"),
            liveliness_lease_duration: QosTime::INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn older_metadata_with_qos_text_and_missing_fields_parses() {
        let text = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - a_0.db3\n  topics_with_message_count:\n    - topic_metadata:\n        name: /x\n        type: std_msgs/msg/String\n        serialization_format: cdr\n        offered_qos_profiles: \"- history: 3\\n  depth: 0\\n\"\n      message_count: 2\n";
        let parsed: MetadataFile = serde_saphyr::from_str(text).unwrap();
        let info = parsed.rosbag2_bagfile_information;
        assert_eq!(info.relative_file_paths, ["a_0.db3"]);
        let topic = &info.topics_with_message_count[0];
        assert_eq!(topic.topic_metadata.type_name, "std_msgs/msg/String");
        assert!(matches!(
            topic.topic_metadata.offered_qos_profiles,
            QosProfiles::Text(_)
        ));
        assert_eq!(topic.message_count, 2);
    }

    #[test]
    fn version_9_profiles_round_trip() {
        let profiles = vec![
            QosProfile::from(&TopicQos::latched()),
            QosProfile::from(&TopicQos::sensor_data(5)),
        ];
        let text = serde_saphyr::to_string(&profiles).unwrap();
        assert!(text.contains("durability: transient_local"), "{text}");
        assert!(text.contains("reliability: best_effort"), "{text}");
        let back: Vec<QosProfile> = serde_saphyr::from_str(&text).unwrap();
        assert_eq!(back, profiles);
    }
}
