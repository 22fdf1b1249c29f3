//! Chunker tests: each trigger, the skip rule, out-of-order views, flush and the bound.

use super::*;
use nalgebra::{Translation3, UnitQuaternion};

const SEC: i64 = 1_000_000_000;

fn config() -> ChunkerConfig {
    ChunkerConfig {
        max_views: 3,
        min_translation_m: 0.25,
        min_rotation_rad: 10f64.to_radians(),
        max_time_span_ns: 10 * SEC,
    }
}

/// A view at `t` seconds, `x` metres along the x axis, turned `yaw_deg`.
fn view(t: f64, x: f64, yaw_deg: f64) -> View<u32> {
    View {
        stamp_ns: (t * 1e9) as i64,
        odom_from_camera: Rigid3::from_parts(
            Translation3::new(x, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians()),
        ),
        payload: (t * 10.0) as u32,
        motion_known: true,
    }
}

fn closed(events: &[ChunkEvent<u32>]) -> Vec<&Chunk<u32>> {
    events
        .iter()
        .filter_map(|e| match e {
            ChunkEvent::Closed(c) => Some(c),
            _ => None,
        })
        .collect()
}

#[test]
fn closes_at_max_views() {
    let mut chunker = Chunker::new(config()).unwrap();
    assert!(closed(&chunker.push(view(0.0, 0.0, 0.0))).is_empty());
    assert!(closed(&chunker.push(view(1.0, 1.0, 0.0))).is_empty());
    let events = chunker.push(view(2.0, 2.0, 0.0));
    assert!(matches!(events[0], ChunkEvent::Kept { index: 2, .. }));
    let chunks = closed(&events);
    assert_eq!(chunks.len(), 1);
    assert_eq!(chunks[0].reason, CloseReason::MaxViews);
    assert_eq!(chunks[0].id, 0);
    let payloads: Vec<u32> = chunks[0].views.iter().map(|v| v.payload).collect();
    assert_eq!(payloads, vec![0, 10, 20]);
    assert_eq!(chunker.open_len(), 0);
    chunker.push(view(3.0, 3.0, 0.0));
    let next = chunker.flush().unwrap();
    assert_eq!(
        (next.id, next.reason, next.views.len()),
        (1, CloseReason::Flush, 1)
    );
}

#[test]
fn closes_before_the_time_span_is_exceeded() {
    let mut chunker = Chunker::new(config()).unwrap();
    chunker.push(view(0.0, 0.0, 0.0));
    assert!(
        closed(&chunker.push(view(10.0, 1.0, 0.0))).is_empty(),
        "exactly 10 s is allowed"
    );
    let events = chunker.push(view(10.5, 2.0, 0.0));
    let chunks = closed(&events);
    assert_eq!(chunks.len(), 1);
    assert_eq!(chunks[0].reason, CloseReason::TimeSpan);
    assert_eq!(chunks[0].views.len(), 2);
    // The closing event comes first, then the view that opens the next chunk.
    assert!(matches!(events[0], ChunkEvent::Closed(_)));
    assert!(matches!(events[1], ChunkEvent::Kept { index: 0, .. }));
}

#[test]
fn zero_time_span_means_no_limit() {
    let mut chunker = Chunker::new(ChunkerConfig {
        max_time_span_ns: 0,
        ..config()
    })
    .unwrap();
    chunker.push(view(0.0, 0.0, 0.0));
    assert!(closed(&chunker.push(view(1e6, 1.0, 0.0))).is_empty());
    assert!(chunker.close_stale(i64::MAX).is_none());
}

#[test]
fn skips_views_that_moved_less_than_both_thresholds() {
    let mut chunker = Chunker::new(config()).unwrap();
    chunker.push(view(0.0, 0.0, 0.0));
    let events = chunker.push(view(0.1, 0.1, 5.0));
    match &events[..] {
        [
            ChunkEvent::Skipped {
                translation_m,
                rotation_rad,
                ..
            },
        ] => {
            assert!((translation_m - 0.1).abs() < 1e-12);
            assert!((rotation_rad - 5f64.to_radians()).abs() < 1e-9);
        }
        other => panic!("{other:?}"),
    }
    // Enough translation alone, or enough rotation alone, keeps the view.
    assert!(matches!(
        chunker.push(view(0.2, 0.3, 0.0))[0],
        ChunkEvent::Kept { .. }
    ));
    assert!(matches!(
        chunker.push(view(0.3, 0.3, 12.0))[0],
        ChunkEvent::Kept { .. }
    ));
    // Motion is measured from the last kept view, not the last offered one.
    let mut creeping = Chunker::new(config()).unwrap();
    creeping.push(view(0.0, 0.0, 0.0));
    for k in 1..=4 {
        let events = creeping.push(view(k as f64, 0.1 * k as f64 - 0.05, 0.0));
        let expected_kept = k == 3; // 0.25 m from the start first reached at k = 3
        assert_eq!(
            matches!(events[0], ChunkEvent::Kept { .. }),
            expected_kept,
            "k = {k}"
        );
    }
    assert_eq!(creeping.stats().skipped, 3);
    assert_eq!(creeping.flush().unwrap().skipped, 3);
}

#[test]
fn out_of_order_and_repeated_views_are_dropped() {
    let mut chunker = Chunker::new(config()).unwrap();
    chunker.push(view(5.0, 0.0, 0.0));
    assert_eq!(
        chunker.push(view(4.0, 3.0, 0.0)),
        vec![ChunkEvent::Dropped {
            stamp_ns: 4 * SEC,
            reason: DropReason::OutOfOrder {
                last_kept_ns: 5 * SEC
            }
        }]
    );
    assert_eq!(
        chunker.push(view(5.0, 3.0, 0.0)),
        vec![ChunkEvent::Dropped {
            stamp_ns: 5 * SEC,
            reason: DropReason::RepeatedStamp
        }]
    );
    assert_eq!(chunker.stats().dropped, 2);
    assert_eq!(chunker.open_len(), 1);
}

#[test]
fn stale_chunks_close_and_flush_returns_the_rest() {
    let mut chunker = Chunker::new(config()).unwrap();
    assert!(chunker.flush().is_none());
    chunker.push(view(0.0, 0.0, 0.0));
    assert!(chunker.close_stale(5 * SEC).is_none());
    let stale = chunker.close_stale(11 * SEC).unwrap();
    assert_eq!(stale.reason, CloseReason::Stale);
    assert!(chunker.flush().is_none());
}

#[test]
fn never_holds_more_than_max_views() {
    let mut chunker = Chunker::new(ChunkerConfig {
        max_views: 7,
        min_translation_m: 0.0,
        min_rotation_rad: 0.0,
        max_time_span_ns: 0,
    })
    .unwrap();
    let mut total = 0;
    for k in 0..100 {
        for event in chunker.push(view(k as f64, 0.0, 0.0)) {
            if let ChunkEvent::Closed(chunk) = event {
                assert_eq!(chunk.views.len(), 7);
                total += chunk.views.len();
            }
        }
        assert!(chunker.open_len() < 7);
    }
    total += chunker.flush().map_or(0, |c| c.views.len());
    assert_eq!(total, 100);
    let stats = chunker.stats();
    assert_eq!((stats.kept, stats.chunks, stats.skipped), (100, 15, 0));
}

#[test]
fn config_from_params_and_validation() {
    let config = ChunkerConfig::from_params(&ChunkParams::default());
    assert_eq!(config.max_views, 10);
    assert!((config.min_rotation_rad - 10f64.to_radians()).abs() < 1e-15);
    assert_eq!(config.max_time_span_ns, 30 * SEC);
    assert_eq!(
        Chunker::<u32>::new(ChunkerConfig {
            max_views: 0,
            ..config
        })
        .unwrap_err(),
        ChunkerError::MaxViews { got: 0, max: 150 }
    );
    assert!(
        Chunker::<u32>::new(ChunkerConfig {
            max_views: 151,
            ..config
        })
        .is_err()
    );
    assert!(
        Chunker::<u32>::new(ChunkerConfig {
            min_translation_m: f64::NAN,
            ..config
        })
        .is_err()
    );
}

#[test]
fn views_without_odometry_are_never_skipped_for_lack_of_motion() {
    let mut c = Chunker::new(ChunkerConfig {
        max_views: 3,
        ..ChunkerConfig::default()
    })
    .unwrap();
    let still = |t: f64| View {
        motion_known: false,
        ..view(t, 0.0, 0.0)
    };
    let mut closed_chunks = 0;
    for i in 0..6 {
        let events = c.push(still(f64::from(i)));
        assert!(
            !events
                .iter()
                .any(|e| matches!(e, ChunkEvent::Skipped { .. })),
            "{events:?}"
        );
        closed_chunks += closed(&events).len();
    }
    assert_eq!(closed_chunks, 2);
    assert!(matches!(
        c.push(view(6.0, 0.0, 0.0)).as_slice(),
        [ChunkEvent::Skipped { .. }]
    ));
}
