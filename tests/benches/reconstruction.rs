//! Depth-backend speed on one chunk of ten 640 x 480 depth views (the `depth` reconstruction
//! backend, stride 1 and the default stride 2), and the ground-truth matcher on the density map
//! of that chunk. Single-threaded, in memory. `cargo bench --bench reconstruction`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::density::{DensityParams, density_map};
use fpl_core::frames::{Rigid3, Sim2};
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::MapGeometry;
use fpl_matcher::{GroundTruthMatcher, GroundTruthParams, MatchInput, Matcher, TruthSource};
use fpl_reconstruction::{
    DepthImage, DepthView, PinholeIntrinsics, ReconstructionParams, reconstruct_depth,
};
use image::RgbImage;
use nalgebra::{Translation3, UnitQuaternion, Vector2, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;

/// Ten views of smooth random depth (1-8 m, 5 % invalid) along a turning path.
fn views() -> Vec<DepthView> {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let intrinsics = PinholeIntrinsics {
        width: WIDTH,
        height: HEIGHT,
        fx: 525.0,
        fy: 525.0,
        cx: 319.5,
        cy: 239.5,
    };
    (0..10)
        .map(|i| {
            let depth_m = (0..WIDTH * HEIGHT)
                .map(|p| {
                    if rng.random::<f64>() < 0.05 {
                        f32::NAN
                    } else {
                        1.0 + 7.0 * ((p % WIDTH) as f32 / WIDTH as f32)
                    }
                })
                .collect();
            let yaw = f64::from(i) * 0.3;
            DepthView {
                stamp_ns: i64::from(i) * 100_000_000,
                depth: DepthImage::new(WIDTH, HEIGHT, depth_m).unwrap(),
                intrinsics,
                odom_from_camera: Rigid3::from_parts(
                    Translation3::new(f64::from(i) * 0.2, 0.0, 1.0),
                    UnitQuaternion::from_euler_angles(-1.5, 0.0, yaw),
                ),
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let views = views();
    for stride_px in [1, 2] {
        let params = ReconstructionParams {
            depth_stride_px: stride_px,
            ..ReconstructionParams::default()
        };
        c.bench_function(
            &format!("reconstruct_depth_10x640x480_stride{stride_px}"),
            |b| b.iter(|| reconstruct_depth(black_box(&views), &params).unwrap()),
        );
    }
    let rec = reconstruct_depth(&views, &ReconstructionParams::default()).unwrap();
    let ground = GroundFrame::from_gravity(Vector3::y()).unwrap();
    let density = density_map(&rec.cloud, &ground, &DensityParams::default()).unwrap();
    let geometry = MapGeometry::unscaled(800, 600);
    let floorplan = RgbImage::new(800, 600);
    let input = MatchInput::without_views(&density, &floorplan, &geometry, 3);
    let truth = TruthSource::Fixed(Sim2::new(20.0, 0.5, Vector2::new(400.0, 300.0)));
    let matcher = GroundTruthMatcher::new(GroundTruthParams::default(), truth).unwrap();
    c.bench_function("ground_truth_matcher_500", |b| {
        b.iter(|| matcher.find(black_box(&input)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
