//! Chunk statistics: how many chunks were aligned, why the others were rejected, and how
//! their scores and inlier counts are distributed (method.md §3.2 `ChunkAlignment`).

use super::distribution::median;
use super::{ChunkRow, ChunkStatistics, Distribution, ReportChunk, ViewOutcome, ViewReport};
use std::collections::BTreeMap;

/// The statistics of `chunks`, with each chunk's view errors taken from `views`.
pub(crate) fn chunk_statistics(chunks: &[ReportChunk], views: &[ViewReport]) -> ChunkStatistics {
    let mut rejection_reasons = BTreeMap::new();
    for reason in chunks.iter().filter_map(ReportChunk::rejection_reason) {
        *rejection_reasons.entry(reason).or_insert(0) += 1;
    }
    let scores = |ok: bool| -> Vec<f64> {
        chunks
            .iter()
            .filter(|c| c.is_ok() == ok)
            .map(|c| c.score)
            .collect()
    };
    let inliers_ok: Vec<f64> = chunks
        .iter()
        .filter(|c| c.is_ok())
        .map(|c| f64::from(c.num_inliers))
        .collect();
    let num_ok = chunks.iter().filter(|c| c.is_ok()).count();
    ChunkStatistics {
        num_chunks: chunks.len(),
        num_ok,
        num_rejected: chunks.len() - num_ok,
        rejection_reasons,
        num_views: chunks.iter().map(|c| u64::from(c.num_views)).sum(),
        score_ok: Distribution::of(&scores(true)),
        score_rejected: Distribution::of(&scores(false)),
        inliers_ok: Distribution::of(&inliers_ok),
        rows: chunk_rows(chunks, views),
    }
}

/// One row per chunk, with the errors of the evaluated views whose `chunk_id` is its id.
fn chunk_rows(chunks: &[ReportChunk], views: &[ViewReport]) -> Vec<ChunkRow> {
    let mut by_chunk: BTreeMap<u32, Vec<&ViewReport>> = BTreeMap::new();
    for v in views.iter().filter(|v| v.outcome == ViewOutcome::Evaluated) {
        if let Some(id) = v.chunk_id {
            by_chunk.entry(id).or_default().push(v);
        }
    }
    chunks
        .iter()
        .map(|chunk| {
            let mine = by_chunk
                .get(&chunk.chunk_id)
                .map(Vec::as_slice)
                .unwrap_or_default();
            let angular: Vec<f64> = mine.iter().filter_map(|v| v.angular_error_deg).collect();
            let positional: Vec<f64> = mine.iter().filter_map(|v| v.positional_error).collect();
            ChunkRow {
                chunk: chunk.clone(),
                num_evaluated_views: mine.len(),
                median_angular_error_deg: median(&angular),
                median_positional_error: median(&positional),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chunk(chunk_id: u32, status: &str, score: f64, num_inliers: u32) -> ReportChunk {
        ReportChunk {
            chunk_id,
            stamp_ns: i64::from(chunk_id) * 1000,
            num_views: 10,
            status: status.into(),
            score,
            num_inliers,
        }
    }

    fn view(chunk_id: u32, angular: Option<f64>) -> ViewReport {
        ViewReport {
            stamp_ns: 0,
            chunk_id: Some(chunk_id),
            outcome: ViewOutcome::Evaluated,
            posed: angular.is_some(),
            angular_error_deg: angular,
            positional_error: angular.map(|a| a / 100.0),
            position_error_m: None,
            reason: None,
        }
    }

    #[test]
    fn statuses_are_counted_by_reason() {
        let chunks = [
            chunk(0, "ok", 0.9, 40),
            chunk(1, "too few inliers: 3 < 10", 0.1, 3),
            chunk(2, "too few inliers: 5 < 10", 0.2, 5),
            chunk(3, " ok ", 0.7, 20),
            chunk(4, "", f64::NAN, 0),
        ];
        let s = chunk_statistics(&chunks, &[]);
        assert_eq!((s.num_chunks, s.num_ok, s.num_rejected), (5, 2, 3));
        assert_eq!(s.rejection_reasons.get("too few inliers"), Some(&2));
        assert_eq!(s.rejection_reasons.get("(no reason given)"), Some(&1));
        assert_eq!(s.num_views, 50);
        let ok = s.score_ok.unwrap();
        assert_eq!((ok.count, ok.min, ok.max), (2, 0.7, 0.9));
        // The NaN score is left out of the rejected distribution.
        assert_eq!(s.score_rejected.unwrap().count, 2);
        assert_eq!(s.inliers_ok.unwrap().median, 30.0);
    }

    #[test]
    fn rows_take_the_errors_of_their_views() {
        let chunks = [chunk(7, "ok", 1.0, 9), chunk(8, "no match", 0.0, 0)];
        let views = [view(7, Some(2.0)), view(7, Some(4.0)), view(7, None)];
        let s = chunk_statistics(&chunks, &views);
        assert_eq!(s.rows[0].num_evaluated_views, 3);
        assert_eq!(s.rows[0].median_angular_error_deg, Some(3.0));
        assert_eq!(s.rows[0].median_positional_error, Some(0.03));
        assert_eq!(s.rows[1].num_evaluated_views, 0);
        assert_eq!(s.rows[1].median_angular_error_deg, None);
    }
}
