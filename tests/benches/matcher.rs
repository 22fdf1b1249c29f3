//! Classical matcher speed: a 512 x 512 density map against a 512 x 512 floorplan, known and
//! unknown scale, default parameters (2 threads), plan features cached as in the node (the
//! first call builds them; the loop reuses them). `cargo bench --bench matcher`. The one-thread
//! runs measure the work itself (the two-thread ones depend on what else the machine runs); the
//! full-precision results printed first show whether a speed change kept the results. The
//! `classical_matcher_512_cpu` group times the one-thread runs in on-CPU time of the thread
//! (Linux), which other load on the machine barely changes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use criterion::{Criterion, criterion_group, criterion_main};
use fpl_core::cloud::PointCloud;
use fpl_core::density::{DensityMap, DensityParams, density_map};
use fpl_core::frames::Sim2;
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::MapGeometry;
use fpl_matcher::classical::plan_features::PlanFeatures;
use fpl_matcher::{ClassicalMatcher, ClassicalParams, MatchInput, Matcher};
use image::{Rgb, RgbImage};
use nalgebra::{Point2, Point3, Vector2, Vector3};
use std::hint::black_box;

/// Metres per plan pixel: the 512 px plan spans 25.6 m.
const RES: f64 = 0.05;

/// Axis-aligned walls (plan metres, y down): an outer box, a corridor and rooms.
fn walls() -> Vec<((f64, f64), (f64, f64))> {
    let mut v = vec![
        ((1.0, 1.0), (24.0, 1.0)),
        ((1.0, 24.0), (24.0, 24.0)),
        ((1.0, 1.0), (1.0, 24.0)),
        ((24.0, 1.0), (24.0, 24.0)),
    ];
    v.extend([
        ((1.0, 11.0), (6.0, 11.0)),
        ((7.0, 11.0), (15.0, 11.0)),
        ((16.0, 11.0), (24.0, 11.0)),
    ]);
    v.extend([((1.0, 13.0), (10.0, 13.0)), ((11.0, 13.0), (24.0, 13.0))]);
    v.extend([
        ((8.0, 1.0), (8.0, 11.0)),
        ((17.0, 1.0), (17.0, 11.0)),
        ((6.0, 13.0), (6.0, 24.0)),
        ((14.0, 13.0), (14.0, 24.0)),
        ((14.0, 18.0), (24.0, 18.0)),
    ]);
    v
}

fn plan() -> RgbImage {
    let mut img = RgbImage::from_pixel(512, 512, Rgb([255; 3]));
    for ((x0, y0), (x1, y1)) in walls() {
        let (c0, c1) = ((x0.min(x1) / RES) as u32, (x0.max(x1) / RES) as u32 + 2);
        let (r0, r1) = ((y0.min(y1) / RES) as u32, (y0.max(y1) / RES) as u32 + 2);
        for r in r0..r1.min(512) {
            for c in c0..c1.min(512) {
                img.put_pixel(c, r, Rgb([0; 3]));
            }
        }
    }
    img
}

/// The density map of the walls in the window x 3..15 m, y 3..15 m, turned by 0.6 rad.
fn density() -> DensityMap {
    let g = Sim2::new(1.0, 0.6, Vector2::new(2.0, -3.0));
    let mut points = Vec::new();
    for ((x0, y0), (x1, y1)) in walls() {
        let len = (x1 - x0).hypot(y1 - y0);
        let n = (len / 0.03) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let p = Point2::new(x0 + t * (x1 - x0), y0 + t * (y1 - y0));
            if !(3.0..=15.0).contains(&p.x) || !(3.0..=15.0).contains(&p.y) {
                continue;
            }
            for h in 0..10 {
                let q = g.apply(&p);
                points.push(Point3::new(q.x, -0.1 - 0.25 * f64::from(h), -q.y));
            }
        }
    }
    let ground = GroundFrame::from_gravity(Vector3::new(0.0, 1.0, 0.0)).unwrap();
    density_map(
        &PointCloud {
            points,
            confidence: None,
        },
        &ground,
        &DensityParams::default(),
    )
    .unwrap()
}

const GEOMETRY: MapGeometry = MapGeometry {
    width_px: 512,
    height_px: 512,
    resolution_m_per_px: RES,
    origin: [0.0; 3],
};

fn bench(c: &mut Criterion) {
    let plan = plan();
    let density = density();
    let geometry = GEOMETRY;
    let input = MatchInput::without_views(&density, &plan, &geometry, 0);
    let mut group = c.benchmark_group("classical_matcher_512");
    group.sample_size(10);
    group.bench_function("plan_features", |b| {
        b.iter(|| black_box(PlanFeatures::from_image(&plan)))
    });
    for (name, known_scale, threads) in [
        ("known_scale", true, 2),
        ("known_scale_1_thread", true, 1),
        ("unknown_scale", false, 2),
        ("unknown_scale_1_thread", false, 1),
    ] {
        let matcher = ClassicalMatcher::new(ClassicalParams {
            known_scale,
            threads,
            ..ClassicalParams::default()
        })
        .unwrap();
        let first = matcher.find(&input).unwrap();
        eprintln!("{name}: confidence {:.3}", first.score);
        // Full precision, to check that speed work keeps the results.
        let c = first.correspondences.first().map(|c| (c.source, c.target));
        eprintln!(
            "{name}: score {:?}, first correspondence {c:?}",
            first.score
        );
        for a in &first.alternatives {
            eprintln!(
                "{name}: alternative {:?} {:?}",
                a.plan_from_density, a.score
            );
        }
        group.bench_function(name, |b| {
            b.iter(|| black_box(matcher.find(&input).unwrap()))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);

/// On-CPU time of the calling thread in nanoseconds (`/proc/thread-self/schedstat`, Linux).
fn thread_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// Criterion measurement of the benchmarking thread's on-CPU time.
struct ThreadCpuTime;

static WALL: WallTime = WallTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;

    fn start(&self) -> u64 {
        thread_cpu_ns().unwrap_or(0)
    }

    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().unwrap_or(0).saturating_sub(start)
    }

    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }

    fn zero(&self) -> u64 {
        0
    }

    fn to_f64(&self, v: &u64) -> f64 {
        *v as f64
    }

    fn formatter(&self) -> &dyn ValueFormatter {
        WALL.formatter()
    }
}

/// The one-thread runs (all work on the benchmarking thread) in on-CPU time.
fn bench_cpu(c: &mut Criterion<ThreadCpuTime>) {
    if thread_cpu_ns().is_none() {
        eprintln!("no /proc/thread-self/schedstat: on-CPU timing skipped");
        return;
    }
    let plan = plan();
    let density = density();
    let geometry = GEOMETRY;
    let input = MatchInput::without_views(&density, &plan, &geometry, 0);
    let mut group = c.benchmark_group("classical_matcher_512_cpu");
    group.sample_size(10);
    for (name, known_scale) in [
        ("known_scale_1_thread", true),
        ("unknown_scale_1_thread", false),
    ] {
        let matcher = ClassicalMatcher::new(ClassicalParams {
            known_scale,
            threads: 1,
            ..ClassicalParams::default()
        })
        .unwrap();
        group.bench_function(name, |b| {
            b.iter(|| black_box(matcher.find(&input).unwrap()))
        });
    }
    group.finish();
}

criterion_group! {
    name = cpu;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = bench_cpu
}
criterion_main!(benches, cpu);
