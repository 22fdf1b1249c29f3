use super::*;
use crate::TruthPoses;
use fpl_core::cloud::PointCloud;
use fpl_core::density::{DensityParams, density_map};
use fpl_core::frames::wrap_angle;
use fpl_core::ground_frame::GroundFrame;
use fpl_core::poses::{MapFromGround, MapGeometry, PoseError};
use fpl_core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use image::RgbImage;
use nalgebra::{Point3, Vector3};

/// Walls of a 6 m x 4 m room in the ground frame (+Y down), plus a pillar, so the density
/// map has structure everywhere on its outline.
fn room_density() -> DensityMap {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let points: Vec<Point3<f64>> = (0..30_000)
        .map(|i| {
            let (a, h) = (rng.random::<f64>(), rng.random_range(-1.0..1.4));
            match i % 5 {
                0 => Point3::new(0.0, h, a * 4.0),
                1 => Point3::new(6.0, h, a * 4.0),
                2 => Point3::new(a * 6.0, h, 0.0),
                3 => Point3::new(a * 6.0, h, 4.0),
                _ => Point3::new(2.0 + 0.3 * a, h, 1.0),
            }
        })
        .collect();
    let cloud = PointCloud::new(points, None).unwrap();
    let ground = GroundFrame::from_gravity(Vector3::y()).unwrap();
    density_map(&cloud, &ground, &DensityParams::default()).unwrap()
}

fn geometry() -> MapGeometry {
    MapGeometry {
        width_px: 300,
        height_px: 200,
        resolution_m_per_px: 0.05,
        origin: [1.0, -2.0, 0.3],
    }
}

/// The room placed in the map, metric (scale 1).
fn truth() -> Sim2 {
    Sim2::new(1.0, 0.7, Vector2::new(6.0, 0.5))
}

struct Fixture {
    density: DensityMap,
    floorplan: RgbImage,
    geometry: MapGeometry,
}

impl Fixture {
    fn new() -> Self {
        let geometry = geometry();
        Self {
            density: room_density(),
            floorplan: RgbImage::from_pixel(geometry.width_px, geometry.height_px, [255; 3].into()),
            geometry,
        }
    }

    fn input(&self, seed: u64) -> MatchInput<'_> {
        MatchInput::without_views(&self.density, &self.floorplan, &self.geometry, seed)
    }
}

/// No truth at all: the instrument must refuse to run.
fn no_truth() -> TruthSource {
    TruthSource::Poses(TruthPoses::new())
}

fn fixed(sim2: Sim2) -> TruthSource {
    TruthSource::Fixed(sim2)
}

/// `m` with its parameters, reading `truth` (or nothing).
fn with_truth(m: &GroundTruthMatcher, truth: Option<Sim2>) -> GroundTruthMatcher {
    let source = truth.map_or_else(no_truth, fixed);
    GroundTruthMatcher::new(*m.params(), source).unwrap()
}

fn matcher(noise_px: f64, outlier_fraction: f64) -> GroundTruthMatcher {
    GroundTruthMatcher::new(
        GroundTruthParams {
            noise_px,
            outlier_fraction,
            ..GroundTruthParams::default()
        },
        fixed(truth()),
    )
    .unwrap()
}

fn expected_target(f: &Fixture, source: &Point2<f64>) -> Point2<f64> {
    let ground = f.density.projection.ground_from_pixel(source);
    f.geometry.map_to_plan_px(&truth().apply(&ground))
}

#[test]
fn exact_matches_follow_the_truth_from_dark_pixel_centres() {
    let f = Fixture::new();
    let result = matcher(0.0, 0.0).find(&f.input(1)).unwrap();
    assert_eq!(result.backend, "ground_truth");
    assert_eq!(result.score, 1.0);
    assert!(result.alternatives.is_empty());
    assert_eq!(result.correspondences.len(), 500);
    for c in &result.correspondences {
        assert_eq!(c.source.x.fract(), 0.5);
        assert_eq!(c.source.y.fract(), 0.5);
        let index = c.source.y as usize * 512 + c.source.x as usize;
        assert!(255 - f.density.pixels[index] >= 20, "sampled a faint pixel");
        assert_eq!(c.target, expected_target(&f, &c.source));
        assert_eq!(c.confidence, 1.0);
    }
    // The room (120 x 80 px at 5 cm) lies inside the 300 x 200 px plan.
    assert!(
        result
            .correspondences
            .iter()
            .all(|c| { (0.0..300.0).contains(&c.target.x) && (0.0..200.0).contains(&c.target.y) })
    );
}

#[test]
fn noise_and_outliers_are_as_asked() {
    let f = Fixture::new();
    let result = matcher(1.0, 0.2).find(&f.input(2)).unwrap();
    assert!((result.score - 0.8).abs() < 1e-12);
    let residuals: Vec<f64> = result
        .correspondences
        .iter()
        .map(|c| (c.target - expected_target(&f, &c.source)).norm())
        .collect();
    let far = residuals.iter().filter(|&&r| r > 6.0).count();
    // 100 outliers uniform in 300 x 200 px; a few may land near their truth by chance.
    assert!((95..=100).contains(&far), "{far} outliers");
    // Inliers: 2D Gaussian of sigma 1 per axis, E|e|^2 = 2.
    let near: Vec<f64> = residuals.iter().copied().filter(|&r| r <= 6.0).collect();
    let mean_sq = near.iter().map(|r| r * r).sum::<f64>() / near.len() as f64;
    assert!(
        (1.7..2.3).contains(&mean_sq),
        "mean squared residual {mean_sq}"
    );
    // Shuffled: outliers are not all at the end.
    let last_hundred_far = residuals[400..].iter().filter(|&&r| r > 6.0).count();
    assert!(last_hundred_far < 50);
}

#[test]
fn ransac_on_the_matches_gives_back_the_truth_chain() {
    let f = Fixture::new();
    let result = GroundTruthMatcher::new(GroundTruthParams::default(), fixed(truth()))
        .unwrap()
        .find(&f.input(3))
        .unwrap();
    let density_from_ground_flipped = f.density.projection.density_from_ground_flipped();
    let free = Sim2Estimator::free();
    // Known scale: plan px per metre over density px per metre (method.md §3.3 alignment.known_scale).
    let known = (1.0 / f.geometry.resolution_m_per_px) / f.density.projection.scale;
    let fixed = Sim2Estimator::fixed_scale(known).unwrap();
    for estimator in [free, fixed] {
        let ransac = Ransac::new(RansacConfig::default()).unwrap();
        let fit = ransac.run(&estimator, &result.correspondences);
        let plan_from_density = fit.model.unwrap();
        assert!(fit.inlier_count() >= 395, "{} inliers", fit.inlier_count());
        let chain = MapFromGround::from_chain(
            &density_from_ground_flipped,
            &plan_from_density,
            &f.geometry,
            1.4,
        )
        .unwrap();
        let got = chain.horizontal;
        assert!((got.scale - 1.0).abs() < 2e-3, "{got:?}");
        assert!(wrap_angle(got.rotation_rad - 0.7).abs() < 2e-3, "{got:?}");
        // 1 px of noise is 5 cm; 400 inliers average it down to a few millimetres.
        for corner in [(0.0, 0.0), (6.0, 0.0), (0.0, 4.0), (6.0, 4.0)] {
            let p = Point2::new(corner.0, corner.1);
            let error_m = (got.apply(&p) - truth().apply(&p)).norm();
            assert!(error_m < 0.02, "corner {corner:?} off by {error_m} m");
        }
    }
}

#[test]
fn same_seed_same_matches_and_the_seed_matters() {
    let f = Fixture::new();
    let m = GroundTruthMatcher::new(GroundTruthParams::default(), no_truth()).unwrap();
    let a = with_truth(&m, Some(truth())).find(&f.input(7)).unwrap();
    assert_eq!(a, with_truth(&m, Some(truth())).find(&f.input(7)).unwrap());
    assert_ne!(a, with_truth(&m, Some(truth())).find(&f.input(8)).unwrap());
}

#[test]
fn the_instrument_needs_a_valid_truth() {
    let f = Fixture::new();
    let m = GroundTruthMatcher::new(GroundTruthParams::default(), no_truth()).unwrap();
    let err = with_truth(&m, None).find(&f.input(1)).unwrap_err();
    assert_eq!(
        err,
        MatcherError::MissingTruth {
            backend: "ground_truth"
        }
    );
    assert!(err.to_string().contains("test instrument"));
    let bad = Sim2::new(0.0, 0.1, Vector2::zeros());
    assert_eq!(
        with_truth(&m, Some(bad)).find(&f.input(1)),
        Err(MatcherError::InvalidTruth {
            scale: 0.0,
            rotation_rad: 0.1
        })
    );
    assert_eq!(m.name(), "ground_truth");
}

#[test]
fn invalid_parameters_are_rejected() {
    let ok = GroundTruthParams::default();
    assert!(ok.validate().is_ok());
    assert_eq!(ok.num_outliers(), 100);
    let bad = [
        GroundTruthParams {
            num_correspondences: 0,
            ..ok
        },
        GroundTruthParams {
            noise_px: -1.0,
            ..ok
        },
        GroundTruthParams {
            noise_px: f64::NAN,
            ..ok
        },
        GroundTruthParams {
            outlier_fraction: 1.5,
            ..ok
        },
        GroundTruthParams {
            outlier_fraction: f64::NAN,
            ..ok
        },
        GroundTruthParams {
            min_weight: 0,
            ..ok
        },
    ];
    for p in bad {
        assert!(
            matches!(
                GroundTruthMatcher::new(p, no_truth()),
                Err(MatcherError::InvalidParam { .. })
            ),
            "{p:?}"
        );
    }
    // All outliers is allowed (a stress test of the RANSAC), and gives score 0.
    let all = GroundTruthMatcher::new(
        GroundTruthParams {
            outlier_fraction: 1.0,
            ..ok
        },
        no_truth(),
    )
    .unwrap();
    let f = Fixture::new();
    let result = with_truth(&all, Some(truth())).find(&f.input(1)).unwrap();
    assert_eq!(result.score, 0.0);
    assert_eq!(result.correspondences.len(), 500);
}

#[test]
fn bad_density_maps_and_floorplans_are_rejected() {
    let m = GroundTruthMatcher::new(GroundTruthParams::default(), no_truth()).unwrap();
    let mut f = Fixture::new();
    f.density.pixels.pop();
    assert_eq!(
        with_truth(&m, Some(truth())).find(&f.input(1)),
        Err(MatcherError::DensitySize {
            pixels: 512 * 512 - 1,
            size_px: 512
        })
    );
    let mut f = Fixture::new();
    f.density.pixels.iter_mut().for_each(|p| *p = (*p).max(240));
    assert_eq!(
        with_truth(&m, Some(truth())).find(&f.input(1)),
        Err(MatcherError::NoDarkPixels { min_weight: 20 })
    );
    let mut f = Fixture::new();
    f.density.projection.scale = 0.0;
    assert_eq!(
        with_truth(&m, Some(truth())).find(&f.input(1)),
        Err(MatcherError::InvalidProjection { scale: 0.0 })
    );
    let mut f = Fixture::new();
    f.floorplan = RgbImage::new(0, 0);
    assert_eq!(
        with_truth(&m, Some(truth())).find(&f.input(1)),
        Err(MatcherError::EmptyFloorplan {
            width: 0,
            height: 0
        })
    );
    let mut f = Fixture::new();
    f.floorplan = RgbImage::new(200, 300);
    assert_eq!(
        with_truth(&m, Some(truth())).find(&f.input(1)),
        Err(MatcherError::GeometryMismatch {
            image_width: 200,
            image_height: 300,
            geometry_width: 300,
            geometry_height: 200
        })
    );
    let mut f = Fixture::new();
    f.geometry.resolution_m_per_px = -1.0;
    assert!(matches!(
        with_truth(&m, Some(truth())).find(&f.input(1)),
        Err(MatcherError::Geometry(PoseError::InvalidGeometry { .. }))
    ));
}
