//! Letterboxing the real MLSTRUCT-FP drawings of `data/mlstructfp` (method.md §1.4).
//!
//! Each floor of `fp.json` gives its drawing and wall rectangles in metres; a point (x, y) is
//! at original pixel `(x * scale, -y * scale)` (the data's README). Walls are drawn as thin
//! outlines of those rectangles, so the midpoints of the rectangle edges lie on drawn lines:
//! after decoding (palette + tRNS composited on white) and letterboxing, the 3 x 3
//! neighbourhood of each such midpoint, mapped with `letterboxed_from_original`, must be darker
//! than the white paper, while random points of the drawing mostly are not.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_core::floorplan::{LetterboxParams, decode_floorplan, letterbox};
use image::RgbImage;
use nalgebra::Point2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/mlstructfp")
}

/// Darkest channel value in the 3 x 3 neighbourhood of a continuous coordinate.
fn darkest_around(img: &RgbImage, p: &Point2<f64>) -> Option<u8> {
    let (cx, cy) = (p.x.floor() as i64, p.y.floor() as i64);
    let mut darkest = None;
    for y in cy - 1..=cy + 1 {
        for x in cx - 1..=cx + 1 {
            if (0..i64::from(img.width())).contains(&x) && (0..i64::from(img.height())).contains(&y)
            {
                let v = *img.get_pixel(x as u32, y as u32).0.iter().min().unwrap();
                darkest = Some(darkest.map_or(v, |d: u8| d.min(v)));
            }
        }
    }
    darkest
}

/// Midpoints of the edges of every wall rectangle of a floor, in original pixels.
fn wall_edge_midpoints(
    fp: &serde_json::Value,
    floor_id: &str,
    scale: f64,
) -> Vec<Vec<Point2<f64>>> {
    let rects = fp["rect"].as_object().unwrap();
    rects
        .values()
        .filter(|r| r["floorID"].as_u64() == floor_id.parse().ok())
        .map(|r| {
            let xs: Vec<f64> = r["x"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            let ys: Vec<f64> = r["y"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect();
            (0..4)
                .map(|i| {
                    let j = (i + 1) % 4;
                    Point2::new(
                        (xs[i] + xs[j]) / 2.0 * scale,
                        -(ys[i] + ys[j]) / 2.0 * scale,
                    )
                })
                .collect()
        })
        .collect()
}

fn check_floor(floor_id: &str) {
    let fp: serde_json::Value =
        serde_json::from_slice(&std::fs::read(data_dir().join("fp.json")).unwrap()).unwrap();
    let floor = &fp["floor"][floor_id];
    let bytes = std::fs::read(data_dir().join(floor["image"].as_str().unwrap())).unwrap();
    let original = decode_floorplan(&bytes).unwrap();
    let (w, h) = original.dimensions();
    let out = letterbox(&original, &LetterboxParams::default()).unwrap();
    let b = out.letterbox;

    // Size and offsets (method.md §1.4): landscape drawings fill the width.
    assert_eq!(out.image.dimensions(), (512, 512));
    let h_resized = (f64::from(h) * 512.0 / f64::from(w)).round() as u32;
    assert_eq!((b.off_x, b.off_y), (0, (512 - h_resized) / 2));
    assert_eq!((b.resized_width, b.resized_height), (512, h_resized));

    // Padding is pure white.
    for y in (0..b.off_y).chain(b.off_y + b.resized_height..512) {
        for x in 0..512 {
            assert_eq!(
                out.image.get_pixel(x, y).0,
                [255; 3],
                "padding at ({x}, {y})"
            );
        }
    }

    // Round trips of the mapping, including the corners.
    let corners = [
        (0.0, 0.0),
        (f64::from(w), 0.0),
        (0.0, f64::from(h)),
        (f64::from(w), f64::from(h)),
    ];
    for (x, y) in corners {
        let p = Point2::new(x, y);
        let q = b.to_letterboxed(&p);
        assert!((b.to_original(&q) - p).norm() < 1e-9);
        assert!(q.x >= -1e-9 && q.x <= 512.0 + 1e-9);
        assert!(
            q.y >= f64::from(b.off_y) - 1e-9 && q.y <= f64::from(b.off_y + b.resized_height) + 0.5
        );
    }

    // Walls land on dark-ish pixels; random points mostly on white paper.
    let walls = wall_edge_midpoints(&fp, floor_id, floor["scale"].as_f64().unwrap());
    let to_box = b.letterboxed_from_original();
    let dark: Vec<bool> = walls
        .iter()
        .filter_map(|mids| {
            mids.iter()
                .filter_map(|m| darkest_around(&out.image, &to_box.apply(m)))
                .min()
        })
        .map(|v| v < 248)
        .collect();
    let wall_rate = dark.iter().filter(|&&d| d).count() as f64 / dark.len() as f64;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let random_dark = (0..500)
        .filter(|_| {
            let p = Point2::new(
                rng.random::<f64>() * f64::from(w),
                rng.random::<f64>() * f64::from(h),
            );
            darkest_around(&out.image, &to_box.apply(&p)).is_some_and(|v| v < 248)
        })
        .count() as f64
        / 500.0;
    assert!(
        dark.len() >= 20,
        "floor {floor_id}: only {} walls",
        dark.len()
    );
    assert!(wall_rate >= 0.95, "floor {floor_id}: wall rate {wall_rate}");
    assert!(
        random_dark < 0.35 && random_dark < wall_rate - 0.5,
        "floor {floor_id}: random {random_dark}"
    );
}

#[test]
fn palette_png_drawing_1058() {
    check_floor("1058");
}

/// The other drawings, RGBA 302 included: each is about 65 Mpx, about a second each with the
/// optimised test profile of Cargo.toml.
#[test]
fn all_other_drawings() {
    for id in ["302", "1059", "748", "848", "966"] {
        check_floor(id);
    }
}
