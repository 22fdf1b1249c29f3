//! Criterion benchmark of localization over time without the matcher: one chunk through the
//! belief (the odometry shift and diffusion of every yaw slice, one chunk's evidence over every
//! cell and bin, the places read off, the decision) on a 50 m x 30 m floor and on a
//! 100 m x 100 m one, the size the memory budget is stated for (0.2 m cells, 72 yaw bins:
//! 18 M cells, 72 MB of belief). The evidence's own cost (the matcher's volume) is in
//! `--bench matcher`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::frames::rigid::Rigid3;
use fpl_core::poses::MapGeometry;
use fpl_engine::params::TrackingParams;
use fpl_tracking::Localization;
use fpl_tracking::evidence::LlrVolume;
use nalgebra::{Translation3, UnitQuaternion, Vector3};
use std::hint::black_box;

fn bases(k: usize) -> Vec<Rigid3> {
    (0..10)
        .map(|i| {
            let s = (10 * k + i) as f64;
            Rigid3::from_parts(
                Translation3::new(0.35 * s, (0.1 * s).sin(), 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.05 * s),
            )
        })
        .collect()
}

fn bench_floor(c: &mut Criterion, name: &str, width_m: f64, height_m: f64) {
    let geometry = MapGeometry {
        width_px: (width_m / 0.05) as u32,
        height_px: (height_m / 0.05) as u32,
        resolution_m_per_px: 0.05,
        origin: [0.0, 0.0, 0.0],
    };
    let mut loc = Localization::new(&TrackingParams::default(), &geometry).unwrap();
    let g = *loc.belief().grid();
    // Evidence with one right place and structure elsewhere.
    let llr: Vec<f32> = (0..g.len())
        .map(|i| ((i % 977) as f32 / 977.0 - 0.7) * 3.0)
        .collect();
    let evidence = LlrVolume {
        width: g.width,
        height: g.height,
        yaw_bins: g.yaw_bins,
        llr,
    };
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let poses = bases(k);
            k += 1;
            loc.predict(&poses).unwrap();
            let a = loc.update(Some(&evidence)).unwrap();
            black_box(loc.decide(&a, None))
        })
    });
}

fn bench(c: &mut Criterion) {
    bench_floor(c, "belief_chunk_50x30m", 50.0, 30.0);
    bench_floor(c, "belief_chunk_100x100m", 100.0, 100.0);
}

criterion_group!(benches, bench);
criterion_main!(benches);
