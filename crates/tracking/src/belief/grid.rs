//! The grid a belief lives on: square cells over the drawing and bins of yaw.
//!
//! A cell indexes where one point fixed in odom (the belief's anchor, [`super::Belief`])
//! lies on the drawing, in floorplan pixels divided by the cell side (`i` right, `j` down, as
//! the drawing's pixels); a yaw bin indexes the yaw of `map <- odom`. Bin `k` is centred on
//! `k * 2 pi / bins`.

use std::f64::consts::TAU;

/// Cells over the drawing and yaw bins.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeliefGrid {
    /// Cell side, floorplan pixels.
    pub cell_px: f64,
    /// Cells across (the drawing's width / `cell_px`, rounded up).
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Yaw bins over the full circle.
    pub yaw_bins: usize,
}

impl BeliefGrid {
    /// The grid of a `width_px x height_px` drawing at `cell_px` per cell and `yaw_bins`.
    pub fn new(width_px: u32, height_px: u32, cell_px: f64, yaw_bins: usize) -> Option<Self> {
        if !(cell_px.is_finite() && cell_px > 0.0) || yaw_bins == 0 {
            return None;
        }
        let cells = |n: u32| (f64::from(n) / cell_px).ceil().max(1.0) as usize;
        Some(Self {
            cell_px,
            width: cells(width_px),
            height: cells(height_px),
            yaw_bins,
        })
    }

    /// Cells of one yaw slice.
    pub fn slice_len(&self) -> usize {
        self.width * self.height
    }

    /// Every cell of every slice.
    pub fn len(&self) -> usize {
        self.slice_len() * self.yaw_bins
    }

    /// Whether the grid holds no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The width of a yaw bin, radians.
    pub fn bin_rad(&self) -> f64 {
        TAU / self.yaw_bins as f64
    }

    /// The yaw at the centre of bin `k`, radians in [0, 2 pi).
    pub fn yaw_of(&self, k: usize) -> f64 {
        k as f64 * self.bin_rad()
    }

    /// The bin whose centre is nearest `yaw`.
    pub fn bin_of(&self, yaw: f64) -> usize {
        let b = (yaw.rem_euclid(TAU) / self.bin_rad()).round() as usize;
        b % self.yaw_bins
    }

    /// The floorplan pixel at the centre of cell `(i, j)`.
    pub fn centre_px(&self, i: usize, j: usize) -> (f64, f64) {
        (
            (i as f64 + 0.5) * self.cell_px,
            (j as f64 + 0.5) * self.cell_px,
        )
    }

    /// The (fractional) cell coordinates of floorplan pixel `(u, v)`: cell `(i, j)`'s centre is
    /// at `(i, j)`.
    pub fn cell_of_px(&self, u: f64, v: f64) -> (f64, f64) {
        (u / self.cell_px - 0.5, v / self.cell_px - 0.5)
    }

    /// The index of cell `(i, j)` of bin `k`.
    pub fn index(&self, k: usize, i: usize, j: usize) -> usize {
        (k * self.height + j) * self.width + i
    }

    /// `(k, i, j)` of an index.
    pub fn unindex(&self, index: usize) -> (usize, usize, usize) {
        let slice = self.slice_len().max(1);
        let k = index / slice;
        let rest = index % slice;
        (k, rest % self.width.max(1), rest / self.width.max(1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_bins_and_indices_round_trip() {
        let g = BeliefGrid::new(1001, 400, 4.0, 72).unwrap();
        assert_eq!((g.width, g.height, g.len()), (251, 100, 251 * 100 * 72));
        assert_eq!(g.bin_of(g.yaw_of(17)), 17);
        assert_eq!(g.bin_of(-1e-9), 0);
        assert_eq!(g.bin_of(TAU - 0.01), 0);
        let idx = g.index(5, 7, 9);
        assert_eq!(g.unindex(idx), (5, 7, 9));
        let (u, v) = g.centre_px(7, 9);
        assert_eq!(g.cell_of_px(u, v), (7.0, 9.0));
        assert!(BeliefGrid::new(10, 10, 0.0, 72).is_none());
        assert!(BeliefGrid::new(10, 10, 1.0, 0).is_none());
    }
}
