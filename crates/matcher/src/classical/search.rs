//! Coarse search: every (rotation, scale) hypothesis, translation by FFT cross-correlation.
//!
//! For one rotation `theta` and scale `s` (original plan px per density px) the density's wall
//! points are rotated, scaled into the pixels of a pyramid level and splatted (bilinear) into a
//! raster `D`. The score of every integer translation `t` at once is the cross-correlation
//! `C(t) = sum_x D(x) M(x + t)` with the level's score map `M` (wall proximity minus an exterior
//! penalty; padded with the penalty, so mass off the drawing costs too), computed with FFTs
//! (the correlation theorem; phase-correlation registration, Kuglin & Hines 1975, Reddy &
//! Chatterji 1996, here with the plain rather than the whitened spectrum). `C / sum w` is the
//! mean score of the density mass, the coarse fit. Rasters are padded to at least
//! `plan + footprint / 2` (translations keep half the footprint on the plan), so circular
//! wrap-around cannot alias them. Each hypothesis keeps its best few local maxima.

use super::density_points::WallPoint;
use super::fft::{self, Fft2, Spectrum};
use super::plan_features::{PlanFeatures, WallLevel};
use fpl_core::frames::Sim2;
use nalgebra::{Point2, Vector2};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A coarse or refined alignment with its fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Density px -> original plan px.
    pub plan_from_density: Sim2,
    /// Mean score-map value of the density mass (in [-penalty, 1]).
    pub fit: f64,
    /// The pyramid level it was found at.
    pub level: usize,
}

/// One rotation and scale to test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis2 {
    /// Rotation, radians.
    pub rotation_rad: f64,
    /// Original plan px per density px.
    pub scale: f64,
}

/// Settings of the coarse search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSettings {
    /// Score-map sigma in density px (see [`sigma_quarters`]).
    pub sigma_density_px: f64,
    /// Score-map exterior penalty.
    pub exterior_penalty: f64,
    /// Peaks kept per hypothesis.
    pub peaks_per_hypothesis: usize,
    /// Longest level side searched, px.
    pub max_level_side_px: usize,
    /// Longest density footprint searched, level px.
    pub max_footprint_px: f64,
    /// Worker threads (1 or 2).
    pub threads: usize,
}

/// The level a scale is searched at: the finest whose long side and footprint fit.
pub fn level_for(
    plan: &PlanFeatures,
    scale: f64,
    extent_density_px: f64,
    s: &SearchSettings,
) -> usize {
    let last = plan.levels.len().saturating_sub(1);
    plan.levels
        .iter()
        .position(|l| {
            l.width.max(l.height) <= s.max_level_side_px
                && extent_density_px * scale / l.original_per_level <= s.max_footprint_px
        })
        .unwrap_or(last)
}

/// The score-map sigma of a hypothesis on a level, in quarter level px: `sigma_density_px`
/// mapped to the level by the scale, clamped to [0.75, 2.5] level px, in half-px steps. A fixed sigma in level
/// px would be ever more tolerant, in density terms, the smaller the scale, and favour
/// shrinking the density map onto clutter.
pub fn sigma_quarters(sigma_density_px: f64, scale: f64, original_per_level: f64) -> i32 {
    // Half-pixel steps (few distinct maps, so few plan spectra), at least 0.75 px.
    let s = (sigma_density_px * scale / original_per_level).clamp(0.75, 2.5);
    (((s * 2.0).round() * 2.0) as i32).max(3)
}

/// One correlation job: a hypothesis with its level, FFT size and sigma.
struct Job {
    level: usize,
    sigma_q: i32,
    size: (usize, usize),
    hypothesis: Hypothesis2,
}

/// Runs the coarse search over `hypotheses`; candidates sorted by fit, best first.
pub fn coarse_search(
    plan: &PlanFeatures,
    points: &[WallPoint],
    hypotheses: &[Hypothesis2],
    extent_density_px: f64,
    s: &SearchSettings,
) -> Vec<Candidate> {
    let total_weight: f64 = points.iter().map(|p| p.weight).sum();
    if total_weight <= 0.0 {
        return Vec::new();
    }
    let jobs = make_jobs(plan, hypotheses, extent_density_px, s);
    // Transform plans, one per size (shared by the workers).
    let mut sizes: Vec<(usize, usize)> = jobs.iter().map(|j| j.size).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let ffts: Vec<Option<Fft2>> = sizes
        .iter()
        .map(|&(nx, ny)| Fft2::new(nx, ny).ok())
        .collect();
    let fft_of = |size| {
        let k = sizes.binary_search(&size).ok()?;
        ffts.get(k)?.as_ref()
    };
    // Plan spectra, one per (level, sigma, size).
    let mut keys: Vec<(usize, i32, (usize, usize))> =
        jobs.iter().map(|j| (j.level, j.sigma_q, j.size)).collect();
    keys.sort_unstable();
    keys.dedup();
    let spectra: Vec<Option<Spectrum>> = in_parallel(keys.len(), s.threads, |i| {
        let &(l, q, size) = keys.get(i)?;
        plan_spectrum(plan.levels.get(l)?, fft_of(size)?, f64::from(q) / 4.0, s)
    });
    let per_job = in_parallel(jobs.len(), s.threads, |i| {
        let job = jobs.get(i)?;
        let k = keys
            .binary_search(&(job.level, job.sigma_q, job.size))
            .ok()?;
        let spectrum = spectra.get(k)?.as_ref()?;
        let level = plan.levels.get(job.level)?;
        correlate(
            level,
            job,
            fft_of(job.size)?,
            spectrum,
            points,
            total_weight,
            s,
        )
    });
    let mut found: Vec<Candidate> = per_job.into_iter().flatten().flatten().collect();
    found.sort_by(|a, b| b.fit.total_cmp(&a.fit));
    found
}

/// `work(i)` for `i` in `0..n`, in index order, on `threads` (1 or 2) workers that take the
/// next index as they finish (jobs differ in size, so a fixed split would leave one idle).
pub(crate) fn in_parallel<T: Send>(
    n: usize,
    threads: usize,
    work: impl Fn(usize) -> Option<T> + Sync,
) -> Vec<Option<T>> {
    if threads < 2 || n < 2 {
        return (0..n).map(&work).collect();
    }
    let next = AtomicUsize::new(0);
    let worker = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= n {
                return done;
            }
            done.push((i, work(i)));
        }
    };
    let mut all = std::thread::scope(|scope| {
        let other = scope.spawn(worker);
        let mut mine = worker();
        mine.extend(other.join().unwrap_or_default());
        mine
    });
    all.sort_by_key(|e| e.0);
    all.into_iter().map(|e| e.1).collect()
}

/// One job per hypothesis, ordered by level, sigma and FFT size.
fn make_jobs(
    plan: &PlanFeatures,
    hyps: &[Hypothesis2],
    extent: f64,
    s: &SearchSettings,
) -> Vec<Job> {
    let mut jobs: Vec<Job> = hyps
        .iter()
        .filter_map(|h| {
            let level = level_for(plan, h.scale, extent, s);
            let lv = plan.levels.get(level)?;
            // Translations keep half the footprint (at most its diagonal) on the plan, so
            // `plan + diagonal / 2` is enough padding against wrap-around.
            let foot = (extent * h.scale / lv.original_per_level * std::f64::consts::FRAC_1_SQRT_2)
                .ceil() as usize
                + 3;
            let size = (
                fft::good_size(lv.width + foot),
                fft::good_size(lv.height + foot),
            );
            let q = sigma_quarters(s.sigma_density_px, h.scale, lv.original_per_level);
            Some(Job {
                level,
                sigma_q: q,
                size,
                hypothesis: *h,
            })
        })
        .collect();
    jobs.sort_by_key(|j| (j.level, j.sigma_q, j.size));
    jobs
}

/// The spectrum of a level's score map padded with the exterior penalty.
fn plan_spectrum(
    level: &WallLevel,
    fft: &Fft2,
    sigma_px: f64,
    s: &SearchSettings,
) -> Option<Spectrum> {
    let nx = fft.width;
    let map = level.score_map(sigma_px, s.exterior_penalty);
    let mut buf = vec![-s.exterior_penalty as f32; nx * fft.height];
    for (dst, src) in buf
        .chunks_exact_mut(nx)
        .zip(map.chunks_exact(level.width.max(1)))
        .take(level.height)
    {
        if let Some(dst) = dst.get_mut(..src.len()) {
            dst.copy_from_slice(src);
        }
    }
    fft.forward(&mut buf).ok()
}

/// The rotated, scaled density points in level px, shifted so the raster starts at 0.
struct Placed {
    /// Level px subtracted from every point (so that the splat starts at 0).
    offset: Vector2<f64>,
    /// Footprint, level px.
    size: (usize, usize),
}

/// Splats the points of `h` into the raster `buf` (`nx` columns).
fn splat(
    buf: &mut [f32],
    nx: usize,
    points: &[WallPoint],
    h: &Hypothesis2,
    per_level: f64,
) -> Placed {
    let s = h.scale / per_level;
    let (sin, cos) = h.rotation_rad.sin_cos();
    let map =
        |p: &Point2<f64>| Vector2::new(s * (cos * p.x - sin * p.y), s * (sin * p.x + cos * p.y));
    let (mut min, mut max) = (Vector2::repeat(f64::MAX), Vector2::repeat(f64::MIN));
    for p in points {
        let q = map(&p.position);
        min = min.inf(&q);
        max = max.sup(&q);
    }
    let offset = min - Vector2::repeat(1.0);
    let ny = buf.len() / nx.max(1);
    for p in points {
        // Continuous level coordinate minus the pixel-centre half.
        let q = map(&p.position) - offset - Vector2::repeat(0.5);
        let (c0, r0) = (q.x.floor(), q.y.floor());
        let (fx, fy) = (q.x - c0, q.y - r0);
        let w = p.weight;
        for (dc, dr, k) in [
            (0, 0, (1.0 - fx) * (1.0 - fy)),
            (1, 0, fx * (1.0 - fy)),
            (0, 1, (1.0 - fx) * fy),
            (1, 1, fx * fy),
        ] {
            let (c, r) = (c0 as usize + dc, r0 as usize + dr);
            if c < nx && r < ny {
                if let Some(b) = buf.get_mut(r * nx + c) {
                    *b += (w * k) as f32;
                }
            }
        }
    }
    let size = (
        (max.x - offset.x).ceil() as usize + 1,
        (max.y - offset.y).ceil() as usize + 1,
    );
    Placed { offset, size }
}

/// Correlates one job's hypothesis with the plan spectrum; its peaks as candidates.
fn correlate(
    level: &WallLevel,
    job: &Job,
    fft: &Fft2,
    spectrum: &Spectrum,
    points: &[WallPoint],
    total_weight: f64,
    s: &SearchSettings,
) -> Option<Vec<Candidate>> {
    let (nx, ny) = (fft.width, fft.height);
    let h = &job.hypothesis;
    let mut buf = vec![0.0f32; nx * ny];
    let placed = splat(&mut buf, nx, points, h, level.original_per_level);
    let mut corr = fft.forward(&mut buf).ok()?;
    corr.correlate_with(spectrum).ok()?;
    let win = Window::of(level, &placed);
    let values = fft.inverse(corr, &|r| win.wants_row(r, ny)).ok()?;
    let grid = win.values(&values, nx, ny);
    let out = peaks(&grid, &win, &placed, s.peaks_per_hypothesis)
        .into_iter()
        .map(|(tx, ty, v)| {
            // plan_level = s R p - offset + t, so plan_orig = S R p + F (t - offset).
            let t = (Vector2::new(tx as f64, ty as f64) - placed.offset) * level.original_per_level;
            Candidate {
                plan_from_density: Sim2::new(h.scale, h.rotation_rad, t),
                fit: f64::from(v) / total_weight,
                level: job.level,
            }
        })
        .collect();
    Some(out)
}

/// The translations searched for one placed hypothesis: those that keep at least half of the
/// footprint's box on the plan, `x0..x1` by `y0..y1` (level px).
#[derive(Debug, Clone, Copy)]
struct Window {
    x0: i64,
    x1: i64,
    y0: i64,
    y1: i64,
}

impl Window {
    fn of(level: &WallLevel, p: &Placed) -> Self {
        let (fw, fh) = (p.size.0 as i64, p.size.1 as i64);
        Self {
            x0: -fw / 2,
            x1: level.width as i64 - fw / 2,
            y0: -fh / 2,
            y1: level.height as i64 - fh / 2,
        }
    }

    /// Whether correlation row `r` is read: a translation row or its neighbour.
    fn wants_row(&self, r: usize, ny: usize) -> bool {
        let span = self.y1 - self.y0 + 2;
        span >= ny as i64 || (r as i64 - (self.y0 - 1)).rem_euclid(ny as i64) < span
    }

    /// The correlation values of the window plus a one-pixel border (for the neighbour
    /// test), row-major with `x1 - x0 + 2` columns; wrapped circularly into the buffer.
    fn values(&self, buf: &[f32], nx: usize, ny: usize) -> Grid {
        let (w, h) = (
            (self.x1 - self.x0 + 2).max(0),
            (self.y1 - self.y0 + 2).max(0),
        );
        let (w, h) = (w as usize, h as usize);
        let first = (self.x0 - 1).rem_euclid(nx.max(1) as i64) as usize;
        let mut values = Vec::with_capacity(w * h);
        for ty in self.y0 - 1..=self.y1 {
            let r = ty.rem_euclid(ny as i64) as usize;
            let row = buf.get(r * nx..(r + 1) * nx).unwrap_or(&[]);
            if row.is_empty() {
                values.resize(values.len() + w, f32::MIN);
                continue;
            }
            // Columns x0 - 1 ..= x1, wrapped circularly.
            let wrapped = row
                .get(first..)
                .unwrap_or(&[])
                .iter()
                .chain(row.iter().cycle());
            values.extend(wrapped.take(w));
        }
        Grid { width: w, values }
    }
}

/// Correlation values of a [`Window`] with its border.
struct Grid {
    width: usize,
    values: Vec<f32>,
}

/// The best `k` local maxima of the window's translations, greedy non-maximum suppression.
/// Scans rows of the grid directly (a local maximum: positive and no neighbour larger).
fn peaks(grid: &Grid, win: &Window, p: &Placed, k: usize) -> Vec<(i64, i64, f32)> {
    let (fw, fh) = (p.size.0 as i64, p.size.1 as i64);
    let gw = grid.width;
    let mut maxima = Vec::new();
    let rows: Vec<&[f32]> = grid.values.chunks_exact(gw.max(1)).collect();
    for (r, w3) in rows.windows(3).enumerate() {
        let [above, row, below] = [w3[0], w3[1], w3[2]];
        for c in 1..gw.saturating_sub(1) {
            let v = row[c];
            if v <= 0.0 {
                continue;
            }
            let is_max = above[c - 1] <= v
                && above[c] <= v
                && above[c + 1] <= v
                && row[c - 1] <= v
                && row[c + 1] <= v
                && below[c - 1] <= v
                && below[c] <= v
                && below[c + 1] <= v;
            if is_max {
                maxima.push((win.x0 + c as i64 - 1, win.y0 + r as i64, v));
            }
        }
    }
    maxima.sort_by(|a, b| b.2.total_cmp(&a.2));
    let radius = (fw.max(fh) / 4).max(3);
    let mut kept: Vec<(i64, i64, f32)> = Vec::new();
    for m in maxima {
        if kept.len() >= k {
            break;
        }
        if kept
            .iter()
            .all(|q| (q.0 - m.0).abs().max((q.1 - m.1).abs()) > radius)
        {
            kept.push(m);
        }
    }
    kept
}
