//! The density map in four streaming passes, with the same result as the plain filters of
//! [`super::filter`] followed by [`super::render`], bit for bit.
//!
//! Every numpy percentile of method.md §1.3 is an order statistic of the survivors of the previous
//! filter. A regular sample of the cloud, filtered with the exact thresholds known so far,
//! gives for each percentile a [`RankWindow`]: a value interval that holds the wanted ranks
//! with overwhelming probability. The passes count the values below each window and keep the
//! few inside, and the exact percentile is selected among those ([`stats::percentile_in_window`]).
//! The windows also classify the points before their thresholds are known: a point below
//! the window of a lower threshold (or above that of an upper one) is out, a point between
//! the windows is in, and only the points inside a window wait for the exact value.
//!
//! 1. confidence: count below / keep inside the window of `p(conf, 45)` -> threshold `t`;
//! 2. rotation: rotate every point, keep the confident ones between the height windows as
//!    ground `(x, z)` pairs and those inside a height window aside -> height band; the
//!    waiting points inside the band join the kept pairs;
//! 3. horizontal percentiles: count below / keep inside the windows of x and z (kept with the
//!    other coordinate, which also gives the extent of the points inside the box);
//! 4. rendering: box test, pixel, count.
//!
//! Each pass splits its input into contiguous parts, one per thread, whose counts and kept
//! values add up: the result does not depend on the number of threads. Whenever a window
//! misses its ranks, a value is not finite, or any other assumption fails, the caller falls
//! back to the plain filters, which handle every case.

use super::filter::{FilterCounts, FilterThresholds, HeightBand};
use super::params::DensityParams;
use super::projection::{Extent, Projection};
use super::render;
use super::{DensityError, DensityMap, FilterStage};
use crate::cloud::PointCloud;
use crate::ground_frame::GroundFrame;
use crate::stats::{self, RankWindow, WindowTally};
use nalgebra::Point3;

/// Points in the regular sample that places the windows.
const SAMPLE_SIZE: usize = 32_768;
/// Points handled per block by the compacting loops (block-local buffers stay in L1).
const BLOCK: usize = 256;
/// Most worker threads used by one pass.
pub const MAX_THREADS: usize = 8;

/// What one thread sees of each pass, reused from one map to the next.
#[derive(Debug, Clone, Default)]
struct Part {
    /// Pass 1: the confidence window.
    conf: WindowTally<f32>,
    /// Every value seen by passes 1 and 2 was finite.
    finite: bool,
    /// Pass 2: confident points.
    confident: usize,
    /// Pass 2: confident points below the lower / upper height window.
    below_low: usize,
    below_high: usize,
    /// Ground `(x, z)` of the points kept by the height filter.
    kept: Vec<[f64; 2]>,
    /// Ground `(x, y, z)` of the confident points inside a height window.
    waiting: Vec<[f64; 3]>,
    /// Pass 3: kept points below each horizontal window (x low, x high, z low, z high).
    below_xz: [usize; 4],
    /// Pass 3: kept points inside each horizontal window, as (that coordinate, the other).
    inside_xz: [Vec<[f64; 2]>; 4],
    /// Pass 4: counts per pixel, points inside the box, points inside the image.
    counts: Vec<u32>,
    horizontal: usize,
    rendered: usize,
}

/// One sampled point: ground coordinates and confidence.
#[derive(Debug, Clone, Copy)]
struct SamplePoint {
    g: [f64; 3],
    c: f32,
}

/// Buffers of [`density_map_fast`], reused from one map to the next.
#[derive(Debug, Clone, Default)]
pub struct FastBuffers {
    parts: Vec<Part>,
    sample: Vec<SamplePoint>,
}

/// `a[0] * b[0] + a[1] * b[1] + a[2] * b[2]`, left to right (as [`GroundFrame::apply`]).
#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The half-open range of the items of part `i` of `parts` (contiguous, block aligned).
fn part_range(i: usize, parts: usize, n: usize) -> std::ops::Range<usize> {
    let per = n.div_ceil(parts.max(1)).div_ceil(BLOCK) * BLOCK;
    let start = (i * per).min(n);
    start..(start + per).min(n)
}

/// Runs `work(i, part)` for every part, part 0 on the calling thread and each other one on
/// a scoped thread of its own.
fn run_parts(parts: &mut [Part], work: impl Fn(usize, &mut Part) + Sync) {
    let work = &work;
    match parts.split_first_mut() {
        None => {}
        Some((first, [])) => work(0, first),
        Some((first, rest)) => std::thread::scope(|scope| {
            for (i, part) in rest.iter_mut().enumerate() {
                scope.spawn(move || work(i + 1, part));
            }
            work(0, first);
        }),
    }
}

fn stats_error(stage: FilterStage) -> impl Fn(stats::StatsError) -> DensityError {
    move |source| DensityError::Percentile { stage, source }
}

/// The density map by the streaming passes; `Ok(None)` when the caller must use the plain
/// filters instead (non-finite values, a window that missed, nothing left at some stage).
/// `params` must be valid and `cloud` consistent.
pub fn density_map_fast(
    buffers: &mut FastBuffers,
    threads: usize,
    cloud: &PointCloud,
    ground: &GroundFrame,
    params: &DensityParams,
) -> Result<Option<DensityMap>, DensityError> {
    let n = cloud.len();
    if n == 0 {
        return Ok(None);
    }
    let rows = ground.rows();
    let conf = cloud.confidence.as_deref();
    let threads = threads.clamp(1, MAX_THREADS);
    let FastBuffers { parts, sample } = buffers;
    parts.resize_with(threads, Part::default);
    let parts = parts.as_mut_slice();
    take_sample(sample, cloud, &rows);
    if !sample
        .iter()
        .all(|s| s.c.is_finite() && s.g.iter().all(|v| v.is_finite()))
    {
        return Ok(None);
    }

    // 1. Confidence threshold.
    let threshold = match conf {
        Some(conf) => match confidence_threshold(parts, conf, sample, params)? {
            Some(t) => Some(t),
            None => return Ok(None),
        },
        None => None,
    };
    let confident = |s: &SamplePoint| threshold.is_none_or(|t| s.c > t);

    // 2. Rotation and height band.
    let mut ys: Vec<f64> = sample
        .iter()
        .filter(|s| confident(s))
        .map(|s| s.g[1])
        .collect();
    let low_w = RankWindow::from_sample(&mut ys, params.height_percentile_min / 100.0);
    let high_w = RankWindow::from_sample(&mut ys, params.height_percentile_max / 100.0);
    if !(low_w.lo <= low_w.hi && high_w.lo <= high_w.hi) {
        return Ok(None);
    }
    // Overlapping windows become one window for both thresholds (nothing is kept between).
    let (low_w, high_w) = if low_w.hi < high_w.lo {
        (low_w, high_w)
    } else {
        let both = RankWindow {
            lo: low_w.lo.min(high_w.lo),
            hi: low_w.hi.max(high_w.hi),
        };
        (both, both)
    };
    run_parts(parts, |i, part| {
        let r = part_range(i, threads, n);
        let points = cloud.points.get(r.clone()).unwrap_or_default();
        let conf = match (threshold, conf) {
            (Some(_), Some(conf)) => Some(conf.get(r).unwrap_or_default()),
            _ => None,
        };
        let t = threshold.unwrap_or(f32::NEG_INFINITY);
        ground_pass(part, points, conf, t, &rows, low_w, high_w);
    });
    if !parts.iter().all(|p| p.finite) {
        return Ok(None);
    }
    let n_conf: usize = parts.iter().map(|p| p.confident).sum();
    if n_conf == 0 {
        return Ok(None);
    }
    let Some(band) = height_band(parts, n_conf, low_w, high_w, params)? else {
        return Ok(None);
    };
    for part in parts.iter_mut() {
        let Part { kept, waiting, .. } = part;
        kept.extend(
            waiting
                .iter()
                .filter(|g| band.low_m <= g[1] && g[1] <= band.high_m)
                .map(|g| [g[0], g[2]]),
        );
    }
    let n_height: usize = parts.iter().map(|p| p.kept.len()).sum();
    if n_height == 0 {
        return Ok(None);
    }

    // 3. Horizontal box and extent.
    let in_band = |s: &&SamplePoint| confident(s) && band.low_m <= s.g[1] && s.g[1] <= band.high_m;
    let mut xs: Vec<f64> = sample.iter().filter(in_band).map(|s| s.g[0]).collect();
    let mut zs: Vec<f64> = sample.iter().filter(in_band).map(|s| s.g[2]).collect();
    let q = params.horizontal_percentile;
    let windows = [
        RankWindow::from_sample(&mut xs, q / 100.0),
        RankWindow::from_sample(&mut xs, (100.0 - q) / 100.0),
        RankWindow::from_sample(&mut zs, q / 100.0),
        RankWindow::from_sample(&mut zs, (100.0 - q) / 100.0),
    ];
    run_parts(parts, |_, part| horizontal_pass(part, &windows));
    let Some((bounds, extent)) = horizontal_box(parts, n_height, &windows, q)? else {
        return Ok(None);
    };

    // 4. Rendering.
    let projection = Projection::from_extent(&extent, params.size_px, params.margin_fraction)?;
    run_parts(parts, |_, part| render_pass(part, &bounds, &projection));
    let (first, rest) = parts
        .split_first_mut()
        .ok_or(DensityError::NothingRendered)?;
    for other in rest.iter() {
        for (c, o) in first.counts.iter_mut().zip(&other.counts) {
            *c = c.saturating_add(*o);
        }
    }
    let pixels = render::shade(&first.counts, params.gamma)?;
    let horizontal: usize = std::iter::once(&*first)
        .chain(rest.iter())
        .map(|p| p.horizontal)
        .sum();
    let rendered = std::iter::once(&*first)
        .chain(rest.iter())
        .map(|p| p.rendered)
        .sum();
    Ok(Some(DensityMap {
        size_px: params.size_px,
        pixels,
        projection,
        counts: FilterCounts {
            input: n,
            non_finite: 0,
            confidence: n_conf,
            height: n_height,
            horizontal,
        },
        thresholds: FilterThresholds {
            confidence: threshold,
            height_band: band,
            horizontal: bounds,
        },
        rendered,
    }))
}

/// A regular sample of about [`SAMPLE_SIZE`] points, rotated into the ground frame.
#[inline(never)]
fn take_sample(sample: &mut Vec<SamplePoint>, cloud: &PointCloud, rows: &[[f64; 3]; 3]) {
    let n = cloud.len();
    let stride = (n / SAMPLE_SIZE).max(1);
    sample.clear();
    let conf = cloud.confidence.as_deref();
    for i in (0..n).step_by(stride) {
        let Some(p) = cloud.points.get(i) else {
            break;
        };
        let v = [p.x, p.y, p.z];
        sample.push(SamplePoint {
            g: [dot(&rows[0], &v), dot(&rows[1], &v), dot(&rows[2], &v)],
            c: conf.and_then(|c| c.get(i)).copied().unwrap_or(1.0),
        });
    }
}

/// Pass 1: `p(conf, q)` of all confidences, or `None` (a window miss, a non-finite value).
fn confidence_threshold(
    parts: &mut [Part],
    conf: &[f32],
    sample: &[SamplePoint],
    params: &DensityParams,
) -> Result<Option<f32>, DensityError> {
    let q = params.confidence_percentile;
    let mut cs: Vec<f32> = sample.iter().map(|s| s.c).collect();
    let window = RankWindow::from_sample(&mut cs, q / 100.0);
    let threads = parts.len();
    run_parts(parts, |i, part| {
        let values = conf
            .get(part_range(i, threads, conf.len()))
            .unwrap_or_default();
        confidence_pass(part, values, window);
    });
    if !parts.iter().all(|p| p.finite) {
        return Ok(None);
    }
    let mut tally = WindowTally::default();
    for part in parts.iter() {
        tally.merge(&part.conf);
    }
    stats::percentile_in_window(conf.len(), q, &mut tally)
        .map_err(stats_error(FilterStage::Confidence))
}

/// Counts the confidences below the window, keeps those inside, checks finiteness: a
/// vectorisable count per block of 32, and a compaction of the block only when some value
/// lies inside the window.
#[inline(never)]
fn confidence_pass(part: &mut Part, values: &[f32], w: RankWindow<f32>) {
    part.conf.clear();
    let mut finite = true;
    let mut below = 0usize;
    let mut buf = [0f32; 32];
    for block in values.chunks(32) {
        let (mut b, mut inside, mut bad) = (0u32, 0u32, 0u32);
        for &c in block {
            bad += u32::from(!c.is_finite());
            b += u32::from(c < w.lo);
            inside += u32::from(c >= w.lo) & u32::from(c <= w.hi);
        }
        finite &= bad == 0;
        below += b as usize;
        if inside > 0 {
            let mut k = 0usize;
            for &c in block {
                if let Some(slot) = buf.get_mut(k) {
                    *slot = c;
                }
                k += usize::from(w.contains(c));
            }
            part.conf
                .inside
                .extend_from_slice(buf.get(..k).unwrap_or_default());
        }
    }
    part.conf.below = below;
    part.finite = finite;
}

/// Confidences standing in for a cloud without them (all above the threshold `-inf`).
const ALL_CONFIDENT: [f32; BLOCK] = [f32::INFINITY; BLOCK];

/// Pass 2 over one part (`conf`: the part's confidences, or `None` with `t = -inf`): rotates
/// every point; keeps the confident ones between the height windows, sets aside the
/// confident ones inside a window, counts those below each window. The windows are either
/// disjoint and ordered (`low_w.hi < high_w.lo`) or the same.
///
/// Block by block: a first loop computes ground y of every point (which also tells whether
/// the point is finite) and the block indices of the confident points; a second loop over
/// those classifies them by height and rotates them fully.
#[inline(never)]
fn ground_pass(
    part: &mut Part,
    points: &[Point3<f64>],
    conf: Option<&[f32]>,
    t: f32,
    rows: &[[f64; 3]; 3],
    low_w: RankWindow<f64>,
    high_w: RankWindow<f64>,
) {
    part.kept.clear();
    part.waiting.clear();
    let (mut n_conf, mut below_low, mut below_high) = (0usize, 0usize, 0usize);
    let mut finite = true;
    let [r0, r1, r2] = *rows;
    let [lo_l, hi_l, lo_h, hi_h] = [low_w.lo, low_w.hi, high_w.lo, high_w.hi];
    let mut gys = [0f64; BLOCK];
    let mut idx = [0u8; BLOCK];
    let mut kept = [[0f64; 2]; BLOCK];
    for (b, pb) in points.chunks(BLOCK).enumerate() {
        let cb = match conf {
            Some(c) => c.get(b * BLOCK..b * BLOCK + pb.len()).unwrap_or_default(),
            None => ALL_CONFIDENT.get(..pb.len()).unwrap_or_default(),
        };
        let mut n = 0usize;
        for (i, ((g, p), &c)) in gys.iter_mut().zip(pb).zip(cb).enumerate() {
            *g = dot(&r1, &[p.x, p.y, p.z]);
            // Block indices fit in a byte (BLOCK = 256); n <= i < BLOCK.
            if let Some(slot) = idx.get_mut(n) {
                *slot = i as u8;
            }
            n += usize::from(c > t);
        }
        n_conf += n;
        // A non-finite coordinate makes ground y non-finite (each coefficient of the row
        // either multiplies it to an infinity or to NaN).
        let len = pb.len().min(cb.len());
        finite &= gys
            .get(..len)
            .unwrap_or_default()
            .iter()
            .fold(true, |ok, &v| ok & v.is_finite());
        let (mut nk, mut bl, mut bh) = (0usize, 0u32, 0u32);
        for &i in idx.get(..n).unwrap_or_default() {
            let i = usize::from(i);
            let (Some(p), Some(&gy)) = (pb.get(i), gys.get(i)) else {
                continue;
            };
            let (below_l, above_l, below_h, above_h) = (gy < lo_l, gy > hi_l, gy < lo_h, gy > hi_h);
            bl += u32::from(below_l);
            bh += u32::from(below_h);
            let v = [p.x, p.y, p.z];
            let (gx, gz) = (dot(&r0, &v), dot(&r2, &v));
            if let Some(slot) = kept.get_mut(nk) {
                *slot = [gx, gz];
            }
            let keep = above_l & below_h;
            nk += usize::from(keep);
            if !(keep | below_l | above_h) {
                part.waiting.push([gx, gy, gz]);
            }
        }
        below_low += bl as usize;
        below_high += bh as usize;
        part.kept
            .extend_from_slice(kept.get(..nk).unwrap_or_default());
    }
    part.confident = n_conf;
    part.below_low = below_low;
    part.below_high = below_high;
    part.finite = finite;
}

/// The height band from the windows' tallies; `None` when a window missed its ranks or the
/// classification of pass 2 does not hold for the exact band.
#[inline(never)]
fn height_band(
    parts: &[Part],
    n_conf: usize,
    low_w: RankWindow<f64>,
    high_w: RankWindow<f64>,
    params: &DensityParams,
) -> Result<Option<HeightBand>, DensityError> {
    let err = stats_error(FilterStage::Height);
    let mut low_t = WindowTally::default();
    let mut high_t = WindowTally::default();
    for part in parts {
        low_t.below += part.below_low;
        high_t.below += part.below_high;
        for g in &part.waiting {
            if low_w.contains(g[1]) {
                low_t.inside.push(g[1]);
            }
            if high_w.contains(g[1]) {
                high_t.inside.push(g[1]);
            }
        }
    }
    let low = stats::percentile_in_window(n_conf, params.height_percentile_min, &mut low_t)
        .map_err(&err)?;
    let high = stats::percentile_in_window(n_conf, params.height_percentile_max, &mut high_t)
        .map_err(&err)?;
    let (Some(low_m), Some(high_m)) = (low, high) else {
        return Ok(None);
    };
    // Dropped below the low window: y < lo <= low. Dropped above the high window:
    // y > hi >= high. Kept between the windows: low <= low_w.hi < y < high_w.lo <= high.
    let holds =
        low_w.lo <= low_m && low_m <= low_w.hi && high_w.lo <= high_m && high_m <= high_w.hi;
    Ok(holds.then_some(HeightBand { low_m, high_m }))
}

/// Pass 3 over one part: counts the kept points below each horizontal window and keeps those
/// inside (x windows keep `(x, z)`, z windows `(z, x)`).
#[inline(never)]
fn horizontal_pass(part: &mut Part, w: &[RankWindow<f64>; 4]) {
    let Part {
        kept,
        below_xz,
        inside_xz,
        ..
    } = part;
    for v in inside_xz.iter_mut() {
        v.clear();
    }
    let mut below = [0usize; 4];
    for &[x, z] in kept.iter() {
        below[0] += usize::from(w[0].is_below(x));
        below[1] += usize::from(w[1].is_below(x));
        below[2] += usize::from(w[2].is_below(z));
        below[3] += usize::from(w[3].is_below(z));
        let inside = [
            w[0].contains(x),
            w[1].contains(x),
            w[2].contains(z),
            w[3].contains(z),
        ];
        if inside[0] | inside[1] | inside[2] | inside[3] {
            for (j, (&is_in, list)) in inside.iter().zip(inside_xz.iter_mut()).enumerate() {
                if is_in {
                    list.push(if j < 2 { [x, z] } else { [z, x] });
                }
            }
        }
    }
    *below_xz = below;
}

/// The horizontal percentile box and the extent of the kept points inside it; `None` when a
/// window missed its ranks or does not bound the extent.
#[inline(never)]
fn horizontal_box(
    parts: &[Part],
    n_height: usize,
    windows: &[RankWindow<f64>; 4],
    q: f64,
) -> Result<Option<(Extent, Extent)>, DensityError> {
    let err = stats_error(FilterStage::Horizontal);
    let mut thresholds = [0f64; 4];
    for (j, threshold) in thresholds.iter_mut().enumerate() {
        let mut tally = WindowTally::default();
        for part in parts {
            tally.below += part.below_xz.get(j).copied().unwrap_or(0);
            if let Some(list) = part.inside_xz.get(j) {
                tally.inside.extend(list.iter().map(|pair| pair[0]));
            }
        }
        let q_j = if j % 2 == 0 { q } else { 100.0 - q };
        match stats::percentile_in_window(n_height, q_j, &mut tally).map_err(&err)? {
            Some(v) => *threshold = v,
            None => return Ok(None),
        }
    }
    let [min_x, max_x, min_z, max_z] = thresholds;
    let bounds = Extent {
        min_x,
        max_x,
        min_z,
        max_z,
    };
    let inbox = |x: f64, z: f64| min_x <= x && x <= max_x && min_z <= z && z <= max_z;
    // The extreme of the kept points inside the box, from the window next to its bound: every
    // kept point outside that window is beyond the window, so farther inside the box.
    let extreme = |j: usize, lower: bool| -> Option<f64> {
        let w = windows.get(j)?;
        let bound = *thresholds.get(j)?;
        let bounded = if lower { w.lo <= bound } else { bound <= w.hi };
        if !bounded {
            return None;
        }
        let candidates = parts
            .iter()
            .filter_map(|p| p.inside_xz.get(j))
            .flatten()
            .filter(|pair| {
                if j < 2 {
                    inbox(pair[0], pair[1])
                } else {
                    inbox(pair[1], pair[0])
                }
            })
            .map(|pair| pair[0]);
        let best = candidates.clone().reduce(|a, b| {
            if lower {
                if b < a { b } else { a }
            } else if b > a {
                b
            } else {
                a
            }
        })?;
        // The plain filters keep the first of equal extremes in input order: with both signed
        // zeros among the extremes that order is unknown here.
        if best == 0.0 {
            let (neg, pos) = candidates
                .filter(|v| *v == 0.0)
                .fold((false, false), |(n, p), v| {
                    (n | v.is_sign_negative(), p | v.is_sign_positive())
                });
            if neg && pos {
                return None;
            }
        }
        Some(best)
    };
    let (Some(ex0), Some(ex1), Some(ez0), Some(ez1)) = (
        extreme(0, true),
        extreme(1, false),
        extreme(2, true),
        extreme(3, false),
    ) else {
        return Ok(None);
    };
    let extent = Extent {
        min_x: ex0,
        max_x: ex1,
        min_z: ez0,
        max_z: ez1,
    };
    Ok(Some((bounds, extent)))
}

/// Pass 4 over one part: the kept points inside the box, counted per pixel.
#[inline(never)]
fn render_pass(part: &mut Part, b: &Extent, projection: &Projection) {
    let size = projection.size_px as usize;
    let Part {
        kept,
        counts,
        horizontal,
        rendered,
        ..
    } = part;
    counts.clear();
    counts.resize(size * size, 0);
    let last = f64::from(projection.size_px) - 1.0;
    let (scale, min_x, min_z) = (projection.scale, projection.min_x, projection.min_z);
    let (cx, cz) = (projection.cx, projection.cz);
    let side = i32::try_from(projection.size_px).unwrap_or(i32::MAX);
    let (mut inside_box, mut inside_image) = (0usize, 0usize);
    let mut slots = [render::OUTSIDE; BLOCK];
    for block in kept.chunks(BLOCK) {
        for (slot, &[x, z]) in slots.iter_mut().zip(block) {
            let keep = b.min_x <= x && x <= b.max_x && b.min_z <= z && z <= b.max_z;
            inside_box += usize::from(keep);
            let u = (x - min_x) * scale + cx;
            let v = last - ((z - min_z) * scale + cz);
            let s = render::pixel_slot(u, v, side);
            *slot = if keep { s } else { render::OUTSIDE };
        }
        for &slot in slots.get(..block.len()).unwrap_or_default() {
            if let Some(c) = counts.get_mut(slot as usize) {
                *c = c.saturating_add(1);
                inside_image += 1;
            }
        }
    }
    *horizontal = inside_box;
    *rendered = inside_image;
}
