//! The classical matcher's score volume: how well the chunk's walls fit the drawing's walls for
//! every rotation of a request and every cell its anchor may stand on.
//!
//! The drawing's walls are pooled onto the request's cell grid and turned into the same
//! wall-proximity map the search uses (`exp(-d^2 / 2 sigma^2)` near walls, an exterior penalty
//! outside the building), cached per grid. For each rotation the density map's wall points,
//! rotated and scaled about the anchor, are splatted into a raster and cross-correlated with
//! the map by FFT ([`super::fft`]): one transform pair per rotation gives the score of every
//! cell at once, the weight-normalised mean of the map under the points. The padding around
//! the map holds the exterior penalty, so points that leave the drawing count as outside.
//!
//! The space the cameras saw through (the chunk's free-space samples, [`super::free_space`])
//! is charged the same way: its samples are splatted into a second raster correlated with a
//! narrow wall map, and `free_space_weight` times their mean is subtracted, in the frequency
//! domain, so one inverse transform per rotation still gives every cell.

use super::density_points::WallPoint;
use super::fft::{self, Fft2, Spectrum};
use super::plan_features::{PlanFeatures, WallLevel};
use crate::{MatcherError, ScoreVolume, VolumeRequest};
use nalgebra::Vector2;

/// The wall map of a drawing on one cell grid, with its spectrum at one FFT size.
#[derive(Debug, Clone)]
pub struct CellMap {
    /// Cell side, floorplan pixels.
    pub cell_px: f64,
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// The proximity map minus the exterior penalty, row-major.
    pub map: Vec<f32>,
    /// The FFT raster side (map plus padding).
    pub fft_size: (usize, usize),
    spectrum: Spectrum,
    fft: Fft2,
    /// Padding value (outside the drawing).
    outside: f32,
    /// The narrow wall map free-space samples are charged on (no exterior penalty, 0 in the
    /// padding), row-major ...
    pub free_map: Vec<f32>,
    /// ... and its spectrum.
    free_spectrum: Spectrum,
}

/// The walls of `plan`'s finest level pooled onto cells of `cell_px` floorplan pixels.
pub fn cell_level(
    plan: &PlanFeatures,
    cell_px: f64,
    width: usize,
    height: usize,
) -> Option<WallLevel> {
    let finest = plan.levels.first()?;
    let per = finest.original_per_level;
    let mut wall = vec![false; width * height];
    for r in 0..finest.height {
        for c in 0..finest.width {
            if !finest.wall[r * finest.width + c] {
                continue;
            }
            let (x0, x1) = (c as f64 * per, (c + 1) as f64 * per);
            let (y0, y1) = (r as f64 * per, (r + 1) as f64 * per);
            let (i0, i1) = ((x0 / cell_px) as usize, ((x1 - 1e-9) / cell_px) as usize);
            let (j0, j1) = ((y0 / cell_px) as usize, ((y1 - 1e-9) / cell_px) as usize);
            for j in j0..=j1.min(height.saturating_sub(1)) {
                for i in i0..=i1.min(width.saturating_sub(1)) {
                    wall[j * width + i] = true;
                }
            }
        }
    }
    if !wall.iter().any(|&w| w) {
        return None;
    }
    Some(WallLevel::new(width, height, cell_px, wall))
}

impl CellMap {
    /// The map of `plan` on the request's grid, padded by `pad` cells each way for the FFT.
    pub fn new(
        plan: &PlanFeatures,
        request: &VolumeRequest,
        sigma_cells: f64,
        free_sigma_cells: f64,
        exterior_penalty: f64,
        pad: usize,
    ) -> Result<Self, MatcherError> {
        let (w, h) = (request.width, request.height);
        let level = cell_level(plan, request.cell_px, w, h).ok_or(MatcherError::NoPlanWalls {
            width: plan.original_width,
            height: plan.original_height,
        })?;
        let map = level.score_map(sigma_cells, exterior_penalty);
        let size = (fft::good_size(w + pad), fft::good_size(h + pad));
        let fft = Fft2::new(size.0, size.1).map_err(|e| MatcherError::BadVolumeRequest {
            reason: e.to_string(),
        })?;
        let outside = -exterior_penalty as f32;
        let spectrum = padded_spectrum(&fft, &map, w, size, outside)?;
        let free_map = level.score_map(free_sigma_cells, 0.0);
        let free_spectrum = padded_spectrum(&fft, &free_map, w, size, 0.0)?;
        Ok(Self {
            cell_px: request.cell_px,
            width: w,
            height: h,
            map,
            fft_size: size,
            spectrum,
            fft,
            outside,
            free_map,
            free_spectrum,
        })
    }

    /// Whether this map serves `request` with points reaching `reach` cells from the anchor.
    pub fn fits(&self, request: &VolumeRequest, reach: f64) -> bool {
        self.cell_px == request.cell_px
            && (self.width, self.height) == (request.width, request.height)
            && self.fft_size.0 >= self.width + 2 * reach.ceil() as usize + 2
            && self.fft_size.1 >= self.height + 2 * reach.ceil() as usize + 2
    }

    /// The map value at cell `(i, j)` (the padding value outside).
    pub fn value(&self, i: i64, j: i64) -> f32 {
        if i < 0 || j < 0 || i >= self.width as i64 || j >= self.height as i64 {
            return self.outside;
        }
        self.map[j as usize * self.width + i as usize]
    }

    /// The free-space map's value at cell `(i, j)` (0 outside).
    pub fn free_value(&self, i: i64, j: i64) -> f32 {
        if i < 0 || j < 0 || i >= self.width as i64 || j >= self.height as i64 {
            return 0.0;
        }
        self.free_map[j as usize * self.width + i as usize]
    }
}

/// The points relative to the anchor, in cells, for one rotation: `s R (p - anchor) / cell`.
fn rotated(
    points: &[WallPoint],
    request: &VolumeRequest,
    rotation: f64,
) -> Vec<(Vector2<f64>, f64)> {
    let s = request.scale / request.cell_px;
    let (sin, cos) = rotation.sin_cos();
    let a = request.anchor_density_px;
    points
        .iter()
        .map(|p| {
            let d = p.position - a;
            (
                Vector2::new(s * (cos * d.x - sin * d.y), s * (sin * d.x + cos * d.y)),
                p.weight,
            )
        })
        .collect()
}

/// How far the points reach from the anchor, cells.
pub fn reach(points: &[WallPoint], request: &VolumeRequest) -> f64 {
    let s = request.scale / request.cell_px;
    points
        .iter()
        .map(|p| (p.position - request.anchor_density_px).norm() * s)
        .fold(0.0, f64::max)
}

/// The transform of `map` (`w` wide) placed at the origin of a `size` raster filled with
/// `fill`.
fn padded_spectrum(
    fft: &Fft2,
    map: &[f32],
    w: usize,
    size: (usize, usize),
    fill: f32,
) -> Result<Spectrum, MatcherError> {
    let mut buf = vec![fill; size.0 * size.1];
    for (dst, src) in buf.chunks_exact_mut(size.0).zip(map.chunks_exact(w)) {
        dst[..w].copy_from_slice(src);
    }
    fft.forward(&mut buf)
        .map_err(|e| MatcherError::BadVolumeRequest {
            reason: e.to_string(),
        })
}

/// Splats weighted points (cells, relative to the anchor) bilinearly into an `nx x ny`
/// raster at offset `o`.
fn splat(q: &[(Vector2<f64>, f64)], o: f64, nx: usize, ny: usize) -> Vec<f32> {
    let mut buf = vec![0.0f32; nx * ny];
    for (v, w) in q {
        let (x, y) = (v.x + o, v.y + o);
        let (c0, r0) = (x.floor(), y.floor());
        let (fx, fy) = (x - c0, y - r0);
        for (dc, dr, k) in [
            (0, 0, (1.0 - fx) * (1.0 - fy)),
            (1, 0, fx * (1.0 - fy)),
            (0, 1, (1.0 - fx) * fy),
            (1, 1, fx * fy),
        ] {
            let (c, r) = (c0 as usize + dc, r0 as usize + dr);
            if c < nx && r < ny {
                buf[r * nx + c] += (w * k) as f32;
            }
        }
    }
    buf
}

/// Free-space samples and the weight each carries in the score.
#[derive(Debug, Clone, Copy)]
pub struct FreeSamples<'a> {
    /// The samples, density px.
    pub samples: &'a [nalgebra::Point2<f64>],
    /// `free_space_weight`: the mean wall proximity at the samples is subtracted this many
    /// times.
    pub weight: f64,
}

/// The score of every cell for one rotation, row-major `width x height`.
fn score_rotation(
    map: &CellMap,
    points: &[WallPoint],
    free: FreeSamples<'_>,
    request: &VolumeRequest,
    rotation: f64,
    total_weight: f64,
) -> Option<Vec<f32>> {
    let (nx, ny) = map.fft_size;
    let q = rotated(points, request, rotation);
    // Free-space samples carry total_weight * weight / n each: after the final 1 / total
    // weight, their sum is `weight` times their mean.
    let n_free = free.samples.len();
    let per_free = if n_free > 0 {
        total_weight * free.weight / n_free as f64
    } else {
        0.0
    };
    let f: Vec<WallPoint> = free
        .samples
        .iter()
        .map(|&position| WallPoint {
            position,
            weight: per_free,
        })
        .collect();
    let qf = rotated(&f, request, rotation);
    let reach = q
        .iter()
        .chain(&qf)
        .map(|(v, _)| v.abs().max())
        .fold(0.0, f64::max);
    // Raster position of a point: q + o, with o keeping every point inside the raster.
    let o = reach.ceil() + 1.0;
    let mut buf = splat(&q, o, nx, ny);
    let mut corr = map.fft.forward(&mut buf).ok()?;
    corr.correlate_with(&map.spectrum).ok()?;
    if per_free > 0.0 {
        let mut fbuf = splat(&qf, o, nx, ny);
        let mut fcorr = map.fft.forward(&mut fbuf).ok()?;
        fcorr.correlate_with(&map.free_spectrum).ok()?;
        corr.add_scaled(&fcorr, -1.0).ok()?;
    }
    // S(A) = c(A - o), circularly: the rows of A - o for A in the grid.
    let oi = o as i64;
    let (w, h) = (map.width as i64, map.height as i64);
    let row_of = |j: i64| (j - oi).rem_euclid(ny as i64) as usize;
    let wanted: Vec<bool> = {
        let mut v = vec![false; ny];
        for j in 0..h {
            v[row_of(j)] = true;
        }
        v
    };
    let values = map
        .fft
        .inverse(corr, &|r| wanted.get(r).copied().unwrap_or(false))
        .ok()?;
    let norm = (1.0 / total_weight) as f32;
    let mut out = vec![0.0f32; map.width * map.height];
    for j in 0..h {
        let r = row_of(j);
        for i in 0..w {
            let c = (i - oi).rem_euclid(nx as i64) as usize;
            out[(j * w + i) as usize] = values[r * nx + c] * norm;
        }
    }
    Some(out)
}

/// The score volume of `points` on `map` for `request` (every rotation; cells outside the
/// request's window NaN), one rotation per job on `threads` workers.
pub fn score_volume(
    map: &CellMap,
    points: &[WallPoint],
    free: FreeSamples<'_>,
    request: &VolumeRequest,
    threads: usize,
) -> Result<ScoreVolume, MatcherError> {
    let total: f64 = points.iter().map(|p| p.weight).sum();
    if total.is_nan() || total <= 0.0 {
        return Err(MatcherError::BadVolumeRequest {
            reason: "the density map has no wall points".into(),
        });
    }
    let n = request.rotations_rad.len();
    let slices = super::search::in_parallel(n, threads, |k| {
        let rotation = *request.rotations_rad.get(k)?;
        score_rotation(map, points, free, request, rotation, total)
    });
    let cells = map.width * map.height;
    let mut scores = Vec::with_capacity(cells * n);
    for slice in slices {
        match slice {
            Some(s) => scores.extend(s),
            None => {
                return Err(MatcherError::BadVolumeRequest {
                    reason: "an FFT failed".into(),
                });
            }
        }
    }
    if let Some(win) = request.window {
        for k in 0..n {
            for j in 0..map.height {
                for i in 0..map.width {
                    let d = (i as f64 - win.centre.x)
                        .abs()
                        .max((j as f64 - win.centre.y).abs());
                    if d > win.radius_cells {
                        scores[(k * map.height + j) * map.width + i] = f32::NAN;
                    }
                }
            }
        }
    }
    Ok(ScoreVolume {
        width: map.width,
        height: map.height,
        rotations: n,
        scores,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    /// A 100 x 80 px plan with a wall rectangle, as the pyramid's finest level (1 px per px).
    fn plan() -> PlanFeatures {
        let (w, h) = (100usize, 80usize);
        let mut wall = vec![false; w * h];
        for x in 20..80 {
            wall[20 * w + x] = true;
            wall[60 * w + x] = true;
        }
        for y in 20..=60 {
            wall[y * w + 20] = true;
            wall[y * w + 79] = true;
        }
        wall[40 * w + 50] = true; // a pillar breaks the symmetry
        wall[40 * w + 51] = true;
        PlanFeatures {
            original_width: w as u32,
            original_height: h as u32,
            background: [255; 3],
            levels: vec![WallLevel::new(w, h, 1.0, wall)],
        }
    }

    #[test]
    fn the_volume_peaks_at_the_true_cell_and_rotation() {
        let plan = plan();
        // The density "map": the plan's own wall pixels, seen from the anchor at plan (40, 30),
        // under rotation 0.3: density = R(-0.3) (plan - anchor_plan) + anchor_density.
        let anchor_plan = Vector2::new(40.0, 30.0);
        let anchor_density = Point2::new(200.0, 200.0);
        let (s, c) = (-0.3f64).sin_cos();
        let level = &plan.levels[0];
        let points: Vec<WallPoint> = (0..level.height)
            .flat_map(|y| (0..level.width).map(move |x| (x, y)))
            .filter(|&(x, y)| level.wall[y * level.width + x])
            .map(|(x, y)| {
                let d = Vector2::new(x as f64 + 0.5, y as f64 + 0.5) - anchor_plan;
                WallPoint {
                    position: anchor_density + Vector2::new(c * d.x - s * d.y, s * d.x + c * d.y),
                    weight: 1.0,
                }
            })
            .collect();
        let rotations: Vec<f64> = (0..36).map(|k| f64::from(k) * 10f64.to_radians()).collect();
        let request = VolumeRequest {
            scale: 1.0,
            rotations_rad: rotations.clone(),
            anchor_density_px: anchor_density,
            cell_px: 2.0,
            width: 50,
            height: 40,
            window: None,
        };
        let r = reach(&points, &request);
        let map = CellMap::new(&plan, &request, 1.0, 0.5, 0.5, 2 * r.ceil() as usize + 2).unwrap();
        assert!(map.fits(&request, r));
        let none = FreeSamples {
            samples: &[],
            weight: 3.0,
        };
        let v = score_volume(&map, &points, none, &request, 2).unwrap();
        let (best, _) = v
            .scores
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .unwrap();
        let k = best / (50 * 40);
        let (i, j) = (best % 50, (best / 50) % 40);
        // Rotation 0.3 rad is between bins 1 (0.175) and 2 (0.349); the anchor at plan
        // (40, 30) is cell (19.5, 14.5) -> cell 19 or 20, 14 or 15.
        assert!(k == 2 || k == 1, "bin {k}");
        assert!(
            (19..=20).contains(&i) && (14..=15).contains(&j),
            "cell {i} {j}"
        );
        // The best is well above the median.
        let mut sorted = v.scores.clone();
        sorted.sort_by(f32::total_cmp);
        assert!(
            v.scores[best] > 3.0 * sorted[sorted.len() / 2].max(0.05),
            "{}",
            v.scores[best]
        );
        // Brute force at one cell: the FFT score equals the direct mean of the map.
        let direct: f64 = rotated(&points, &request, rotations[k])
            .iter()
            .map(|(q, w)| {
                let x = q.x + i as f64;
                let y = q.y + j as f64;
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
                let at = |a: f64, b: f64| map.value(a as i64, b as i64);
                let v = at(x0, y0) * (1.0 - fx) * (1.0 - fy)
                    + at(x0 + 1.0, y0) * fx * (1.0 - fy)
                    + at(x0, y0 + 1.0) * (1.0 - fx) * fy
                    + at(x0 + 1.0, y0 + 1.0) * fx * fy;
                f64::from(v) * w
            })
            .sum::<f64>()
            / points.len() as f64;
        assert!(
            (direct - f64::from(v.scores[best])).abs() < 1e-3,
            "{direct} {}",
            v.scores[best]
        );
    }

    #[test]
    fn free_space_samples_are_charged_where_the_drawing_has_walls() {
        let plan = plan();
        let anchor_density = Point2::new(200.0, 200.0);
        // The density "map": the plan's walls, seen from plan (40, 30), unrotated.
        let anchor_plan = Vector2::new(40.0, 30.0);
        let level = &plan.levels[0];
        let to_density = |x: f64, y: f64| anchor_density + (Vector2::new(x, y) - anchor_plan);
        let points: Vec<WallPoint> = (0..level.height)
            .flat_map(|y| (0..level.width).map(move |x| (x, y)))
            .filter(|&(x, y)| level.wall[y * level.width + x])
            .map(|(x, y)| WallPoint {
                position: to_density(x as f64 + 0.5, y as f64 + 0.5),
                weight: 1.0,
            })
            .collect();
        // Free space inside the rectangle (plan 25..75 x 25..55), where no wall is drawn.
        let samples: Vec<Point2<f64>> = (0..10)
            .flat_map(|a| (0..6).map(move |b| (a, b)))
            .map(|(a, b)| to_density(26.0 + 5.0 * f64::from(a), 26.0 + 5.0 * f64::from(b)))
            .collect();
        let request = VolumeRequest {
            scale: 1.0,
            rotations_rad: vec![0.0],
            anchor_density_px: anchor_density,
            cell_px: 2.0,
            width: 50,
            height: 40,
            window: None,
        };
        let r = reach(&points, &request);
        let map = CellMap::new(&plan, &request, 1.0, 0.5, 0.5, 2 * r.ceil() as usize + 2).unwrap();
        let none = FreeSamples {
            samples: &[],
            weight: 3.0,
        };
        let free = FreeSamples {
            samples: &samples,
            weight: 3.0,
        };
        let walls = score_volume(&map, &points, none, &request, 1).unwrap();
        let both = score_volume(&map, &points, free, &request, 1).unwrap();
        // At the true cell (plan (40, 30) -> cell (20, 15)) the free space is empty: no charge.
        let (i, j) = (20, 15);
        assert!(
            (walls.at(0, i, j) - both.at(0, i, j)).abs() < 0.02,
            "{} {}",
            walls.at(0, i, j),
            both.at(0, i, j)
        );
        // Shifted so that the samples cross the left wall: charged, as the direct sum says.
        let (i, j) = (14, 15);
        let direct: f64 = samples
            .iter()
            .map(|p| {
                let q = (p - anchor_density) / request.cell_px;
                let (x, y) = (q.x + i as f64, q.y + j as f64);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
                let at = |a: f64, b: f64| map.free_value(a as i64, b as i64);
                f64::from(
                    at(x0, y0) * (1.0 - fx) * (1.0 - fy)
                        + at(x0 + 1.0, y0) * fx * (1.0 - fy)
                        + at(x0, y0 + 1.0) * (1.0 - fx) * fy
                        + at(x0 + 1.0, y0 + 1.0) * fx * fy,
                )
            })
            .sum::<f64>()
            / samples.len() as f64;
        let charged = f64::from(walls.at(0, i, j) - both.at(0, i, j));
        assert!(direct > 0.01, "{direct}");
        assert!(
            (charged - 3.0 * direct).abs() < 1e-3,
            "{charged} vs {}",
            3.0 * direct
        );
    }
}
