use super::*;
use crate::evidence::LlrVolume;
use std::f64::consts::FRAC_PI_2;

/// A 20 m x 16 m drawing at 0.05 m / px, cells of 0.2 m (4 px), 36 yaw bins; v points down.
fn belief() -> Belief {
    let grid = BeliefGrid::new(400, 320, 4.0, 36).unwrap();
    let rates = BeliefRates {
        drift_m_per_m: 0.05,
        drift_rad_per_rad: 0.05,
        drift_rad_per_m: 0.01,
        kidnap_per_m: 0.01,
        null_per_m: 0.002,
        null_prior: 0.2,
    };
    let px_from_map = Matrix2::new(20.0, 0.0, 0.0, -20.0);
    Belief::new(grid, rates, Vector2::zeros(), px_from_map).unwrap()
}

/// Evidence that cell `(i, j)` of bin `k` (and its 8 neighbours) is right with `peak`, and
/// every other cell slightly wrong.
fn evidence(b: &Belief, k: usize, i: usize, j: usize, peak: f32) -> LlrVolume {
    evidence_over(b, k, i, j, peak, -0.5)
}

/// The same with every other cell at `rest`.
fn evidence_over(b: &Belief, k: usize, i: usize, j: usize, peak: f32, rest: f32) -> LlrVolume {
    let g = b.grid();
    let mut llr = vec![rest; g.len()];
    for dj in -1i64..=1 {
        for di in -1i64..=1 {
            let (ii, jj) = ((i as i64 + di) as usize, (j as i64 + dj) as usize);
            llr[g.index(k, ii, jj)] = peak;
        }
    }
    LlrVolume {
        width: g.width,
        height: g.height,
        yaw_bins: g.yaw_bins,
        llr,
    }
}

#[test]
fn starts_uniform_and_sums_to_one() {
    let b = belief();
    assert!(
        b.top_view().iter().all(|&v| v == 255),
        "uniform: every cell at the maximum"
    );
    let total: f64 = b.probabilities().iter().map(|&v| f64::from(v)).sum::<f64>() + b.null();
    assert!((total - 1.0).abs() < 1e-4, "{total}");
    assert!((b.null() - 0.2).abs() < 1e-12);
}

#[test]
fn consistent_evidence_makes_one_mode_that_follows_the_robot() {
    let mut b = belief();
    // map <- odom: yaw of bin 9 (90 deg), the anchor starts at cell (50, 40).
    let (k, i0, j0) = (9, 50usize, 40usize);
    let yaw = b.grid().yaw_of(k);
    assert!((yaw - FRAC_PI_2).abs() < 1e-12);
    b.update(&evidence(&b, k, i0, j0, 8.0), 0.0).unwrap();
    // The robot drives 2 m along odom x: the map direction 90 deg (up), i.e. -v: 40 px = 10 cells.
    b.predict(&Motion {
        anchor_odom: Vector2::new(2.0, 0.0),
        travelled_m: 2.0,
        turned_rad: 0.0,
    })
    .unwrap();
    b.update(&evidence(&b, k, i0, j0 - 10, 8.0), 0.0).unwrap();
    let m = b.modes(5.0, 1, 3);
    // Given some place is right, it is this one (the null is the caller's business).
    assert!(
        m[0].mass / (1.0 - b.null()) > 0.99,
        "{m:?} null {}",
        b.null()
    );
    assert!(
        (m[0].i - i0 as f64).abs() < 0.5 && (m[0].j - (j0 - 10) as f64).abs() < 0.5,
        "{m:?}"
    );
    assert!((m[0].yaw - yaw).abs() < 0.1, "{m:?}");
    let top = b.top_view();
    let g = b.grid();
    assert_eq!(top[(j0 - 10) * g.width + i0], 255);
    assert!(top[0] < 10, "{}", top[0]);
}

#[test]
fn the_null_moves_by_the_given_ratio_and_a_carried_robot_is_found_again() {
    // The places' Bayes update leaves the null alone; the caller's ratio moves its odds.
    let mut b = belief();
    let g = *b.grid();
    let nowhere = LlrVolume {
        width: g.width,
        height: g.height,
        yaw_bins: g.yaw_bins,
        llr: vec![-2.0; g.len()],
    };
    b.update(&nowhere, 0.0).unwrap();
    assert!((b.null() - 0.2).abs() < 1e-6, "null {}", b.null());
    b.update(&nowhere, 4f64.ln()).unwrap();
    // Odds 0.25 -> 1.
    assert!((b.null() - 0.5).abs() < 1e-6, "null {}", b.null());
    assert!(b.update(&nowhere, f64::NAN).is_err());

    // Chunks whose best fits land somewhere else each time never make a place.
    let mut b = belief();
    for step in 0..8usize {
        b.update(
            &evidence(&b, step % 36, 10 + 10 * step, 20 + 7 * step, 5.0),
            0.0,
        )
        .unwrap();
        assert!(b.modes(5.0, 1, 1)[0].mass < 0.5, "step {step}");
    }

    // Localized at A, then carried to B: B's evidence wins within a few chunks.
    let mut b = belief();
    for _ in 0..3 {
        b.update(&evidence(&b, 4, 30, 30, 5.0), 0.0).unwrap();
    }
    let held = b.modes(5.0, 1, 1)[0].mass / (1.0 - b.null());
    assert!(held > 0.99, "{held} null {}", b.null());
    let mut chunks = 0;
    for step in 1..=6 {
        b.predict(&Motion {
            anchor_odom: Vector2::zeros(),
            travelled_m: 3.0,
            turned_rad: 0.5,
        })
        .unwrap();
        // The chunks after the carry contradict the old place: they fit walls elsewhere.
        b.update(&evidence_over(&b, 20, 80, 60, 6.0, -1.0), 0.0)
            .unwrap();
        chunks = step;
        let m = b.modes(5.0, 1, 1);
        if (m[0].i - 80.0).abs() < 2.0 && m[0].mass / (1.0 - b.null()) > 0.9 {
            break;
        }
    }
    assert!(chunks <= 3, "found again after {chunks} chunks");
}

#[test]
fn a_prior_localizes_and_bad_inputs_are_refused() {
    let mut b = belief();
    b.apply_prior(|_| Vector2::new(20.0, 30.0), 1.0, 2.0, 0.1, 0.9)
        .unwrap();
    let m = b.modes(6.0, 2, 2);
    assert!(m[0].mass > 0.85, "{m:?}");
    assert!(
        (m[0].i - 20.0).abs() < 0.5 && (m[0].yaw - 1.0).abs() < 0.1,
        "{m:?}"
    );
    assert!(
        b.apply_prior(|_| Vector2::new(f64::NAN, 0.0), 0.0, 1.0, 0.1, 0.5)
            .is_err()
    );
    assert!(
        b.predict(&Motion {
            anchor_odom: Vector2::new(f64::INFINITY, 0.0),
            travelled_m: 0.0,
            turned_rad: 0.0
        })
        .is_err()
    );
    let g = *b.grid();
    let wrong = LlrVolume {
        width: g.width + 1,
        height: g.height,
        yaw_bins: g.yaw_bins,
        llr: vec![],
    };
    assert!(matches!(
        b.update(&wrong, 0.0),
        Err(BeliefError::GridMismatch { .. })
    ));
    let huge = BeliefGrid::new(100_000, 100_000, 1.0, 72).unwrap();
    assert!(matches!(
        Belief::new(huge, b.rates, Vector2::zeros(), Matrix2::identity()),
        Err(BeliefError::TooLarge { .. })
    ));
}
