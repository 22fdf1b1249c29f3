//! The replay report's files: `write_report` writes JSON that parses back into the report,
//! Markdown with the summary, and PNG plots of the expected sizes with the trajectories in
//! green (truth) and red (estimate) where their plan pixels are; write failures are typed.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_core::frames::Rigid3;
use fpl_core::poses::MapGeometry;
use fpl_report::{
    ANGULAR_CDF_PNG, METRIC_CDF_PNG, POSITION_CDF_PNG, REPORT_JSON, REPORT_MD, Report, ReportChunk,
    ReportError, ReportInput, ReportView, TRAJECTORY_PNG, build_report, write_report,
};
use image::{Rgb, RgbImage};
use nalgebra::{Matrix3, Point2, Rotation3, Translation3, UnitQuaternion};
use std::path::Path;

/// A level camera at map `(x, y)` whose optical axis points along map yaw `yaw_rad`.
fn camera(x: f64, y: f64, yaw_rad: f64) -> Rigid3 {
    let (s, c) = yaw_rad.sin_cos();
    let r = Matrix3::new(s, 0.0, c, -c, 0.0, s, 0.0, -1.0, 0.0);
    Rigid3::from_parts(
        Translation3::new(x, y, 1.2),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

fn geometry() -> MapGeometry {
    MapGeometry {
        width_px: 400,
        height_px: 300,
        resolution_m_per_px: 0.05,
        origin: [-2.0, -1.0, 0.2],
    }
}

/// A drawing: white with a black frame and one wall.
fn floorplan() -> RgbImage {
    RgbImage::from_fn(400, 300, |x, y| {
        let wall = x < 4 || y < 4 || x >= 396 || y >= 296 || (x == 200 && y > 100);
        if wall { Rgb([0, 0, 0]) } else { Rgb([255; 3]) }
    })
}

/// Truth along a line at map y = 5 m; estimates 2 m to the side; the last view unposed.
fn input(floorplan: Option<RgbImage>) -> ReportInput {
    let views = (0..8)
        .map(|i| {
            let x = 2.0 + 2.0 * i as f64;
            ReportView {
                stamp_ns: i * 1_000_000_000,
                chunk_id: Some((i / 4) as u32),
                truth_map_from_camera: Some(camera(x, 5.0, 0.2)),
                estimate_map_from_camera: (i < 7).then(|| camera(x + 0.2, 3.0, 0.3)),
            }
        })
        .collect();
    ReportInput {
        scene_name: "corridor".into(),
        floorplan,
        geometry: geometry(),
        views,
        chunks: vec![ReportChunk {
            chunk_id: 0,
            stamp_ns: 3_000_000_000,
            num_views: 4,
            status: "ok".into(),
            score: 0.7,
            num_inliers: 30,
        }],
        notes: vec!["bag: corridor.mcap".into()],
    }
}

fn is_green(p: &Rgb<u8>) -> bool {
    p[1] > 140 && p[0] < 60 && p[2] < 60
}

fn is_red(p: &Rgb<u8>) -> bool {
    p[0] > 180 && p[1] < 60 && p[2] < 60
}

fn load(path: &Path) -> RgbImage {
    image::open(path).unwrap().to_rgb8()
}

/// The trajectory pixel of a map point, for a plot at the plan's own size.
fn pixel_of(image: &RgbImage, x: f64, y: f64) -> Rgb<u8> {
    let p = geometry().map_to_plan_px(&Point2::new(x, y));
    *image.get_pixel(p.x as u32, p.y as u32)
}

#[test]
fn every_file_is_written_and_readable() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let input = input(Some(floorplan()));
    let report = build_report(&input).unwrap();
    let files = write_report(&report, &input, &out).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            REPORT_JSON,
            REPORT_MD,
            ANGULAR_CDF_PNG,
            POSITION_CDF_PNG,
            METRIC_CDF_PNG,
            TRAJECTORY_PNG
        ]
    );
    for f in &files {
        assert!(
            f.starts_with(&out) && f.metadata().unwrap().len() > 100,
            "{f:?}"
        );
    }
    // The JSON parses, as a value and back into the report.
    let text = std::fs::read_to_string(out.join(REPORT_JSON)).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(value["counts"]["evaluated_posed"], 7);
    let back: Report = serde_json::from_str(&text).unwrap();
    assert_eq!(back, report);
    let md = std::fs::read_to_string(out.join(REPORT_MD)).unwrap();
    for needle in [
        "# Replay report: corridor",
        "Coverage 87.5 %",
        "| angular | 5 deg |",
        "bag: corridor.mcap",
        "## Worst views",
        "](trajectory.png)",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    for cdf in [ANGULAR_CDF_PNG, POSITION_CDF_PNG, METRIC_CDF_PNG] {
        assert_eq!(load(&out.join(cdf)).dimensions(), (800, 500), "{cdf}");
    }
}

#[test]
fn trajectories_are_green_and_red_on_the_floorplan() {
    let dir = tempfile::tempdir().unwrap();
    let input = input(Some(floorplan()));
    write_report(&build_report(&input).unwrap(), &input, dir.path()).unwrap();
    let plot = load(&dir.path().join(TRAJECTORY_PNG));
    assert_eq!(plot.dimensions(), (400, 300));
    for i in 0..7 {
        let x = 2.0 + 2.0 * f64::from(i);
        // Between consecutive cameras: on the polylines, off the dots and ticks.
        assert!(is_green(&pixel_of(&plot, x + 1.0, 5.0)), "truth at {x}");
        if i < 6 {
            assert!(is_red(&pixel_of(&plot, x + 1.2, 3.0)), "estimate at {x}");
        }
    }
    // The drawing is underneath, lightened: the frame is grey, the background white.
    assert_eq!(*plot.get_pixel(1, 150), Rgb([128; 3]));
    assert_eq!(*plot.get_pixel(100, 50), Rgb([255; 3]));
}

#[test]
fn without_a_floorplan_the_plot_fits_the_tracks() {
    let dir = tempfile::tempdir().unwrap();
    let input = input(None);
    write_report(&build_report(&input).unwrap(), &input, dir.path()).unwrap();
    let plot = load(&dir.path().join(TRAJECTORY_PNG));
    assert_eq!(plot.width().max(plot.height()), 800);
    let green = plot.pixels().filter(|p| is_green(p)).count();
    let red = plot.pixels().filter(|p| is_red(p)).count();
    assert!(green > 500 && red > 500, "green {green}, red {red}");
}

#[test]
fn unknown_resolution_writes_no_metric_plot() {
    let dir = tempfile::tempdir().unwrap();
    let mut input = input(None);
    input.geometry.resolution_m_per_px = 0.0;
    let files = write_report(&build_report(&input).unwrap(), &input, dir.path()).unwrap();
    assert_eq!(files.len(), 5);
    assert!(!dir.path().join(METRIC_CDF_PNG).exists());
}

#[test]
fn an_unwritable_folder_is_a_typed_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a_file");
    std::fs::write(&file, b"x").unwrap();
    let input = input(None);
    let report = build_report(&input).unwrap();
    let err = write_report(&report, &input, &file.join("report")).unwrap_err();
    match err {
        ReportError::Write { path, .. } => assert_eq!(path, file.join("report")),
        other => panic!("expected a write error, got {other}"),
    }
}

/// A richer run (a noisy loop with misses and gross errors): every file is written, the
/// misses are counted as unposed and the gross errors show in the tail of the distributions.
/// With `FPL_REPORT_PREVIEW` set the files go there, for a person to look at.
#[test]
fn a_noisy_loop_with_misses_is_reported_as_such() {
    use rand::{Rng, SeedableRng};
    let tmp = tempfile::tempdir().unwrap();
    let dir = std::env::var_os("FPL_REPORT_PREVIEW")
        .map_or_else(|| tmp.path().to_path_buf(), std::path::PathBuf::from);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut input = input(Some(floorplan()));
    let mut posed = 0;
    input.views = (0..60)
        .map(|i| {
            let a = f64::from(i) / 60.0 * std::f64::consts::TAU;
            let (x, y) = (10.0 + 6.0 * a.cos(), 6.0 + 4.0 * a.sin());
            let yaw = a + std::f64::consts::FRAC_PI_2;
            let noise = if rng.random_bool(0.1) { 3.0 } else { 0.4 };
            let estimate = rng.random_bool(0.9).then(|| {
                camera(
                    x + rng.random_range(-noise..noise),
                    y + rng.random_range(-noise..noise),
                    yaw + rng.random_range(-0.3..0.3),
                )
            });
            posed += usize::from(estimate.is_some());
            ReportView {
                stamp_ns: i64::from(i) * 100_000_000,
                chunk_id: Some(i / 10),
                truth_map_from_camera: Some(camera(x, y, yaw)),
                estimate_map_from_camera: estimate,
            }
        })
        .collect();
    let report = build_report(&input).unwrap();
    let files = write_report(&report, &input, &dir).unwrap();
    assert!(files.iter().all(|f| f.is_file()), "{files:?}");
    assert!(dir.join(TRAJECTORY_PNG).is_file());
    assert_eq!(report.counts.total, 60);
    assert!(posed < 60 && posed > 40, "{posed} posed");
    assert_eq!(report.counts.evaluated_posed, posed);
    let pos = report.errors.position_error_m.unwrap();
    assert!(pos.max > 1.0 && pos.median < 0.6, "{pos:?}");
}
