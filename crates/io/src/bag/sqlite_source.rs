//! One sqlite3 storage file (`.db3`, rosbag2's first storage plugin) as a stream of records.
//!
//! Tables as rosbag2 `rosbag2_storage_default_plugins` creates them (method.md §5):
//! `topics(id, name, type, serialization_format, offered_qos_profiles, ...)` and
//! `messages(id, topic_id, timestamp, data)` with an index on `timestamp`. Records are read in
//! pages by keyset (`(timestamp, id)` after the last one seen), so memory stays at one page and
//! a damaged page still lets every earlier record through before the error.
//! A truncated file is read through a repaired temporary copy (see `TruncatedCopy`).

use super::{BagError, BagRecord, TopicInfo};
use rusqlite::{Connection, OpenFlags};
use std::collections::{HashMap, VecDeque};
use std::path::{Path, PathBuf};

/// Rows fetched per query.
const PAGE_ROWS: i64 = 256;

/// A streaming reader of one `.db3` file.
pub(crate) struct SqliteSource {
    path: PathBuf,
    connection: Connection,
    /// Kept alive (and deleted on drop) while a truncated file is read through a copy.
    _copy: Option<TruncatedCopy>,
    topics: Vec<TopicInfo>,
    topic_by_id: HashMap<i64, usize>,
    /// `(timestamp, id)` of the last row fetched.
    cursor: Option<(i64, i64)>,
    ready: VecDeque<BagRecord>,
    delivered: u64,
    finished: bool,
    failure: Option<rusqlite::Error>,
}

impl SqliteSource {
    /// Opens `path` read-only and reads its topic table. A truncated file (shorter than its
    /// header says, which sqlite refuses outright) is read through a repaired temporary copy,
    /// so the records before the cut still come out.
    pub(crate) fn open(path: &Path) -> Result<Self, BagError> {
        match Self::open_database(path, path, None) {
            Err(BagError::Sqlite { source, .. }) if is_corrupt(&source) => {
                let copy = TruncatedCopy::create(path)?;
                let copy_path = copy.path.clone();
                Self::open_database(path, &copy_path, Some(copy))
            }
            other => other,
        }
    }

    fn open_database(
        path: &Path,
        database: &Path,
        copy: Option<TruncatedCopy>,
    ) -> Result<Self, BagError> {
        let sqlite_error = |source| BagError::Sqlite {
            path: path.to_path_buf(),
            message_index: 0,
            source,
        };
        let flags = OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let connection = Connection::open_with_flags(database, flags).map_err(sqlite_error)?;
        let (topics, ids) = read_topics(&connection).map_err(sqlite_error)?;
        let topic_by_id = ids
            .into_iter()
            .enumerate()
            .map(|(index, id)| (id, index))
            .collect();
        Ok(Self {
            path: path.to_path_buf(),
            connection,
            _copy: copy,
            topics,
            topic_by_id,
            cursor: None,
            ready: VecDeque::new(),
            delivered: 0,
            finished: false,
            failure: None,
        })
    }

    /// The topics of the file, with message counts.
    pub(crate) fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// Fetches the next page; rows read before an error are kept.
    fn fetch_page(&mut self) {
        let (after_time, after_id) = self.cursor.unwrap_or((i64::MIN, i64::MIN));
        let mut rows_read = 0i64;
        let result = (|| -> rusqlite::Result<()> {
            let mut statement = self.connection.prepare(
                "SELECT topic_id, timestamp, data, id FROM messages \
                 WHERE timestamp > ?1 OR (timestamp = ?1 AND id > ?2) \
                 ORDER BY timestamp, id LIMIT ?3",
            )?;
            let mut rows = statement.query((after_time, after_id, PAGE_ROWS))?;
            while let Some(row) = rows.next()? {
                let topic_id: i64 = row.get(0)?;
                let timestamp: i64 = row.get(1)?;
                let data: Vec<u8> = row.get(2)?;
                let id: i64 = row.get(3)?;
                rows_read += 1;
                self.cursor = Some((timestamp, id));
                let topic = self
                    .topic_by_id
                    .get(&topic_id)
                    .and_then(|&i| self.topics.get(i));
                self.ready.push_back(BagRecord {
                    topic: topic.map(|t| t.name.clone()).unwrap_or_default(),
                    type_name: topic.map(|t| t.type_name.clone()).unwrap_or_default(),
                    log_time_ns: timestamp,
                    data,
                });
            }
            Ok(())
        })();
        match result {
            Err(err) => {
                self.finished = true;
                self.failure = Some(err);
            }
            Ok(()) if rows_read < PAGE_ROWS => self.finished = true,
            Ok(()) => {}
        }
    }
}

impl Iterator for SqliteSource {
    type Item = Result<BagRecord, BagError>;

    /// The next record; after the last good one, the error (once), then `None`.
    fn next(&mut self) -> Option<Self::Item> {
        if self.ready.is_empty() && !self.finished {
            self.fetch_page();
        }
        if let Some(record) = self.ready.pop_front() {
            self.delivered += 1;
            return Some(Ok(record));
        }
        let source = self.failure.take()?;
        Some(Err(BagError::Sqlite {
            path: self.path.clone(),
            message_index: self.delivered,
            source,
        }))
    }
}

/// The `topics` table (older bags lack `offered_qos_profiles`), with message counts if readable.
fn read_topics(connection: &Connection) -> rusqlite::Result<(Vec<TopicInfo>, Vec<i64>)> {
    let has_qos = connection
        .prepare("SELECT name FROM pragma_table_info('topics')")?
        .query_map([], |row| row.get::<_, String>(0))?
        .collect::<rusqlite::Result<Vec<_>>>()?
        .iter()
        .any(|column| column == "offered_qos_profiles");
    let qos_column = if has_qos {
        "offered_qos_profiles"
    } else {
        "''"
    };
    let query = format!(
        "SELECT id, name, type, serialization_format, {qos_column} FROM topics ORDER BY id"
    );
    let mut statement = connection.prepare(&query)?;
    let mut topics = Vec::new();
    let mut ids = Vec::new();
    let mut rows = statement.query([])?;
    while let Some(row) = rows.next()? {
        ids.push(row.get(0)?);
        topics.push(TopicInfo {
            name: row.get(1)?,
            type_name: row.get(2)?,
            serialization_format: row.get(3)?,
            offered_qos_profiles: row.get(4)?,
            message_count: None,
        });
    }
    // Counts are a convenience: a damaged file still opens, and its good records still stream.
    if let Ok(counts) = message_counts(connection) {
        for (topic, id) in topics.iter_mut().zip(&ids) {
            topic.message_count = Some(counts.get(id).copied().unwrap_or(0));
        }
    }
    Ok((topics, ids))
}

fn message_counts(connection: &Connection) -> rusqlite::Result<HashMap<i64, u64>> {
    let mut statement =
        connection.prepare("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id")?;
    let rows = statement.query_map([], |row| {
        Ok((
            row.get::<_, i64>(0)?,
            u64::try_from(row.get::<_, i64>(1)?).unwrap_or(0),
        ))
    })?;
    rows.collect()
}

fn is_corrupt(err: &rusqlite::Error) -> bool {
    matches!(
        err.sqlite_error_code(),
        Some(rusqlite::ErrorCode::DatabaseCorrupt | rusqlite::ErrorCode::NotADatabase)
    )
}

/// A temporary copy of a truncated database: whole pages only, with the header's page count
/// (bytes 28..32, SQLite file format section 1.3) set to what is there. Deleted on drop.
struct TruncatedCopy {
    path: PathBuf,
}

impl TruncatedCopy {
    fn create(original: &Path) -> Result<Self, BagError> {
        let io_error = |source| BagError::Io {
            path: original.to_path_buf(),
            source,
        };
        let mut bytes = std::fs::read(original).map_err(io_error)?;
        let page_size = match bytes.get(16..18) {
            // The value 1 stands for 65536, which does not fit the field.
            Some([0, 1]) => 65_536,
            Some(&[high, low]) => usize::from(u16::from_be_bytes([high, low])),
            _ => 0,
        };
        if page_size < 512 || bytes.len() < page_size {
            return Err(BagError::NotABag {
                path: original.to_path_buf(),
                reason: "sqlite3 header unreadable".into(),
            });
        }
        let pages = bytes.len() / page_size;
        bytes.truncate(pages * page_size);
        let count = u32::try_from(pages).unwrap_or(u32::MAX).to_be_bytes();
        if let Some(field) = bytes.get_mut(28..32) {
            field.copy_from_slice(&count);
        }
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let unique = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let name = format!(
            "floorplan_localizer_salvage_{}_{unique}.db3",
            std::process::id()
        );
        let path = std::env::temp_dir().join(name);
        std::fs::write(&path, &bytes).map_err(|source| BagError::Io {
            path: path.clone(),
            source,
        })?;
        Ok(Self { path })
    }
}

impl Drop for TruncatedCopy {
    fn drop(&mut self) {
        // Best effort: a leftover file in the temp directory is harmless.
        let _ = std::fs::remove_file(&self.path);
    }
}
