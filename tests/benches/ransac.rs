//! Criterion benchmark of the Sim(2) RANSAC on 5,000 correspondences with 50 % outliers
//! (the speed target of the foundation work: no slower than OpenCV's
//! `estimateAffinePartial2D`; `scripts/bench/ransac.py` times both on the same input).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::correspondence::Correspondence;
use fpl_core::frames::Sim2;
use fpl_core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use nalgebra::{Point2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const COUNT: usize = 5000;
const OUTLIER_RATIO: f64 = 0.5;
const NOISE_PX: f64 = 2.0;

fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u = 1.0 - rng.random::<f64>();
    let v = rng.random::<f64>();
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

/// Sources uniform in a 512 px frame, inliers mapped by `truth` plus noise, outliers uniform.
fn scene(truth: &Sim2, seed: u64) -> Vec<Correspondence> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..COUNT)
        .map(|i| {
            let source = Point2::new(rng.random::<f64>() * 512.0, rng.random::<f64>() * 512.0);
            let target = if (i as f64) < COUNT as f64 * OUTLIER_RATIO {
                Point2::new(rng.random::<f64>() * 512.0, rng.random::<f64>() * 512.0)
            } else {
                let noise = Vector2::new(gaussian(&mut rng), gaussian(&mut rng)) * NOISE_PX;
                truth.apply(&source) + noise
            };
            Correspondence {
                source,
                target,
                confidence: 1.0,
            }
        })
        .collect()
}

fn bench_ransac(c: &mut Criterion) {
    let truth = Sim2::new(0.8, 0.6, Vector2::new(150.0, -20.0));
    let data = scene(&truth, 7);
    let ransac = Ransac::new(RansacConfig::default()).expect("default config is valid");
    let free = Sim2Estimator::free();
    let fixed = Sim2Estimator::fixed_scale(0.8).expect("positive scale");
    c.bench_function("sim2_ransac_5000_50pct", |b| {
        b.iter(|| ransac.run(&free, black_box(&data)))
    });
    c.bench_function("sim2_ransac_fixed_scale_5000_50pct", |b| {
        b.iter(|| ransac.run(&fixed, black_box(&data)))
    });
}

criterion_group!(benches, bench_ransac);
criterion_main!(benches);
