//! Density map -> weighted wall points, and the dominant wall orientation of a raster.
//!
//! The density map (method.md §1.3) is dark where many points of the wall band project, so each
//! pixel with darkness `255 - gray >= min_weight` (method.md §1.5's query threshold) becomes a point
//! at its centre `(col + 0.5, row + 0.5)` weighted by its line contrast ([`WallPoint::weight`]). Orientations come from a
//! magnitude-weighted histogram of gradient directions folded modulo 90 degrees: man-made
//! buildings are mostly rectilinear, so the rotation between density and plan is, modulo 90
//! degrees, the difference of their dominant directions (the "Manhattan world" assumption,
//! Coughlan & Yuille 1999).

use nalgebra::Point2;

/// A density pixel that carries wall evidence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallPoint {
    /// Pixel centre, density px.
    pub position: Point2<f64>,
    /// Line evidence in (0, 1]: the pixel's darkness above its neighbourhood's mean (a
    /// top-hat filter, so the broad light speckle of floor and ceiling points that survive the
    /// height filter weighs little), over the 98th percentile of that contrast (so a few very
    /// dense pixels near a camera do not flatten every other wall), clipped to 1.
    pub weight: f64,
}

/// Half-width of the neighbourhood of the top-hat filter, density px.
const TOP_HAT_RADIUS_PX: usize = 9;
/// Percentile of the positive contrasts that maps to weight 1.
const CONTRAST_PERCENTILE: f64 = 0.98;
/// Weights below this are dropped.
const MIN_POINT_WEIGHT: f64 = 0.02;

/// The weighted wall points of a row-major gray density raster.
pub fn wall_points(pixels: &[u8], size_px: usize, min_weight: u8) -> Vec<WallPoint> {
    let dark: Vec<f64> = pixels.iter().map(|&g| f64::from(255 - g)).collect();
    let mean = box_mean(&dark, size_px, TOP_HAT_RADIUS_PX);
    let contrast: Vec<f64> = dark
        .iter()
        .zip(&mean)
        .map(|(&d, &m)| {
            if d >= f64::from(min_weight) {
                (d - m).max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    let mut positive: Vec<f64> = contrast.iter().copied().filter(|&c| c > 0.0).collect();
    if positive.is_empty() {
        return Vec::new();
    }
    let k = ((positive.len() - 1) as f64 * CONTRAST_PERCENTILE).round() as usize;
    let k = k.min(positive.len() - 1);
    let (_, &mut top, _) = positive.select_nth_unstable_by(k, f64::total_cmp);
    let top = top.max(1.0);
    contrast
        .iter()
        .enumerate()
        .filter_map(|(i, &c)| {
            let weight = (c / top).min(1.0);
            (weight >= MIN_POINT_WEIGHT).then(|| WallPoint {
                position: Point2::new((i % size_px) as f64 + 0.5, (i / size_px) as f64 + 0.5),
                weight,
            })
        })
        .collect()
}

/// The mean of each pixel's `(2r+1)^2` neighbourhood (clipped at the borders), by an
/// integral image.
fn box_mean(values: &[f64], size: usize, r: usize) -> Vec<f64> {
    let n = size + 1;
    let mut integral = vec![0.0; n * n];
    for row in 0..size {
        let mut acc = 0.0;
        for col in 0..size {
            acc += values.get(row * size + col).copied().unwrap_or(0.0);
            let above = integral.get(row * n + col + 1).copied().unwrap_or(0.0);
            if let Some(v) = integral.get_mut((row + 1) * n + col + 1) {
                *v = above + acc;
            }
        }
    }
    let at = |row: usize, col: usize| integral.get(row * n + col).copied().unwrap_or(0.0);
    let mut out = Vec::with_capacity(size * size);
    for row in 0..size {
        let (r0, r1) = (row.saturating_sub(r), (row + r + 1).min(size));
        for col in 0..size {
            let (c0, c1) = (col.saturating_sub(r), (col + r + 1).min(size));
            let sum = at(r1, c1) - at(r0, c1) - at(r1, c0) + at(r0, c0);
            out.push(sum / ((r1 - r0) * (c1 - c0)) as f64);
        }
    }
    out
}

/// A dominant direction modulo 90 degrees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orientation {
    /// The direction, radians in [0, pi/2).
    pub angle_rad: f64,
    /// Peak over mean of the smoothed histogram (1 = no preferred direction).
    pub peakedness: f64,
}

/// Bins of the folded orientation histogram (one degree each).
const BINS: usize = 90;

/// The dominant gradient direction modulo 90 degrees of a row-major raster of "ink"
/// values (any scale; only gradients matter); `None` when it has no gradient.
pub fn dominant_orientation(ink: &[f32], width: usize, height: usize) -> Option<Orientation> {
    if ink.len() != width * height {
        return None;
    }
    // Two 3 x 3 box blurs: staircase edges and dot patterns lose their axis-aligned gradients.
    let ink = box_blur(&box_blur(ink, width, height), width, height);
    let mut hist = [0f64; BINS];
    let at = |c: usize, r: usize| ink.get(r * width + c).copied().unwrap_or(0.0);
    for r in 1..height.saturating_sub(1) {
        for c in 1..width.saturating_sub(1) {
            let gx = (at(c + 1, r - 1) + 2.0 * at(c + 1, r) + at(c + 1, r + 1))
                - (at(c - 1, r - 1) + 2.0 * at(c - 1, r) + at(c - 1, r + 1));
            let gy = (at(c - 1, r + 1) + 2.0 * at(c, r + 1) + at(c + 1, r + 1))
                - (at(c - 1, r - 1) + 2.0 * at(c, r - 1) + at(c + 1, r - 1));
            let m = f64::from(gx.hypot(gy));
            if m <= 1e-6 {
                continue;
            }
            let a = f64::from(gy)
                .atan2(f64::from(gx))
                .rem_euclid(std::f64::consts::FRAC_PI_2);
            let bin = ((a.to_degrees()).floor() as usize).min(BINS - 1);
            hist[bin] += m;
        }
    }
    let total: f64 = hist.iter().sum();
    if total <= 0.0 {
        return None;
    }
    let smooth: Vec<f64> = (0..BINS)
        .map(|i| (0..5).map(|k| hist[(i + BINS + k - 2) % BINS]).sum::<f64>())
        .collect();
    let (best, &peak) = smooth
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))?;
    // Sub-bin peak by the circular weighted mean of the neighbourhood.
    let (mut num, mut den) = (0.0, 0.0);
    for k in -3i64..=3 {
        let v = hist[((best as i64 + k).rem_euclid(BINS as i64)) as usize];
        num += v * (best as f64 + k as f64 + 0.5);
        den += v;
    }
    let angle_deg = if den > 0.0 {
        num / den
    } else {
        best as f64 + 0.5
    };
    let mean = smooth.iter().sum::<f64>() / BINS as f64;
    Some(Orientation {
        angle_rad: angle_deg
            .to_radians()
            .rem_euclid(std::f64::consts::FRAC_PI_2),
        peakedness: peak / mean.max(1e-12),
    })
}

/// A 3 x 3 box blur (edges replicate).
fn box_blur(v: &[f32], w: usize, h: usize) -> Vec<f32> {
    let mut out = vec![0f32; v.len()];
    for r in 0..h {
        for c in 0..w {
            let mut s = 0.0;
            for dr in [r.saturating_sub(1), r, (r + 1).min(h - 1)] {
                for dc in [c.saturating_sub(1), c, (c + 1).min(w - 1)] {
                    s += v.get(dr * w + dc).copied().unwrap_or(0.0);
                }
            }
            if let Some(o) = out.get_mut(r * w + c) {
                *o = s / 9.0;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_carry_darkness_above_the_threshold() {
        // 2 x 2: the darker pixel weighs at least as much; pixels under 20 are no evidence.
        let pixels = [255u8, 0, 240, 100];
        let p = wall_points(&pixels, 2, 20);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].position, Point2::new(1.5, 0.5));
        assert!(p[0].weight >= p[1].weight && p[1].weight > 0.0);
        assert!(p.iter().all(|q| q.weight <= 1.0));
    }

    #[test]
    fn a_rotated_rectangle_gives_its_angle() {
        let n = 200;
        let mut ink = vec![0f32; n * n];
        let a = 20f64.to_radians();
        for r in 0..n {
            for c in 0..n {
                let (x, y) = (c as f64 - 100.0, r as f64 - 100.0);
                let (u, v) = (x * a.cos() + y * a.sin(), -x * a.sin() + y * a.cos());
                if u.abs() < 50.0 && v.abs() < 30.0 {
                    ink[r * n + c] = 1.0;
                }
            }
        }
        let o = dominant_orientation(&ink, n, n).unwrap();
        assert!(
            (o.angle_rad.to_degrees() - 20.0).abs() < 1.5,
            "{}",
            o.angle_rad.to_degrees()
        );
        assert!(o.peakedness > 3.0);
        assert!(dominant_orientation(&vec![0.0; 100], 10, 10).is_none());
    }
}

#[cfg(test)]
mod top_hat_tests {
    use super::*;

    #[test]
    fn a_line_outweighs_a_broad_speckle_of_the_same_darkness() {
        let size = 64;
        let mut pixels = vec![255u8; size * size];
        for r in 0..size {
            pixels[r * size + 10] = 155; // a one-pixel wall line
        }
        for r in 20..60 {
            for c in 25..60 {
                pixels[r * size + c] = 155; // a broad patch (floor speckle)
            }
        }
        let p = wall_points(&pixels, size, 20);
        let weight_at = |c: f64, r: f64| {
            p.iter()
                .find(|q| q.position == Point2::new(c, r))
                .map_or(0.0, |q| q.weight)
        };
        assert!(weight_at(10.5, 40.5) > 0.9);
        assert!(
            weight_at(42.5, 40.5) < 0.05,
            "the patch's inside carries no line evidence"
        );
    }
}
