//! Places on a belief: modes, each the mass of a neighbourhood of cells and yaw bins with its
//! mean cell and mean yaw.
//!
//! One pass sums the belief into blocks (a block spans the radius in cells and in yaw bins),
//! with each block's mass-weighted centroid; modes are then grown greedily from the heaviest
//! block over its unclaimed neighbours (one block each way, yaw circular). The mass of a mode
//! is that of its blocks, so a place is counted once, and the cost is one pass over the grid.

use super::BeliefGrid;

/// A place on the belief.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    /// Probability mass of the mode.
    pub mass: f64,
    /// Mean cell column (fractional).
    pub i: f64,
    /// Mean cell row (fractional).
    pub j: f64,
    /// Mean yaw of `map <- odom`, radians in (-pi, pi].
    pub yaw: f64,
    /// The spread of its mass: covariance of (i, j), cells squared, as `[ii, jj, ij]` ...
    pub cell_cov: [f64; 3],
    /// ... and the circular variance of its yaw, `-2 ln R` (radians squared for small spreads).
    pub yaw_var: f64,
}

/// Sums of one block.
#[derive(Debug, Clone, Copy, Default)]
struct Block {
    mass: f64,
    si: f64,
    sj: f64,
    sii: f64,
    sjj: f64,
    sij: f64,
    cos: f64,
    sin: f64,
}

/// The modes of `p` on `grid` with neighbourhoods of `radius_cells` and `radius_bins`, at
/// most `max_modes`, heaviest first; modes lighter than 1e-9 are left out.
pub fn modes(
    p: &[f32],
    grid: &BeliefGrid,
    radius_cells: f64,
    radius_bins: usize,
    max_modes: usize,
) -> Vec<Mode> {
    let bs = radius_cells.round().max(1.0) as usize;
    let bb = radius_bins.max(1);
    let (nbx, nby) = (grid.width.div_ceil(bs), grid.height.div_ceil(bs));
    let nbk = grid.yaw_bins.div_ceil(bb);
    let mut blocks = vec![Block::default(); nbx * nby * nbk];
    let index = |bk: usize, bj: usize, bi: usize| (bk * nby + bj) * nbx + bi;
    for k in 0..grid.yaw_bins {
        let (s, c) = grid.yaw_of(k).sin_cos();
        let bk = k / bb;
        for j in 0..grid.height {
            let row = grid.index(k, 0, j);
            let bj = j / bs;
            for i in 0..grid.width {
                let v = f64::from(p[row + i]);
                if v == 0.0 {
                    continue;
                }
                let b = &mut blocks[index(bk, bj, i / bs)];
                b.mass += v;
                let (fi, fj) = (i as f64, j as f64);
                b.si += v * fi;
                b.sj += v * fj;
                b.sii += v * fi * fi;
                b.sjj += v * fj * fj;
                b.sij += v * fi * fj;
                b.cos += v * c;
                b.sin += v * s;
            }
        }
    }
    let mut order: Vec<usize> = (0..blocks.len()).collect();
    order.sort_by(|&a, &b| blocks[b].mass.total_cmp(&blocks[a].mass));
    let mut claimed = vec![false; blocks.len()];
    let mut out = Vec::new();
    for seed in order {
        if out.len() >= max_modes {
            break;
        }
        if claimed[seed] || blocks[seed].mass < 1e-9 {
            continue;
        }
        let (bk, rest) = (seed / (nbx * nby), seed % (nbx * nby));
        let (bj, bi) = (rest / nbx, rest % nbx);
        let mut sum = Block::default();
        for dk in [nbk - 1, 0, 1] {
            let k = (bk + dk) % nbk;
            for dj in -1i64..=1 {
                for di in -1i64..=1 {
                    let (j, i) = (bj as i64 + dj, bi as i64 + di);
                    if j < 0 || i < 0 || j >= nby as i64 || i >= nbx as i64 {
                        continue;
                    }
                    let b = index(k, j as usize, i as usize);
                    if claimed[b] {
                        continue;
                    }
                    claimed[b] = true;
                    let x = blocks[b];
                    sum.mass += x.mass;
                    sum.si += x.si;
                    sum.sj += x.sj;
                    sum.sii += x.sii;
                    sum.sjj += x.sjj;
                    sum.sij += x.sij;
                    sum.cos += x.cos;
                    sum.sin += x.sin;
                }
            }
        }
        if sum.mass > 0.0 {
            let m = sum.mass;
            let (mi, mj) = (sum.si / m, sum.sj / m);
            let r = (sum.cos.hypot(sum.sin) / m).clamp(1e-12, 1.0);
            out.push(Mode {
                mass: m,
                i: mi,
                j: mj,
                yaw: sum.sin.atan2(sum.cos),
                cell_cov: [
                    (sum.sii / m - mi * mi).max(0.0),
                    (sum.sjj / m - mj * mj).max(0.0),
                    sum.sij / m - mi * mj,
                ],
                yaw_var: -2.0 * r.ln(),
            });
        }
    }
    out
}

/// The mass within `radius_cells` (Euclidean) of `(i, j)` and within `radius_bins` of bin `k`
/// (circular).
pub fn mass_near(
    p: &[f32],
    grid: &BeliefGrid,
    k: usize,
    i: f64,
    j: f64,
    radius_cells: f64,
    radius_bins: usize,
) -> f64 {
    let r = radius_cells.max(0.0);
    let (i0, i1) = ((i - r).floor().max(0.0) as usize, (i + r).ceil() as usize);
    let (j0, j1) = ((j - r).floor().max(0.0) as usize, (j + r).ceil() as usize);
    let bins = grid.yaw_bins;
    let span = (2 * radius_bins + 1).min(bins);
    let mut mass = 0.0;
    for t in 0..span {
        let kk = (k + bins * (radius_bins / bins + 1) + t - radius_bins) % bins;
        for jj in j0..=j1.min(grid.height.saturating_sub(1)) {
            for ii in i0..=i1.min(grid.width.saturating_sub(1)) {
                let (dx, dy) = (ii as f64 - i, jj as f64 - j);
                if dx * dx + dy * dy <= r * r {
                    mass += f64::from(p[grid.index(kk, ii, jj)]);
                }
            }
        }
    }
    mass
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_places_are_two_modes_with_their_mass() {
        let g = BeliefGrid::new(60, 40, 1.0, 36).unwrap();
        let mut p = vec![0.0f32; g.len()];
        for (k, i, j, v) in [
            (3, 10, 10, 0.3),
            (3, 11, 10, 0.3),
            (4, 10, 11, 0.1),
            (20, 45, 30, 0.3),
        ] {
            p[g.index(k, i, j)] = v;
        }
        let m = modes(&p, &g, 3.0, 2, 5);
        assert_eq!(m.len(), 2, "{m:?}");
        assert!((m[0].mass - 0.7).abs() < 1e-6, "{m:?}");
        assert!(
            (m[0].i - 10.43).abs() < 0.02 && (m[0].j - 10.14).abs() < 0.02,
            "{m:?}"
        );
        assert!((m[1].mass - 0.3).abs() < 1e-6 && (m[1].i - 45.0).abs() < 1e-9);
        assert!(
            (m[1].yaw - g.yaw_of(20)).abs() < 1e-6
                || (m[1].yaw + std::f64::consts::TAU - g.yaw_of(20)).abs() < 1e-6
        );
        // Spread: i over {10, 11, 10} with weights {3, 3, 1} / 7.
        let (w, mi): ([f64; 3], f64) = ([0.3, 0.3, 0.1], 10.0 + 0.3 / 0.7);
        let var_i =
            (w[0] * (10.0 - mi).powi(2) + w[1] * (11.0 - mi).powi(2) + w[2] * (10.0 - mi).powi(2))
                / 0.7;
        assert!((m[0].cell_cov[0] - var_i).abs() < 1e-6, "{m:?}");
        assert!(m[1].cell_cov[0].abs() < 1e-9 && m[1].yaw_var.abs() < 1e-9);
        let near = mass_near(&p, &g, 3, 10.0, 10.0, 1.5, 1);
        assert!((near - 0.7).abs() < 1e-6, "{near}");
        // Across yaw 0: bin 35 and bin 0 are neighbours.
        let mut q = vec![0.0f32; g.len()];
        q[g.index(35, 5, 5)] = 0.5;
        q[g.index(0, 5, 5)] = 0.5;
        assert!((mass_near(&q, &g, 0, 5.0, 5.0, 1.0, 1) - 1.0).abs() < 1e-6);
        let m = modes(&q, &g, 2.0, 2, 5);
        assert!((m[0].mass - 1.0).abs() < 1e-6, "{m:?}");
    }
}
