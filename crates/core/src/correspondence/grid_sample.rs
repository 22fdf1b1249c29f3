//! Bilinear sampling of a feature map at normalised coordinates, with the semantics of
//! PyTorch's `F.grid_sample(mode='bilinear', padding_mode='zeros', align_corners=False)`
//! (method.md §1.5), and L2 normalisation as `F.normalize(p=2, eps=1e-12)`.
//!
//! A normalised coordinate `x` in [-1, 1] spans the *edges* of the map: pixel coordinate
//! `ix = ((x + 1) * W - 1) / 2`, so `x = -1` is the left edge of cell 0 and `x = 1` the right
//! edge of cell `W - 1`. The four taps around `(ix, iy)` are weighted bilinearly; taps outside
//! the map read 0 (their weight is lost, not renormalised).

use super::feature_map::FeatureMap;
use nalgebra::Point2;

/// `F.normalize`'s epsilon: a vector is divided by `max(|v|, 1e-12)`.
const NORMALIZE_EPS: f32 = 1e-12;

/// Descriptors sampled at query points: `count x channels`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptors {
    /// Number of descriptors (query points).
    pub count: usize,
    /// Channels per descriptor.
    pub channels: usize,
    /// `count * channels` values, one descriptor per row.
    pub data: Vec<f32>,
}

impl Descriptors {
    /// The descriptor of query `i`.
    pub fn row(&self, i: usize) -> Option<&[f32]> {
        self.data.get(i * self.channels..(i + 1) * self.channels)
    }
}

/// Scales `v` to unit L2 norm in place, dividing by `max(|v|, 1e-12)` (a zero vector stays 0).
pub fn l2_normalize(v: &mut [f32]) {
    let norm = v.iter().map(|x| f64::from(*x).powi(2)).sum::<f64>().sqrt() as f32;
    let inv = 1.0 / norm.max(NORMALIZE_EPS);
    v.iter_mut().for_each(|x| *x *= inv);
}

/// Samples `map` bilinearly at the normalised point `(x, y)` (x along columns, y along rows)
/// into `out` (`map.channels` values; a shorter `out` receives a prefix).
pub fn grid_sample_bilinear(map: &FeatureMap, point: &Point2<f64>, out: &mut [f32]) {
    out.iter_mut().for_each(|v| *v = 0.0);
    let ix = ((point.x + 1.0) * map.cols as f64 - 1.0) / 2.0;
    let iy = ((point.y + 1.0) * map.rows as f64 - 1.0) / 2.0;
    if !(ix.is_finite() && iy.is_finite()) {
        return;
    }
    let (x0, y0) = (ix.floor(), iy.floor());
    let (fx, fy) = (ix - x0, iy - y0);
    let taps = [
        (y0, x0, (1.0 - fy) * (1.0 - fx)),
        (y0, x0 + 1.0, (1.0 - fy) * fx),
        (y0 + 1.0, x0, fy * (1.0 - fx)),
        (y0 + 1.0, x0 + 1.0, fy * fx),
    ];
    for (row, col, weight) in taps {
        if row < 0.0 || col < 0.0 || weight == 0.0 {
            continue;
        }
        if let Some(cell) = map.cell(row as usize, col as usize) {
            let w = weight as f32;
            out.iter_mut().zip(cell).for_each(|(o, c)| *o += w * c);
        }
    }
}

/// Samples `map` at every point and L2-normalises each descriptor.
pub fn sample_descriptors(map: &FeatureMap, points: &[Point2<f64>]) -> Descriptors {
    let channels = map.channels;
    let mut data = vec![0.0f32; points.len() * channels];
    for (out, p) in data.chunks_exact_mut(channels.max(1)).zip(points) {
        grid_sample_bilinear(map, p, out);
        l2_normalize(out);
    }
    Descriptors {
        count: points.len(),
        channels,
        data,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// A 2-channel map whose channel 0 is `a * col + b * row + c` at cell centres (cell
    /// coordinates, not normalised) and channel 1 is the constant 1.
    fn linear_map(rows: usize, cols: usize, a: f32, b: f32, c: f32) -> FeatureMap {
        let mut data = Vec::new();
        for r in 0..rows {
            for col in 0..cols {
                data.extend([a * col as f32 + b * r as f32 + c, 1.0]);
            }
        }
        FeatureMap::new(rows, cols, 2, data).unwrap()
    }

    fn sample(map: &FeatureMap, x: f64, y: f64) -> Vec<f32> {
        let mut out = vec![0.0; map.channels];
        grid_sample_bilinear(map, &Point2::new(x, y), &mut out);
        out
    }

    proptest! {
        #[test]
        fn linear_field_is_reproduced_inside(
            a in -3.0f32..3.0, b in -3.0f32..3.0, c in -5.0f32..5.0,
            u in 0.0f64..1.0, v in 0.0f64..1.0,
        ) {
            let (rows, cols) = (5usize, 7usize);
            let map = linear_map(rows, cols, a, b, c);
            // Inside the hull of cell centres: ix in [0, cols - 1], iy in [0, rows - 1].
            let ix = u * (cols - 1) as f64;
            let iy = v * (rows - 1) as f64;
            let x = (2.0 * ix + 1.0) / cols as f64 - 1.0;
            let y = (2.0 * iy + 1.0) / rows as f64 - 1.0;
            let got = sample(&map, x, y);
            let want = a as f64 * ix + b as f64 * iy + c as f64;
            prop_assert!((f64::from(got[0]) - want).abs() < 1e-4, "{} vs {}", got[0], want);
            prop_assert!((got[1] - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn cell_centres_read_the_cell() {
        let map = linear_map(4, 4, 1.0, 10.0, 0.0);
        // Centre of cell (row 2, col 1): x = 2 * 1.5 / 4 - 1, y = 2 * 2.5 / 4 - 1.
        let got = sample(&map, 2.0 * 1.5 / 4.0 - 1.0, 2.0 * 2.5 / 4.0 - 1.0);
        assert!((got[0] - 21.0).abs() < 1e-6);
    }

    #[test]
    fn taps_outside_read_zero_padding() {
        let map = linear_map(4, 4, 0.0, 0.0, 2.0); // channel 0 = 2, channel 1 = 1 everywhere
        // x = -1 is the left edge: ix = -0.5, half the weight falls on column -1.
        let got = sample(&map, -1.0, 2.0 * 1.5 / 4.0 - 1.0);
        assert!((got[0] - 1.0).abs() < 1e-6 && (got[1] - 0.5).abs() < 1e-6);
        // The top-left corner keeps a quarter.
        let got = sample(&map, -1.0, -1.0);
        assert!((got[1] - 0.25).abs() < 1e-6);
        // x = 1 (right edge) likewise; far outside is all padding.
        assert!((sample(&map, 1.0, 0.0)[1] - 0.5).abs() < 1e-6);
        assert_eq!(sample(&map, 3.0, 0.0), vec![0.0, 0.0]);
        assert_eq!(sample(&map, 0.0, -2.0), vec![0.0, 0.0]);
        assert_eq!(sample(&map, f64::NAN, 0.0), vec![0.0, 0.0]);
        // Between the outer centre and the edge: ix = 3.25 keeps 0.75 of column 3.
        let x = (2.0 * 3.25 + 1.0) / 4.0 - 1.0;
        assert!((sample(&map, x, 0.0)[1] - 0.75).abs() < 1e-6);
    }

    #[test]
    fn descriptors_are_unit_length() {
        let map = linear_map(3, 3, 1.0, 2.0, 0.5);
        let pts = [
            Point2::new(0.1, -0.3),
            Point2::new(0.9, 0.9),
            Point2::new(5.0, 5.0),
        ];
        let d = sample_descriptors(&map, &pts);
        assert_eq!((d.count, d.channels), (3, 2));
        for i in 0..2 {
            let n: f32 = d.row(i).unwrap().iter().map(|v| v * v).sum();
            assert!((n - 1.0).abs() < 1e-5);
        }
        assert_eq!(d.row(2).unwrap(), &[0.0, 0.0]);
        assert!(d.row(3).is_none());
    }
}
