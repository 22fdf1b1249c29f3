//! A dense belief over `map <- odom` (method.md §1.8: F3Loc's and UnLoc's histogram filter,
//! done for drifting odometry, kidnapping and the wrong drawing).
//!
//! The belief holds a probability for every cell of a [`BeliefGrid`] (where a point fixed in
//! odom, the *anchor*, lies on the drawing) and every yaw bin of `map <- odom`, plus the mass of
//! "no place on this drawing" (the null: a wrong floorplan, or a robot carried off what the
//! drawing shows). `map <- odom` is static up to odometry drift, so between chunks:
//!
//! - [`Belief::predict`] moves the anchor to the robot's newest position in odom: each yaw
//!   slice shifts by that motion rotated into its yaw (one shift per slice, bilinear), then
//!   diffuses by the drift of the travel (a Gaussian in x, y of `drift_m_per_m` per metre, a
//!   circular one over yaw of `drift_rad_per_rad` per radian turned and `drift_rad_per_m` per
//!   metre: yaw drift turns `map <- odom` about the robot, which is the anchor); a share of the
//!   mass that grows with travel is spread uniformly over the drawing (the robot may have been
//!   carried), and a share moves to the null and back.
//! - [`Belief::update`] multiplies in one chunk's evidence, a log-likelihood ratio per cell
//!   ([`crate::evidence::LlrVolume`]: right vs wrong, calibrated) on the places; the null's
//!   odds move by the caller's ratio (how well the chunk fits where the robot was expected).
//!   Chunks hold disjoint views, so every view is counted once.
//!
//! [`Belief::modes`] reads places (mass within a radius) off the grid.

pub mod diffuse;
pub mod grid;
pub mod modes;

pub use grid::BeliefGrid;
pub use modes::Mode;

use crate::evidence::LlrVolume;
use nalgebra::{Matrix2, Vector2};
use thiserror::Error;

/// Why a belief cannot be made or updated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BeliefError {
    /// The evidence was computed on another grid.
    #[error("evidence on a {got_w} x {got_h} x {got_k} grid, the belief has {w} x {h} x {k}")]
    GridMismatch {
        /// Evidence width.
        got_w: usize,
        /// Evidence height.
        got_h: usize,
        /// Evidence yaw bins.
        got_k: usize,
        /// Belief width.
        w: usize,
        /// Belief height.
        h: usize,
        /// Belief yaw bins.
        k: usize,
    },
    /// The grid would hold more cells than the budget.
    #[error("a belief of {cells} cells is above the budget of {max} cells")]
    TooLarge {
        /// Cells asked for.
        cells: usize,
        /// The budget.
        max: usize,
    },
    /// A motion or a prior is not finite.
    #[error("{what} is not finite")]
    NotFinite {
        /// What.
        what: &'static str,
    },
}

/// How the belief moves between chunks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// The robot's new position in odom (the new anchor), metres.
    pub anchor_odom: Vector2<f64>,
    /// Path length since the previous chunk, metres.
    pub travelled_m: f64,
    /// Absolute turning since the previous chunk, radians.
    pub turned_rad: f64,
}

/// The belief's rates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefRates {
    /// Translation drift, standard deviation per metre travelled.
    pub drift_m_per_m: f64,
    /// Yaw drift per radian turned.
    pub drift_rad_per_rad: f64,
    /// Yaw drift per metre travelled.
    pub drift_rad_per_m: f64,
    /// Probability per metre that the robot was carried somewhere else (uniform re-spread).
    pub kidnap_per_m: f64,
    /// Probability per metre that the drawing stops explaining the views (mass to the null).
    pub null_per_m: f64,
    /// Prior mass of the null at the start.
    pub null_prior: f64,
}

/// A belief over `map <- odom` (module doc).
#[derive(Debug, Clone)]
pub struct Belief {
    grid: BeliefGrid,
    rates: BeliefRates,
    /// Probability of each cell, [`BeliefGrid::index`] order; with `null` it sums to 1.
    p: Vec<f32>,
    null: f64,
    /// The odom point the cells locate, metres.
    anchor_odom: Vector2<f64>,
    /// A map displacement (metres) as a floorplan pixel displacement (u right, v down).
    px_from_map: Matrix2<f64>,
    /// Scratch space of one slice.
    scratch: Vec<f32>,
    /// Nothing has been learnt since the start or the last reset.
    uniform: bool,
}

/// Largest belief held, cells (about 200 MB with its scratch: a 100 m x 100 m floor at 0.2 m
/// and 72 yaw bins is 18 M cells).
pub const MAX_CELLS: usize = 25_000_000;

impl Belief {
    /// A uniform belief over `grid` with the null's prior mass, anchored at `anchor_odom`.
    /// `px_from_map` turns a map displacement (metres) into floorplan pixels.
    pub fn new(
        grid: BeliefGrid,
        rates: BeliefRates,
        anchor_odom: Vector2<f64>,
        px_from_map: Matrix2<f64>,
    ) -> Result<Self, BeliefError> {
        if grid.len() > MAX_CELLS {
            return Err(BeliefError::TooLarge {
                cells: grid.len(),
                max: MAX_CELLS,
            });
        }
        if !(anchor_odom.iter().all(|v| v.is_finite()) && px_from_map.iter().all(|v| v.is_finite()))
        {
            return Err(BeliefError::NotFinite { what: "the anchor" });
        }
        let null = rates.null_prior.clamp(0.0, 1.0);
        let each = ((1.0 - null) / grid.len().max(1) as f64) as f32;
        Ok(Self {
            grid,
            rates,
            p: vec![each; grid.len()],
            null,
            anchor_odom,
            px_from_map,
            scratch: Vec::new(),
            uniform: true,
        })
    }

    /// The grid.
    pub fn grid(&self) -> &BeliefGrid {
        &self.grid
    }

    /// The probability of every cell.
    pub fn probabilities(&self) -> &[f32] {
        &self.p
    }

    /// The null's mass.
    pub fn null(&self) -> f64 {
        self.null
    }

    /// The anchor, metres in odom.
    pub fn anchor_odom(&self) -> Vector2<f64> {
        self.anchor_odom
    }

    /// Back to uniform with the null's prior (global localization from scratch).
    pub fn reset(&mut self) {
        self.null = self.rates.null_prior.clamp(0.0, 1.0);
        let each = ((1.0 - self.null) / self.grid.len().max(1) as f64) as f32;
        self.p.fill(each);
        self.uniform = true;
    }

    /// The cell displacement of an odom displacement `d` in yaw slice `k`.
    pub fn cell_shift(&self, k: usize, d: &Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.grid.yaw_of(k).sin_cos();
        let map = Vector2::new(c * d.x - s * d.y, s * d.x + c * d.y);
        self.px_from_map * map / self.grid.cell_px
    }

    /// Moves the anchor and diffuses (module doc).
    pub fn predict(&mut self, motion: &Motion) -> Result<(), BeliefError> {
        let finite = motion.anchor_odom.iter().all(|v| v.is_finite())
            && motion.travelled_m.is_finite()
            && motion.turned_rad.is_finite();
        if !finite {
            return Err(BeliefError::NotFinite { what: "the motion" });
        }
        let d = motion.anchor_odom - self.anchor_odom;
        self.anchor_odom = motion.anchor_odom;
        if self.uniform {
            // A uniform belief is uniform about any anchor: nothing moves.
            return Ok(());
        }
        let g = self.grid;
        let places_before: f64 = self.p.iter().map(|&v| f64::from(v)).sum();
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.resize(g.slice_len(), 0.0);
        for k in 0..g.yaw_bins {
            let shift = self.cell_shift(k, &d);
            let slice = &mut self.p[k * g.slice_len()..(k + 1) * g.slice_len()];
            diffuse::shift_slice(slice, &mut scratch, g.width, g.height, shift.x, shift.y);
        }
        let r = &self.rates;
        let sigma_px = r.drift_m_per_m * motion.travelled_m * self.px_per_m();
        let sigma_cells = sigma_px / g.cell_px;
        let sigma_bins = (r.drift_rad_per_rad * motion.turned_rad
            + r.drift_rad_per_m * motion.travelled_m)
            / g.bin_rad();
        diffuse::blur_slices(&mut self.p, &mut scratch, &g, sigma_cells);
        diffuse::blur_yaw(&mut self.p, &mut scratch, &g, sigma_bins);
        self.scratch = scratch;
        // Places whose anchor left the grid would put the robot off the drawing: they are
        // impossible, not "no place", so the places keep their total mass.
        let places_after: f64 = self.p.iter().map(|&v| f64::from(v)).sum();
        if places_after > 0.0 && places_before > 0.0 {
            let scale = (places_before / places_after) as f32;
            for v in &mut self.p {
                *v *= scale;
            }
        }
        let kidnap = (1.0 - (-r.kidnap_per_m * motion.travelled_m).exp()).clamp(0.0, 1.0);
        let to_null = (1.0 - (-r.null_per_m * motion.travelled_m).exp()).clamp(0.0, 1.0);
        self.mix(kidnap, to_null);
        Ok(())
    }

    /// Spreads `share` of the places' mass uniformly over the drawing (the robot may have been
    /// carried anywhere); the null keeps its mass.
    pub fn respread(&mut self, share: f64) {
        if self.uniform {
            return;
        }
        self.mix(share.clamp(0.0, 1.0), 0.0);
    }

    /// Floorplan pixels per metre (the mean scale of `px_from_map`).
    fn px_per_m(&self) -> f64 {
        self.px_from_map.determinant().abs().sqrt()
    }

    /// Spreads `kidnap` of the places' mass uniformly; moves `to_null` of it to the null and the
    /// same share of the null back, uniformly.
    fn mix(&mut self, kidnap: f64, to_null: f64) {
        let places: f64 = self.p.iter().map(|&v| f64::from(v)).sum();
        let n = self.grid.len().max(1) as f64;
        let keep = (1.0 - kidnap) * (1.0 - to_null);
        let back = to_null * self.null;
        let spread = kidnap * (1.0 - to_null) * places + back;
        let uniform = (spread / n) as f32;
        let keep = keep as f32;
        for v in &mut self.p {
            *v = *v * keep + uniform;
        }
        self.null = self.null - back + to_null * places;
        self.normalise();
    }

    /// Multiplies in a chunk's evidence on the places: each cell times its ratio, the places
    /// renormalised to the mass they held (the Bayes update given that the drawing shows the
    /// robot). The null's odds against the places then move by `null_log_ratio` (the caller's
    /// judgement of how well the drawing explains the chunk where the robot was expected:
    /// [`crate::localization`]).
    pub fn update(&mut self, evidence: &LlrVolume, null_log_ratio: f64) -> Result<(), BeliefError> {
        let g = &self.grid;
        if (evidence.width, evidence.height, evidence.yaw_bins) != (g.width, g.height, g.yaw_bins) {
            return Err(BeliefError::GridMismatch {
                got_w: evidence.width,
                got_h: evidence.height,
                got_k: evidence.yaw_bins,
                w: g.width,
                h: g.height,
                k: g.yaw_bins,
            });
        }
        if !null_log_ratio.is_finite() {
            return Err(BeliefError::NotFinite {
                what: "the null's ratio",
            });
        }
        self.uniform = false;
        let before: f64 = self.p.iter().map(|&v| f64::from(v)).sum();
        let max = evidence
            .llr
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(f32::MIN, f32::max);
        let mut after = 0.0f64;
        for (p, &l) in self.p.iter_mut().zip(&evidence.llr) {
            let l = if l.is_finite() { l } else { f32::MIN };
            *p *= (l - max).exp();
            after += f64::from(*p);
        }
        if !(after.is_finite() && after > 0.0 && before > 0.0) {
            self.reset();
            return Ok(());
        }
        let odds = (self.null / before) * null_log_ratio.exp();
        let null = if odds.is_finite() {
            odds / (1.0 + odds)
        } else {
            1.0 - f64::EPSILON
        };
        let scale = ((1.0 - null) / after) as f32;
        for v in &mut self.p {
            *v *= scale;
        }
        self.null = null;
        self.normalise();
        Ok(())
    }

    /// Rescales so that the cells and the null sum to 1.
    fn normalise(&mut self) {
        let places: f64 = self.p.iter().map(|&v| f64::from(v)).sum();
        let total = places + self.null;
        if !(total.is_finite() && total > 0.0) {
            self.reset();
            return;
        }
        let scale = (1.0 / total) as f32;
        for v in &mut self.p {
            *v *= scale;
        }
        self.null /= total;
    }

    /// Multiplies in a Gaussian prior on the anchor's yaw and, per yaw, its cell (an operator's
    /// initial pose) with weight `weight` against the current belief: `p <- (1 - w) p + w N`.
    /// `centre_cell(yaw)` is where the anchor lies if `map <- odom` has that yaw: a pose given
    /// at another place than the anchor swings the anchor's cell with the yaw, so the prior is
    /// a curved ridge, not a blob widened by the lever arm.
    pub fn apply_prior(
        &mut self,
        centre_cell: impl Fn(f64) -> Vector2<f64>,
        yaw: f64,
        sigma_cells: f64,
        sigma_rad: f64,
        weight: f64,
    ) -> Result<(), BeliefError> {
        let ok = yaw.is_finite()
            && sigma_cells.is_finite()
            && sigma_cells > 0.0
            && sigma_rad.is_finite()
            && sigma_rad > 0.0
            && (0.0..=1.0).contains(&weight);
        if !ok {
            return Err(BeliefError::NotFinite { what: "the prior" });
        }
        let g = self.grid;
        let mut prior = vec![0.0f64; g.len()];
        let mut sum = 0.0;
        let radius = (4.0 * sigma_cells).ceil() as i64 + 1;
        for k in 0..g.yaw_bins {
            let dyaw = (g.yaw_of(k) - yaw).sin().atan2((g.yaw_of(k) - yaw).cos());
            let wy = (-0.5 * (dyaw / sigma_rad).powi(2)).exp();
            if wy < 1e-6 {
                continue;
            }
            let centre = centre_cell(g.yaw_of(k));
            if !centre.iter().all(|v| v.is_finite()) {
                return Err(BeliefError::NotFinite { what: "the prior" });
            }
            let (ci, cj) = (centre.x.round() as i64, centre.y.round() as i64);
            for j in (cj - radius).max(0)..=(cj + radius).min(g.height as i64 - 1) {
                for i in (ci - radius).max(0)..=(ci + radius).min(g.width as i64 - 1) {
                    let dx = i as f64 - centre.x;
                    let dy = j as f64 - centre.y;
                    let w = wy * (-0.5 * (dx * dx + dy * dy) / (sigma_cells * sigma_cells)).exp();
                    let idx = g.index(k, i as usize, j as usize);
                    if let Some(slot) = prior.get_mut(idx) {
                        *slot = w;
                        sum += w;
                    }
                }
            }
        }
        if sum <= 0.0 {
            return Err(BeliefError::NotFinite {
                what: "the prior (outside the drawing)",
            });
        }
        let keep = 1.0 - weight;
        for (p, q) in self.p.iter_mut().zip(&prior) {
            *p = (f64::from(*p) * keep + weight * q / sum) as f32;
        }
        self.null *= keep;
        self.uniform = false;
        self.normalise();
        Ok(())
    }

    /// The belief seen from above: per cell the largest probability over yaw, as 8-bit gray
    /// (`width x height`, row-major, 0 = none, 255 = the most probable cell; square-root
    /// scaled so weak places stay visible).
    pub fn top_view(&self) -> Vec<u8> {
        let g = &self.grid;
        let mut top = vec![0.0f32; g.slice_len()];
        for slice in self.p.chunks_exact(g.slice_len().max(1)) {
            for (t, &v) in top.iter_mut().zip(slice) {
                *t = t.max(v);
            }
        }
        let max = top.iter().copied().fold(0.0f32, f32::max);
        if max <= 0.0 {
            return vec![0; top.len()];
        }
        top.iter()
            .map(|&v| ((v / max).sqrt() * 255.0).round().clamp(0.0, 255.0) as u8)
            .collect()
    }

    /// The places of the belief, most probable first (see [`modes::modes`]).
    pub fn modes(&self, radius_cells: f64, radius_bins: usize, max_modes: usize) -> Vec<Mode> {
        modes::modes(&self.p, &self.grid, radius_cells, radius_bins, max_modes)
    }

    /// The mass within `radius_cells` and `radius_bins` of cell `(i, j)` in bin `k`.
    pub fn mass_near(
        &self,
        k: usize,
        i: f64,
        j: f64,
        radius_cells: f64,
        radius_bins: usize,
    ) -> f64 {
        modes::mass_near(&self.p, &self.grid, k, i, j, radius_cells, radius_bins)
    }
}

#[cfg(test)]
mod tests;
