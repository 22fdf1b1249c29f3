//! The classical matcher on real drawings: the MLSTRUCT-FP floorplans of
//! `data/mlstructfp` (README there: `u = x * scale`, `v = -y * scale`; walls are the
//! `rect` entries of `fp.json`). A point cloud is built from the wall rectangles inside a window
//! of the building (wall faces extruded 0.1 - 2.5 m, floor and ceiling), seen under a known yaw
//! and offset; its density map is matched against the original PNG and the recovered
//! `plan_from_density` is compared with the truth. Each PNG is decoded once.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_core::cloud::PointCloud;
use fpl_core::density::{DensityMap, DensityParams, density_map};
use fpl_core::floorplan::decode_floorplan;
use fpl_core::frames::{Sim2, wrap_angle};
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::MapGeometry;
use fpl_matcher::{ClassicalMatcher, ClassicalParams, MatchInput};
use image::RgbImage;
use nalgebra::{Point2, Point3, Vector2, Vector3};
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/mlstructfp")
}

/// A wall rectangle's corners in plan metres `(x, -y)` (y down, like the image rows).
type Rect = [Point2<f64>; 4];

struct Floor {
    image: RgbImage,
    px_per_m: f64,
    rects: Vec<Rect>,
}

fn load(floor_id: &str) -> Floor {
    let text = std::fs::read_to_string(data_dir().join("fp.json")).unwrap();
    let fp: serde_json::Value = serde_json::from_str(&text).unwrap();
    let floor = &fp["floor"][floor_id];
    let px_per_m = floor["scale"].as_f64().unwrap();
    let bytes = std::fs::read(data_dir().join(floor["image"].as_str().unwrap())).unwrap();
    let image = decode_floorplan(&bytes).unwrap();
    let id: i64 = floor_id.parse().unwrap();
    let rects = fp["rect"]
        .as_object()
        .unwrap()
        .values()
        .filter(|r| r["floorID"].as_i64() == Some(id))
        .map(|r| {
            let c =
                |i: usize| Point2::new(r["x"][i].as_f64().unwrap(), -r["y"][i].as_f64().unwrap());
            [c(0), c(1), c(2), c(3)]
        })
        .collect();
    Floor {
        image,
        px_per_m,
        rects,
    }
}

/// The cloud of the walls inside the square window of side `side_m` centred at `centre`
/// (plan metres), under `ground_flipped_from_plan_m`.
fn cloud(rects: &[Rect], centre: Point2<f64>, side_m: f64, g: &Sim2) -> PointCloud {
    let half = side_m / 2.0;
    let inside = |p: &Point2<f64>| (p.x - centre.x).abs() <= half && (p.y - centre.y).abs() <= half;
    let mut points = Vec::new();
    let mut push = |p: Point2<f64>, h: f64| {
        let q = g.apply(&p);
        points.push(Point3::new(q.x, -h, -q.y));
    };
    for r in rects {
        for i in 0..4 {
            let (a, b) = (r[i], r[(i + 1) % 4]);
            let n = ((b - a).norm() / 0.03).ceil().max(1.0) as usize;
            for k in 0..=n {
                let p = a + (b - a) * (k as f64 / n as f64);
                if inside(&p) {
                    for j in 0..10 {
                        push(p, 0.1 + 0.25 * f64::from(j));
                    }
                }
            }
        }
    }
    let steps = (side_m / 0.1) as i32;
    for i in 0..=steps {
        for j in 0..=steps {
            let p = centre + Vector2::new(f64::from(i) * 0.1 - half, f64::from(j) * 0.1 - half);
            push(p, 0.0);
            push(p, 2.6);
        }
    }
    PointCloud {
        points,
        confidence: None,
    }
}

/// The wall rectangles' centroid, plan metres.
fn centre_of(rects: &[Rect]) -> Point2<f64> {
    let sum = rects
        .iter()
        .flatten()
        .fold(Vector2::zeros(), |s, p| s + p.coords);
    Point2::from(sum / (4 * rects.len()) as f64)
}

/// Density map and true plan_from_density of a window seen under `yaw`.
fn chunk(floor: &Floor, centre: Point2<f64>, side_m: f64, yaw: f64) -> (DensityMap, Sim2) {
    let g = Sim2::new(1.0, yaw, Vector2::new(-4.0, 9.0));
    let ground = GroundFrame::from_gravity(Vector3::new(0.0, 1.0, 0.0)).unwrap();
    let density = density_map(
        &cloud(&floor.rects, centre, side_m, &g),
        &ground,
        &DensityParams::default(),
    )
    .unwrap();
    let plan_from_m = Sim2::new(floor.px_per_m, 0.0, Vector2::zeros());
    let density_from_plan =
        density.projection.density_from_ground_flipped() * g * plan_from_m.inverse().unwrap();
    (density, density_from_plan.inverse().unwrap())
}

/// Matches and returns (position error m, rotation error deg, confidence).
fn check(floor: &Floor, density: &DensityMap, truth: &Sim2, known_scale: bool) -> (f64, f64, f64) {
    let geometry = MapGeometry {
        width_px: floor.image.width(),
        height_px: floor.image.height(),
        resolution_m_per_px: 1.0 / floor.px_per_m,
        origin: [0.0; 3],
    };
    let matcher = ClassicalMatcher::new(ClassicalParams {
        known_scale,
        ..ClassicalParams::default()
    })
    .unwrap();
    let found = matcher
        .align(&MatchInput::without_views(
            density,
            &floor.image,
            &geometry,
            1,
        ))
        .unwrap();
    let c = Point2::new(256.0, 256.0);
    let best = found.best.plan_from_density;
    let dist_m = (best.apply(&c) - truth.apply(&c)).norm() / floor.px_per_m;
    let rot = wrap_angle(best.rotation_rad - truth.rotation_rad)
        .to_degrees()
        .abs();
    (dist_m, rot, found.best.score)
}

#[test]
fn real_drawings_known_scale() {
    for (id, yaw) in [("1058", 0.7), ("302", -2.1), ("848", 2.8)] {
        let floor = load(id);
        let centre = centre_of(&floor.rects);
        let (density, truth) = chunk(&floor, centre, 14.0, yaw);
        let (d, r, score) = check(&floor, &density, &truth, true);
        eprintln!("floor {id}: {d:.3} m, {r:.2} deg, confidence {score:.3}");
        assert!(
            d < 0.25 && r < 1.5,
            "floor {id}: off by {d:.3} m, {r:.2} deg"
        );
        if id == "302" {
            let (d, r, score) = check(&floor, &density, &truth, false);
            eprintln!("floor {id} unknown scale: {d:.3} m, {r:.2} deg, confidence {score:.3}");
            assert!(
                d < 0.4 && r < 1.5,
                "floor {id} unknown scale: off by {d:.3} m, {r:.2} deg"
            );
        }
    }
}
