//! A small robot tour with drifting odometry and a kidnapping, simulated and replayed (the
//! ground-truth matcher); the library's online metrics of the run are checked against an
//! independent computation here, from the output bag's `~/alignment` messages and the
//! scene's true camera poses.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers fail the test

use fpl_io::bag::BagReader;
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_sim::recipe::{Recipe, WorldChoice};
use fpl_sim::sensor::{DepthNoise, PinholeCamera};
use fpl_sim::{OdometryNoise, SceneOptions, TrajectoryKind, WorldKind};
use fpl_suite::run::{OUTPUT_DIR, run_scene};
use fpl_suite::runner::online_of;
use nalgebra::{Quaternion, UnitQuaternion, Vector2, Vector3};
use std::collections::BTreeMap;
use std::path::Path;

const VIEWS: usize = 40;

/// A camera on the floor: centre and optical-axis direction.
type FloorPose = (Vector2<f64>, Vector2<f64>);
/// An error: degrees, metres.
type Error = (f64, f64);
const KIDNAP: usize = 22;

/// A camera's centre and the direction of its optical axis on the floor.
fn floor(t: Vector3<f64>, q: UnitQuaternion<f64>) -> FloorPose {
    let axis = q * Vector3::z();
    (t.xy(), axis.xy().normalize())
}

/// Angle (degrees) and distance between two floor poses.
fn error(a: FloorPose, b: FloorPose) -> Error {
    let cos = a.1.dot(&b.1).clamp(-1.0, 1.0);
    (cos.acos().to_degrees(), (a.0 - b.0).norm())
}

fn within(e: Error, deg: f64, m: f64) -> bool {
    e.0 <= deg && e.1 <= m
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The `~/alignment` messages of the output bag, in log order.
fn alignments(output: &Path) -> Vec<ChunkAlignment> {
    let mut out = Vec::new();
    for r in BagReader::open(output).unwrap() {
        let r = r.unwrap();
        if r.topic == "/floorplan_localizer/alignment" {
            out.push(fpl_msgs::cdr::decode::<ChunkAlignment>(&r.data).unwrap());
        }
    }
    out
}

#[test]
fn online_metrics_of_a_replayed_tour_match_an_independent_count() {
    let recipe = Recipe {
        world: WorldChoice::Generated(WorldKind::Rooms),
        style: "plain".into(),
        options: SceneOptions {
            trajectory: TrajectoryKind::Tour,
            views: VIEWS,
            max_views: 5,
            camera: PinholeCamera {
                width_px: 64,
                height_px: 48,
                focal_px: 40.0,
            },
            noise: DepthNoise::none(),
            odometry: OdometryNoise {
                scale_error: 0.05,
                yaw_bias_rad_per_m: 0.08,
                yaw_sigma_rad_per_sqrt_m: 0.02,
                translation_sigma_m_per_sqrt_m: 0.05,
                ..OdometryNoise::EXACT
            },
            kidnap_at_view: Some(KIDNAP),
            seed: 11,
            ..SceneOptions::default()
        },
        data_dir: Path::new(env!("CARGO_MANIFEST_DIR")).join("data/mlstructfp"),
    };
    let dir = tempfile::tempdir().unwrap();
    let run = run_scene(
        &recipe,
        dir.path(),
        // The tour creeps (about 1 m of travel at the base in 40 views): the travel gate is
        // lowered so that the metrics have published chunks to count.
        &[
            "matcher.backend:=ground_truth".into(),
            "tracker.min_travel_m:=0.2".into(),
        ],
        false,
    )
    .unwrap();
    let m = online_of(&run).unwrap();

    // The truth: the scene's camera per view, by stamp.
    let scene = &run.scene;
    let truth: Vec<(i64, FloorPose)> = (0..VIEWS)
        .map(|i| {
            let p = scene.trajectory.map_from_camera(i).unwrap();
            (scene.stamp_ns(i), floor(p.translation.vector, p.rotation))
        })
        .collect();
    let index: BTreeMap<i64, usize> = truth.iter().enumerate().map(|(i, t)| (t.0, i)).collect();

    // Each view's first published pose, each chunk's median error, in log order.
    let msgs = alignments(&dir.path().join(OUTPUT_DIR));
    assert!(!msgs.is_empty());
    let mut first: Vec<Option<Error>> = vec![None; VIEWS];
    let mut chunk_errors: Vec<(bool, Option<Error>, i64)> = Vec::new();
    for a in &msgs {
        let ok = a.status == "ok";
        let mut errs = Vec::new();
        if ok {
            for p in &a.view_poses {
                let stamp = p.header.stamp.as_nanos();
                let Some(&i) = index.get(&stamp) else {
                    continue;
                };
                let o = &p.pose.orientation;
                let q = UnitQuaternion::from_quaternion(Quaternion::new(o.w, o.x, o.y, o.z));
                let t = Vector3::new(p.pose.position.x, p.pose.position.y, p.pose.position.z);
                let e = error(floor(t, q), truth[i].1);
                errs.push(e);
                first[i].get_or_insert(e);
            }
        }
        let med = (!errs.is_empty()).then(|| {
            (
                median(errs.iter().map(|e| e.0).collect()),
                median(errs.iter().map(|e| e.1).collect()),
            )
        });
        let stamp = a.header.stamp.as_nanos();
        chunk_errors.push((ok, med, stamp));
    }
    let posed = first.iter().flatten().count();
    let hits = first
        .iter()
        .flatten()
        .filter(|e| within(**e, 10.0, 0.5))
        .count();
    let late_from = VIEWS.div_ceil(3);
    let late_hits = first[late_from..]
        .iter()
        .flatten()
        .filter(|e| within(**e, 10.0, 0.5))
        .count();
    let fine = first
        .iter()
        .flatten()
        .filter(|e| within(**e, 20.0, 1.0))
        .count();
    let correct: Vec<bool> = chunk_errors
        .iter()
        .map(|(ok, med, _)| *ok && med.is_some_and(|e| within(e, 10.0, 0.5)))
        .collect();
    let wrong: Vec<bool> = chunk_errors
        .iter()
        .map(|(ok, med, _)| *ok && med.is_some_and(|e| !within(e, 20.0, 1.0)))
        .collect();
    let episodes = wrong
        .iter()
        .enumerate()
        .filter(|(i, w)| **w && (*i == 0 || !wrong[i - 1]))
        .count();

    eprintln!(
        "views {} posed {posed} hits {hits} fine {fine} chunks {} wrong {:?} fix {:?} kidnap {:?}",
        m.views, m.chunks, wrong, m.first_fix, m.kidnap
    );
    // Something was published.
    assert!(posed > 0, "{msgs:?}");
    assert_eq!(m.views, VIEWS);
    assert_eq!(m.views_published, posed);
    assert!((m.recall - hits as f64 / VIEWS as f64).abs() < 1e-12);
    let late = late_hits as f64 / (VIEWS - late_from) as f64;
    assert!((m.late_recall.unwrap() - late).abs() < 1e-12);
    assert!((m.precision.unwrap() - fine as f64 / posed as f64).abs() < 1e-12);
    assert_eq!(m.chunks, msgs.len());
    assert_eq!(
        m.chunks_published,
        msgs.iter().filter(|a| a.status == "ok").count()
    );
    assert_eq!(m.chunks_wrong, wrong.iter().filter(|w| **w).count());
    assert_eq!(m.wrong_episodes, episodes);
    // The first correct chunk: the views up to its stamp, the distance the camera travelled.
    let fix = correct.iter().position(|c| *c);
    assert_eq!(m.first_fix.is_some(), fix.is_some());
    if let (Some(f), Some(k)) = (m.first_fix, fix) {
        let stamp = chunk_errors[k].2;
        let views = truth.iter().filter(|t| t.0 <= stamp).count();
        let metres: f64 = truth[..views]
            .windows(2)
            .map(|w| (w[1].1.0 - w[0].1.0).norm())
            .sum();
        assert_eq!(f.views, views);
        assert!((f.metres - metres).abs() < 1e-9);
        assert!((f.seconds - (stamp - truth[0].0) as f64 * 1e-9).abs() < 1e-9);
    }
    // Kidnapping: chunks stamped from the kidnap view on, up to the first correct one.
    let kidnap_stamp = scene.stamp_ns(KIDNAP);
    let after: Vec<usize> = (0..chunk_errors.len())
        .filter(|&i| chunk_errors[i].2 >= kidnap_stamp)
        .collect();
    let recovery = after.iter().position(|&i| correct[i]).map(|p| p + 1);
    let k = m.kidnap.unwrap();
    assert_eq!(k.chunks_to_recovery, recovery);
    assert_eq!(k.recovered, recovery.is_some_and(|r| r <= 3));
    assert!(m.published_any);
    // The timeline plot is written next to the report.
    assert!(run.report_dir.join("timeline.png").is_file());
}
