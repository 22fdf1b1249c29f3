//! How well a wall mask read from a drawing matches the true walls (method.md §4): wall pixel
//! precision (predicted wall pixels within `tolerance_px` of a true wall pixel) and recall (true
//! wall outline pixels within `tolerance_px` of a predicted wall pixel), both on one raster.
//! A true wall's outline is its pixels with a 4-neighbour outside the wall (or on the raster's
//! edge), so a thick wall is recalled by its two faces, as a drawing's outline style draws it.

/// Precision, recall and F1 of a wall mask against the true walls.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallMaskScore {
    /// Predicted wall pixels within the tolerance of a true wall pixel, fraction (1 when none
    /// is predicted).
    pub precision: f64,
    /// True outline pixels within the tolerance of a predicted wall pixel, fraction (1 when
    /// there is no true wall).
    pub recall: f64,
    /// Harmonic mean of the two (0 when both are 0).
    pub f1: f64,
    /// Predicted wall pixels.
    pub predicted_px: usize,
    /// True outline pixels.
    pub outline_px: usize,
}

/// Scores `predicted` against `truth` (both row-major `width x height`, `true` = wall) with a
/// disc tolerance of `tolerance_px` pixels.
///
/// Returns `None` when either slice's length is not `width * height`.
pub fn score_wall_mask(
    predicted: &[bool],
    truth: &[bool],
    width: usize,
    height: usize,
    tolerance_px: usize,
) -> Option<WallMaskScore> {
    let n = width.checked_mul(height)?;
    if predicted.len() != n || truth.len() != n {
        return None;
    }
    let near_truth = dilate(truth, width, height, tolerance_px);
    let near_predicted = dilate(predicted, width, height, tolerance_px);
    let predicted_px = predicted.iter().filter(|&&p| p).count();
    let hits = predicted
        .iter()
        .zip(&near_truth)
        .filter(|&(&p, &t)| p && t)
        .count();
    let outline = outline(truth, width, height);
    let outline_px = outline.iter().filter(|&&o| o).count();
    let recalled = outline
        .iter()
        .zip(&near_predicted)
        .filter(|&(&o, &p)| o && p)
        .count();
    let precision = ratio(hits, predicted_px);
    let recall = ratio(recalled, outline_px);
    let f1 = if precision + recall > 0.0 {
        2.0 * precision * recall / (precision + recall)
    } else {
        0.0
    };
    Some(WallMaskScore {
        precision,
        recall,
        f1,
        predicted_px,
        outline_px,
    })
}

fn ratio(part: usize, whole: usize) -> f64 {
    if whole == 0 {
        1.0
    } else {
        part as f64 / whole as f64
    }
}

/// Wall pixels with a 4-neighbour that is not wall, or on the raster's border.
pub fn outline(wall: &[bool], width: usize, height: usize) -> Vec<bool> {
    let at = |r: usize, c: usize| wall.get(r * width + c).copied().unwrap_or(false);
    let mut out = vec![false; wall.len()];
    for r in 0..height {
        for c in 0..width {
            if !at(r, c) {
                continue;
            }
            let edge = r == 0
                || c == 0
                || r + 1 == height
                || c + 1 == width
                || !at(r - 1, c)
                || !at(r + 1, c)
                || !at(r, c - 1)
                || !at(r, c + 1);
            if let Some(o) = out.get_mut(r * width + c) {
                *o = edge;
            }
        }
    }
    out
}

/// Every pixel within `radius` (Euclidean, inclusive) of a set pixel.
fn dilate(mask: &[bool], width: usize, height: usize, radius: usize) -> Vec<bool> {
    let rad = radius as i64;
    let offsets: Vec<(i64, i64)> = (-rad..=rad)
        .flat_map(|dr| (-rad..=rad).map(move |dc| (dr, dc)))
        .filter(|&(dr, dc)| dr * dr + dc * dc <= rad * rad)
        .collect();
    let (w, h) = (width as i64, height as i64);
    let mut out = vec![false; mask.len()];
    for (i, _) in mask.iter().enumerate().filter(|&(_, &m)| m) {
        let (r, c) = ((i / width) as i64, (i % width) as i64);
        for &(dr, dc) in &offsets {
            let (rr, cc) = (r + dr, c + dc);
            if rr >= 0 && cc >= 0 && rr < h && cc < w {
                if let Some(o) = out.get_mut((rr * w + cc) as usize) {
                    *o = true;
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(width: usize, r0: usize, r1: usize, c0: usize, c1: usize) -> Vec<bool> {
        (0..width * width)
            .map(|i| (r0..r1).contains(&(i / width)) && (c0..c1).contains(&(i % width)))
            .collect()
    }

    #[test]
    fn the_truth_scores_one_and_nothing_scores_zero_recall() {
        let truth = square(20, 5, 10, 2, 18);
        let s = score_wall_mask(&truth, &truth, 20, 20, 2).unwrap();
        assert_eq!((s.precision, s.recall, s.f1), (1.0, 1.0, 1.0));
        let none = vec![false; 400];
        let s = score_wall_mask(&none, &truth, 20, 20, 2).unwrap();
        assert_eq!((s.precision, s.recall, s.f1), (1.0, 0.0, 0.0));
    }

    #[test]
    fn a_shift_within_the_tolerance_is_forgiven_and_beyond_it_is_not() {
        let truth = square(30, 10, 12, 3, 27);
        let near = square(30, 12, 14, 3, 27);
        let s = score_wall_mask(&near, &truth, 30, 30, 2).unwrap();
        assert!(s.precision == 1.0 && s.recall > 0.45, "{s:?}");
        let far = square(30, 20, 22, 3, 27);
        let s = score_wall_mask(&far, &truth, 30, 30, 2).unwrap();
        assert_eq!((s.precision, s.recall), (0.0, 0.0));
    }

    #[test]
    fn clutter_lowers_precision_only() {
        let truth = square(30, 10, 12, 3, 27);
        let mut with_clutter = truth.clone();
        for i in square(30, 20, 28, 5, 15)
            .iter()
            .enumerate()
            .filter(|p| *p.1)
        {
            with_clutter[i.0] = true;
        }
        let s = score_wall_mask(&with_clutter, &truth, 30, 30, 2).unwrap();
        assert_eq!(s.recall, 1.0);
        assert!((s.precision - 48.0 / 128.0).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn mismatched_sizes_are_refused() {
        assert!(score_wall_mask(&[true; 4], &[true; 5], 2, 2, 1).is_none());
    }
}
