//! The belief judged against the truth, chunk by chunk: where the true `map <- odom` stands
//! among the belief's places (its mass, the leader's error), independently of what was
//! published. The truth of a chunk is `map <- camera` (the bag's ground truth) times
//! `(odom <- camera)^-1` of its newest view; errors are measured at that view's position,
//! where the belief's anchor is.

use fpl_app::replay::ReplayDetail;
use fpl_core::frames::rigid::Rigid3;
use fpl_tracking::pose2::{Pose2, pose2_of};
use std::collections::HashMap;

/// A place counts as the truth within this distance at the anchor, metres, and this yaw,
/// degrees (the radius the replay reads each chunk's own evidence at the truth with).
pub use fpl_app::replay::{TRUTH_RADIUS_DEG, TRUTH_RADIUS_M};

/// One chunk's belief against the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct BeliefRecord {
    /// The chunk.
    pub chunk_id: u32,
    /// The state after it.
    pub state: String,
    /// The mass of the places within ([`TRUTH_RADIUS_M`], [`TRUTH_RADIUS_DEG`]) of the truth.
    pub truth_mass: f64,
    /// The rank (0 = leader) of the first such place, if any is among the reported places.
    pub truth_rank: Option<usize>,
    /// The leader's mass.
    pub leader_mass: f64,
    /// The leader's error at the anchor: metres, degrees.
    pub leader_error: Option<(f64, f64)>,
    /// The mass of "no place".
    pub null: f64,
    /// The runner-up place's mass and error at the anchor (metres, degrees).
    pub second: Option<(f64, f64, f64)>,
    /// The chunk's own best log-likelihood ratio near the leader.
    pub chunk_llr: Option<f64>,
    /// The chunk's own evidence at the truth and away from it (within / beyond
    /// [`TRUTH_RADIUS_M`] and [`TRUTH_RADIUS_DEG`]), where its volume was scored.
    pub evidence: Option<fpl_engine::TruthEvidence>,
}

impl BeliefRecord {
    /// Whether the leader is the truth.
    pub fn leader_right(&self) -> bool {
        self.truth_rank == Some(0)
    }
}

/// The error of `estimate` against `truth`, both `map <- odom`, at `anchor` (odom): metres,
/// degrees.
pub fn error_at(estimate: &Pose2, truth: &Pose2, anchor: &nalgebra::Vector2<f64>) -> (f64, f64) {
    let d = (estimate.apply(anchor) - truth.apply(anchor)).norm();
    (d, estimate.minus(truth).z.abs().to_degrees())
}

/// The belief records of a replay (chunks with a decision and ground truth at their newest
/// view; `scale`: metres per map unit).
pub fn belief_records(detail: &ReplayDetail, metres_per_unit: f64) -> Vec<BeliefRecord> {
    let truth: HashMap<i64, &Rigid3> = detail.ground_truth.iter().map(|(s, p)| (*s, p)).collect();
    let mut out = Vec::new();
    for d in &detail.chunk_details {
        let Some(decision) = &d.decision else {
            continue;
        };
        let (Some(stamp), Some(odom_from_camera)) =
            (d.stamps_ns.last(), d.odom_from_cameras.last())
        else {
            continue;
        };
        let Some(map_from_camera) = truth.get(stamp) else {
            continue;
        };
        let true_map_from_odom = pose2_of(&(*map_from_camera * odom_from_camera.inverse()));
        let anchor = odom_from_camera.translation.vector.xy();
        let near = |p: &Pose2| {
            let (m, deg) = error_at(p, &true_map_from_odom, &anchor);
            m * metres_per_unit <= TRUTH_RADIUS_M && deg <= TRUTH_RADIUS_DEG
        };
        let places = &decision.places;
        out.push(BeliefRecord {
            chunk_id: d.chunk_id,
            state: decision.state.as_str().to_string(),
            truth_mass: places
                .iter()
                .filter(|p| near(&p.map_from_odom))
                .fold(0.0, |sum, p| sum + p.mass),
            truth_rank: places.iter().position(|p| near(&p.map_from_odom)),
            leader_mass: decision.leader_probability(),
            leader_error: places.first().map(|p| {
                let (m, deg) = error_at(&p.map_from_odom, &true_map_from_odom, &anchor);
                (m * metres_per_unit, deg)
            }),
            null: decision.null,
            second: places.get(1).map(|p| {
                let (m, deg) = error_at(&p.map_from_odom, &true_map_from_odom, &anchor);
                (p.mass, m * metres_per_unit, deg)
            }),
            chunk_llr: decision.chunk_llr_at_leader,
            evidence: d.truth_evidence,
        });
    }
    out
}

/// The belief's numbers over a run: the share of chunks whose leader is the truth, the median
/// mass on the truth, and the same over the chunks after the first third.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefSummary {
    /// Chunks judged.
    pub chunks: usize,
    /// Share of chunks whose leader is the truth.
    pub leader_right: f64,
    /// Median mass on the truth.
    pub truth_mass_median: f64,
    /// Share of chunks after the first third whose leader is the truth.
    pub late_leader_right: Option<f64>,
    /// The final null mass.
    pub final_null: f64,
    /// Share of the chunks whose volume scored the truth where the chunk's own evidence is
    /// strictly higher at the truth than anywhere beyond it (`None`: no such chunk).
    pub evidence_points_at_truth: Option<f64>,
    /// Median over those chunks of the evidence at the truth less the best beyond it, nats.
    pub evidence_margin_median: Option<f64>,
}

/// The summary of `records` (`None` when empty).
pub fn summarize(records: &[BeliefRecord]) -> Option<BeliefSummary> {
    let n = records.len();
    if n == 0 {
        return None;
    }
    let share = |r: &[BeliefRecord]| {
        (!r.is_empty())
            .then(|| r.iter().filter(|b| b.leader_right()).count() as f64 / r.len() as f64)
    };
    let masses: Vec<f64> = records.iter().map(|r| r.truth_mass).collect();
    let margins: Vec<f64> = records
        .iter()
        .filter_map(|r| {
            let e = r.evidence?;
            Some(f64::from(e.at_truth?) - f64::from(e.elsewhere.unwrap_or(f32::NEG_INFINITY)))
        })
        .collect();
    let pointing = margins.iter().filter(|&&m| m > 0.0).count();
    Some(BeliefSummary {
        chunks: n,
        leader_right: share(records).unwrap_or(0.0),
        truth_mass_median: median(masses).unwrap_or(0.0),
        late_leader_right: share(&records[n / 3..]),
        final_null: records.last().map_or(0.0, |r| r.null),
        evidence_points_at_truth: (!margins.is_empty())
            .then(|| pointing as f64 / margins.len() as f64),
        evidence_margin_median: median(margins.into_iter().filter(|m| m.is_finite()).collect()),
    })
}

/// The median of `values` (`None` when empty), as numpy's.
fn median(values: Vec<f64>) -> Option<f64> {
    fpl_core::stats::percentile(&values, 50.0).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn the_error_is_measured_at_the_anchor() {
        let truth = Pose2::new(1.0, 2.0, 0.0);
        // A yaw error of 0.1 rad about the origin moves a point 10 m away by ~1 m.
        let est = Pose2::new(1.0, 2.0, 0.1);
        let (m, deg) = error_at(&est, &truth, &Vector2::new(10.0, 0.0));
        assert!((m - 2.0 * 10.0 * (0.05f64).sin()).abs() < 1e-9, "{m}");
        assert!((deg - 0.1f64.to_degrees()).abs() < 1e-9);
        let (m0, _) = error_at(&est, &truth, &Vector2::zeros());
        assert!(m0 < 1e-12);
    }

    fn record(rank: Option<usize>, mass: f64) -> BeliefRecord {
        BeliefRecord {
            chunk_id: 0,
            state: "NOT_LOCALIZED".into(),
            truth_mass: mass,
            truth_rank: rank,
            leader_mass: 0.5,
            leader_error: None,
            null: 0.1,
            second: None,
            chunk_llr: None,
            evidence: None,
        }
    }

    #[test]
    fn the_summary_counts_right_leaders_and_takes_the_median_mass() {
        let r = [
            record(None, 0.0),
            record(Some(1), 0.2),
            record(Some(0), 0.9),
            record(Some(0), 0.99),
        ];
        let s = summarize(&r).unwrap();
        assert_eq!(s.chunks, 4);
        assert!((s.leader_right - 0.5).abs() < 1e-12);
        assert!((s.truth_mass_median - 0.55).abs() < 1e-12);
        // After the first third (4 / 3 = 1 chunk): 2 of 3.
        assert!((s.late_leader_right.unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert!(summarize(&[]).is_none());
        assert_eq!(s.evidence_points_at_truth, None);
    }

    #[test]
    fn the_evidence_summary_reads_only_chunks_that_scored_the_truth() {
        let with = |at_truth: Option<f32>, elsewhere: Option<f32>| BeliefRecord {
            evidence: Some(fpl_engine::TruthEvidence {
                at_truth,
                elsewhere,
            }),
            ..record(Some(0), 0.5)
        };
        let r = [
            with(Some(8.0), Some(7.0)), // +1
            with(Some(8.5), Some(8.5)), // a tie says nothing
            with(Some(3.0), Some(5.0)), // -2
            with(None, Some(6.0)),      // the truth was not scored
            with(Some(4.0), None),      // nothing else was: it points at the truth
            record(None, 0.0),
        ];
        let s = summarize(&r).unwrap();
        assert!((s.evidence_points_at_truth.unwrap() - 0.5).abs() < 1e-12);
        // Margins +1, 0, -2 (the infinite one left out of the median).
        assert!((s.evidence_margin_median.unwrap() - 0.0).abs() < 1e-12);
    }
}
