//! Bags written by our writer read back by our reader; multi-file merges; sqlite3 bags;
//! truncated and corrupt files give the good records, then an error naming file and position.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_io::bag::writer::ChunkCompression;
use fpl_io::bag::{BagError, BagReader, BagRecord, BagWriter, TopicQos, WriterOptions};
use fpl_msgs::builtin_interfaces::Time;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{PoseStamped, PoseWithCovarianceStamped};
use fpl_msgs::sensor_msgs::Image;
use fpl_msgs::std_msgs::Header;
use fpl_msgs::{AnyMessage, RosMessage};
use std::path::Path;

const T0: i64 = 1_700_000_000_000_000_000;

fn image(k: u32, bytes: usize) -> Image {
    Image {
        header: Header {
            stamp: Time::from_nanos(T0 + i64::from(k)),
            frame_id: "cam".into(),
        },
        height: 1,
        width: bytes as u32,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: bytes as u32,
        data: vec![(k % 251) as u8; bytes],
    }
}

/// Writes `count` images at T0 + k * step_ns + offset_ns and poses in between.
fn write_bag(dir: &Path, count: u32, step_ns: i64, offset_ns: i64, options: WriterOptions) {
    let mut bag = BagWriter::create(dir, options).unwrap();
    let images = bag
        .add_topic::<Image>("/camera/image_raw", TopicQos::sensor_data(5))
        .unwrap();
    let poses = bag
        .add_topic::<PoseStamped>("/pose", TopicQos::default())
        .unwrap();
    for k in 0..count {
        let time = T0 + i64::from(k) * step_ns + offset_ns;
        bag.write(images, time, &image(k, 300)).unwrap();
        let mut pose = PoseStamped::default();
        pose.pose.position.x = f64::from(k);
        bag.write(poses, time + step_ns / 2, &pose).unwrap();
    }
    bag.finish().unwrap();
}

fn read_all(path: &Path) -> (Vec<BagRecord>, Option<BagError>) {
    let mut records = Vec::new();
    for item in BagReader::open(path).unwrap() {
        match item {
            Ok(record) => records.push(record),
            Err(err) => return (records, Some(err)),
        }
    }
    (records, None)
}

#[test]
fn written_bag_reads_back_with_the_same_records() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("out");
    let mut bag = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let chunk_topic = bag
        .add_topic::<ChunkAlignment>("/alignment", TopicQos::default())
        .unwrap();
    let pose_topic = bag
        .add_topic::<PoseWithCovarianceStamped>("/floorplan_pose", TopicQos::latched())
        .unwrap();
    let mut expected = Vec::new();
    for k in 0..5u32 {
        let chunk = ChunkAlignment {
            chunk_id: k,
            status: "ok".into(),
            ..Default::default()
        };
        let mut pose = PoseWithCovarianceStamped::default();
        pose.pose.covariance[35] = f64::from(k);
        let time = T0 + i64::from(k) * 1000;
        bag.write(chunk_topic, time, &chunk).unwrap();
        bag.write(pose_topic, time, &pose).unwrap();
        expected.push(("/alignment", time, AnyMessage::from(chunk)));
        expected.push(("/floorplan_pose", time, AnyMessage::from(pose)));
    }
    let info = bag.finish().unwrap();
    assert_eq!(info.message_count, 10);
    assert_eq!(info.duration.nanoseconds, 4000);

    for path in [dir.clone(), dir.join("out_0.mcap")] {
        let reader = BagReader::open(&path).unwrap();
        let topics: Vec<_> = reader
            .topics()
            .iter()
            .map(|t| (t.name.as_str(), t.type_name.as_str(), t.message_count))
            .collect();
        assert_eq!(
            topics,
            [
                ("/alignment", ChunkAlignment::ROS_NAME, Some(5)),
                (
                    "/floorplan_pose",
                    PoseWithCovarianceStamped::ROS_NAME,
                    Some(5)
                )
            ]
        );
        assert!(
            reader.topics()[1]
                .offered_qos_profiles
                .contains("durability: transient_local")
        );
        let (records, err) = read_all(&path);
        assert!(err.is_none());
        let got: Vec<_> = records
            .iter()
            .map(|r| {
                let message = AnyMessage::decode(&r.type_name, &r.data).unwrap().unwrap();
                (r.topic.as_str(), r.log_time_ns, message)
            })
            .collect();
        assert_eq!(got, expected);
    }
}

#[test]
fn same_messages_give_byte_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    for compression in [ChunkCompression::Zstd, ChunkCompression::None] {
        let options = WriterOptions {
            compression,
            ..WriterOptions::default()
        };
        let a = tmp.path().join(format!("a{compression:?}")).join("bag");
        let b = tmp.path().join(format!("b{compression:?}")).join("bag");
        write_bag(&a, 20, 1000, 0, options.clone());
        write_bag(&b, 20, 1000, 0, options);
        for file in ["bag_0.mcap", "metadata.yaml"] {
            assert_eq!(
                std::fs::read(a.join(file)).unwrap(),
                std::fs::read(b.join(file)).unwrap()
            );
        }
    }
}

#[test]
fn files_of_a_directory_are_merged_in_log_time_order() {
    let tmp = tempfile::tempdir().unwrap();
    // Two recordings whose times interleave: 0, 1000, ... and 250, 1250, ...
    write_bag(
        &tmp.path().join("first"),
        10,
        1000,
        0,
        WriterOptions::default(),
    );
    write_bag(
        &tmp.path().join("second"),
        10,
        1000,
        250,
        WriterOptions::default(),
    );
    let bag = tmp.path().join("merged");
    std::fs::create_dir(&bag).unwrap();
    std::fs::rename(
        tmp.path().join("first/first_0.mcap"),
        bag.join("merged_0.mcap"),
    )
    .unwrap();
    std::fs::rename(
        tmp.path().join("second/second_0.mcap"),
        bag.join("merged_1.mcap"),
    )
    .unwrap();
    let metadata = "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  relative_file_paths:\n    - merged_0.mcap\n    - merged_1.mcap\n  topics_with_message_count: []\n";
    std::fs::write(bag.join("metadata.yaml"), metadata).unwrap();
    let reader = BagReader::open(&bag).unwrap();
    assert_eq!(reader.storage_files().len(), 2);
    let (records, err) = read_all(&bag);
    assert!(err.is_none());
    assert_eq!(records.len(), 40);
    let times: Vec<i64> = records.iter().map(|r| r.log_time_ns - T0).collect();
    let mut sorted = times.clone();
    sorted.sort();
    assert_eq!(times, sorted);
    assert_eq!(&times[..4], &[0, 250, 500, 750]);
}

#[test]
fn truncated_mcap_gives_good_records_then_error_with_offset() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("cut");
    let options = WriterOptions {
        compression: ChunkCompression::Zstd,
        chunk_size_bytes: 4096,
        ..WriterOptions::default()
    };
    write_bag(&dir, 100, 1000, 0, options);
    let full = std::fs::read(dir.join("cut_0.mcap")).unwrap();
    let cut_path = tmp.path().join("half.mcap");
    std::fs::write(&cut_path, &full[..full.len() / 2]).unwrap();
    let (records, err) = read_all(&cut_path);
    assert!(records.len() > 20, "{}", records.len());
    for (i, record) in records.iter().enumerate() {
        assert_eq!(
            record.log_time_ns - T0,
            (i as i64 / 2) * 1000 + (i as i64 % 2) * 500
        );
    }
    let err = err.expect("a truncated file must end in an error");
    let text = err.to_string();
    assert!(
        text.contains("half.mcap") && text.contains("byte offset"),
        "{text}"
    );
    match err {
        BagError::Mcap {
            offset,
            messages_read,
            ..
        } => {
            assert_eq!(messages_read as usize, records.len());
            assert_eq!(offset as usize, full.len() / 2);
        }
        other => panic!("unexpected {other}"),
    }
}

#[test]
fn flipped_bytes_in_a_chunk_fail_its_crc() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("flip");
    let options = WriterOptions {
        compression: ChunkCompression::None,
        chunk_size_bytes: 4096,
        ..WriterOptions::default()
    };
    write_bag(&dir, 60, 1000, 0, options);
    let mut bytes = std::fs::read(dir.join("flip_0.mcap")).unwrap();
    // Inside the pixels of image 30 (300 bytes of value 30), in a chunk mid-file.
    let at = bytes
        .windows(300)
        .position(|w| w.iter().all(|&b| b == 30))
        .unwrap()
        + 150;
    bytes[at] ^= 0x5a;
    bytes[at + 1] ^= 0xa5;
    let damaged = tmp.path().join("damaged.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    let (records, err) = read_all(&damaged);
    let text = err.expect("flipped bytes must be noticed").to_string();
    assert!(
        text.contains("damaged.mcap") && text.contains("byte offset"),
        "{text}"
    );
    // The chunk holding image 30 is refused whole; every earlier chunk came out.
    assert!(
        records.len() > 10 && records.len() < 60,
        "{}",
        records.len()
    );
    assert!(records.iter().all(|r| r.log_time_ns < T0 + 30 * 1000));
}

/// A rosbag2 sqlite3 bag written directly, as `rosbag2_storage_default_plugins` lays it out.
fn write_db3(path: &Path, count: i64, newest_first: bool) {
    let db = rusqlite::Connection::open(path).unwrap();
    db.execute_batch(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
           serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
           timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO topics VALUES (1, '/camera/image_raw', 'sensor_msgs/msg/Image', 'cdr', '');
         INSERT INTO topics VALUES (2, '/unknown', 'std_msgs/msg/String', 'cdr', '');",
    )
    .unwrap();
    for k in 0..count {
        // Newest first: the reader must still give log-time order.
        let k = if newest_first { count - 1 - k } else { k };
        let data = image(k as u32, 2000).to_cdr().unwrap();
        db.execute(
            "INSERT INTO messages (topic_id, timestamp, data) VALUES (1, ?1, ?2)",
            (T0 + k * 10, data),
        )
        .unwrap();
    }
    db.execute(
        "INSERT INTO messages (topic_id, timestamp, data) VALUES (2, ?1, ?2)",
        (T0 + 5, vec![0u8, 1, 0, 0, 1, 0, 0, 0, 0]),
    )
    .unwrap();
}

#[test]
fn sqlite_bags_read_in_log_time_order_with_unknown_types_passed_through() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("bag.db3");
    write_db3(&path, 30, true);
    let reader = BagReader::open(&path).unwrap();
    let counts: Vec<_> = reader.topics().iter().map(|t| t.message_count).collect();
    assert_eq!(counts, [Some(30), Some(1)]);
    let (records, err) = read_all(&path);
    assert!(err.is_none());
    assert_eq!(records.len(), 31);
    assert_eq!(records[1].type_name, "std_msgs/msg/String");
    assert_eq!(
        AnyMessage::decode(&records[1].type_name, &records[1].data).unwrap(),
        None
    );
    let images: Vec<_> = records
        .iter()
        .filter(|r| r.topic == "/camera/image_raw")
        .collect();
    for (k, record) in images.iter().enumerate() {
        assert_eq!(record.log_time_ns, T0 + k as i64 * 10);
        assert_eq!(
            Image::from_cdr(&record.data).unwrap(),
            image(k as u32, 2000)
        );
    }
}

#[test]
fn truncated_sqlite_gives_good_records_then_error_with_index() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("full.db3");
    write_db3(&path, 200, false);
    let full = std::fs::read(&path).unwrap();
    let cut = tmp.path().join("cut.db3");
    std::fs::write(&cut, &full[..full.len() * 2 / 3]).unwrap();
    let (records, err) = read_all(&cut);
    let text = err
        .expect("a truncated database must end in an error")
        .to_string();
    assert!(
        text.contains("cut.db3") && text.contains("message index"),
        "{text}"
    );
    assert!(!records.is_empty());
    let images = records.iter().filter(|r| r.topic == "/camera/image_raw");
    for record in images {
        Image::from_cdr(&record.data).unwrap();
    }
}

#[test]
fn truncated_sqlite_with_64_kib_pages_is_salvaged_too() {
    // Page size 65536 is stored as 1 in the header (SQLite file format section 1.3.2).
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("big_pages.db3");
    write_db3(&path, 200, false);
    rusqlite::Connection::open(&path)
        .unwrap()
        .execute_batch("PRAGMA page_size = 65536; VACUUM;")
        .unwrap();
    let full = std::fs::read(&path).unwrap();
    assert_eq!(&full[16..18], &[0, 1]);
    assert!(full.len() >= 4 * 65_536, "{}", full.len());
    let cut = tmp.path().join("cut.db3");
    std::fs::write(&cut, &full[..full.len() * 2 / 3]).unwrap();
    let (records, err) = read_all(&cut);
    let text = err
        .expect("a truncated database must end in an error")
        .to_string();
    assert!(text.contains("message index"), "{text}");
    assert!(!records.is_empty());
}

#[test]
fn bad_paths_and_writer_misuse_are_typed_errors() {
    let tmp = tempfile::tempdir().unwrap();
    assert!(matches!(
        BagReader::open(&tmp.path().join("none")),
        Err(BagError::NotABag { .. })
    ));
    let text_file = tmp.path().join("notes.txt");
    std::fs::write(&text_file, "hello").unwrap();
    assert!(matches!(
        BagReader::open(&text_file),
        Err(BagError::NotABag { .. })
    ));
    assert!(matches!(
        BagReader::open(tmp.path()),
        Err(BagError::NotABag { .. })
    ));

    let dir = tmp.path().join("w");
    let mut bag = BagWriter::create(&dir, WriterOptions::default()).unwrap();
    let topic = bag.add_topic::<Image>("/i", TopicQos::default()).unwrap();
    assert_eq!(
        bag.add_topic::<Image>("/i", TopicQos::default()).unwrap(),
        topic
    );
    assert!(
        bag.add_topic::<PoseStamped>("/i", TopicQos::default())
            .is_err()
    );
    assert!(bag.write(topic, 5, &PoseStamped::default()).is_err());
    assert!(bag.write(topic, -1, &image(0, 1)).is_err());
    bag.finish().unwrap();
    assert!(matches!(
        BagWriter::create(&dir, WriterOptions::default()),
        Err(BagError::Writer { .. })
    ));
}
