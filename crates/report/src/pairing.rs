//! Pairing ground-truth poses with published poses by stamp.
//!
//! method.md §3.1: the ground truth is one `PoseStamped` per image stamp, and method.md §3.2 stamps every
//! published view pose with its image stamp, so the two normally agree exactly; a tolerance
//! absorbs recorders that re-stamp. The pairing is one-to-one and deterministic: candidate
//! pairs within the tolerance are taken in order of increasing stamp gap (ties by truth, then
//! estimate order), each truth and each estimate used at most once.

use super::ReportView;
use fpl_core::frames::Rigid3;

/// How many estimates on each side of a truth stamp are considered for it. One per side
/// suffices for distinct stamps; two let a truth fall back to its second neighbour when a
/// nearer truth took the first, while keeping the work linear in the input size.
const CANDIDATES_PER_SIDE: usize = 2;

/// A candidate pair: stamp gap, truth index, estimate index (indices into the sorted lists).
type Candidate = (u64, usize, usize);

/// Pairs each true pose with at most one estimate whose stamp is within `tolerance_ns`.
///
/// Returns one view per truth (its stamp is the truth's; `estimate_map_from_camera` is `None`
/// when no estimate matched) and one view per unmatched estimate (with `truth_map_from_camera`
/// `None`), sorted by stamp. `chunk_id` is left `None` for the caller to fill in.
pub fn pair_by_stamp(
    truth: &[(i64, Rigid3)],
    estimates: &[(i64, Rigid3)],
    tolerance_ns: u64,
) -> Vec<ReportView> {
    let truth = sorted_by_stamp(truth);
    let estimates = sorted_by_stamp(estimates);
    let mut candidates = candidates(&truth, &estimates, tolerance_ns);
    candidates.sort_unstable();
    let mut truth_match: Vec<Option<usize>> = vec![None; truth.len()];
    let mut estimate_used = vec![false; estimates.len()];
    for (_, t, e) in candidates {
        if let (Some(slot), Some(used)) = (truth_match.get_mut(t), estimate_used.get_mut(e)) {
            if slot.is_none() && !*used {
                *slot = Some(e);
                *used = true;
            }
        }
    }
    let mut views: Vec<ReportView> = truth
        .iter()
        .zip(&truth_match)
        .map(|((stamp_ns, pose), matched)| ReportView {
            stamp_ns: *stamp_ns,
            chunk_id: None,
            truth_map_from_camera: Some(*pose),
            estimate_map_from_camera: matched.and_then(|e| estimates.get(e)).map(|(_, p)| *p),
        })
        .collect();
    let unmatched = estimates
        .iter()
        .zip(&estimate_used)
        .filter(|(_, used)| !**used)
        .map(|((stamp_ns, pose), _)| ReportView {
            stamp_ns: *stamp_ns,
            chunk_id: None,
            truth_map_from_camera: None,
            estimate_map_from_camera: Some(*pose),
        });
    views.extend(unmatched);
    views.sort_by_key(|v| v.stamp_ns);
    views
}

/// The poses in stamp order (stable: equal stamps keep their input order).
fn sorted_by_stamp(poses: &[(i64, Rigid3)]) -> Vec<(i64, Rigid3)> {
    let mut sorted = poses.to_vec();
    sorted.sort_by_key(|(stamp, _)| *stamp);
    sorted
}

/// For each truth, the nearest [`CANDIDATES_PER_SIDE`] estimates on each side within the
/// tolerance.
fn candidates(
    truth: &[(i64, Rigid3)],
    estimates: &[(i64, Rigid3)],
    tolerance_ns: u64,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    for (t, (stamp, _)) in truth.iter().enumerate() {
        let split = estimates.partition_point(|(s, _)| s < stamp);
        let below = (0..split).rev().take(CANDIDATES_PER_SIDE);
        let above = (split..estimates.len()).take(CANDIDATES_PER_SIDE);
        for e in below.chain(above) {
            if let Some((s, _)) = estimates.get(e) {
                let gap = stamp.abs_diff(*s);
                if gap <= tolerance_ns {
                    out.push((gap, t, e));
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn pose(x: f64) -> Rigid3 {
        Rigid3::new(Vector3::new(x, 0.0, 0.0), Vector3::zeros())
    }

    fn x_of(p: &Option<Rigid3>) -> Option<f64> {
        p.map(|p| p.translation.vector.x)
    }

    #[test]
    fn exact_and_near_stamps_pair_and_far_ones_do_not() {
        let truth = [(100, pose(1.0)), (200, pose(2.0)), (300, pose(3.0))];
        let estimates = [(305, pose(30.0)), (100, pose(10.0)), (260, pose(26.0))];
        let views = pair_by_stamp(&truth, &estimates, 10);
        let stamps: Vec<i64> = views.iter().map(|v| v.stamp_ns).collect();
        assert_eq!(stamps, vec![100, 200, 260, 300]);
        assert_eq!(x_of(&views[0].estimate_map_from_camera), Some(10.0));
        assert_eq!(x_of(&views[1].estimate_map_from_camera), None);
        // 260 is 40 ns from the nearest truth: unmatched, kept as a view without truth.
        assert_eq!(x_of(&views[2].truth_map_from_camera), None);
        assert_eq!(x_of(&views[2].estimate_map_from_camera), Some(26.0));
        assert_eq!(x_of(&views[3].truth_map_from_camera), Some(3.0));
        assert_eq!(x_of(&views[3].estimate_map_from_camera), Some(30.0));
    }

    #[test]
    fn each_estimate_is_used_once_and_the_nearer_truth_wins() {
        // Both truths are within 50 ns of the one estimate at 140: 150 is nearer.
        let truth = [(100, pose(1.0)), (150, pose(1.5))];
        let estimates = [(140, pose(14.0))];
        let views = pair_by_stamp(&truth, &estimates, 50);
        assert_eq!(views.len(), 2);
        assert_eq!(x_of(&views[0].estimate_map_from_camera), None);
        assert_eq!(x_of(&views[1].estimate_map_from_camera), Some(14.0));
    }

    #[test]
    fn second_neighbour_is_a_fallback() {
        // Truth 100 and 101 both prefer estimate 101; 100 then takes 99.
        let truth = [(100, pose(1.0)), (101, pose(2.0))];
        let estimates = [(99, pose(9.9)), (101, pose(10.1))];
        let views = pair_by_stamp(&truth, &estimates, 5);
        let matched: Vec<_> = views
            .iter()
            .map(|v| x_of(&v.estimate_map_from_camera))
            .collect();
        assert_eq!(matched, vec![Some(9.9), Some(10.1)]);
    }

    #[test]
    fn extreme_stamps_do_not_overflow_and_empty_inputs_work() {
        let truth = [(i64::MIN, pose(0.0))];
        let estimates = [(i64::MAX, pose(1.0))];
        let views = pair_by_stamp(&truth, &estimates, u64::MAX);
        assert_eq!(views.len(), 1);
        assert!(views[0].estimate_map_from_camera.is_some());
        assert!(pair_by_stamp(&[], &[], 0).is_empty());
        assert_eq!(pair_by_stamp(&truth, &[], 0).len(), 1);
    }
}
