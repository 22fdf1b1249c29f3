//! The belief's transition: a sub-cell shift of a yaw slice (bilinear), a Gaussian blur of
//! every slice in x and y (separable), and a circular Gaussian blur over yaw. Mass that moves
//! off the grid is lost (the next normalisation gives it back to what stays).

use super::BeliefGrid;

/// Blurs narrower than this (cells or bins) are skipped: they would move no visible mass.
const MIN_SIGMA: f64 = 0.25;
/// Kernels reach this many standard deviations.
const KERNEL_SIGMAS: f64 = 3.0;
/// Cells blurred over yaw at once (a block of every bin of these cells is kept in a buffer).
const YAW_BLOCK: usize = 4096;

/// Moves the content of a `width x height` slice by `(dx, dy)` cells: `new(i, j) = old(i - dx,
/// j - dy)`, bilinear. `scratch` is reused (resized to the slice).
pub fn shift_slice(
    slice: &mut [f32],
    scratch: &mut Vec<f32>,
    width: usize,
    height: usize,
    dx: f64,
    dy: f64,
) {
    if dx == 0.0 && dy == 0.0 {
        return;
    }
    scratch.clear();
    scratch.resize(slice.len(), 0.0);
    let (fx, fy) = (dx.floor(), dy.floor());
    let (ax, ay) = ((dx - fx) as f32, (dy - fy) as f32);
    let (ix, iy) = (fx as i64, fy as i64);
    // Each old cell spreads to the four cells around its new position.
    let weights = [
        (0, 0, (1.0 - ax) * (1.0 - ay)),
        (1, 0, ax * (1.0 - ay)),
        (0, 1, (1.0 - ax) * ay),
        (1, 1, ax * ay),
    ];
    for (ox, oy, w) in weights {
        if w == 0.0 {
            continue;
        }
        let sx = ix + ox;
        let sy = iy + oy;
        for j in 0..height as i64 {
            let nj = j + sy;
            if nj < 0 || nj >= height as i64 {
                continue;
            }
            let src = &slice[j as usize * width..(j as usize + 1) * width];
            let dst = &mut scratch[nj as usize * width..(nj as usize + 1) * width];
            let lo = (-sx).max(0) as usize;
            let hi = (width as i64 - sx).min(width as i64).max(0) as usize;
            for (i, &s) in src.iter().enumerate().take(hi).skip(lo) {
                let ni = (i as i64 + sx) as usize;
                dst[ni] += w * s;
            }
        }
    }
    slice.copy_from_slice(scratch);
}

/// A normalised Gaussian kernel of `sigma`, radius `3 sigma`.
fn kernel(sigma: f64) -> Vec<f32> {
    let radius = (KERNEL_SIGMAS * sigma).ceil().max(1.0) as usize;
    let mut k: Vec<f64> = (0..=2 * radius)
        .map(|t| {
            let x = t as f64 - radius as f64;
            (-0.5 * (x / sigma).powi(2)).exp()
        })
        .collect();
    let sum: f64 = k.iter().sum();
    for v in &mut k {
        *v /= sum;
    }
    k.into_iter().map(|v| v as f32).collect()
}

/// Convolves `row` (length `n`, stride `stride`) with `k` into `out`, zero outside.
fn convolve_strided(src: &[f32], out: &mut [f32], n: usize, stride: usize, k: &[f32]) {
    let r = (k.len() / 2) as i64;
    for t in 0..n as i64 {
        let mut acc = 0.0f32;
        for (q, &w) in k.iter().enumerate() {
            let s = t + q as i64 - r;
            if s >= 0 && s < n as i64 {
                acc += w * src[s as usize * stride];
            }
        }
        out[t as usize * stride] = acc;
    }
}

/// Blurs every yaw slice by a Gaussian of `sigma` cells in x and y.
pub fn blur_slices(p: &mut [f32], scratch: &mut Vec<f32>, grid: &BeliefGrid, sigma: f64) {
    if !(sigma.is_finite() && sigma >= MIN_SIGMA) {
        return;
    }
    let k = kernel(sigma);
    let (w, h) = (grid.width, grid.height);
    scratch.clear();
    scratch.resize(grid.slice_len(), 0.0);
    for slice in p.chunks_exact_mut(grid.slice_len()) {
        if slice.iter().all(|&v| v == 0.0) {
            continue;
        }
        for j in 0..h {
            let row = j * w;
            convolve_strided(&slice[row..row + w], &mut scratch[row..row + w], w, 1, &k);
        }
        for i in 0..w {
            convolve_strided(&scratch[i..], &mut slice[i..], h, w, &k);
        }
    }
}

/// Blurs over yaw (circularly) by a Gaussian of `sigma` bins.
pub fn blur_yaw(p: &mut [f32], scratch: &mut Vec<f32>, grid: &BeliefGrid, sigma: f64) {
    if !(sigma.is_finite() && sigma >= MIN_SIGMA) {
        return;
    }
    let bins = grid.yaw_bins;
    let k = kernel(sigma.min(bins as f64));
    let r = k.len() / 2;
    let slice = grid.slice_len();
    let mut start = 0;
    while start < slice {
        let n = YAW_BLOCK.min(slice - start);
        scratch.clear();
        scratch.resize(n * bins, 0.0);
        for b in 0..bins {
            let src = &p[b * slice + start..b * slice + start + n];
            for (q, &w) in k.iter().enumerate() {
                let to = (b + q + bins * (r / bins + 1) - r) % bins;
                let dst = &mut scratch[to * n..(to + 1) * n];
                for (d, &s) in dst.iter_mut().zip(src) {
                    *d += w * s;
                }
            }
        }
        for b in 0..bins {
            p[b * slice + start..b * slice + start + n]
                .copy_from_slice(&scratch[b * n..(b + 1) * n]);
        }
        start += n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shift_moves_mass_by_fractions_of_a_cell() {
        let (w, h) = (8, 6);
        let mut s = vec![0.0f32; w * h];
        s[2 * w + 3] = 1.0;
        let mut scratch = Vec::new();
        shift_slice(&mut s, &mut scratch, w, h, 1.5, -1.0);
        assert!(
            (s[w + 4] - 0.5).abs() < 1e-6 && (s[w + 5] - 0.5).abs() < 1e-6,
            "{s:?}"
        );
        assert!((s.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        shift_slice(&mut s, &mut scratch, w, h, 10.0, 0.0);
        assert_eq!(s.iter().sum::<f32>(), 0.0, "off the grid");
    }

    #[test]
    fn blurs_keep_mass_and_spread_as_asked() {
        let g = BeliefGrid::new(40, 40, 1.0, 36).unwrap();
        let mut p = vec![0.0f32; g.len()];
        p[g.index(35, 20, 20)] = 1.0;
        let mut scratch = Vec::new();
        blur_slices(&mut p, &mut scratch, &g, 2.0);
        blur_yaw(&mut p, &mut scratch, &g, 1.5);
        let total: f32 = p.iter().sum();
        assert!((total - 1.0).abs() < 1e-4, "{total}");
        // Circular over yaw: bin 35's neighbour across 0 got mass.
        let bin0: f32 = p[0..g.slice_len()].iter().sum();
        assert!(bin0 > 0.05, "{bin0}");
        // The x variance is sigma^2 = 4 cells^2.
        let mut var = 0.0f64;
        for (idx, &v) in p.iter().enumerate() {
            let (_, i, _) = g.unindex(idx);
            var += f64::from(v) * (i as f64 - 20.0).powi(2);
        }
        assert!((var - 4.0).abs() < 0.3, "{var}");
    }
}
