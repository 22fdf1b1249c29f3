use super::*;
use crate::pose2::rigid_of;
use nalgebra::{Translation3, UnitQuaternion};

/// A 30 m x 20 m drawing at 0.05 m / px with its origin at (0, 0).
fn geometry() -> MapGeometry {
    MapGeometry {
        width_px: 600,
        height_px: 400,
        resolution_m_per_px: 0.05,
        origin: [0.0, 0.0, 0.0],
    }
}

fn base(x: f64, y: f64, yaw: f64) -> Rigid3 {
    Rigid3::from_parts(
        Translation3::new(x, y, 0.0),
        UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), yaw),
    )
}

/// Evidence that puts `peak` on the cells within one cell and one bin of where `truth` puts
/// the query's anchor, and `rest` everywhere else it scores.
fn evidence(
    loc: &Localization,
    q: &EvidenceQuery,
    truth: &Pose2,
    peak: f32,
    rest: f32,
) -> LlrVolume {
    let g = q.grid;
    let mut llr = vec![0.0f32; g.len()];
    let cell = loc.cell_of(truth);
    let bin = g.bin_of(truth.yaw) as i64;
    for &(k, _) in &q.bins {
        for j in 0..g.height {
            for i in 0..g.width {
                let dk = (k as i64 - bin).rem_euclid(g.yaw_bins as i64);
                let dk = dk.min(g.yaw_bins as i64 - dk);
                let near = (i as f64 - cell.x).abs() <= 1.0 && (j as f64 - cell.y).abs() <= 1.0;
                llr[g.index(k, i, j)] = if near && dk <= 1 { peak } else { rest };
            }
        }
    }
    LlrVolume {
        width: g.width,
        height: g.height,
        yaw_bins: g.yaw_bins,
        llr,
    }
}

/// Runs one chunk of bases along x from `x0`, with the evidence of `truth` (or none).
fn chunk(loc: &mut Localization, x0: f64, truth: Option<&Pose2>, peak: f32) -> Decision {
    chunk_with_rest(loc, x0, truth, peak, -1.0)
}

/// [`chunk`] with every cell away from `truth` at `rest`.
fn chunk_with_rest(
    loc: &mut Localization,
    x0: f64,
    truth: Option<&Pose2>,
    peak: f32,
    rest: f32,
) -> Decision {
    let poses: Vec<Rigid3> = (0..5)
        .map(|i| base(x0 + 0.4 * f64::from(i), 0.0, 0.0))
        .collect();
    let q = loc.predict(&poses).unwrap();
    let e = truth.map(|t| evidence(loc, &q, t, peak, rest));
    let a = loc.update(e.as_ref()).unwrap();
    loc.decide(&a, None)
}

/// Localization brought to LOCALIZED on `truth` by agreeing chunks, and the x where the next
/// chunk starts.
fn localized_at(truth: &Pose2) -> (Localization, f64) {
    let mut loc = Localization::new(&TrackingParams::default(), &geometry()).unwrap();
    let mut x = 0.0;
    while loc.state() != Some(TrackerState::Localized) {
        chunk(&mut loc, x, Some(truth), 9.0);
        x += 2.0;
        assert!(x < 40.0, "never localized");
    }
    (loc, x)
}

/// The cell-by-cell larger of two evidence volumes on one grid.
fn larger_of(a: LlrVolume, b: &LlrVolume) -> LlrVolume {
    let llr = a.llr.iter().zip(&b.llr).map(|(x, y)| x.max(*y)).collect();
    LlrVolume { llr, ..a }
}

#[test]
fn consistent_chunks_localize_after_motion_and_track() {
    let mut loc = Localization::new(&TrackingParams::default(), &geometry()).unwrap();
    let truth = Pose2::new(8.0, 6.0, 0.6);
    let d = chunk(&mut loc, 0.0, Some(&truth), 9.0);
    assert_ne!(
        d.state,
        TrackerState::Localized,
        "one chunk is never enough: {d:?}"
    );
    assert!(d.withheld.is_some() && d.publish.is_none());
    let mut published = None;
    for k in 1..5 {
        let d = chunk(&mut loc, 2.0 * f64::from(k), Some(&truth), 9.0);
        if let Some(p) = d.publish {
            published = Some(p);
            // Cells of 0.2 m, bins of 5 deg: the place is right to a cell.
            let e = p.minus(&truth);
            assert!(e.xy().norm() < 0.3 && e.z.abs() < 0.06, "{p:?}");
            assert_eq!(d.state, TrackerState::Localized);
        }
    }
    assert!(published.is_some(), "never published");
    // While LOCALIZED the query is a window, a few yaw bins.
    let q = loc.predict(&[base(12.0, 0.0, 0.0)]).unwrap();
    assert!(q.window.is_some() && q.bins.len() < 20, "{q:?}");
    // Chunks without evidence (odometry only) keep the fix, its covariance growing.
    let a = loc.update(None).unwrap();
    let d = loc.decide(&a, None);
    assert_eq!(d.state, TrackerState::Localized, "{d:?}");
    let held = d.covariance[(0, 0)] + d.covariance[(1, 1)];
    let mut last = held;
    for k in 0..6 {
        let poses = [base(14.0 + 2.0 * f64::from(k), 0.0, 0.0)];
        loc.predict(&poses).unwrap();
        let a = loc.update(None).unwrap();
        let d = loc.decide(&a, None);
        assert_eq!(
            d.state,
            TrackerState::Localized,
            "chunk {k} without evidence: {d:?}"
        );
        assert!(d.publish.is_some());
        last = d.covariance[(0, 0)] + d.covariance[(1, 1)];
    }
    assert!(last > held, "the covariance did not grow: {held} -> {last}");
    loc.reset();
    assert_eq!(loc.state(), None);
}

#[test]
fn evidence_against_the_fix_withholds_then_loses_it() {
    let mut loc = Localization::new(&TrackingParams::default(), &geometry()).unwrap();
    let truth = Pose2::new(8.0, 6.0, 0.6);
    for k in 0..4 {
        chunk(&mut loc, 2.0 * f64::from(k), Some(&truth), 9.0);
    }
    assert_eq!(loc.state(), Some(TrackerState::Localized));
    // Carried: chunks now fit somewhere else entirely (turned round, the robot on the drawing),
    // and the walls around the held place fit nothing.
    let elsewhere = Pose2::new(28.0, 10.0, std::f64::consts::PI);
    let mut states = Vec::new();
    for k in 4..9 {
        let d = chunk_with_rest(&mut loc, 2.0 * f64::from(k), Some(&elsewhere), 9.0, -3.0);
        if let Some(published) = &d.publish {
            let e = published.minus(&elsewhere);
            assert!(
                e.xy().norm() < 0.3,
                "published the old place after the carry: {d:?}"
            );
        }
        states.push(d.state);
    }
    assert!(
        states.contains(&TrackerState::Lost) || states.contains(&TrackerState::NotLocalized),
        "{states:?}"
    );
    assert_eq!(states.last(), Some(&TrackerState::Localized), "{states:?}");
}

#[test]
fn a_wrong_drawing_publishes_nothing_and_a_contradicted_place_ends_in_mismatch() {
    // A drawing of another building: each chunk fits best somewhere else.
    let mut loc = Localization::new(&TrackingParams::default(), &geometry()).unwrap();
    for k in 0..8 {
        let x0 = 2.0 * f64::from(k);
        let stray = Pose2::new(
            3.0 + 2.5 * f64::from(k),
            4.0 + 1.5 * f64::from(k),
            0.8 * f64::from(k),
        );
        let d = chunk(&mut loc, x0, Some(&stray), 6.0);
        assert!(d.publish.is_none(), "chunk {k}: {d:?}");
        assert_ne!(d.state, TrackerState::Localized, "chunk {k}");
    }
    // A place the chunks agreed on, then chunks that fit nowhere (nor does any other place):
    // "no place on this drawing" takes over.
    let mut loc = Localization::new(&TrackingParams::default(), &geometry()).unwrap();
    let place = Pose2::new(8.0, 6.0, 0.6);
    for k in 0..3 {
        chunk(&mut loc, 2.0 * f64::from(k), Some(&place), 9.0);
    }
    let g = *loc.belief().grid();
    let mut states = Vec::new();
    for k in 3..12 {
        let poses = [base(2.0 * f64::from(k), 0.0, 0.0)];
        loc.predict(&poses).unwrap();
        let e = LlrVolume {
            width: g.width,
            height: g.height,
            yaw_bins: g.yaw_bins,
            llr: vec![-2.5f32; g.len()],
        };
        let a = loc.update(Some(&e)).unwrap();
        let d = loc.decide(&a, None);
        assert!(d.publish.is_none(), "chunk {k}: {d:?}");
        states.push(d.state);
    }
    assert_eq!(
        states.last(),
        Some(&TrackerState::FloorplanMismatch),
        "{states:?}"
    );
}

#[test]
fn an_initial_pose_then_one_agreeing_chunk_localizes() {
    let params = TrackingParams::default();
    let mut loc = Localization::new(&params, &geometry()).unwrap();
    let truth = Pose2::new(8.0, 6.0, 0.6);
    let first = [base(0.0, 0.0, 0.0)];
    loc.predict(&first).unwrap();
    let odom_robot = base(0.0, 0.0, 0.0);
    let map_robot = rigid_of(&truth) * odom_robot;
    let cov = Matrix3::from_diagonal(&Vector3::new(0.25, 0.25, 0.07));
    loc.initial_pose(&map_robot, &cov, &odom_robot).unwrap();
    let d = chunk(&mut loc, 0.4, Some(&truth), 6.0);
    let d = if d.publish.is_some() {
        d
    } else {
        chunk(&mut loc, 1.6, Some(&truth), 6.0)
    };
    assert_eq!(d.state, TrackerState::Localized, "{d:?}");
    let p = d.publish.unwrap();
    assert!(p.minus(&truth).xy().norm() < 0.3, "{p:?}");
    assert!(Localization::new(&params, &MapGeometry::unscaled(10, 10)).is_err());
}

#[test]
fn a_held_fix_whose_window_does_not_fit_asks_for_the_whole_drawing() {
    let truth = Pose2::new(8.0, 6.0, 0.6);
    let (mut loc, x) = localized_at(&truth);
    let poses: Vec<Rigid3> = (0..5)
        .map(|i| base(x + 0.4 * f64::from(i), 0.0, 0.0))
        .collect();
    let q = loc.predict(&poses).unwrap();
    assert!(q.window.is_some(), "a held fix scores a window");
    // The chunk fits the fix: no second volume.
    let fits = evidence(&loc, &q, &truth, 6.0, -1.0);
    assert!(loc.rescore_query(&fits).is_none());
    // It fits nothing near the fix (carried elsewhere): the whole drawing, every bin.
    let elsewhere = Pose2::new(20.0, 12.0, -2.0);
    let misfit = evidence(&loc, &q, &elsewhere, 6.0, 1.0);
    let global = loc.rescore_query(&misfit).expect("a whole-drawing query");
    assert!(global.window.is_none());
    assert_eq!(global.bins.len(), q.grid.yaw_bins);
    assert_eq!(global.anchor_odom, q.anchor_odom);
}

#[test]
fn a_chunk_that_fits_another_place_far_better_is_not_published_under_the_fix() {
    let truth = Pose2::new(8.0, 6.0, 0.6);
    let (mut loc, x) = localized_at(&truth);
    // Carried 8 m away, beyond the 5 m window (scored on the whole drawing once the fix does
    // not fit): the chunk's walls fit the new place (8) and, as the best of the cells near any
    // place may, the fix a little (1.5).
    let carried = Pose2::new(16.0, 6.0, 0.6);
    let poses: Vec<Rigid3> = (0..5)
        .map(|i| base(x + 0.4 * f64::from(i), 0.0, 0.0))
        .collect();
    let q = loc.predict(&poses).unwrap();
    let windowed = evidence(&loc, &q, &truth, 1.5, -4.0);
    let q = loc
        .rescore_query(&windowed)
        .expect("the fix does not fit: global");
    let there = evidence(&loc, &q, &carried, 8.0, -4.0);
    let near_fix = evidence(&loc, &q, &truth, 1.5, -4.0);
    let a = loc.update(Some(&larger_of(there, &near_fix))).unwrap();
    assert!(
        a.chunk_llr_at_leader.is_some_and(|l| l > CONTRADICTION_LLR),
        "{a:?}"
    );
    assert_eq!(a.chunk_llr_elsewhere, Some(8.0));
    let d = loc.decide(&a, None);
    assert!(d.publish.is_none(), "{d:?}");
    assert!(
        matches!(d.withheld, Some(Withheld::ChunkFitsElsewhere { elsewhere, .. }) if elsewhere == 8.0),
        "{d:?}"
    );
    assert!(
        d.reason().contains("fit another place far better"),
        "{}",
        d.reason()
    );
    // A chunk that fits the fix best is not held back for fitting elsewhere.
    let poses: Vec<Rigid3> = (0..5)
        .map(|i| base(x + 2.0 + 0.4 * f64::from(i), 0.0, 0.0))
        .collect();
    let q = loc.predict(&poses).unwrap();
    let e = evidence(&loc, &q, &truth, 8.0, -4.0);
    let a = loc.update(Some(&e)).unwrap();
    let d = loc.decide(&a, None);
    assert_eq!(a.chunk_llr_elsewhere, Some(-4.0));
    assert!(
        !matches!(d.withheld, Some(Withheld::ChunkFitsElsewhere { .. })),
        "{d:?}"
    );
}

#[test]
fn a_carried_robot_whose_chunks_fit_elsewhere_decisively_leads_there_after_two_chunks() {
    let truth = Pose2::new(8.0, 6.0, 0.6);
    let (mut loc, x) = localized_at(&truth);
    // Carried 10 m off, odometry blind: the chunks fit the new place (7) and the fix a little
    // (1, as the best of the cells near any place may).
    let carried = Pose2::new(18.0, 12.0, -1.0);
    let mut leaders = Vec::new();
    for k in 0..2 {
        let poses: Vec<Rigid3> = (0..5)
            .map(|i| base(x + 2.0 * f64::from(k) + 0.4 * f64::from(i), 0.0, 0.0))
            .collect();
        let q = loc.predict(&poses).unwrap();
        let windowed = evidence(&loc, &q, &truth, 1.0, -4.0);
        let global = loc
            .rescore_query(&windowed)
            .expect("the fix does not fit: global");
        let there = evidence(&loc, &global, &carried, 7.0, -4.0);
        let near_fix = evidence(&loc, &global, &truth, 1.0, -4.0);
        let a = loc.update(Some(&larger_of(there, &near_fix))).unwrap();
        let d = loc.decide(&a, None);
        assert!(d.publish.is_none(), "chunk {k}: {d:?}");
        leaders.push(a.leader().unwrap().map_from_odom);
    }
    // With the fix and "carried anywhere" at even odds before each such chunk, two chunks move
    // the lead (the prior of kidnap_per_m alone would need three).
    let last = leaders.last().unwrap();
    assert!(last.minus(&carried).xy().norm() < 0.5, "{leaders:?}");
}
