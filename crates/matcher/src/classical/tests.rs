//! The classical matcher on synthetic drawings with known truth.

use super::synthetic::{self, Style, Window};
use super::{ClassicalMatcher, ClassicalParams};
use crate::{MatchInput, Matcher};
use fpl_core::frames::{Sim2, wrap_angle};
use fpl_core::ransac::{Ransac, RansacConfig, Sim2Estimator};
use image::RgbImage;
use nalgebra::Point2;

/// Distance at the density centre (plan px) and rotation difference (deg) of two poses.
fn pose_error(a: &Sim2, b: &Sim2) -> (f64, f64) {
    let c = Point2::new(256.0, 256.0);
    (
        (a.apply(&c) - b.apply(&c)).norm(),
        wrap_angle(a.rotation_rad - b.rotation_rad)
            .to_degrees()
            .abs(),
    )
}

fn run(
    plan: &RgbImage,
    chunk: &synthetic::Chunk,
    res: f64,
    known_scale: bool,
) -> super::ClassicalAlignment {
    let matcher = ClassicalMatcher::new(ClassicalParams {
        known_scale,
        ..ClassicalParams::default()
    })
    .unwrap();
    let geometry = synthetic::geometry(plan, res);
    matcher
        .align(&MatchInput::without_views(
            &chunk.density,
            plan,
            &geometry,
            3,
        ))
        .unwrap()
}

const OFFICE_WINDOW: Window = Window {
    x0: 4.0,
    y0: 1.0,
    x1: 16.0,
    y1: 13.0,
};

#[test]
fn known_scale_recovers_the_pose_in_every_style() {
    let walls = synthetic::office();
    let res = 0.06;
    for (i, style) in [
        Style::ThinBlack,
        Style::Filled,
        Style::WhiteOnBlack,
        Style::Coloured,
    ]
    .into_iter()
    .enumerate()
    {
        let plan = synthetic::draw(&walls, res, style, i as u64);
        let yaw = 0.4 + 1.3 * i as f64;
        let chunk = synthetic::chunk(&walls, &OFFICE_WINDOW, res, yaw, i as u64);
        let a = run(&plan, &chunk, res, true);
        let (dist, rot) = pose_error(&a.best.plan_from_density, &chunk.truth);
        assert!(
            dist < 3.0 && rot < 1.0,
            "{style:?}: off by {dist:.2} px, {rot:.2} deg (fit {:.3})",
            a.fit
        );
        assert!((a.best.plan_from_density.scale / chunk.truth.scale - 1.0).abs() < 1e-9);
        assert!(a.best.score > 0.4, "{style:?}: confidence {}", a.best.score);
        // RANSAC over the correspondences recovers about the same pose.
        let fit = Ransac::new(RansacConfig {
            threshold_px: 3.0,
            ..RansacConfig::default()
        })
        .unwrap()
        .run(
            &Sim2Estimator::fixed_scale(chunk.truth.scale).unwrap(),
            &a.correspondences,
        );
        let (dr, rr) = pose_error(&fit.model.unwrap(), &chunk.truth);
        assert!(
            dr < 4.0 && rr < 1.5,
            "{style:?}: RANSAC off by {dr:.2} px, {rr:.2} deg"
        );
        assert!(fit.inlier_count() * 2 > a.correspondences.len());
    }
}

#[test]
fn unknown_scale_is_found_over_a_tenfold_range() {
    let walls = synthetic::office();
    let cases = [
        (
            0.04,
            Window {
                x0: -0.5,
                y0: -0.5,
                x1: 30.5,
                y1: 20.5,
            },
        ),
        (0.06, OFFICE_WINDOW),
        (
            0.12,
            Window {
                x0: 12.0,
                y0: 7.0,
                x1: 20.0,
                y1: 15.0,
            },
        ),
    ];
    let mut scales = Vec::new();
    for (i, (res, window)) in cases.into_iter().enumerate() {
        let plan = synthetic::draw(&walls, res, Style::ThinBlack, 7 + i as u64);
        let chunk = synthetic::chunk(&walls, &window, res, -2.0 + 1.1 * i as f64, 20 + i as u64);
        scales.push(chunk.truth.scale);
        let a = run(&plan, &chunk, res, false);
        let (dist, rot) = pose_error(&a.best.plan_from_density, &chunk.truth);
        let scale_err = (a.best.plan_from_density.scale / chunk.truth.scale - 1.0).abs();
        let tol = 0.01 * chunk.truth.scale * 512.0;
        assert!(
            dist < tol.max(3.0) && rot < 1.5 && scale_err < 0.03,
            "case {i}: off by {dist:.2} px, {rot:.2} deg, scale {scale_err:.3}"
        );
    }
    let (lo, hi) = scales
        .iter()
        .fold((f64::MAX, 0.0f64), |m, &s| (m.0.min(s), m.1.max(s)));
    assert!(hi / lo > 10.0, "scales {scales:?}");
}

#[test]
fn an_unrelated_plan_scores_low() {
    let res = 0.06;
    let chunk = synthetic::chunk(&synthetic::office(), &OFFICE_WINDOW, res, 0.7, 5);
    let right = run(
        &synthetic::draw(&synthetic::office(), res, Style::ThinBlack, 1),
        &chunk,
        res,
        true,
    );
    let wrong = run(
        &synthetic::draw(&synthetic::grid_building(), res, Style::ThinBlack, 1),
        &chunk,
        res,
        true,
    );
    assert!(
        wrong.best.score < 0.2
            && right.best.score > 0.4
            && right.best.score > 4.0 * wrong.best.score,
        "wrong {} right {}",
        wrong.best.score,
        right.best.score
    );
    assert!(wrong.fit < right.fit * 0.7);
}

#[test]
fn a_symmetric_plan_reports_the_flip_as_an_alternative() {
    let walls = synthetic::symmetric();
    let res = 0.05;
    let plan = synthetic::draw(&walls, res, Style::ThinBlack, 9);
    let window = Window {
        x0: -0.5,
        y0: -0.5,
        x1: 20.5,
        y1: 10.5,
    };
    let chunk = synthetic::chunk(&walls, &window, res, 1.0, 9);
    let a = run(&plan, &chunk, res, true);
    let flip = a.alternatives.first().expect("an alternative");
    let turn =
        wrap_angle(flip.plan_from_density.rotation_rad - a.best.plan_from_density.rotation_rad)
            .abs();
    assert!(
        (turn - std::f64::consts::PI).abs() < 0.05,
        "alternative turned by {turn}"
    );
    assert!(flip.score > 0.8 * super::score::fit_quality(a.fit));
    assert!(
        a.best.score < 0.7,
        "ambiguity lowers the confidence: {}",
        a.best.score
    );
    let truth_err = pose_error(&a.best.plan_from_density, &chunk.truth).0;
    let flip_err = pose_error(&flip.plan_from_density, &chunk.truth).0;
    assert!(truth_err.min(flip_err) < 3.0);
}

#[test]
fn find_returns_correspondences_and_caches_the_plan() {
    let res = 0.06;
    let walls = synthetic::office();
    let plan = synthetic::draw(&walls, res, Style::ThinBlack, 2);
    let chunk = synthetic::chunk(&walls, &OFFICE_WINDOW, res, 2.0, 2);
    let matcher = ClassicalMatcher::new(ClassicalParams {
        known_scale: true,
        ..ClassicalParams::default()
    })
    .unwrap();
    let geometry = synthetic::geometry(&plan, res);
    let input = MatchInput::without_views(&chunk.density, &plan, &geometry, 1);
    let first = matcher.find(&input).unwrap();
    let f1 = matcher.plan_features(&plan).unwrap();
    let second = matcher.find(&input).unwrap();
    assert!(std::sync::Arc::ptr_eq(
        &f1,
        &matcher.plan_features(&plan).unwrap()
    ));
    assert_eq!(first, second);
    assert_eq!(first.backend, "classical");
    assert!(first.correspondences.len() > 300);
    // Degenerate inputs.
    let blank = RgbImage::from_pixel(plan.width(), plan.height(), [255u8; 3].into());
    assert!(
        matcher
            .find(&MatchInput {
                view_positions_px: &[],
                floorplan: &blank,
                ..input
            })
            .is_err()
    );
    let mut white = chunk.density.clone();
    white.pixels.fill(255);
    assert!(
        matcher
            .find(&MatchInput {
                view_positions_px: &[],
                density: &white,
                ..input
            })
            .is_err()
    );
    assert!(
        ClassicalMatcher::new(ClassicalParams {
            threads: 3,
            ..ClassicalParams::default()
        })
        .is_err()
    );
}

#[test]
fn a_failed_placement_says_why() {
    use super::plan_features::PlanFeatures;
    use super::{Footprint, no_alignment_reason};
    let mut img = RgbImage::from_pixel(400, 300, image::Rgb([255, 255, 255]));
    for x in 50..350 {
        for t in 0..4 {
            img.put_pixel(x, 50 + t, image::Rgb([0, 0, 0]));
            img.put_pixel(x, 250 + t, image::Rgb([0, 0, 0]));
        }
    }
    let plan = PlanFeatures::from_image(&img).unwrap();
    let shape = Footprint {
        centroid: Point2::origin(),
        extent_px: 300.0,
    };
    let why = no_alignment_reason(&plan, 5000, &shape, Some(2.0));
    assert!(why.starts_with("scale out of range"), "{why}");
    assert!(why.contains("600") && why.contains("400"), "{why}");
    let why = no_alignment_reason(&plan, 50, &shape, Some(1.0));
    assert!(
        why.starts_with("too sparse") && why.contains("50 wall pixels"),
        "{why}"
    );
    let why = no_alignment_reason(&plan, 5000, &shape, None);
    assert!(why.starts_with("no placement"), "{why}");
}
