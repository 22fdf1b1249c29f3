//! The matcher interface: what every correspondence backend takes and returns.
//!
//! A matcher turns a chunk's density map and the floorplan into correspondences from density
//! pixels to pixels of the ORIGINAL floorplan image (not the 512 px letterbox: a learned
//! backend maps its letterboxed matches back with
//! [`Letterbox`](fpl_core::floorplan::Letterbox)), which the Sim(2) RANSAC (method.md §1.6)
//! consumes. Backends: `ground_truth` (test instrument, [`super::GroundTruthMatcher`]);
//! `classical` and `learned` (method.md §1.5) implement the same trait.

use super::MatcherError;
use fpl_core::correspondence::Correspondence;
use fpl_core::density::DensityMap;
use fpl_core::frames::Sim2;
use fpl_core::frames::rigid::Rigid3;
use fpl_core::poses::MapGeometry;
use image::RgbImage;
use serde::{Deserialize, Serialize};

/// Everything a matcher may look at for one chunk.
#[derive(Debug, Clone, Copy)]
pub struct MatchInput<'a> {
    /// The chunk's density map (with its ground <-> pixel projection).
    pub density: &'a DensityMap,
    /// The floorplan as decoded, at its original size (not letterboxed).
    pub floorplan: &'a RgbImage,
    /// How the floorplan raster sits in the map frame (same size as `floorplan`).
    pub geometry: &'a MapGeometry,
    /// Where the chunk's cameras stood, density px (empty when unknown, e.g. a bare point
    /// cloud): the classical matcher checks the space they saw through.
    pub view_positions_px: &'a [nalgebra::Point2<f64>],
    /// The views' image stamps (empty when unknown).
    pub view_stamps_ns: &'a [i64],
    /// The views' cameras in the ground frame, in the order of `view_stamps_ns` (empty when
    /// unknown).
    pub ground_from_cameras: &'a [Rigid3],
    /// Whether the scene is metric (a depth reconstruction).
    pub metric: bool,
    /// Seed of every random choice the matcher makes.
    pub seed: u64,
}

impl<'a> MatchInput<'a> {
    /// The input of a density map whose cameras are unknown (a bare point cloud): no view
    /// positions, stamps or ground-frame cameras; a metric scene.
    pub fn without_views(
        density: &'a DensityMap,
        floorplan: &'a RgbImage,
        geometry: &'a MapGeometry,
        seed: u64,
    ) -> Self {
        Self {
            density,
            floorplan,
            geometry,
            view_positions_px: &[],
            view_stamps_ns: &[],
            ground_from_cameras: &[],
            metric: true,
            seed,
        }
    }
}

/// An alternative alignment a matcher considered (structural or symmetric ambiguity,
/// method.md §1.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hypothesis {
    /// Density pixels -> original floorplan pixels.
    pub plan_from_density: Sim2,
    /// The matcher's score of this hypothesis, in [0, 1].
    pub score: f64,
}

/// What a matcher found.
#[derive(Debug, Clone, PartialEq)]
pub struct MatchResult {
    /// Density pixel -> original floorplan pixel matches (continuous, pixel centres at +0.5).
    pub correspondences: Vec<Correspondence>,
    /// The matcher's overall confidence in [0, 1].
    pub score: f64,
    /// Other alignments worth reporting; may be empty.
    pub alternatives: Vec<Hypothesis>,
    /// The backend that produced this result (`ground_truth`, `classical`, `learned`).
    pub backend: &'static str,
}

/// Which alignments a score volume covers: the Sim(2) `plan_from_density` of known `scale`,
/// each rotation of `rotations_rad`, and every translation that puts the density pixel
/// `anchor_density_px` on the centre of a cell of a `width x height` grid of `cell_px` floorplan
/// pixels (cell `(i, j)` centred on `((i + 0.5) cell_px, (j + 0.5) cell_px)`).
#[derive(Debug, Clone, PartialEq)]
pub struct VolumeRequest {
    /// Floorplan pixels per density pixel (known: a metric scene on a metric drawing).
    pub scale: f64,
    /// The rotations of `plan_from_density`, radians.
    pub rotations_rad: Vec<f64>,
    /// The density pixel the cells locate.
    pub anchor_density_px: nalgebra::Point2<f64>,
    /// Cell side, floorplan pixels.
    pub cell_px: f64,
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Only cells within this many cells of `window_centre` (every cell when `None`), for a
    /// search around a known place.
    pub window: Option<VolumeWindow>,
}

/// A part of a volume's cells and rotations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeWindow {
    /// Centre cell (fractional).
    pub centre: nalgebra::Point2<f64>,
    /// Half side, cells.
    pub radius_cells: f64,
}

/// A matcher's score of every alignment of a [`VolumeRequest`], in the backend's own units
/// (a calibration turns them into likelihood ratios), `scores[(k * height + j) * width + i]`
/// for rotation `k` and cell `(i, j)`; cells outside the request's window score NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreVolume {
    /// Cells across.
    pub width: usize,
    /// Cells down.
    pub height: usize,
    /// Rotations (the request's).
    pub rotations: usize,
    /// One score per rotation and cell.
    pub scores: Vec<f32>,
}

impl ScoreVolume {
    /// The score of rotation `k` at cell `(i, j)`.
    pub fn at(&self, k: usize, i: usize, j: usize) -> f32 {
        self.scores
            .get((k * self.height + j) * self.width + i)
            .copied()
            .unwrap_or(f32::NAN)
    }
}

/// A correspondence backend.
pub trait Matcher: Send {
    /// The backend's name, as `matcher.backend` spells it.
    fn name(&self) -> &'static str;

    /// Finds correspondences for one chunk.
    fn find(&self, input: &MatchInput) -> Result<MatchResult, MatcherError>;

    /// Scores every alignment of `request` (the dense evidence of localization over time).
    fn score_volume(
        &self,
        input: &MatchInput,
        request: &VolumeRequest,
    ) -> Result<ScoreVolume, MatcherError> {
        let _ = (input, request);
        Err(MatcherError::NoVolume {
            backend: self.name(),
        })
    }

    /// Refines an alignment already known to within a cell of the belief (`None`: the backend
    /// does not refine, the caller keeps `initial`).
    fn refine(
        &self,
        input: &MatchInput,
        initial: &Sim2,
    ) -> Result<Option<Hypothesis>, MatcherError> {
        let _ = (input, initial);
        Ok(None)
    }
}
