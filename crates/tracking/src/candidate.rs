//! What the tracker takes from a chunk: the alignments the matcher found, as the cameras each
//! one puts in the map.

use fpl_core::frames::{Rigid3, Sim2};

/// One candidate alignment of a scene: rank 0 is the fitted alignment (when RANSAC accepted
/// it), ranks 1.. the matcher's distinct alternatives, each with the views' cameras it implies.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneCandidate {
    /// 0 = the fitted alignment, 1.. = the matcher's alternatives in its order.
    pub rank: usize,
    /// The matcher's score: its confidence for rank 0, the fit quality of an alternative.
    pub score: f64,
    /// Density px -> original floorplan px.
    pub plan_from_density: Sim2,
    /// Each view's camera in the map under this candidate.
    pub map_from_cameras: Vec<Rigid3>,
}
