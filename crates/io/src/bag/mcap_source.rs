//! One MCAP storage file as a stream of records, read with `mcap`'s sans-io linear reader so
//! memory stays at about one chunk, and a truncated file still yields every message before
//! the damage (MCAP spec, "Reading": readers may stream from the start without the summary).
//!
//! Messages are delivered sorted by log time within each chunk (rosbag2 writes in receive
//! order, which is log-time order up to small reorderings inside a chunk); the reader's k-way
//! merge orders across files. CRCs are checked when the file has them (0 = absent): each
//! chunk's before its messages are used, the data section's and the summary's at their end.
//!
//! Lengths in the file are untrusted. The reader is offered at most [`READ_BLOCK`] bytes per
//! read, so its buffer holds only bytes the file has, whatever a record's length field claims;
//! a chunk's declared uncompressed size is refused beyond what the file could expand to.

use super::{BagError, BagRecord, TopicInfo};
use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::{HashMap, VecDeque};
use std::fs::File;
use std::io::{ErrorKind, Read};
use std::path::{Path, PathBuf};

/// Largest record or decompressed chunk accepted, whatever the file's size.
const RECORD_LENGTH_LIMIT: usize = 1 << 31;
/// Most bytes one decompressed byte of input can become: a 4-byte zstd RLE block yields at
/// most 128 KiB (zstd format, "Blocks"); LZ4 expands less. A chunk's declared uncompressed
/// size is only believed up to this many times the file's length.
const MAX_EXPANSION: u64 = 1 << 15;
/// Most bytes offered to a reader per read. A reader asks for a whole record at once, as its
/// header claims; offering at most this much grows its buffer only with bytes that are there.
const READ_BLOCK: usize = 1 << 20;
/// Messages buffered before a batch is released even without a chunk boundary (unchunked files).
const MAX_BATCH_BYTES: usize = 64 << 20;

/// A channel as the file declares it.
#[derive(Debug, Clone)]
struct ChannelEntry {
    topic: String,
    type_name: String,
}

/// A streaming reader of one `.mcap` file.
pub(crate) struct McapSource {
    path: PathBuf,
    file: File,
    reader: LinearReader,
    bytes_read: u64,
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, ChannelEntry>,
    topics: Vec<TopicInfo>,
    batch: Vec<BagRecord>,
    batch_bytes: usize,
    ready: VecDeque<BagRecord>,
    delivered: u64,
    finished: bool,
    failure: Option<Failure>,
}

/// What stopped the stream, turned into a [`BagError`] once the good records are out.
enum Failure {
    Mcap(mcap::McapError),
    Io(std::io::Error),
}

impl McapSource {
    /// Opens `path`; nothing is read yet.
    pub(crate) fn open(path: &Path) -> Result<Self, BagError> {
        let io_error = |source| BagError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(io_error)?;
        let file_len = file.metadata().map_err(io_error)?.len();
        let options = LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_validate_data_section_crc(true)
            .with_validate_summary_section_crc(true)
            .with_record_length_limit(record_length_limit(file_len));
        Ok(Self {
            path: path.to_path_buf(),
            file,
            reader: LinearReader::new_with_options(options),
            bytes_read: 0,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            topics: Vec::new(),
            batch: Vec::new(),
            batch_bytes: 0,
            ready: VecDeque::new(),
            delivered: 0,
            finished: false,
            failure: None,
        })
    }

    /// Topics declared so far, in order of appearance.
    pub(crate) fn topics_seen(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// Reads ahead until at least one record is ready or the file ends or fails.
    fn fill(&mut self) {
        while self.ready.is_empty() && !self.finished {
            match self.step() {
                Ok(true) => {}
                Ok(false) => self.finish_with(None),
                Err(failure) => self.finish_with(Some(failure)),
            }
        }
    }

    fn finish_with(&mut self, failure: Option<Failure>) {
        self.release_batch();
        self.finished = true;
        self.failure = failure;
    }

    /// Handles one reader event; `Ok(false)` at the end of the file.
    fn step(&mut self) -> Result<bool, Failure> {
        let event = match self.reader.next_event() {
            None => return Ok(false),
            Some(Err(err)) => return Err(Failure::Mcap(err)),
            Some(Ok(event)) => event,
        };
        match event {
            LinearReadEvent::ReadRequest(wanted) => {
                let buffer = self.reader.insert(wanted.min(READ_BLOCK));
                let read = read_some(&mut self.file, buffer).map_err(Failure::Io)?;
                self.reader.notify_read(read);
                self.bytes_read += read as u64;
            }
            LinearReadEvent::Record { data, opcode } => {
                let record = mcap::parse_record(opcode, data).map_err(Failure::Mcap)?;
                let owned = record.into_owned();
                self.take_record(owned)?;
            }
        }
        Ok(true)
    }

    fn take_record(&mut self, record: Record<'static>) -> Result<(), Failure> {
        match record {
            Record::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => self.add_channel(channel),
            Record::Message { header, data } => {
                let entry = self
                    .channels
                    .get(&header.channel_id)
                    .cloned()
                    .ok_or(Failure::Mcap(mcap::McapError::UnknownChannel(
                        header.sequence,
                        header.channel_id,
                    )))?;
                self.batch_bytes += data.len();
                self.batch.push(BagRecord {
                    topic: entry.topic,
                    type_name: entry.type_name,
                    log_time_ns: i64::try_from(header.log_time).unwrap_or(i64::MAX),
                    data: data.into_owned(),
                });
                if self.batch_bytes >= MAX_BATCH_BYTES {
                    self.release_batch();
                }
            }
            // A message index, chunk index, data end or footer closes a chunk's messages.
            _ => self.release_batch(),
        }
        Ok(())
    }

    fn add_channel(&mut self, channel: mcap::records::Channel) {
        let type_name = self
            .schemas
            .get(&channel.schema_id)
            .cloned()
            .unwrap_or_default();
        if !self
            .topics
            .iter()
            .any(|t| t.name == channel.topic && t.type_name == type_name)
        {
            self.topics.push(TopicInfo {
                name: channel.topic.clone(),
                type_name: type_name.clone(),
                serialization_format: channel.message_encoding.clone(),
                offered_qos_profiles: channel
                    .metadata
                    .get("offered_qos_profiles")
                    .cloned()
                    .unwrap_or_default(),
                message_count: None,
            });
        }
        self.channels.insert(
            channel.id,
            ChannelEntry {
                topic: channel.topic,
                type_name,
            },
        );
    }

    fn release_batch(&mut self) {
        self.batch.sort_by_key(|record| record.log_time_ns);
        self.ready.extend(self.batch.drain(..));
        self.batch_bytes = 0;
    }

    fn error(&self, failure: Failure) -> BagError {
        match failure {
            Failure::Mcap(source) => BagError::Mcap {
                path: self.path.clone(),
                offset: self.bytes_read,
                messages_read: self.delivered,
                source,
            },
            Failure::Io(source) => BagError::Io {
                path: self.path.clone(),
                source,
            },
        }
    }
}

impl Iterator for McapSource {
    type Item = Result<BagRecord, BagError>;

    /// The next record; after the last good one, the error (once), then `None`.
    fn next(&mut self) -> Option<Self::Item> {
        self.fill();
        if let Some(record) = self.ready.pop_front() {
            self.delivered += 1;
            return Some(Ok(record));
        }
        let failure = self.failure.take()?;
        Some(Err(self.error(failure)))
    }
}

/// The longest record (or decompressed chunk) a file of `file_len` bytes can hold: an
/// uncompressed record is no longer than the file, a chunk expands at most [`MAX_EXPANSION`]
/// times; never more than [`RECORD_LENGTH_LIMIT`].
fn record_length_limit(file_len: u64) -> usize {
    let most = file_len.saturating_mul(MAX_EXPANSION);
    usize::try_from(most).map_or(RECORD_LENGTH_LIMIT, |most| most.min(RECORD_LENGTH_LIMIT))
}

/// `read` that retries when interrupted.
fn read_some(file: &mut File, buffer: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match file.read(buffer) {
            Err(err) if err.kind() == ErrorKind::Interrupted => continue,
            other => return other,
        }
    }
}

/// The topics of an MCAP file: from its summary when the file is complete, otherwise by
/// scanning the records (a truncated file has no summary).
pub(crate) fn mcap_topics(path: &Path) -> Result<Vec<TopicInfo>, BagError> {
    if let Some(topics) = summary_topics(path)? {
        return Ok(topics);
    }
    let mut scan = McapSource::open(path)?;
    for _ in scan.by_ref() {}
    Ok(scan.topics_seen().to_vec())
}

fn summary_topics(path: &Path) -> Result<Option<Vec<TopicInfo>>, BagError> {
    use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader};
    use std::io::Seek;
    let io_error = |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut file = File::open(path).map_err(io_error)?;
    let mut reader = SummaryReader::new();
    while let Some(event) = reader.next_event() {
        match event {
            Err(_) => return Ok(None),
            Ok(SummaryReadEvent::ReadRequest(wanted)) => {
                let buffer = reader.insert(wanted.min(READ_BLOCK));
                let read = read_some(&mut file, buffer).map_err(io_error)?;
                reader.notify_read(read);
            }
            Ok(SummaryReadEvent::SeekRequest(to)) => {
                let position = file.seek(to).map_err(io_error)?;
                reader.notify_seeked(position);
            }
        }
    }
    let Some(summary) = reader.finish() else {
        return Ok(None);
    };
    let counts = summary
        .stats
        .as_ref()
        .map(|s| s.channel_message_counts.clone());
    let mut channels: Vec<_> = summary.channels.values().collect();
    channels.sort_by_key(|channel| channel.id);
    let topics = channels
        .into_iter()
        .map(|channel| TopicInfo {
            name: channel.topic.clone(),
            type_name: channel
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            serialization_format: channel.message_encoding.clone(),
            offered_qos_profiles: channel
                .metadata
                .get("offered_qos_profiles")
                .cloned()
                .unwrap_or_default(),
            message_count: counts.as_ref().and_then(|c| c.get(&channel.id).copied()),
        })
        .collect();
    Ok(Some(topics))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limit_follows_the_file_length() {
        assert_eq!(record_length_limit(0), 0);
        assert_eq!(record_length_limit(100), 100 << 15);
        assert_eq!(record_length_limit(1 << 20), RECORD_LENGTH_LIMIT);
        assert_eq!(record_length_limit(u64::MAX), RECORD_LENGTH_LIMIT);
    }
}
