//! The replay report's numbers: known poses with known errors give the method.md §4 metrics that
//! `core::metrics` computes for the same 2D poses, pairing by stamp leaves unmatched views as
//! misses (coverage < 1), chunk statistics count statuses, and bad input gives typed errors.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use approx::assert_relative_eq;
use fpl_core::frames::Rigid3;
use fpl_core::metrics::{
    MetricParams, MetricsInput, PlanPose, PositionUnits, SceneInput, ViewEstimate, evaluate,
};
use fpl_core::poses::MapGeometry;
use fpl_report::{
    ReportChunk, ReportError, ReportInput, ReportView, ViewOutcome, build_report, pair_by_stamp,
};
use nalgebra::{Matrix3, Point2, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A level camera at map `(x, y, 1.2)` whose optical axis points along map yaw `yaw_rad`.
fn camera(x: f64, y: f64, yaw_rad: f64) -> Rigid3 {
    let (s, c) = yaw_rad.sin_cos();
    // Columns: camera x (right), y (down), z (forward) in the z-up map.
    let r = Matrix3::new(
        s, 0.0, c, //
        -c, 0.0, s, //
        0.0, -1.0, 0.0,
    );
    Rigid3::from_parts(
        Translation3::new(x, y, 1.2),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

fn geometry(resolution_m_per_px: f64) -> MapGeometry {
    MapGeometry {
        width_px: 400,
        height_px: 300,
        resolution_m_per_px,
        origin: [-3.0, 2.0, 0.4],
    }
}

fn input(geometry: MapGeometry, views: Vec<ReportView>) -> ReportInput {
    ReportInput {
        scene_name: "known".into(),
        floorplan: None,
        geometry,
        views,
        chunks: vec![],
        notes: vec!["seed 7".into()],
    }
}

/// `(position error m, angular error deg)` per view; `None` = no estimate.
fn views_with_errors(errors: &[Option<(f64, f64)>]) -> Vec<ReportView> {
    errors
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let (x, y, yaw) = (i as f64, 0.5 * i as f64, 0.3 * i as f64);
            ReportView {
                stamp_ns: i as i64 * 100_000_000,
                chunk_id: Some(i as u32 / 2),
                truth_map_from_camera: Some(camera(x, y, yaw)),
                estimate_map_from_camera: e.map(|(d_m, a_deg)| {
                    // Offset along a direction unrelated to the heading.
                    camera(x + 0.6 * d_m, y - 0.8 * d_m, yaw + a_deg.to_radians())
                }),
            }
        })
        .collect()
}

#[test]
fn known_errors_give_the_expected_recalls() {
    // Diagonal: 400 sqrt(2) px * 0.05 m/px = 28.284 m; 5 % of it = 1.414 m.
    let errors = [
        Some((0.05, 2.0)), // all thresholds
        Some((0.4, 7.0)),  // 0.5 m, 5 %; angular 10
        Some((1.2, 25.0)), // pos 5 % (1.2 < 1.414); angular 30
        Some((3.0, 40.0)), // pos 20 % only; no angular
        None,              // a miss
    ];
    let report = build_report(&input(geometry(0.05), views_with_errors(&errors))).unwrap();
    assert_eq!(report.position_units, PositionUnits::MapM);
    let s = &report.metrics.overall;
    assert_relative_eq!(s.coverage, 0.8);
    let angular: Vec<f64> = s.angular_recall.iter().map(|r| r.recall).collect();
    assert_eq!(angular, vec![0.2, 0.4, 0.4, 0.6]);
    let positional: Vec<f64> = s.positional_recall.iter().map(|r| r.recall).collect();
    assert_eq!(positional, vec![0.6, 0.6, 0.8]);
    assert_relative_eq!(s.combined_recall, 0.6);
    let metric: Vec<f64> = s
        .metric_recall
        .as_ref()
        .unwrap()
        .iter()
        .map(|r| r.recall)
        .collect();
    assert_eq!(metric, vec![0.2, 0.4, 0.4]);
    assert_eq!(s.combined_metric_recall, Some(0.4));
    assert!(s.pck.is_none() && s.rmse.is_none());
    assert!(report.notes.iter().any(|n| n.contains("PCK")));
    assert_eq!(report.notes.first().map(String::as_str), Some("seed 7"));
    // Per-view errors, in input order.
    let v = &report.views[2];
    assert_eq!(v.outcome, ViewOutcome::Evaluated);
    assert_relative_eq!(v.position_error_m.unwrap(), 1.2, epsilon = 1e-9);
    assert_relative_eq!(
        v.positional_error.unwrap(),
        1.2 / (400.0 * 2f64.sqrt() * 0.05),
        epsilon = 1e-9
    );
    assert_relative_eq!(v.angular_error_deg.unwrap(), 25.0, epsilon = 1e-9);
    assert!(!report.views[4].posed && report.views[4].angular_error_deg.is_none());
    let d = report.errors.position_error_m.unwrap();
    assert_eq!(d.count, 4);
    assert_relative_eq!(d.max, 3.0, epsilon = 1e-9);
}

#[test]
fn report_equals_core_metrics_on_the_same_2d_poses() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let errors: Vec<Option<(f64, f64)>> = (0..40)
        .map(|_| {
            rng.random_bool(0.85)
                .then(|| (rng.random_range(0.0..6.0), rng.random_range(-60.0..60.0)))
        })
        .collect();
    for resolution in [0.05, 0.0] {
        let g = geometry(resolution);
        let views = views_with_errors(&errors);
        let report = build_report(&input(g, views.clone())).unwrap();
        // The same views through core::metrics directly.
        let pose = |p: &Rigid3| PlanPose::from_map_camera(p).unwrap();
        let scene = SceneInput {
            name: "known".into(),
            plan_width_px: g.width_px,
            plan_height_px: g.height_px,
            resolution_m_per_px: (resolution > 0.0).then_some(resolution),
            position_units: if resolution > 0.0 {
                PositionUnits::MapM
            } else {
                PositionUnits::PlanPx
            },
            views: views
                .iter()
                .map(|v| ViewEstimate {
                    name: String::new(),
                    truth: pose(v.truth_map_from_camera.as_ref().unwrap()),
                    predicted: v.estimate_map_from_camera.as_ref().map(pose),
                })
                .collect(),
            correspondences: vec![],
        };
        let expected = evaluate(
            &MetricsInput {
                scenes: vec![scene],
            },
            &MetricParams::default(),
        )
        .unwrap();
        assert_eq!(
            report.metrics.overall, expected.overall,
            "resolution {resolution}"
        );
        assert_eq!(
            report.metrics.overall.metric_recall.is_some(),
            resolution > 0.0
        );
    }
}

#[test]
fn unknown_resolution_gives_errors_on_the_plan() {
    // Without a resolution the map unit is the plan pixel: 10 units off is 10 px.
    let views = vec![ReportView {
        stamp_ns: 5,
        chunk_id: None,
        truth_map_from_camera: Some(camera(100.0, 100.0, 0.0)),
        estimate_map_from_camera: Some(camera(106.0, 108.0, 0.0)),
    }];
    let report = build_report(&input(geometry(0.0), views)).unwrap();
    assert_eq!(report.position_units, PositionUnits::PlanPx);
    let e = report.views[0].positional_error.unwrap();
    assert_relative_eq!(e, 10.0 / (400.0 * 2f64.sqrt()), epsilon = 1e-12);
    assert!(report.views[0].position_error_m.is_none());
    assert!(
        report
            .notes
            .iter()
            .any(|n| n.contains("resolution is unknown"))
    );
    // The plan-pixel positions agree: (u, v) of both centres are 10 px apart.
    let g = geometry(0.0);
    let a = g.map_to_plan_px(&Point2::new(100.0, 100.0));
    let b = g.map_to_plan_px(&Point2::new(106.0, 108.0));
    assert_relative_eq!((a - b).norm(), 10.0, epsilon = 1e-9);
}

#[test]
fn pairing_by_stamp_with_missing_estimates_lowers_coverage() {
    let truth: Vec<(i64, Rigid3)> = (0..10)
        .map(|i| (i * 100_000_000, camera(i as f64, 0.0, 0.0)))
        .collect();
    // Estimates for 7 of the 10 views, re-stamped by up to 2 us, plus one far from any truth.
    let mut estimates: Vec<(i64, Rigid3)> = [0i64, 1, 2, 4, 5, 7, 9]
        .iter()
        .map(|&i| {
            (
                i * 100_000_000 + (i % 3 - 1) * 2_000,
                camera(i as f64, 0.1, 0.0),
            )
        })
        .collect();
    estimates.push((950_000_000, camera(50.0, 0.0, 0.0)));
    let views = pair_by_stamp(&truth, &estimates, 5_000);
    assert_eq!(views.len(), 11);
    let report = build_report(&input(geometry(0.05), views)).unwrap();
    let c = &report.counts;
    assert_eq!((c.total, c.with_truth, c.with_estimate), (11, 10, 8));
    assert_eq!(
        (c.evaluated, c.evaluated_posed, c.estimate_without_truth),
        (10, 7, 1)
    );
    assert_relative_eq!(report.metrics.overall.coverage, 0.7);
    // Every matched estimate is 0.1 m off: all posed views within 0.5 m.
    let metric = report.metrics.overall.metric_recall.as_ref().unwrap();
    assert_relative_eq!(metric[1].recall, 0.7);
    let orphan = report
        .views
        .iter()
        .find(|v| v.stamp_ns == 950_000_000)
        .unwrap();
    assert_eq!(orphan.outcome, ViewOutcome::WithoutTruth);
    // A zero tolerance pairs only the exact stamps (i % 3 == 1: 1, 4, 7).
    let exact = build_report(&input(geometry(0.05), pair_by_stamp(&truth, &estimates, 0))).unwrap();
    assert_eq!(exact.counts.evaluated_posed, 3);
}

#[test]
fn chunks_are_counted_and_matched_to_their_views() {
    let mut i = input(
        geometry(0.05),
        views_with_errors(&[Some((0.1, 1.0)), Some((0.3, 3.0)), None, None]),
    );
    i.chunks = vec![
        ReportChunk {
            chunk_id: 0,
            stamp_ns: 100_000_000,
            num_views: 2,
            status: "ok".into(),
            score: 0.8,
            num_inliers: 55,
        },
        ReportChunk {
            chunk_id: 1,
            stamp_ns: 300_000_000,
            num_views: 2,
            status: "too few inliers: 4 < 10".into(),
            score: 0.1,
            num_inliers: 4,
        },
    ];
    let report = build_report(&i).unwrap();
    let c = &report.chunks;
    assert_eq!(
        (c.num_chunks, c.num_ok, c.num_rejected, c.num_views),
        (2, 1, 1, 4)
    );
    assert_eq!(c.rejection_reasons.get("too few inliers"), Some(&1));
    assert_relative_eq!(
        c.rows[0].median_angular_error_deg.unwrap(),
        2.0,
        epsilon = 1e-9
    );
    assert_eq!(c.rows[1].num_evaluated_views, 2);
    assert_eq!(c.rows[1].median_angular_error_deg, None);
}

#[test]
fn unusable_poses_are_excluded_or_missed() {
    let down = Rigid3::from_parts(
        Translation3::new(1.0, 1.0, 2.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let mut nan = camera(0.0, 0.0, 0.0);
    nan.translation.vector.x = f64::NAN;
    let ok = camera(1.0, 1.0, 0.0);
    let views = vec![
        ReportView {
            stamp_ns: 0,
            chunk_id: None,
            truth_map_from_camera: Some(down),
            estimate_map_from_camera: Some(ok),
        },
        ReportView {
            stamp_ns: 1,
            chunk_id: None,
            truth_map_from_camera: Some(ok),
            estimate_map_from_camera: Some(nan),
        },
        ReportView {
            stamp_ns: 2,
            chunk_id: None,
            truth_map_from_camera: Some(ok),
            estimate_map_from_camera: Some(ok),
        },
    ];
    let report = build_report(&input(geometry(0.05), views)).unwrap();
    assert_eq!(report.views[0].outcome, ViewOutcome::Excluded);
    assert!(
        report.views[0]
            .reason
            .as_deref()
            .unwrap()
            .contains("vertical")
    );
    // The non-finite estimate is a miss, not an exclusion.
    assert_eq!(report.views[1].outcome, ViewOutcome::Evaluated);
    assert!(report.views[1].angular_error_deg.is_none());
    assert_eq!((report.counts.evaluated, report.counts.excluded), (2, 1));
    assert_relative_eq!(report.metrics.overall.coverage, 0.5);
}

#[test]
fn bad_input_gives_typed_errors() {
    assert!(matches!(
        build_report(&input(geometry(0.05), vec![])),
        Err(ReportError::NoViews)
    ));
    let no_truth = vec![ReportView {
        stamp_ns: 0,
        chunk_id: None,
        truth_map_from_camera: None,
        estimate_map_from_camera: Some(camera(0.0, 0.0, 0.0)),
    }];
    assert!(matches!(
        build_report(&input(geometry(0.05), no_truth)),
        Err(ReportError::NoGroundTruth { num_views: 1 })
    ));
    let down = Rigid3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let all_excluded = vec![ReportView {
        stamp_ns: 0,
        chunk_id: None,
        truth_map_from_camera: Some(down),
        estimate_map_from_camera: None,
    }];
    assert!(matches!(
        build_report(&input(geometry(0.05), all_excluded)),
        Err(ReportError::NoEvaluableViews {
            num_excluded: 1,
            ..
        })
    ));
    let mut bad = geometry(0.05);
    bad.width_px = 0;
    let err = build_report(&input(bad, views_with_errors(&[None]))).unwrap_err();
    assert!(matches!(err, ReportError::Geometry(_)), "{err}");
}
