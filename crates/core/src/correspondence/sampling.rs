//! Query points: density-map pixels drawn in proportion to their darkness (method.md §1.5).
//!
//! The authors draw `N = 10,000` pixels with replacement, probability proportional to
//! `255 - gray` (dark = dense), with weights below 20 set to 0 so that faint noise is never
//! queried. Draws use a seeded RNG over cumulative integer weights with a binary search, which
//! is exact (no floating-point drift in the cumulative sum). Each draw becomes the normalised
//! coordinate of its pixel centre, `x = 2 (col + 0.5) / W - 1`, `y = 2 (row + 0.5) / H - 1`,
//! rounded to 3 decimals (numpy's `round`, half to even); duplicates are dropped and the rest
//! sorted lexicographically on (x, y), as `np.unique(points, axis=0)` returns them.

use super::CorrespondenceError;
use super::params::MatchingParams;
use image::GrayImage;
use nalgebra::Point2;
use rand::Rng;

/// Unique query points of one density map.
#[derive(Debug, Clone, PartialEq)]
pub struct QueryPoints {
    /// Normalised `(x, y)` in (-1, 1), rounded, unique, sorted on (x, y).
    pub points: Vec<Point2<f64>>,
    /// Draws made before duplicates were dropped.
    pub num_draws: usize,
}

/// Draws the query points of a density map (gray, dark = dense).
pub fn sample_query_points<R: Rng + ?Sized>(
    density: &GrayImage,
    params: &MatchingParams,
    rng: &mut R,
) -> Result<QueryPoints, CorrespondenceError> {
    params.validate()?;
    let (width, height) = density.dimensions();
    if width == 0 || height == 0 {
        return Err(CorrespondenceError::EmptyDensityMap { width, height });
    }
    let sampler = DarknessSampler::new(density.as_raw(), width as usize, params.min_weight).ok_or(
        CorrespondenceError::NoDensity {
            min_weight: params.min_weight,
        },
    )?;
    let scale = 10f64.powi(params.round_decimals as i32);
    let round = |v: f64| (v * scale).round_ties_even() / scale;
    let (w, h) = (f64::from(width), f64::from(height));
    let mut points: Vec<Point2<f64>> = (0..params.num_queries)
        .map(|_| {
            let (col, row) = sampler.draw(rng);
            Point2::new(
                round(2.0 * (col as f64 + 0.5) / w - 1.0),
                round(2.0 * (row as f64 + 0.5) / h - 1.0),
            )
        })
        .collect();
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    Ok(QueryPoints {
        points,
        num_draws: params.num_queries,
    })
}

/// Pixels drawn with replacement in proportion to their darkness `255 - gray`, weights below
/// `min_weight` set to 0 (method.md §1.5): one cumulative table and a binary search per draw. Shared
/// by the query sampler here and the ground-truth test matcher, so both draw alike.
#[derive(Debug, Clone)]
pub struct DarknessSampler {
    cumulative: Vec<u64>,
    width: usize,
}

impl DarknessSampler {
    /// Builds the table for row-major gray `pixels` of a `width`-wide image; `None` when no
    /// pixel carries weight (or `width` is 0).
    pub fn new(pixels: &[u8], width: usize, min_weight: u8) -> Option<Self> {
        let mut sum = 0u64;
        let cumulative: Vec<u64> = pixels
            .iter()
            .map(|&gray| {
                let weight = 255 - gray;
                if weight >= min_weight {
                    sum += u64::from(weight);
                }
                sum
            })
            .collect();
        (sum > 0 && width > 0).then_some(Self { cumulative, width })
    }

    /// Draws one pixel; returns its `(col, row)`.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> (usize, usize) {
        let total = self.cumulative.last().copied().unwrap_or(0).max(1);
        let u = rng.random_range(0..total);
        let index = self.cumulative.partition_point(|&c| c <= u);
        (index % self.width, index / self.width)
    }
}

/// A normalised coordinate to continuous pixels of a `width x height` image,
/// `((x + 1) / 2 * width, (y + 1) / 2 * height)`.
pub fn normalized_to_pixel(p: &Point2<f64>, width: u32, height: u32) -> Point2<f64> {
    Point2::new(
        (p.x + 1.0) / 2.0 * f64::from(width),
        (p.y + 1.0) / 2.0 * f64::from(height),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Luma;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn params(n: usize) -> MatchingParams {
        MatchingParams {
            num_queries: n,
            ..Default::default()
        }
    }

    #[test]
    fn two_pixels_weighted_one_to_three() {
        // Pixel (col 1, row 2) weight 60, pixel (col 6, row 5) weight 180; the rest is white
        // or too faint (weight 19 < 20).
        let mut img = GrayImage::from_pixel(8, 8, Luma([255]));
        img.put_pixel(1, 2, Luma([195]));
        img.put_pixel(6, 5, Luma([75]));
        img.put_pixel(3, 3, Luma([236]));
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 40_000;
        let w = 8u32;
        let mut counts = [0usize; 2];
        let sampler = DarknessSampler::new(img.as_raw(), w as usize, 20).unwrap();
        for _ in 0..n {
            match sampler.draw(&mut rng) {
                (1, 2) => counts[0] += 1,
                (6, 5) => counts[1] += 1,
                other => panic!("drew pixel {other:?}"),
            }
        }
        let ratio = counts[1] as f64 / counts[0] as f64;
        assert!((ratio - 3.0).abs() < 0.15, "ratio {ratio}");
        // Through the public function: only those two points survive deduplication.
        let q =
            sample_query_points(&img, &params(1000), &mut ChaCha8Rng::seed_from_u64(2)).unwrap();
        assert_eq!(q.num_draws, 1000);
        let a = Point2::new(2.0 * 1.5 / 8.0 - 1.0, 2.0 * 2.5 / 8.0 - 1.0);
        let b = Point2::new(2.0 * 6.5 / 8.0 - 1.0, 2.0 * 5.5 / 8.0 - 1.0);
        assert_eq!(q.points, vec![a, b]);
    }

    #[test]
    fn seeds_reproduce_and_differ() {
        let img = GrayImage::from_fn(64, 64, |x, y| Luma([((x * 7 + y * 3) % 256) as u8]));
        let p = params(500);
        let a = sample_query_points(&img, &p, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        let b = sample_query_points(&img, &p, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
        let c = sample_query_points(&img, &p, &mut ChaCha8Rng::seed_from_u64(10)).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn points_are_rounded_sorted_and_unique() {
        let img = GrayImage::from_fn(512, 512, |x, y| {
            Luma([if (x + y) % 5 == 0 { 0 } else { 255 }])
        });
        let q =
            sample_query_points(&img, &params(10_000), &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
        assert!(
            q.points.len() > 9000 && q.points.len() < 10_000,
            "{}",
            q.points.len()
        );
        for pair in q.points.windows(2) {
            assert!((pair[0].x, pair[0].y) < (pair[1].x, pair[1].y));
        }
        for p in &q.points {
            assert!((p.x * 1000.0 - (p.x * 1000.0).round()).abs() < 1e-9);
            // The rounded coordinate is within half a millesimal of a dark pixel's centre.
            let px = normalized_to_pixel(p, 512, 512);
            let (col, row) = (px.x.floor() as u32, px.y.floor() as u32);
            assert_eq!(img.get_pixel(col, row).0[0], 0);
            assert!((px.x - (f64::from(col) + 0.5)).abs() <= 0.129);
        }
    }

    #[test]
    fn white_or_faint_maps_are_typed_errors() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let white = GrayImage::from_pixel(16, 16, Luma([255]));
        assert_eq!(
            sample_query_points(&white, &params(10), &mut rng),
            Err(CorrespondenceError::NoDensity { min_weight: 20 })
        );
        let faint = GrayImage::from_pixel(16, 16, Luma([236]));
        assert!(sample_query_points(&faint, &params(10), &mut rng).is_err());
        let empty = GrayImage::new(0, 4);
        assert!(matches!(
            sample_query_points(&empty, &params(10), &mut rng),
            Err(CorrespondenceError::EmptyDensityMap { .. })
        ));
    }

    #[test]
    fn pixel_mapping_inverts_normalisation() {
        let p = normalized_to_pixel(&Point2::new(-1.0, 1.0), 512, 256);
        assert_eq!((p.x, p.y), (0.0, 256.0));
        let centre = Point2::new(2.0 * 10.5 / 512.0 - 1.0, 2.0 * 3.5 / 256.0 - 1.0);
        let p = normalized_to_pixel(&centre, 512, 256);
        assert!((p.x - 10.5).abs() < 1e-12 && (p.y - 3.5).abs() < 1e-12);
    }
}
