//! Hostile inputs: files and messages whose length fields claim far more than their bytes.
//!
//! Every reader must answer such an input with a clean, typed error, and must not let a
//! claimed length size an allocation before checking it against the bytes there. This test
//! binary counts the bytes each thread holds (a counting global allocator) and asserts that
//! reading each hostile input stays under [`BUDGET`], far below what its length fields claim.
//! The last test runs the real binary on a PLY claiming 10^12 vertices.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_core::floorplan::{FloorplanError, decode_floorplan};
use fpl_io::bag::{BagError, BagReader};
use fpl_io::ply::{PlyError, parse_ply};
use fpl_msgs::AnyMessage;
use fpl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{PoseStamped, TransformStamped};
use fpl_msgs::nav_msgs::OccupancyGrid;
use fpl_msgs::sensor_msgs::{CameraInfo, Image, PointCloud2, PointField};
use fpl_msgs::std_msgs::Header;
use fpl_msgs::tf2_msgs::TFMessage;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::process::Command;

/// Most bytes a thread may hold at once above what it held before reading a hostile input.
const BUDGET: usize = 8 << 20;

struct Counting;

thread_local! {
    static LIVE: Cell<usize> = const { Cell::new(0) };
    static PEAK: Cell<usize> = const { Cell::new(0) };
    static LARGEST: Cell<usize> = const { Cell::new(0) };
}

fn grow(bytes: usize) {
    let _ = LIVE.try_with(|live| {
        let now = live.get().saturating_add(bytes);
        live.set(now);
        let _ = PEAK.try_with(|peak| peak.set(peak.get().max(now)));
    });
    let _ = LARGEST.try_with(|largest| largest.set(largest.get().max(bytes)));
}

fn shrink(bytes: usize) {
    let _ = LIVE.try_with(|live| live.set(live.get().saturating_sub(bytes)));
}

// SAFETY: every call is forwarded to `System` unchanged; the counters only read sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        grow(layout.size());
        // SAFETY: same layout, as the caller promised for `alloc`.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        grow(layout.size());
        // SAFETY: as above.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        shrink(layout.size());
        // SAFETY: `ptr` came from `System` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        shrink(layout.size());
        grow(new_size);
        // SAFETY: as for `dealloc`; `new_size` is the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f` and returns its result with the most bytes this thread held at once during it
/// (above the start) and the largest single request, which counts even when it failed.
fn measured<T>(f: impl FnOnce() -> T) -> (T, usize, usize) {
    let start = LIVE.with(Cell::get);
    PEAK.with(|peak| peak.set(start));
    LARGEST.with(|largest| largest.set(0));
    let out = f();
    let peak = PEAK.with(Cell::get) - start;
    (out, peak, LARGEST.with(Cell::get))
}

/// Asserts that `f` stays within [`BUDGET`] and returns its result.
fn within_budget<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let (out, peak, largest) = measured(f);
    assert!(
        peak < BUDGET && largest < BUDGET,
        "{what}: held {peak} bytes at once, largest request {largest} (budget {BUDGET})"
    );
    out
}

#[test]
fn the_budget_sees_real_allocations() {
    let (_, peak, largest) = measured(|| vec![1u8; 3 * BUDGET]);
    assert!(
        peak >= 3 * BUDGET && largest >= 3 * BUDGET,
        "{peak} {largest}"
    );
}

const TRILLION: usize = 1_000_000_000_000;

fn ply_header(format: &str, vertices: usize) -> Vec<u8> {
    format!(
        "ply\nformat {format} 1.0\nelement vertex {vertices}\nproperty float x\n\
         property float y\nproperty float z\nproperty float confidence\nend_header\n"
    )
    .into_bytes()
}

#[test]
fn ply_claiming_a_trillion_vertices() {
    let mut binary = ply_header("binary_little_endian", TRILLION);
    binary.extend_from_slice(&[0; 32]);
    let mut ascii = ply_header("ascii", TRILLION);
    ascii.extend_from_slice(b"1 2 3 0.5\n4 5 6 0.5\n");
    for (name, bytes) in [("binary", binary), ("ascii", ascii)] {
        match within_budget(name, || parse_ply(&bytes, "hostile.ply")) {
            Err(PlyError::CountExceedsData { element, count, .. }) => {
                assert_eq!((element.as_str(), count), ("vertex", TRILLION))
            }
            other => panic!("{name}: expected CountExceedsData, got {other:?}"),
        }
    }
}

/// Messages with sequences and strings of every kind, each of them non-empty.
fn cdr_samples() -> Vec<AnyMessage> {
    let header = Header {
        frame_id: "camera".into(),
        ..Header::default()
    };
    let status = DiagnosticStatus {
        name: "n".into(),
        message: "m".into(),
        hardware_id: "h".into(),
        values: vec![KeyValue {
            key: "k".into(),
            value: "v".into(),
        }],
        ..DiagnosticStatus::default()
    };
    vec![
        Image {
            header: header.clone(),
            encoding: "mono8".into(),
            data: vec![7; 16],
            ..Image::default()
        }
        .into(),
        CameraInfo {
            header: header.clone(),
            distortion_model: "plumb_bob".into(),
            d: vec![0.1; 5],
            ..CameraInfo::default()
        }
        .into(),
        PointCloud2 {
            header: header.clone(),
            fields: vec![PointField {
                name: "x".into(),
                ..PointField::default()
            }],
            data: vec![1; 8],
            ..PointCloud2::default()
        }
        .into(),
        TFMessage {
            transforms: vec![
                TransformStamped {
                    header: header.clone(),
                    child_frame_id: "base_link".into(),
                    ..TransformStamped::default()
                };
                2
            ],
        }
        .into(),
        OccupancyGrid {
            header: header.clone(),
            data: vec![0; 8],
            ..OccupancyGrid::default()
        }
        .into(),
        ChunkAlignment {
            header: header.clone(),
            status: "ok".into(),
            matcher: "classical".into(),
            gravity_source: "odom".into(),
            view_poses: vec![
                PoseStamped {
                    header,
                    ..PoseStamped::default()
                };
                2
            ],
            ..ChunkAlignment::default()
        }
        .into(),
        DiagnosticArray {
            status: vec![status; 2],
            ..DiagnosticArray::default()
        }
        .into(),
    ]
}

#[test]
fn cdr_with_any_length_field_set_to_u32_max() {
    // Every 4-aligned word of the body in turn (every count and string length among them)
    // becomes 0xFFFFFFFF, and the payload ends 8 bytes later.
    let mut lengths_hit = 0usize;
    for sample in cdr_samples() {
        let name = sample.ros_name();
        let bytes = sample.to_cdr().unwrap();
        for at in (4..bytes.len().saturating_sub(3)).step_by(4) {
            let mut hostile = bytes[..(at + 12).min(bytes.len())].to_vec();
            hostile[at..at + 4].copy_from_slice(&[0xff; 4]);
            let decoded = within_budget(name, || AnyMessage::decode(name, &hostile));
            lengths_hit += usize::from(decoded.is_err());
        }
    }
    assert!(lengths_hit > 40, "{lengths_hit}");
}

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

fn mcap_record(out: &mut Vec<u8>, opcode: u8, claimed_len: u64, content: &[u8]) {
    out.push(opcode);
    out.extend_from_slice(&claimed_len.to_le_bytes());
    out.extend_from_slice(content);
}

fn mcap_string(out: &mut Vec<u8>, text: &str) {
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(text.as_bytes());
}

/// Magic and a header record.
fn mcap_start() -> Vec<u8> {
    let mut header = Vec::new();
    mcap_string(&mut header, "ros2");
    mcap_string(&mut header, "hostile");
    let mut out = MCAP_MAGIC.to_vec();
    mcap_record(&mut out, 0x01, header.len() as u64, &header);
    out
}

fn read_bag(path: &Path) -> BagError {
    let mut reader = match BagReader::open(path) {
        Ok(reader) => reader,
        Err(err) => return err,
    };
    reader
        .find_map(Result::err)
        .unwrap_or_else(|| panic!("{} read without an error", path.display()))
}

#[test]
fn mcap_chunk_claiming_two_gigabytes_from_sixteen_bytes() {
    let mut chunk = Vec::new();
    chunk.extend_from_slice(&0u64.to_le_bytes());
    chunk.extend_from_slice(&0u64.to_le_bytes());
    chunk.extend_from_slice(&((1u64 << 31) - 1).to_le_bytes()); // uncompressed size
    chunk.extend_from_slice(&1u32.to_le_bytes()); // a CRC, so the chunk is checked first
    mcap_string(&mut chunk, "zstd");
    chunk.extend_from_slice(&16u64.to_le_bytes());
    chunk.extend_from_slice(&[0x5a; 16]);
    let mut file = mcap_start();
    mcap_record(&mut file, 0x06, chunk.len() as u64, &chunk);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("chunk.mcap");
    std::fs::write(&path, &file).unwrap();
    match within_budget("mcap chunk", || read_bag(&path)) {
        BagError::Mcap {
            source: mcap::McapError::ChunkTooLarge(claimed),
            ..
        } => assert_eq!(claimed, (1 << 31) - 1),
        other => panic!("expected ChunkTooLarge, got {other}"),
    }
}

#[test]
fn mcap_record_claiming_two_gigabytes_in_seventy_kilobytes() {
    let mut file = mcap_start();
    mcap_record(&mut file, 0x03, (1 << 31) - 1, &[0x20; 70_000]);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("record.mcap");
    std::fs::write(&path, &file).unwrap();
    match within_budget("mcap record", || read_bag(&path)) {
        BagError::Mcap {
            source: mcap::McapError::UnexpectedEof,
            ..
        } => {}
        other => panic!("expected a truncation error, got {other}"),
    }
}

#[test]
fn db3_header_claiming_four_billion_pages() {
    // The sqlite3 header (file format section 1.3): page size 65536, 2^32 - 1 pages, in 100
    // bytes.
    let mut file = b"SQLite format 3\0".to_vec();
    file.extend_from_slice(&[0, 1, 1, 1, 0, 64, 32, 32]);
    file.extend_from_slice(&[0; 4]);
    file.extend_from_slice(&[0xff; 4]);
    file.resize(100, 0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("pages.db3");
    std::fs::write(&path, &file).unwrap();
    let err = within_budget("db3", || read_bag(&path));
    assert!(
        matches!(err, BagError::NotABag { .. } | BagError::Sqlite { .. }),
        "{err}"
    );
}

#[test]
fn metadata_yaml_alias_bomb() {
    // Nine levels of ten aliases each: 10^9 strings once expanded, in a few hundred bytes.
    let mut yaml = String::from("l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n");
    for level in 1..9 {
        let prev = format!("*l{}", level - 1);
        let items = [prev.as_str(); 10].join(", ");
        yaml.push_str(&format!("l{level}: &l{level} [{items}]\n"));
    }
    yaml.push_str("rosbag2_bagfile_information:\n  relative_file_paths: *l8\n");
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("metadata.yaml"), yaml).unwrap();
    let err = within_budget("metadata.yaml", || read_bag(dir.path()));
    assert!(matches!(err, BagError::Metadata { .. }), "{err}");
}

/// CRC-32 (ISO 3309), as PNG chunks carry it.
fn crc32(data: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &byte in data {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn png_and_gif_dimension_bombs() {
    use image::codecs::gif::GifEncoder;
    use image::codecs::png::PngEncoder;
    use image::{ExtendedColorType, Frame, ImageEncoder, Rgba, RgbaImage};

    // A 1 x 1 RGBA PNG whose IHDR then claims 100000 x 100000 px (40 GB).
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(&[1, 2, 3, 255], 1, 1, ExtendedColorType::Rgba8)
        .unwrap();
    png[16..20].copy_from_slice(&100_000u32.to_be_bytes());
    png[20..24].copy_from_slice(&100_000u32.to_be_bytes());
    let crc = crc32(&png[12..29]);
    png[29..33].copy_from_slice(&crc.to_be_bytes());
    // A GIF whose canvas claims 65535 x 65535 px (17 GB as RGBA) around a 1 x 1 frame.
    let mut gif = Vec::new();
    GifEncoder::new(&mut gif)
        .encode_frames([Frame::new(RgbaImage::from_pixel(
            1,
            1,
            Rgba([1, 2, 3, 255]),
        ))])
        .unwrap();
    gif[6..10].copy_from_slice(&[0xff; 4]);
    for (name, bytes) in [("PNG", png), ("GIF", gif)] {
        match within_budget(name, || decode_floorplan(&bytes)) {
            Err(FloorplanError::Decode {
                format,
                source: image::ImageError::Limits(_),
            }) => assert_eq!(format, name),
            other => panic!("{name}: expected a limits error, got {other:?}"),
        }
    }
}

#[test]
fn density_cli_on_a_ply_claiming_a_trillion_vertices() {
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("trillion.ply");
    let mut bytes = ply_header("binary_little_endian", TRILLION);
    bytes.extend_from_slice(&[0; 64]);
    std::fs::write(&ply, bytes).unwrap();
    let out = dir.path().join("density.png");
    let run = Command::new(env!("CARGO_BIN_EXE_floorplan_localizer"))
        .arg("density")
        .arg("--points")
        .arg(&ply)
        .args(["--gravity", "0,1,0", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(run.status.signal(), None, "killed by a signal: {stderr}");
    }
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(
        lines[0].starts_with("error: ")
            && lines[0].contains("trillion.ply")
            && lines[0].contains("'vertex' claims 1000000000000 records"),
        "{stderr}"
    );
    assert!(!out.exists());
}
