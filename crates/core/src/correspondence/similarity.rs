//! Soft matching of query descriptors against floorplan patches (SceneAligner Sec. 3.3;
//! method.md §1.5).
//!
//! With unit descriptors `d_i` (queries) and `f_p` (floorplan patches), `S = D F^T` holds
//! cosine similarities; `prob = softmax(S / T)` per query (T = 0.02, shifted by the row maximum
//! for stability); the confidence is the largest probability (`1 / sum_p exp((S_ip - max) / T)`),
//! the nearest patch is the row argmax, and the soft-argmax target is `prob @ centres` with
//! patch centres `((col + 0.5) / cols, (row + 0.5) / rows)`. A query is a mutual nearest
//! neighbour when the query most similar to its nearest patch (the column argmax of S) is
//! itself. Ties go to the lowest index, as numpy's and PyTorch's argmax.
//!
//! Cost: the product is `N x C x P` multiply-adds (10,000 x 768 x 1,024 = 7.9 G), done by
//! nalgebra's `matrixmultiply` GEMM in f32, with S laid out query-major so each query's
//! softmax runs over one contiguous row of 1,024 values. S (N x P f32, 41 MB at the sizes of method.md §1.5) is
//! the only large buffer; the softmax is evaluated in place.

use super::CorrespondenceError;
use super::feature_map::FeatureMap;
use super::grid_sample::Descriptors;
use super::params::MatchingParams;
use nalgebra::{DMatrix, DMatrixView, Dyn, Point2};

/// Per-query results of soft matching.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftMatches {
    /// Largest softmax probability of each query.
    pub confidence: Vec<f32>,
    /// Index (`row * cols + col`) of each query's most similar patch.
    pub best_patch: Vec<usize>,
    /// Soft-argmax target in units of the floorplan side, (0, 1) x (0, 1).
    pub target_unit: Vec<Point2<f64>>,
    /// Whether each query is its nearest patch's most similar query.
    pub mutual: Vec<bool>,
}

/// Matches unit query descriptors against unit floorplan patch features.
///
/// `floorplan` must be L2-normalised already ([`FeatureMap::l2_normalized`]).
pub fn soft_match(
    queries: &Descriptors,
    floorplan: &FeatureMap,
    params: &MatchingParams,
) -> Result<SoftMatches, CorrespondenceError> {
    params.validate()?;
    floorplan.validate()?;
    if queries.channels != floorplan.channels {
        return Err(CorrespondenceError::ChannelMismatch {
            density: queries.channels,
            floorplan: floorplan.channels,
        });
    }
    if queries.count == 0 || queries.data.len() != queries.count * queries.channels {
        return Err(CorrespondenceError::NoQueries);
    }
    let mut similarity = similarity_rows(queries, floorplan);
    let patches = floorplan.len();
    let best_query = column_argmax(&similarity, patches);
    let centres = patch_centres(floorplan);
    let mut out = SoftMatches {
        confidence: Vec::with_capacity(queries.count),
        best_patch: Vec::with_capacity(queries.count),
        target_unit: Vec::with_capacity(queries.count),
        mutual: Vec::with_capacity(queries.count),
    };
    for (i, row) in similarity.chunks_exact_mut(patches).enumerate() {
        let (best, confidence, target) = softmax_row(row, params.temperature, &centres);
        out.confidence.push(confidence);
        out.best_patch.push(best);
        out.target_unit.push(target);
        out.mutual.push(best_query.get(best) == Some(&i));
    }
    Ok(out)
}

/// `S = D F^T`, query-major (`count x patches`, row-major), by one GEMM.
fn similarity_rows(queries: &Descriptors, floorplan: &FeatureMap) -> Vec<f32> {
    let (n, c, p) = (queries.count, queries.channels, floorplan.len());
    // D^T is C x N column-major without a copy (column i = descriptor i). F (P x C) is copied
    // once into column-major order (0.8 M values at the sizes of method.md §1.5, negligible next to the GEMM).
    let d_t = DMatrixView::from_slice_generic(&queries.data, Dyn(c), Dyn(n));
    let f = DMatrix::from_row_slice(p, c, &floorplan.data);
    // F D^T is P x N column-major, i.e. S row-major N x P.
    (f * d_t).data.into()
}

/// For each patch, the first query with the largest similarity.
fn column_argmax(similarity: &[f32], patches: usize) -> Vec<usize> {
    let mut best = vec![f32::NEG_INFINITY; patches];
    let mut arg = vec![0usize; patches];
    for (i, row) in similarity.chunks_exact(patches).enumerate() {
        for ((b, a), &s) in best.iter_mut().zip(arg.iter_mut()).zip(row) {
            if s > *b {
                *b = s;
                *a = i;
            }
        }
    }
    arg
}

/// Patch centres in units of the image side, row-major.
fn patch_centres(map: &FeatureMap) -> Vec<Point2<f64>> {
    let (rows, cols) = (map.rows as f64, map.cols as f64);
    (0..map.rows)
        .flat_map(|r| {
            (0..map.cols)
                .map(move |c| Point2::new((c as f64 + 0.5) / cols, (r as f64 + 0.5) / rows))
        })
        .collect()
}

/// Turns a similarity row into probabilities in place; returns the argmax, the largest
/// probability and the soft-argmax of the centres.
fn softmax_row(
    row: &mut [f32],
    temperature: f32,
    centres: &[Point2<f64>],
) -> (usize, f32, Point2<f64>) {
    let (mut best, mut max) = (0usize, f32::NEG_INFINITY);
    for (p, &s) in row.iter().enumerate() {
        if s > max {
            (best, max) = (p, s);
        }
    }
    let inv_t = 1.0 / temperature;
    let mut sum = 0.0f64;
    for s in row.iter_mut() {
        *s = ((*s - max) * inv_t).exp();
        sum += f64::from(*s);
    }
    let inv_sum = 1.0 / sum;
    let (mut x, mut y) = (0.0f64, 0.0f64);
    for (s, c) in row.iter_mut().zip(centres) {
        let prob = f64::from(*s) * inv_sum;
        *s = prob as f32;
        x += prob * c.x;
        y += prob * c.y;
    }
    (best, inv_sum as f32, Point2::new(x, y))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_map(
        rows: usize,
        cols: usize,
        channels: usize,
        f: impl Fn(usize, usize) -> f32,
    ) -> FeatureMap {
        let data = (0..rows * cols * channels)
            .map(|i| f(i / channels, i % channels))
            .collect();
        FeatureMap::new(rows, cols, channels, data)
            .unwrap()
            .l2_normalized()
    }

    fn descriptors(rows: &[Vec<f32>]) -> Descriptors {
        let channels = rows[0].len();
        Descriptors {
            count: rows.len(),
            channels,
            data: rows.concat(),
        }
    }

    #[test]
    fn similarity_matches_naive_dot_products() {
        // 7 x 9 patches, 11 channels, 8 queries: above nalgebra's GEMM threshold.
        let plan = unit_map(7, 9, 11, |p, c| ((p * 31 + c * 17) % 13) as f32 - 6.0);
        let q: Vec<Vec<f32>> = (0..8)
            .map(|i| {
                (0..11)
                    .map(|c| ((i * 7 + c * 5) % 11) as f32 - 5.0)
                    .collect()
            })
            .collect();
        let d = descriptors(&q);
        let s = similarity_rows(&d, &plan);
        for i in 0..8 {
            for p in 0..63 {
                let want: f32 = q[i]
                    .iter()
                    .zip(plan.cell(p / 9, p % 9).unwrap())
                    .map(|(a, b)| a * b)
                    .sum();
                assert!((s[i * 63 + p] - want).abs() < 1e-4, "({i}, {p})");
            }
        }
    }

    #[test]
    fn softmax_is_stable_and_sums_to_one() {
        let centres = [Point2::new(0.25, 0.5), Point2::new(0.75, 0.5)];
        let mut row = [1.0f32, 1.0];
        let (best, conf, target) = softmax_row(&mut row, 0.02, &centres);
        assert_eq!(best, 0); // tie: first index
        assert!((conf - 0.5).abs() < 1e-6 && (target.x - 0.5).abs() < 1e-9);
        // A difference of 0.2 at T = 0.02 is a factor e^10; huge values do not overflow.
        let mut row = [0.8f32, 1.0];
        let (best, conf, target) = softmax_row(&mut row, 0.02, &centres);
        let want = 1.0 / (1.0 + (-10.0f64).exp());
        assert_eq!(best, 1);
        assert!((f64::from(conf) - want).abs() < 1e-6);
        assert!((target.x - (0.25 * (1.0 - want) + 0.75 * want)).abs() < 1e-6);
        assert!((row[0] + row[1] - 1.0).abs() < 1e-6);
        let mut row = [1e30f32, -1e30];
        let (_, conf, _) = softmax_row(&mut row, 0.02, &centres);
        assert_eq!(conf, 1.0);
    }

    #[test]
    fn mutual_flags_follow_column_argmax() {
        // Two patches (axes), three queries: q0 and q1 both prefer patch 0, q1 more strongly.
        let plan = FeatureMap::new(1, 2, 2, vec![1.0, 0.0, 0.0, 1.0]).unwrap();
        let d = descriptors(&[vec![0.8, 0.6], vec![1.0, 0.0], vec![0.0, 1.0]]);
        let m = soft_match(&d, &plan, &MatchingParams::default()).unwrap();
        assert_eq!(m.best_patch, vec![0, 0, 1]);
        assert_eq!(m.mutual, vec![false, true, true]);
        assert!(m.confidence[1] > m.confidence[0]);
        assert!(
            (m.target_unit[2].x - 0.75).abs() < 1e-6 && (m.target_unit[2].y - 0.5).abs() < 1e-9
        );
    }

    #[test]
    fn mismatched_inputs_are_errors() {
        let plan = FeatureMap::new(1, 2, 2, vec![1.0, 0.0, 0.0, 1.0]).unwrap();
        let d = descriptors(&[vec![1.0, 0.0, 0.0]]);
        assert_eq!(
            soft_match(&d, &plan, &MatchingParams::default()),
            Err(CorrespondenceError::ChannelMismatch {
                density: 3,
                floorplan: 2
            })
        );
        let empty = Descriptors {
            count: 0,
            channels: 2,
            data: vec![],
        };
        assert_eq!(
            soft_match(&empty, &plan, &MatchingParams::default()),
            Err(CorrespondenceError::NoQueries)
        );
    }
}
