//! Tests of the whole density pipeline on synthetic rooms with known geometry.

use super::*;
use nalgebra::{Point3, Rotation3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A 6 m x 4 m room in the ground frame (+Y down, floor at y = 1.5, ceiling at y = -1.0):
/// walls (81%), floor (15%) and ceiling (4%), with confidences; then expressed in a
/// reference frame where gravity is tilted.
fn tilted_room(seed: u64, n: usize) -> (PointCloud, GroundFrame, Rotation3<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut points = Vec::with_capacity(n);
    let mut conf = Vec::with_capacity(n);
    for _ in 0..n {
        let kind = rng.random_range(0..100u8);
        let (a, b) = (rng.random::<f64>(), rng.random::<f64>());
        let p = match kind {
            0..15 => Point3::new(a * 6.0, 1.5, b * 4.0),
            15..19 => Point3::new(a * 6.0, -1.0, b * 4.0),
            19..35 => Point3::new(0.0, b * 2.5 - 1.0, a * 4.0),
            35..51 => Point3::new(6.0, b * 2.5 - 1.0, a * 4.0),
            51..75 => Point3::new(a * 6.0, b * 2.5 - 1.0, 0.0),
            _ => Point3::new(a * 6.0, b * 2.5 - 1.0, 4.0),
        };
        points.push(p);
        conf.push(rng.random::<f32>());
    }
    let gravity = Rotation3::from_euler_angles(0.2, -0.1, 0.7) * Vector3::y();
    let ground = GroundFrame::from_gravity(gravity).unwrap();
    let reference_from_ground = ground.ground_from_reference().inverse();
    let points = points.iter().map(|p| reference_from_ground * p).collect();
    (
        PointCloud::new(points, Some(conf)).unwrap(),
        ground,
        reference_from_ground,
    )
}

#[test]
fn room_walls_are_dark_and_floor_is_dropped() {
    let (cloud, ground, _) = tilted_room(1, 40_000);
    let map = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    assert_eq!(map.pixels.len(), 512 * 512);
    let c = map.counts;
    assert_eq!(c.input, 40_000);
    assert_eq!(c.non_finite, 0);
    assert_eq!(
        c.confidence,
        40_000 - 18_000,
        "distinct confidences: 55% stay"
    );
    assert!(c.height < c.confidence && c.horizontal < c.height && c.horizontal > 0);
    // The band excludes the floor (y = 1.5) and ceiling (y = -1.0).
    let band = map.thresholds.height_band;
    assert!(
        band.low_m > -1.0 + 1e-6 && band.high_m < 1.5 - 1e-6,
        "{band:?}"
    );
    // The room spans x in [0, 6] (the longer side) mapped to [51.2, 460.8] px, up to the
    // horizontal percentiles and the tilt's rounding.
    let p = map.projection;
    assert!((p.scale - 409.6 / 6.0).abs() < 1.0, "{p:?}");
    // Pixels on the wall x = 6 (right) are dark; the room centre is empty.
    let uv_wall = p.pixel_from_ground(&nalgebra::Point2::new(5.999, 2.0));
    let uv_mid = p.pixel_from_ground(&nalgebra::Point2::new(3.0, 2.0));
    let at = |uv: nalgebra::Point2<f64>| map.pixels[uv.y as usize * 512 + uv.x as usize];
    assert!(at(uv_wall) < 128, "wall pixel {}", at(uv_wall));
    assert_eq!(at(uv_mid), 255);
    // Larger z is higher up in the image (v decreases).
    let uv_far = p.pixel_from_ground(&nalgebra::Point2::new(3.0, 4.0));
    assert!(uv_far.y < uv_mid.y);
}

#[test]
fn without_confidence_the_filter_is_skipped() {
    let (mut cloud, ground, _) = tilted_room(2, 5_000);
    cloud.confidence = None;
    let map = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    assert_eq!(map.counts.confidence, 5_000);
    assert_eq!(map.thresholds.confidence, None);
}

#[test]
fn non_finite_confidences_are_dropped_and_counted() {
    // Large enough for the sampled percentile path of `stats`.
    let (cloud, ground, _) = tilted_room(4, 30_000);
    let mut dirty = cloud.clone();
    dirty.points.push(Point3::new(1.0, 0.0, 1.0));
    dirty.points.insert(7, Point3::new(2.0, 0.0, 1.0));
    let conf = dirty.confidence.as_mut().unwrap();
    conf.push(f32::INFINITY);
    conf.insert(7, f32::NAN);
    let clean = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    let mut workspace = DensityWorkspace::default();
    for _ in 0..2 {
        let got =
            density_map_in(&mut workspace, &dirty, &ground, &DensityParams::default()).unwrap();
        assert_eq!(got.counts.non_finite, 2);
        assert_eq!(got.counts.confidence, clean.counts.confidence);
        assert_eq!(got.pixels, clean.pixels);
        assert_eq!(got.thresholds, clean.thresholds);
    }
}

#[test]
fn non_finite_points_are_dropped_and_counted() {
    let (cloud, ground, _) = tilted_room(3, 5_000);
    let mut dirty = cloud.clone();
    dirty.points.push(Point3::new(f64::NAN, 0.0, 0.0));
    dirty
        .points
        .insert(10, Point3::new(0.0, f64::INFINITY, 0.0));
    let conf = dirty.confidence.as_mut().unwrap();
    conf.push(0.9);
    conf.insert(10, 0.9);
    let clean = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    let got = density_map(&dirty, &ground, &DensityParams::default()).unwrap();
    assert_eq!(got.counts.non_finite, 2);
    assert_eq!(got.counts.input, 5_002);
    assert_eq!(got.pixels, clean.pixels);
    assert_eq!(got.projection, clean.projection);
}

#[test]
fn equal_confidences_leave_nothing() {
    let (mut cloud, ground, _) = tilted_room(4, 1_000);
    cloud.confidence = Some(vec![0.5; 1_000]);
    assert_eq!(
        density_map(&cloud, &ground, &DensityParams::default()),
        Err(DensityError::EmptyAfter {
            stage: FilterStage::Confidence
        })
    );
}

#[test]
fn vertical_line_has_degenerate_extent() {
    let points = (0..100)
        .map(|i| Point3::new(1.0, f64::from(i) * 0.01, 2.0))
        .collect();
    let cloud = PointCloud::new(points, None).unwrap();
    let ground = GroundFrame::from_gravity(Vector3::y()).unwrap();
    assert!(matches!(
        density_map(&cloud, &ground, &DensityParams::default()),
        Err(DensityError::DegenerateExtent { .. })
    ));
}

#[test]
fn empty_and_mismatched_clouds_are_errors() {
    let ground = GroundFrame::from_gravity(Vector3::y()).unwrap();
    let empty = PointCloud::default();
    assert_eq!(
        density_map(&empty, &ground, &DensityParams::default()),
        Err(DensityError::EmptyAfter {
            stage: FilterStage::NonFinite
        })
    );
    let nan_only = PointCloud::new(vec![Point3::new(f64::NAN, 0.0, 0.0)], None).unwrap();
    assert_eq!(
        density_map(&nan_only, &ground, &DensityParams::default()),
        Err(DensityError::EmptyAfter {
            stage: FilterStage::NonFinite
        })
    );
    let bad = PointCloud {
        points: vec![Point3::origin(); 2],
        confidence: Some(vec![1.0]),
    };
    assert!(matches!(
        density_map(&bad, &ground, &DensityParams::default()),
        Err(DensityError::Cloud(_))
    ));
}

#[test]
fn invalid_params_are_rejected() {
    let (cloud, ground, _) = tilted_room(5, 100);
    let params = DensityParams {
        gamma: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        density_map(&cloud, &ground, &params),
        Err(DensityError::InvalidParam(e)) if e.field == "gamma"
    ));
}

#[test]
fn map_is_deterministic_and_close_under_a_global_rotation() {
    let (cloud, ground, _) = tilted_room(6, 20_000);
    let a = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    let b = density_map(&cloud, &ground, &DensityParams::default()).unwrap();
    assert_eq!(a, b);
    // Rotating the reference frame about gravity changes the view but not the point count.
    let spin =
        Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(ground.gravity_down()), 0.3);
    let rotated = PointCloud::new(
        cloud.points.iter().map(|p| spin * p).collect(),
        cloud.confidence.clone(),
    )
    .unwrap();
    let g2 = GroundFrame::from_gravity(spin * ground.gravity_down()).unwrap();
    let c = density_map(&rotated, &g2, &DensityParams::default()).unwrap();
    assert_eq!(c.counts.confidence, a.counts.confidence);
    let band = (c.thresholds.height_band.low_m - a.thresholds.height_band.low_m).abs();
    assert!(band < 1e-9, "height band moved by {band}");
}

#[test]
fn reused_workspace_gives_the_same_maps() {
    let mut workspace = DensityWorkspace::default();
    let params = DensityParams::default();
    for (seed, n) in [(7, 20_000), (8, 3_000), (9, 12_000)] {
        let (cloud, ground, _) = tilted_room(seed, n);
        let fresh = density_map(&cloud, &ground, &params).unwrap();
        let reused = density_map_in(&mut workspace, &cloud, &ground, &params).unwrap();
        assert_eq!(fresh, reused, "seed {seed}");
    }
}

/// The map by the streaming passes on `threads` threads, which must not hand over.
fn fast_map(
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
    threads: usize,
) -> Result<DensityMap, DensityError> {
    let mut buffers = fast::FastBuffers::default();
    fast::density_map_fast(&mut buffers, threads, cloud, ground, params)
        .map(|m| m.expect("the streaming passes handed over to the plain filters"))
}

fn plain_map(
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<DensityMap, DensityError> {
    density_map_plain(
        &mut DensityWorkspace::with_threads(1),
        cloud,
        ground,
        params,
    )
}

#[test]
fn streaming_passes_equal_the_plain_filters() {
    let variants = [
        DensityParams::default(),
        DensityParams {
            confidence_percentile: 90.0,
            horizontal_percentile: 0.0,
            gamma: 0.25,
            ..Default::default()
        },
        DensityParams {
            confidence_percentile: 0.0,
            height_percentile_min: 20.0,
            height_percentile_max: 95.0,
            horizontal_percentile: 5.0,
            size_px: 300,
            ..Default::default()
        },
    ];
    for (seed, n) in [(21, 300), (22, 4_000), (23, 70_000), (24, 250_000)] {
        let (cloud, ground, _) = tilted_room(seed, n);
        let mut no_conf = cloud.clone();
        no_conf.confidence = None;
        for params in &variants {
            for c in [&cloud, &no_conf] {
                let want = plain_map(c, &ground, params).unwrap();
                for threads in [1, 2, 3] {
                    let got = fast_map(c, &ground, params, threads).unwrap();
                    assert_eq!(got, want, "seed {seed} n {n} threads {threads} {params:?}");
                }
            }
        }
    }
}

#[test]
fn quantized_coordinates_with_many_ties_equal_the_plain_filters() {
    // Centimetre grid: many points share their x, y or z, also at the thresholds.
    let (cloud, ground, _) = tilted_room(25, 60_000);
    let ground_from_reference = ground.ground_from_reference();
    let reference_from_ground = ground_from_reference.inverse();
    let points = cloud
        .points
        .iter()
        .map(|p| {
            let g = ground_from_reference * p;
            reference_from_ground * g.map(|v| (v * 20.0).round() / 20.0)
        })
        .collect();
    let conf = cloud
        .confidence
        .as_ref()
        .map(|c| c.iter().map(|v| (v * 10.0).round() / 10.0 + 0.05).collect());
    let cloud = PointCloud::new(points, conf).unwrap();
    let params = DensityParams::default();
    let want = plain_map(&cloud, &ground, &params).unwrap();
    assert_eq!(fast_map(&cloud, &ground, &params, 2).unwrap(), want);
}

#[test]
fn unrepresentative_sample_hands_over_to_the_plain_filters() {
    // The regular sample sees only the points at multiples of its stride: give those a
    // confidence of 1 and the window of the confidence percentile misses the real one.
    let (mut cloud, ground, _) = tilted_room(26, 100_000);
    let stride = (cloud.len() / 32_768).max(1);
    let conf = cloud.confidence.as_mut().unwrap();
    for c in conf.iter_mut().step_by(stride) {
        *c = 1.0;
    }
    let params = DensityParams::default();
    let mut buffers = fast::FastBuffers::default();
    let fast = fast::density_map_fast(&mut buffers, 2, &cloud, &ground, &params).unwrap();
    assert!(fast.is_none(), "the window should have missed");
    let want = plain_map(&cloud, &ground, &params).unwrap();
    assert_eq!(density_map(&cloud, &ground, &params).unwrap(), want);
}

#[test]
fn streaming_errors_equal_the_plain_filters() {
    let ground = GroundFrame::from_gravity(Vector3::y()).unwrap();
    // All points on one vertical line: degenerate extent in both.
    let points: Vec<_> = (0..5_000)
        .map(|i| Point3::new(1.0, f64::from(i) * 0.001, 2.0))
        .collect();
    let cloud = PointCloud::new(points, None).unwrap();
    let params = DensityParams::default();
    let want = plain_map(&cloud, &ground, &params);
    assert!(matches!(want, Err(DensityError::DegenerateExtent { .. })));
    let mut buffers = fast::FastBuffers::default();
    let got = fast::density_map_fast(&mut buffers, 2, &cloud, &ground, &params);
    assert!(
        matches!(got, Ok(None)) || got == want.clone().map(Some),
        "{got:?}"
    );
    assert_eq!(density_map(&cloud, &ground, &params), want);
}

#[test]
fn thread_count_does_not_change_the_map() {
    let (cloud, ground, _) = tilted_room(27, 120_000);
    let params = DensityParams::default();
    let maps: Vec<DensityMap> = [1, 2, 4, 8]
        .into_iter()
        .map(|t| {
            density_map_in(
                &mut DensityWorkspace::with_threads(t),
                &cloud,
                &ground,
                &params,
            )
            .unwrap()
        })
        .collect();
    assert!(maps.windows(2).all(|w| w[0] == w[1]));
    assert!(DensityWorkspace::default().threads() >= 1);
    assert_eq!(DensityWorkspace::with_threads(0).threads(), 1);
}
