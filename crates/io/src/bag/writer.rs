//! Writing a rosbag2 MCAP bag as ROS 2 Jazzy records one: a directory with `<name>_0.mcap` and
//! `metadata.yaml` (version 9), MCAP profile `ros2`, schema encoding `ros2msg` with the
//! complete definition from [`fpl_msgs::definitions`], channel encoding `cdr`, channel
//! metadata `offered_qos_profiles` (method.md §5; rosbag2 `rosbag2_storage_mcap`).
//!
//! Deterministic by construction (STYLE: reproducible replay): no wall-clock time is written,
//! zstd runs single-threaded, and channels, schemas and metadata are in the order of calls,
//! so the same calls give byte-identical files.

use super::BagError;
use super::metadata::{
    BagInfo, DurationNanos, FileInfo, MetadataFile, QosProfile, QosProfiles, StartingTime,
    TopicMetadata, TopicQos, TopicWithMessageCount,
};
use fpl_msgs::RosMessage;
use mcap::records::MessageHeader;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The bag format version written.
pub const BAG_VERSION: u32 = 9;

/// Chunk compression of the MCAP file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChunkCompression {
    /// Uncompressed chunks.
    None,
    /// zstd chunks (rosbag2's `--storage-preset-profile zstd_fast` and Foxglove's default).
    Zstd,
}

/// Options of [`BagWriter`]; the default is zstd chunks and `ros_distro: jazzy`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WriterOptions {
    /// Chunk compression.
    pub compression: ChunkCompression,
    /// Target uncompressed chunk size in bytes.
    pub chunk_size_bytes: u64,
    /// `ros_distro` written to the metadata.
    pub ros_distro: String,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: ChunkCompression::Zstd,
            chunk_size_bytes: 1 << 20,
            ros_distro: "jazzy".into(),
        }
    }
}

/// A topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

#[derive(Debug, Clone)]
struct WrittenTopic {
    name: String,
    type_name: String,
    qos: TopicQos,
    channel_id: u16,
    message_count: u64,
}

/// Writes one MCAP rosbag2 directory.
pub struct BagWriter {
    dir: PathBuf,
    file_name: String,
    options: WriterOptions,
    mcap: mcap::Writer<BufWriter<File>>,
    schemas: HashMap<String, u16>,
    topics: Vec<WrittenTopic>,
    first_time_ns: Option<i64>,
    last_time_ns: i64,
    message_count: u64,
}

impl BagWriter {
    /// Creates the bag directory `dir` (it must not exist, or be empty) and its MCAP file.
    pub fn create(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        let io_error = |path: &Path| {
            let path = path.to_path_buf();
            move |source| BagError::Io { path, source }
        };
        if dir.exists() {
            let mut entries = std::fs::read_dir(dir).map_err(io_error(dir))?;
            if entries.next().is_some() {
                return Err(BagError::Writer {
                    path: dir.to_path_buf(),
                    reason: "output bag directory exists and is not empty".into(),
                });
            }
        }
        std::fs::create_dir_all(dir).map_err(io_error(dir))?;
        let stem = dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("bag")
            .to_string();
        let file_name = format!("{stem}_0.mcap");
        let file_path = dir.join(&file_name);
        let file = File::create(&file_path).map_err(io_error(&file_path))?;
        let compression = match options.compression {
            ChunkCompression::None => None,
            ChunkCompression::Zstd => Some(mcap::Compression::Zstd),
        };
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("floorplan_localizer ", env!("CARGO_PKG_VERSION")))
            .compression(compression)
            .compression_threads(0)
            .chunk_size(Some(options.chunk_size_bytes))
            .create(BufWriter::new(file))
            .map_err(|source| BagError::McapWrite {
                path: file_path.clone(),
                source,
            })?;
        Ok(Self {
            dir: dir.to_path_buf(),
            file_name,
            options,
            mcap,
            schemas: HashMap::new(),
            topics: Vec::new(),
            first_time_ns: None,
            last_time_ns: 0,
            message_count: 0,
        })
    }

    fn file_path(&self) -> PathBuf {
        self.dir.join(&self.file_name)
    }

    fn writer_error(&self, reason: String) -> BagError {
        BagError::Writer {
            path: self.dir.clone(),
            reason,
        }
    }

    /// Adds a topic of type `M` (schema from its definition); adding it again returns the
    /// same id.
    pub fn add_topic<M: RosMessage>(
        &mut self,
        name: &str,
        qos: TopicQos,
    ) -> Result<TopicId, BagError> {
        let schema = M::schema().map_err(|err| self.writer_error(err.to_string()))?;
        self.add_topic_raw(name, M::ROS_NAME, &schema, qos)
    }

    /// Adds a topic by type name and complete `ros2msg` schema text.
    pub fn add_topic_raw(
        &mut self,
        name: &str,
        type_name: &str,
        schema_text: &str,
        qos: TopicQos,
    ) -> Result<TopicId, BagError> {
        if let Some(index) = self.topics.iter().position(|t| t.name == name) {
            let known = self
                .topics
                .get(index)
                .map(|t| t.type_name.clone())
                .unwrap_or_default();
            if known != type_name {
                return Err(self.writer_error(format!(
                    "topic {name} already has type {known}, cannot add it as {type_name}"
                )));
            }
            return Ok(TopicId(index));
        }
        let path = self.file_path();
        let schema_id = match self.schemas.get(type_name) {
            Some(id) => *id,
            None => {
                let id = self
                    .mcap
                    .add_schema(type_name, "ros2msg", schema_text.as_bytes())
                    .map_err(|source| BagError::McapWrite {
                        path: path.clone(),
                        source,
                    })?;
                self.schemas.insert(type_name.to_string(), id);
                id
            }
        };
        let qos_text = serde_saphyr::to_string(&vec![QosProfile::from(&qos)])
            .map_err(|err| self.writer_error(format!("QoS profile YAML: {err}")))?;
        let metadata = BTreeMap::from([("offered_qos_profiles".to_string(), qos_text)]);
        let channel_id = self
            .mcap
            .add_channel(schema_id, name, "cdr", &metadata)
            .map_err(|source| BagError::McapWrite { path, source })?;
        self.topics.push(WrittenTopic {
            name: name.to_string(),
            type_name: type_name.to_string(),
            qos,
            channel_id,
            message_count: 0,
        });
        Ok(TopicId(self.topics.len() - 1))
    }

    /// Writes a typed message; its type must be the topic's.
    pub fn write<M: RosMessage>(
        &mut self,
        topic: TopicId,
        log_time_ns: i64,
        message: &M,
    ) -> Result<(), BagError> {
        let type_name = self
            .topics
            .get(topic.0)
            .map(|t| t.type_name.as_str())
            .unwrap_or_default();
        if type_name != M::ROS_NAME {
            return Err(self.writer_error(format!(
                "cannot write a {} on a topic of type {type_name}",
                M::ROS_NAME
            )));
        }
        let payload = message
            .to_cdr()
            .map_err(|err| self.writer_error(err.to_string()))?;
        self.write_raw(topic, log_time_ns, &payload)
    }

    /// Writes a serialized payload (CDR header included) at `log_time_ns` (>= 0).
    pub fn write_raw(
        &mut self,
        topic: TopicId,
        log_time_ns: i64,
        payload: &[u8],
    ) -> Result<(), BagError> {
        let log_time = u64::try_from(log_time_ns).map_err(|_| {
            self.writer_error(format!("log time {log_time_ns} ns is before the epoch"))
        })?;
        let path = self.file_path();
        let Some(entry) = self.topics.get_mut(topic.0) else {
            return Err(self.writer_error(format!("unknown topic id {}", topic.0)));
        };
        let sequence = u32::try_from(entry.message_count).unwrap_or(u32::MAX);
        let header = MessageHeader {
            channel_id: entry.channel_id,
            sequence,
            log_time,
            publish_time: log_time,
        };
        self.mcap
            .write_to_known_channel(&header, payload)
            .map_err(|source| BagError::McapWrite { path, source })?;
        entry.message_count += 1;
        self.message_count += 1;
        self.first_time_ns = Some(
            self.first_time_ns
                .map_or(log_time_ns, |t| t.min(log_time_ns)),
        );
        self.last_time_ns = self.last_time_ns.max(log_time_ns);
        Ok(())
    }

    /// The metadata that [`BagWriter::finish`] writes.
    fn bag_info(&self) -> BagInfo {
        let start = self.first_time_ns.unwrap_or(0);
        let duration = if self.first_time_ns.is_some() {
            self.last_time_ns - start
        } else {
            0
        };
        BagInfo {
            version: BAG_VERSION,
            storage_identifier: "mcap".into(),
            relative_file_paths: vec![self.file_name.clone()],
            starting_time: StartingTime {
                nanoseconds_since_epoch: start,
            },
            duration: DurationNanos {
                nanoseconds: duration,
            },
            message_count: self.message_count,
            topics_with_message_count: self
                .topics
                .iter()
                .map(|topic| TopicWithMessageCount {
                    topic_metadata: TopicMetadata {
                        name: topic.name.clone(),
                        type_name: topic.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: QosProfiles::List(vec![QosProfile::from(&topic.qos)]),
                        type_description_hash: String::new(),
                    },
                    message_count: topic.message_count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            files: vec![FileInfo {
                path: self.file_name.clone(),
                starting_time: StartingTime {
                    nanoseconds_since_epoch: start,
                },
                duration: DurationNanos {
                    nanoseconds: duration,
                },
                message_count: self.message_count,
            }],
            custom_data: None,
            ros_distro: self.options.ros_distro.clone(),
        }
    }

    /// Closes the MCAP file (summary, indexes, the `rosbag2` metadata record) and writes
    /// `metadata.yaml`; returns what was written there.
    pub fn finish(mut self) -> Result<BagInfo, BagError> {
        let info = self.bag_info();
        let path = self.file_path();
        let inner = serde_saphyr::to_string(&info)
            .map_err(|err| self.writer_error(format!("metadata YAML: {err}")))?;
        let metadata = MetadataFile {
            rosbag2_bagfile_information: info.clone(),
        };
        let text = serde_saphyr::to_string(&metadata)
            .map_err(|err| self.writer_error(format!("metadata YAML: {err}")))?;
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([("serialized_metadata".to_string(), inner)]),
        };
        self.mcap
            .write_metadata(&record)
            .map_err(|source| BagError::McapWrite {
                path: path.clone(),
                source,
            })?;
        self.mcap.finish().map_err(|source| BagError::McapWrite {
            path: path.clone(),
            source,
        })?;
        let mut buffered = self.mcap.into_inner();
        std::io::Write::flush(&mut buffered).map_err(|source| BagError::Io {
            path: path.clone(),
            source,
        })?;
        let metadata_path = self.dir.join("metadata.yaml");
        std::fs::write(&metadata_path, text).map_err(|source| BagError::Io {
            path: metadata_path,
            source,
        })?;
        Ok(info)
    }
}
