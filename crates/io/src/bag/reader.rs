//! Opening a bag (rosbag2 directory, bare `.mcap`, bare `.db3`) and reading its records in
//! log-time order across storage files.
//!
//! The iterator yields every record it can, then at most one error, then ends: a damaged
//! file stops the stream at the point where its next record would have come, so the caller
//! has processed all good records before it sees the error naming the file and position.
//! Records of types this crate does not know are yielded like any other; the caller skips
//! them (the `type_name` says what they are).

use super::mcap_source::{McapSource, mcap_topics};
use super::metadata::{MetadataFile, QosProfiles};
use super::sqlite_source::SqliteSource;
use super::{BagError, BagRecord, TopicInfo};
use std::path::{Path, PathBuf};

/// First bytes of an MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// First bytes of a sqlite3 database.
const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";

/// A per-file record stream.
enum Source {
    Mcap(Box<McapSource>),
    Sqlite(Box<SqliteSource>),
}

impl Source {
    fn open(path: &Path) -> Result<Self, BagError> {
        match storage_kind(path)? {
            StorageKind::Mcap => McapSource::open(path).map(|s| Source::Mcap(Box::new(s))),
            StorageKind::Sqlite => SqliteSource::open(path).map(|s| Source::Sqlite(Box::new(s))),
        }
    }

    fn next_item(&mut self) -> Option<Result<BagRecord, BagError>> {
        match self {
            Source::Mcap(source) => source.next(),
            Source::Sqlite(source) => source.next(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum StorageKind {
    Mcap,
    Sqlite,
}

/// The next item of one file in the merge.
enum Head {
    /// Not pulled yet.
    Unread,
    Record(BagRecord),
    /// The file failed; ordered at the log time of its last good record.
    Failed(BagError, i64),
    Done,
}

/// A bag opened for reading; iterate it for records in log-time order.
pub struct BagReader {
    path: PathBuf,
    files: Vec<PathBuf>,
    topics: Vec<TopicInfo>,
    sources: Vec<Source>,
    heads: Vec<Head>,
    last_time_ns: Vec<i64>,
    stopped: bool,
}

impl BagReader {
    /// Opens a rosbag2 directory (storage files in the order `metadata.yaml` lists them), a
    /// bare `.mcap` or a bare `.db3`. Topics are known on return; no record is read yet.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let (files, metadata_topics) = if path.is_dir() {
            directory_files(path)?
        } else if path.is_file() {
            (vec![path.to_path_buf()], None)
        } else {
            return Err(BagError::NotABag {
                path: path.to_path_buf(),
                reason: "no such file or directory".into(),
            });
        };
        let sources = files
            .iter()
            .map(|file| Source::open(file))
            .collect::<Result<Vec<_>, _>>()?;
        let topics = match metadata_topics {
            Some(topics) => topics,
            None => storage_topics(&files, &sources)?,
        };
        Ok(Self {
            path: path.to_path_buf(),
            heads: sources.iter().map(|_| Head::Unread).collect(),
            last_time_ns: vec![i64::MIN; sources.len()],
            files,
            topics,
            sources,
            stopped: false,
        })
    }

    /// The path the bag was opened from.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The storage files, in reading order.
    pub fn storage_files(&self) -> &[PathBuf] {
        &self.files
    }

    /// Every topic of the bag with its type, known before reading.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    fn refill(&mut self, index: usize) {
        let Some(source) = self.sources.get_mut(index) else {
            return;
        };
        let head = match source.next_item() {
            Some(Ok(record)) => Head::Record(record),
            Some(Err(err)) => Head::Failed(err, self.last_time_ns.get(index).copied().unwrap_or(0)),
            None => Head::Done,
        };
        if let Some(slot) = self.heads.get_mut(index) {
            *slot = head;
        }
    }

    /// Index of the earliest head (ties: the file listed first).
    fn earliest(&self) -> Option<usize> {
        let mut best: Option<(i64, usize)> = None;
        for (index, head) in self.heads.iter().enumerate() {
            let time = match head {
                Head::Record(record) => record.log_time_ns,
                Head::Failed(_, time) => *time,
                Head::Unread | Head::Done => continue,
            };
            if best.is_none_or(|(best_time, _)| time < best_time) {
                best = Some((time, index));
            }
        }
        best.map(|(_, index)| index)
    }
}

impl Iterator for BagReader {
    type Item = Result<BagRecord, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.stopped {
            return None;
        }
        for index in 0..self.heads.len() {
            if matches!(self.heads.get(index), Some(Head::Unread)) {
                self.refill(index);
            }
        }
        let index = self.earliest()?;
        let head = std::mem::replace(self.heads.get_mut(index)?, Head::Unread);
        match head {
            Head::Record(record) => {
                if let Some(time) = self.last_time_ns.get_mut(index) {
                    *time = record.log_time_ns;
                }
                Some(Ok(record))
            }
            Head::Failed(err, _) => {
                self.stopped = true;
                Some(Err(err))
            }
            Head::Unread | Head::Done => None,
        }
    }
}

/// Storage files and topics of a rosbag2 directory.
fn directory_files(dir: &Path) -> Result<(Vec<PathBuf>, Option<Vec<TopicInfo>>), BagError> {
    let metadata_path = dir.join("metadata.yaml");
    if !metadata_path.is_file() {
        // Without metadata (an interrupted recording): every storage file, by name.
        let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
            .map_err(|source| BagError::Io {
                path: dir.to_path_buf(),
                source,
            })?
            .filter_map(|entry| entry.ok().map(|e| e.path()))
            .filter(|p| matches!(extension(p).as_deref(), Some("mcap" | "db3")))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(BagError::NotABag {
                path: dir.to_path_buf(),
                reason: "no metadata.yaml and no .mcap or .db3 file".into(),
            });
        }
        return Ok((files, None));
    }
    let text = std::fs::read_to_string(&metadata_path).map_err(|source| BagError::Io {
        path: metadata_path.clone(),
        source,
    })?;
    let metadata: MetadataFile =
        crate::yaml::from_str_bounded(&text).map_err(|err| BagError::Metadata {
            path: metadata_path.clone(),
            reason: err.to_string(),
        })?;
    let info = metadata.rosbag2_bagfile_information;
    if !info.compression_mode.is_empty() && !info.compression_mode.eq_ignore_ascii_case("none") {
        return Err(BagError::NotABag {
            path: dir.to_path_buf(),
            reason: format!(
                "{} compression of whole files or messages ({}) is not supported",
                info.compression_mode, info.compression_format
            ),
        });
    }
    if info.relative_file_paths.is_empty() {
        return Err(BagError::Metadata {
            path: metadata_path,
            reason: "relative_file_paths is empty".into(),
        });
    }
    let files = info
        .relative_file_paths
        .iter()
        .map(|name| dir.join(name))
        .collect();
    let topics = info
        .topics_with_message_count
        .iter()
        .map(|entry| {
            let topic = &entry.topic_metadata;
            TopicInfo {
                name: topic.name.clone(),
                type_name: topic.type_name.clone(),
                serialization_format: topic.serialization_format.clone(),
                offered_qos_profiles: qos_text(&topic.offered_qos_profiles),
                message_count: Some(entry.message_count),
            }
        })
        .collect();
    Ok((files, Some(topics)))
}

fn qos_text(profiles: &QosProfiles) -> String {
    match profiles {
        QosProfiles::Text(text) => text.clone(),
        QosProfiles::List(list) if list.is_empty() => String::new(),
        QosProfiles::List(list) => serde_saphyr::to_string(list).unwrap_or_default(),
    }
}

/// Topics from the storage files themselves (bare files, or a directory without metadata).
fn storage_topics(files: &[PathBuf], sources: &[Source]) -> Result<Vec<TopicInfo>, BagError> {
    let mut topics: Vec<TopicInfo> = Vec::new();
    for (file, source) in files.iter().zip(sources) {
        let found = match source {
            Source::Mcap(_) => mcap_topics(file)?,
            Source::Sqlite(sqlite) => sqlite.topics().to_vec(),
        };
        for topic in found {
            match topics
                .iter_mut()
                .find(|t| t.name == topic.name && t.type_name == topic.type_name)
            {
                Some(known) => {
                    known.message_count = match (known.message_count, topic.message_count) {
                        (Some(a), Some(b)) => Some(a + b),
                        _ => None,
                    }
                }
                None => topics.push(topic),
            }
        }
    }
    Ok(topics)
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// MCAP or sqlite3, by extension, else by magic bytes.
fn storage_kind(path: &Path) -> Result<StorageKind, BagError> {
    match extension(path).as_deref() {
        Some("mcap") => return Ok(StorageKind::Mcap),
        Some("db3") => return Ok(StorageKind::Sqlite),
        _ => {}
    }
    let mut start = [0u8; 16];
    let read = {
        use std::io::Read;
        let mut file = std::fs::File::open(path).map_err(|source| BagError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        file.read(&mut start).map_err(|source| BagError::Io {
            path: path.to_path_buf(),
            source,
        })?
    };
    let start = start.get(..read).unwrap_or_default();
    if start.starts_with(MCAP_MAGIC) {
        Ok(StorageKind::Mcap)
    } else if start.starts_with(SQLITE_MAGIC) {
        Ok(StorageKind::Sqlite)
    } else {
        Err(BagError::NotABag {
            path: path.to_path_buf(),
            reason: "neither an MCAP nor a sqlite3 file".into(),
        })
    }
}
