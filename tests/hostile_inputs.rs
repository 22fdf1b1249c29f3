//! Hostile inputs: files and messages whose length fields claim far more than their bytes.
//!
//! Every reader must answer such an input with a clean, typed error, and must not let a
//! claimed length size an allocation before checking it against the bytes there. This test
//! binary counts the bytes each thread holds (a counting global allocator) and asserts that
//! reading each hostile input stays under [`BUDGET`], far below what its length fields claim.
//! The real binary runs on a PLY claiming 10^12 vertices. Beyond lengths: photos claiming
//! 65500 x 65500 px, photos far larger than the models read, model manifests naming devices,
//! paths outside the model's folder or huge inputs, parameters set to NaN, infinity or 1e308,
//! and an initial pose whose covariance overflows.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

mod replay_scene;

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

/// A 16 x 16 baseline JPEG whose frame header then claims `width x height` px.
fn jpeg_claiming(width: u16, height: u16) -> Vec<u8> {
    use image::codecs::jpeg::JpegEncoder;
    use image::{ExtendedColorType, ImageEncoder};
    let mut jpeg = Vec::new();
    JpegEncoder::new_with_quality(&mut jpeg, 90)
        .write_image(&[128u8; 16 * 16 * 3], 16, 16, ExtendedColorType::Rgb8)
        .unwrap();
    // SOF0 (FF C0): length (2), precision (1), height (2), width (2).
    let sof = jpeg.windows(2).position(|w| w == [0xff, 0xc0]).unwrap();
    jpeg[sof + 5..sof + 7].copy_from_slice(&height.to_be_bytes());
    jpeg[sof + 7..sof + 9].copy_from_slice(&width.to_be_bytes());
    jpeg
}

#[test]
fn a_jpeg_photo_claiming_65500_squared_pixels_is_refused_before_decoding() {
    use fpl_engine::sensor_decode::photo_from_compressed;
    use fpl_msgs::sensor_msgs::CompressedImage;
    let photo = CompressedImage {
        format: "jpeg".into(),
        data: jpeg_claiming(65500, 65500),
        ..CompressedImage::default()
    };
    let err = within_budget("JPEG photo", || photo_from_compressed(&photo)).unwrap_err();
    assert!(err.to_string().contains("limit"), "{err}");
    // The same bytes as a drawing: the same limits.
    let drawing = within_budget("JPEG drawing", || decode_floorplan(&photo.data));
    assert!(
        matches!(drawing, Err(FloorplanError::Decode { .. })),
        "{drawing:?}"
    );
    // The untouched 16 x 16 JPEG still decodes.
    let fine = CompressedImage {
        data: jpeg_claiming(16, 16),
        ..photo
    };
    assert_eq!(photo_from_compressed(&fine).unwrap().dimensions(), (16, 16));
}

#[test]
fn large_photos_are_reduced_to_the_models_size_at_intake() {
    use fpl_engine::TfBuffer;
    use fpl_engine::view_intake::{IntakeEvent, PhotoBudget, ViewData, ViewIntake};
    use fpl_msgs::sensor_msgs::CompressedImage;
    use image::codecs::png::PngEncoder;
    use image::{ExtendedColorType, ImageEncoder};
    let (w, h) = (3000u32, 2000u32);
    let mut png = Vec::new();
    PngEncoder::new(&mut png)
        .write_image(
            &vec![90u8; (w * h * 3) as usize],
            w,
            h,
            ExtendedColorType::Rgb8,
        )
        .unwrap();
    let budget = PhotoBudget {
        long_side_px: 518,
        min_short_side_px: 0,
    };
    let mut intake = ViewIntake::new("odom", 0).with_photo_budget(budget);
    let tf = TfBuffer::new(fpl_engine::TfBufferConfig::default()).unwrap();
    let mut kept = Vec::new();
    let start = LIVE.with(Cell::get);
    for i in 0..10i64 {
        let photo = CompressedImage {
            header: Header {
                stamp: fpl_msgs::builtin_interfaces::Time::from_nanos(1_000_000_000 * (i + 1)),
                frame_id: "camera".into(),
            },
            format: "png".into(),
            data: png.clone(),
        };
        kept.extend(intake.push_compressed_photo(&photo, 1_000_000_000 * (i + 1), &tf));
    }
    let held = LIVE.with(Cell::get).saturating_sub(start);
    let sizes: Vec<(u32, u32)> = kept
        .iter()
        .filter_map(|e| match e {
            IntakeEvent::Ready(v) => match &v.payload.data {
                ViewData::Photo(p) => Some(p.dimensions()),
                _ => None,
            },
            _ => None,
        })
        .collect();
    assert_eq!(sizes, vec![(518, 345); 10], "{kept:?}");
    // Ten photos as the model sees them: about 5 MB, not the 180 MB they decode to.
    assert!(held < 16 << 20, "ten photos hold {held} bytes");
    // GeoCalib's short side is kept too.
    let geocalib = PhotoBudget {
        long_side_px: 518,
        min_short_side_px: 320,
    };
    let reduced = geocalib.reduce(image::RgbImage::new(4000, 1000));
    assert_eq!(reduced.dimensions(), (1280, 320));
    assert_eq!(
        geocalib.reduce(image::RgbImage::new(300, 200)).dimensions(),
        (300, 200)
    );
}

#[test]
fn model_manifests_naming_devices_outside_paths_or_huge_inputs_are_refused_quickly() {
    use fpl_onnx::{MANIFEST_FORMAT, Manifest, ModelKind, manifest_path};
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("m.onnx");
    std::fs::write(&model, b"model bytes").unwrap();
    let sha = fpl_onnx::sha256_file(&model).unwrap();
    let check = |extra: &str| {
        let manifest = format!(
            r#"{{"format": "{MANIFEST_FORMAT}", "kind": "pi3", "sha256": "{sha}"{extra}}}"#
        );
        std::fs::write(manifest_path(&model), manifest).unwrap();
        within_budget(extra, || Manifest::load_and_check(&model, ModelKind::Pi3))
            .unwrap_err()
            .to_string()
    };
    for file in ["/dev/zero", "../../etc/passwd", "/abs/weights.bin"] {
        let err = check(&format!(
            r#", "external_data": [{{"file": "{file}", "sha256": "00"}}]"#
        ));
        assert!(err.contains("inside the model's folder"), "{file}: {err}");
    }
    std::os::unix::fs::symlink("/dev/zero", dir.path().join("zero.bin")).unwrap();
    let err = check(r#", "external_data": [{"file": "zero.bin", "sha256": "00"}]"#);
    assert!(err.contains("not a regular file"), "{err}");
    let err = check(r#", "input_size": [14000, 14000]"#);
    assert!(err.contains("input_size [14000, 14000]"), "{err}");
}

/// A params file setting `name` to `value` in its group, loaded as the node and replay load it.
fn load_with(group: &str, field: &str, value: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.yaml");
    std::fs::write(
        &file,
        format!("floorplan_localizer:\n  ros__parameters:\n    {group}:\n      {field}: {value}\n"),
    )
    .unwrap();
    fpl_app::setup::load_params_file(&file, &[])
        .unwrap_err()
        .to_string()
}

#[test]
fn non_finite_and_huge_parameter_values_are_refused_by_name() {
    for value in [".nan", ".inf", "-.inf", ".NaN"] {
        let err = load_with("density", "gamma", value);
        assert!(
            err.contains("density.gamma") && err.contains("finite") && err.contains("p.yaml"),
            "{value}: {err}"
        );
        assert!(!err.contains("line"), "{value}: {err}");
    }
    for field in ["drift_m_per_m", "drift_rad_per_rad", "drift_rad_per_m"] {
        for value in ["1e100", "1e308"] {
            let err = load_with("tracker", field, value);
            assert!(
                err.contains(&format!("tracker.{field}")) && err.contains("must be in [0, 1]"),
                "{field} = {value}: {err}"
            );
        }
    }
    let err = load_with("onnx", "max_memory_mb", "1");
    assert!(err.contains("onnx.max_memory_mb"), "{err}");
}

#[test]
fn an_initial_pose_with_an_absurd_covariance_publishes_no_nan() {
    use fpl_core::frames::Rigid3;
    use fpl_engine::convert::{header, pose_msg};
    use fpl_engine::{Engine, Input, Output};
    use fpl_msgs::geometry_msgs::PoseWithCovarianceStamped;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};
    let scene = replay_scene::scene(&replay_scene::tracked_options(12));
    let truth = scene.trajectory.map_from_base[0];
    let t = truth.translation.vector;
    let yaw = fpl_engine::convert::yaw_of(&truth.rotation);
    for variance in [1e160, 1e200, 1e300, f64::MAX] {
        let mut prior = PoseWithCovarianceStamped {
            header: header(fpl_sim::scene::T0_NS, "map"),
            ..PoseWithCovarianceStamped::default()
        };
        prior.pose.pose = pose_msg(&Rigid3::from_parts(
            Translation3::new(t.x, t.y, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        ));
        prior.pose.covariance[0] = variance;
        prior.pose.covariance[7] = variance;
        prior.pose.covariance[35] = variance;
        let mut params =
            fpl_engine::params::Params::from_yaml_str(&scene.params_yaml(), "/floorplan_localizer")
                .unwrap();
        params.tf.message_wait_s = 1.0;
        let mut engine = Engine::new(params).unwrap();
        let out = replay_scene::feed_engine(&mut engine, &scene, Some(Input::InitialPose(prior)));
        let finite = |p: &fpl_msgs::geometry_msgs::Pose| {
            let (a, q) = (&p.position, &p.orientation);
            [a.x, a.y, a.z, q.x, q.y, q.z, q.w]
                .iter()
                .all(|v| v.is_finite())
        };
        let mut hypotheses = 0;
        for o in &out {
            match o {
                Output::Hypotheses(h, _) => {
                    hypotheses += h.poses.len();
                    assert!(h.poses.iter().all(finite), "{variance}: {h:?}");
                }
                Output::FloorplanPose(p) => {
                    assert!(finite(&p.pose.pose), "{variance}: {p:?}");
                    assert!(p.pose.covariance.iter().all(|v| v.is_finite()), "{p:?}");
                }
                Output::Alignment(a) => {
                    assert!(a.view_poses.iter().all(|v| finite(&v.pose)), "{a:?}");
                }
                _ => {}
            }
        }
        assert!(hypotheses > 0, "{variance}: no hypotheses published");
        assert!(
            out.iter().any(|o| matches!(o, Output::Log { message, .. }
                if message.contains("initial pose covariance ignored"))),
            "{variance}: the covariance was not refused"
        );
    }
}
