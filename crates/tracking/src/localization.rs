//! Localization over time on the dense belief ([`crate::belief`]): each chunk moves the belief
//! by the odometry travelled since the previous one, multiplies in the chunk's evidence, reads
//! the places off it, and decides what the robot may act on.
//!
//! A chunk is three calls, because the evidence is computed by the caller (the engine holds the
//! matcher and the chunk's scene):
//! 1. [`Localization::predict`]: the chunk's bases (or cameras) in odom move the anchor and
//!    diffuse; the returned [`EvidenceQuery`] says which yaw bins and which cells to score
//!    (every one for a global search; a window around the fix while LOCALIZED, which is what
//!    keeps a localized robot cheap);
//! 2. [`Localization::update`]: the log-likelihood ratios of those cells (none for a chunk that
//!    saw nothing usable: the belief then only moves by odometry, so a fix survives chunks
//!    without evidence) update the belief, and the leading place comes back as an
//!    [`Assessment`];
//! 3. [`Localization::decide`]: with the caller's refinement of the leading place (a windowed
//!    match of the accumulated submap), the state and the `map <- odom` to publish.
//!
//! States: LOCALIZED when the leading place holds `tracker.localized_probability` of the mass,
//! supported by `tracker.min_support` chunks' evidence, after `tracker.min_travel_m`; AMBIGUOUS
//! when two places hold a share each; LOST when evidence took a fix's mass away;
//! FLOORPLAN_MISMATCH when "no place" holds most of it; NOT_LOCALIZED otherwise. A chunk whose
//! own evidence contradicts the fix is not published under it.

use crate::belief::{Belief, BeliefError, BeliefGrid, BeliefRates, Mode, Motion};
use crate::evidence::LlrVolume;
use crate::params::TrackingParams;
use crate::pose2::{Pose2, map_from_odom_covariance, travel};
use crate::state::{TrackerState, Withheld};
use fpl_core::frames::rigid::Rigid3;
use fpl_core::frames::yaw_of;
use fpl_core::poses::MapGeometry;
use nalgebra::{Matrix2, Matrix3, Point2, Vector2, Vector3};
use thiserror::Error;

/// Mass below which a leader counts as lost once it was a fix (above it, a held fix whose place
/// still leads stays LOCALIZED).
pub const LOST_PROBABILITY: f64 = 0.5;
/// Mass each of two places needs for AMBIGUOUS.
pub const AMBIGUOUS_PROBABILITY: f64 = 0.15;
/// Mass of "no place" for FLOORPLAN_MISMATCH.
pub const MISMATCH_PROBABILITY: f64 = 0.9;
/// A chunk's log-likelihood ratio near the fix below which it contradicts the fix.
pub const CONTRADICTION_LLR: f64 = -1.0;
/// A chunk supports a place when its ratio near the place is at least this.
pub const SUPPORT_LLR: f64 = 1.0;
/// A chunk whose best ratio beyond the fix's drift window exceeds its best ratio near the fix
/// by this much (100 to 1, decisive on Jeffreys' scale) is not published under the fix: its
/// own walls say the robot is elsewhere (carried), even where they fit the fix a little, as the
/// best of a few dozen cells near any place often does. (A fix that drifted within its window
/// is the refinement's to correct.)
pub const FITS_ELSEWHERE_BY_LLR: f64 = 4.605_170_185_988_092;
/// Share of the places' mass spread over the whole drawing before the evidence of a held fix's
/// chunk that fits another place [`FITS_ELSEWHERE_BY_LLR`] better (scored on the whole
/// drawing): the fix and "carried anywhere" at even odds, so that the chunk's own evidence
/// decides between them instead of the small prior of [`TrackingParams::kidnap_per_m`].
pub const CARRIED_RESPREAD: f64 = 0.5;
/// A held fix's chunk whose windowed evidence fits it less than this (best ratio near it) is
/// scored again on the whole drawing: a right chunk fits its place with 2.7 or more in 95 %
/// of the training split's chunks (docs/suites/tracking_chunks.csv, `chunk_llr_at_leader`).
pub const RESCORE_BELOW_LLR: f64 = 2.5;
/// How far from a place a chunk's own evidence is read when it is asked whether it fits the
/// place, metres and degrees: the cell and bin quantisation, not the mode's radius (the best
/// of hundreds of cells fits by chance).
pub const CHUNK_FIT_RADIUS_M: f64 = 0.4;
/// ... and degrees.
pub const CHUNK_FIT_RADIUS_DEG: f64 = 5.0;
/// Share of the mass an operator's initial pose takes.
pub const INITIAL_POSE_WEIGHT: f64 = 0.9;
/// Standard deviation of a published position that a refinement gives at least, metres.
pub const MIN_SIGMA_M: f64 = 0.05;
/// ... and of its yaw, radians.
pub const MIN_SIGMA_RAD: f64 = 0.02;

/// Why localization could not start or go on.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LocalizationError {
    /// The drawing has no metric scale.
    #[error("localization over time needs a floorplan with a resolution")]
    NotMetric,
    /// The belief refused.
    #[error(transparent)]
    Belief(#[from] BeliefError),
    /// No pose was given for the chunk.
    #[error("a chunk without poses")]
    NoPoses,
}

/// Which cells and yaw bins the caller scores for a chunk.
#[derive(Debug, Clone, PartialEq)]
pub struct EvidenceQuery {
    /// The belief's grid.
    pub grid: BeliefGrid,
    /// The anchor, metres in odom: the cells locate it.
    pub anchor_odom: Vector2<f64>,
    /// The yaw bins to score, with the `map <- odom` yaw of each.
    pub bins: Vec<(usize, f64)>,
    /// Only cells within this square window (centre cell, half side in cells), or all.
    pub window: Option<(Point2<f64>, f64)>,
}

/// A place on the belief as a `map <- odom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Place {
    /// The place's mean `map <- odom`.
    pub map_from_odom: Pose2,
    /// Its probability mass.
    pub mass: f64,
    /// Its mean cell (fractional) and yaw bin.
    pub cell: Point2<f64>,
    /// Its yaw bin.
    pub bin: usize,
    /// The spread of its mass about its mean: covariance of the robot's position on the map
    /// (x, y, metres squared) and the variance of the yaw (radians squared).
    pub spread: Matrix3<f64>,
}

/// What a chunk's evidence left: the places, best first, and "no place".
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    /// The places, heaviest first (at most `tracker.max_hypotheses`).
    pub places: Vec<Place>,
    /// The mass of "no place on this drawing".
    pub null: f64,
    /// The chunk's best log-likelihood ratio near the leading place (`None`: no evidence).
    pub chunk_llr_at_leader: Option<f64>,
    /// The chunk's best log-likelihood ratio among the cells it was scored on away from the
    /// leading place (beyond its drift window; `None`: no evidence, or no such cell).
    pub chunk_llr_elsewhere: Option<f64>,
}

impl Assessment {
    /// The leading place.
    pub fn leader(&self) -> Option<&Place> {
        self.places.first()
    }
}

/// What localization made of a chunk: the typed decision every consumer reads.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The state after the chunk.
    pub state: TrackerState,
    /// The places, heaviest first (`~/hypotheses`).
    pub places: Vec<Place>,
    /// The mass of "no place".
    pub null: f64,
    /// The `map <- odom` to publish, when the robot may act on it.
    pub publish: Option<Pose2>,
    /// Why nothing is published (`None` when something is).
    pub withheld: Option<Withheld>,
    /// Covariance (x, y, yaw) of the published (or leading) `map <- odom`.
    pub covariance: Matrix3<f64>,
    /// The chunk's own best log-likelihood ratio near the leading place (`None`: no evidence).
    pub chunk_llr_at_leader: Option<f64>,
}

impl Decision {
    /// The leading place's mass (0 without one).
    pub fn leader_probability(&self) -> f64 {
        self.places.first().map_or(0.0, |p| p.mass)
    }

    /// Why nothing is published, as text (empty when something is).
    pub fn reason(&self) -> String {
        self.withheld
            .as_ref()
            .map(ToString::to_string)
            .unwrap_or_default()
    }
}

/// The refinement of a place the caller could make (a match of the accumulated submap in a
/// window around it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refined {
    /// The refined `map <- odom`.
    pub map_from_odom: Pose2,
}

/// Localization over time (module doc).
#[derive(Debug, Clone)]
pub struct Localization {
    params: TrackingParams,
    geometry: MapGeometry,
    belief: Belief,
    last_pose: Option<Rigid3>,
    travelled_m: f64,
    state: Option<TrackerState>,
    /// The last published `map <- odom`.
    published: Option<Pose2>,
    /// A new leading place and the chunks it has led, before poses switch to it.
    challenger: Option<(Pose2, usize)>,
    /// The leading place and the chunks whose evidence supported it.
    support: Option<(Pose2, usize)>,
    chunks: usize,
    /// The leading place's share of the places' mass after the latest chunk ...
    leader_share: f64,
    /// ... and its `map <- odom`.
    leader: Option<Pose2>,
    query: Option<EvidenceQuery>,
}

/// Floorplan pixels per map metre as a linear map (the drawing's axes and its origin's yaw).
fn px_from_map(geometry: &MapGeometry) -> Matrix2<f64> {
    let o = geometry.map_to_plan_px(&Point2::origin());
    let x = geometry.map_to_plan_px(&Point2::new(1.0, 0.0)) - o;
    let y = geometry.map_to_plan_px(&Point2::new(0.0, 1.0)) - o;
    Matrix2::new(x.x, y.x, x.y, y.y)
}

impl Localization {
    /// Localization on the drawing of `geometry` (metric) with `tracker.*`.
    pub fn new(params: &TrackingParams, geometry: &MapGeometry) -> Result<Self, LocalizationError> {
        if !geometry.has_metric_scale() {
            return Err(LocalizationError::NotMetric);
        }
        let cell_px = params.cell_m / geometry.resolution_m_per_px;
        let grid = BeliefGrid::new(
            geometry.width_px,
            geometry.height_px,
            cell_px,
            params.yaw_bins,
        )
        .ok_or(BeliefError::NotFinite { what: "the grid" })?;
        let rates = BeliefRates {
            drift_m_per_m: params.drift_m_per_m,
            drift_rad_per_rad: params.drift_rad_per_rad,
            drift_rad_per_m: params.drift_rad_per_m,
            kidnap_per_m: params.kidnap_per_m,
            null_per_m: params.null_per_m,
            null_prior: params.null_prior,
        };
        let belief = Belief::new(grid, rates, Vector2::zeros(), px_from_map(geometry))?;
        Ok(Self {
            params: params.clone(),
            geometry: *geometry,
            belief,
            last_pose: None,
            travelled_m: 0.0,
            state: None,
            published: None,
            challenger: None,
            support: None,
            chunks: 0,
            leader_share: 0.0,
            leader: None,
            query: None,
        })
    }

    /// The state after the latest chunk, if any was seen.
    pub fn state(&self) -> Option<TrackerState> {
        self.state
    }

    /// The belief.
    pub fn belief(&self) -> &Belief {
        &self.belief
    }

    /// Forgets every place and the travel so far (global localization from scratch).
    pub fn reset(&mut self) {
        self.belief.reset();
        self.travelled_m = 0.0;
        self.state = None;
        self.published = None;
        self.challenger = None;
        self.support = None;
        self.chunks = 0;
        self.leader_share = 0.0;
        self.leader = None;
        self.query = None;
    }

    /// The `map <- odom` of the anchor at `cell` (fractional) with yaw `yaw`.
    pub fn map_from_odom_at(&self, cell: &Point2<f64>, yaw: f64) -> Pose2 {
        let (u, v) = self.belief.grid().centre_px(0, 0);
        let g = self.belief.grid();
        let px = Point2::new(u + cell.x * g.cell_px, v + cell.y * g.cell_px);
        let x = self.geometry.plan_px_to_map(px.x, px.y);
        let a = self.belief.anchor_odom();
        let (s, c) = yaw.sin_cos();
        Pose2::new(x.x - (c * a.x - s * a.y), x.y - (s * a.x + c * a.y), yaw)
    }

    /// The anchor's cell (fractional) under `map_from_odom`.
    pub fn cell_of(&self, map_from_odom: &Pose2) -> Point2<f64> {
        let x = map_from_odom.apply(&self.belief.anchor_odom());
        let px = self.geometry.map_to_plan_px(&Point2::new(x.x, x.y));
        let (i, j) = self.belief.grid().cell_of_px(px.x, px.y);
        Point2::new(i, j)
    }

    /// An operator's pose of the robot in the map (x, y, yaw, with its covariance) at a time
    /// the robot was at `odom_from_robot`: most of the mass goes to a Gaussian about it.
    pub fn initial_pose(
        &mut self,
        map_from_robot: &Rigid3,
        cov_robot: &Matrix3<f64>,
        odom_from_robot: &Rigid3,
    ) -> Result<(), LocalizationError> {
        let map_from_odom = crate::pose2::pose2_of(&(map_from_robot * odom_from_robot.inverse()));
        let robot_map = map_from_robot.translation.vector.xy();
        let robot_odom = odom_from_robot.translation.vector.xy();
        let sigma_m = (cov_robot[(0, 0)].max(cov_robot[(1, 1)]).max(0.0)).sqrt();
        let sigma_rad = cov_robot[(2, 2)].max(0.0).sqrt();
        let g = *self.belief.grid();
        let sigma_cells = (sigma_m / (g.cell_px * self.geometry.resolution_m_per_px)).max(0.5);
        let anchor = self.belief.anchor_odom();
        let geometry = &self.geometry;
        // For a yaw of map <- odom, the translation that puts the robot where the operator said.
        let at_yaw = |yaw: f64| {
            let (s, c) = yaw.sin_cos();
            let t = robot_map
                - Vector2::new(
                    c * robot_odom.x - s * robot_odom.y,
                    s * robot_odom.x + c * robot_odom.y,
                );
            let x = Pose2::new(t.x, t.y, yaw).apply(&anchor);
            let px = geometry.map_to_plan_px(&Point2::new(x.x, x.y));
            let (i, j) = g.cell_of_px(px.x, px.y);
            Vector2::new(i, j)
        };
        self.belief.apply_prior(
            at_yaw,
            map_from_odom.yaw,
            sigma_cells,
            sigma_rad.max(g.bin_rad() / 2.0),
            INITIAL_POSE_WEIGHT,
        )?;
        // The operator vouches for it: it needs no support of its own, and the belief now
        // predicts what the next chunk sees.
        self.support = Some((map_from_odom, self.params.min_support));
        self.leader_share = INITIAL_POSE_WEIGHT;
        self.leader = Some(map_from_odom);
        self.published = None;
        self.challenger = None;
        Ok(())
    }

    /// Step 1 (module doc): the chunk's poses in odom (bases, or cameras without a base; the
    /// newest last) move the belief; what to score comes back.
    pub fn predict(
        &mut self,
        odom_from_poses: &[Rigid3],
    ) -> Result<EvidenceQuery, LocalizationError> {
        let last = *odom_from_poses.last().ok_or(LocalizationError::NoPoses)?;
        let heading = |p: &Rigid3| yaw_of(&p.rotation);
        let (metres, turned) = travel(self.last_pose.as_ref(), odom_from_poses, heading);
        self.last_pose = Some(last);
        self.travelled_m += metres;
        self.belief.predict(&Motion {
            anchor_odom: last.translation.vector.xy(),
            travelled_m: metres,
            turned_rad: turned,
        })?;
        let g = *self.belief.grid();
        let localized = self.state == Some(TrackerState::Localized);
        let lead = if localized {
            self.belief
                .modes(self.mode_radius_cells(), self.mode_radius_bins(), 1)
                .first()
                .copied()
        } else {
            None
        };
        let (bins, window) = match lead {
            Some(m) => {
                let half = (self.params.window_deg.to_radians() / g.bin_rad()).ceil() as i64;
                let centre = g.bin_of(m.yaw) as i64;
                let k = g.yaw_bins as i64;
                let bins: Vec<(usize, f64)> = (-half..=half)
                    .map(|d| ((centre + d).rem_euclid(k)) as usize)
                    .map(|b| (b, g.yaw_of(b)))
                    .collect();
                let radius = self.params.window_m / self.cell_m();
                (bins, Some((Point2::new(m.i, m.j), radius)))
            }
            None => ((0..g.yaw_bins).map(|b| (b, g.yaw_of(b))).collect(), None),
        };
        let query = EvidenceQuery {
            grid: g,
            anchor_odom: self.belief.anchor_odom(),
            bins,
            window,
        };
        self.query = Some(query.clone());
        Ok(query)
    }

    /// Metres per cell.
    fn cell_m(&self) -> f64 {
        self.belief.grid().cell_px * self.geometry.resolution_m_per_px
    }

    fn mode_radius_cells(&self) -> f64 {
        (self.params.mode_radius_m / self.cell_m()).max(1.0)
    }

    fn mode_radius_bins(&self) -> usize {
        let g = self.belief.grid();
        ((self.params.mode_radius_deg.to_radians() / g.bin_rad()).round() as usize).max(1)
    }

    /// Step 2 (module doc): the chunk's evidence (`None`: none usable).
    pub fn update(
        &mut self,
        evidence: Option<&LlrVolume>,
    ) -> Result<Assessment, LocalizationError> {
        if let Some(e) = evidence {
            if self.carried_off(e) {
                self.belief.respread(CARRIED_RESPREAD);
            }
            let ratio = self.null_log_ratio(e);
            self.belief.update(e, ratio)?;
        }
        self.chunks += 1;
        let modes = self.belief.modes(
            self.mode_radius_cells(),
            self.mode_radius_bins(),
            self.params.max_hypotheses,
        );
        let places: Vec<Place> = modes.iter().map(|m| self.place(m)).collect();
        let null = self.belief.null();
        self.leader_share = places.first().map_or(0.0, |p| {
            if null < 1.0 {
                p.mass / (1.0 - null)
            } else {
                0.0
            }
        });
        self.leader = places.first().map(|p| p.map_from_odom);
        let chunk_llr_at_leader = match (evidence, places.first()) {
            (Some(e), Some(p)) => Some(self.llr_near(e, &p.cell, p.bin)),
            _ => None,
        };
        let chunk_llr_elsewhere = match (evidence, places.first(), self.query.as_ref()) {
            (Some(e), Some(p), Some(q)) => self.best_away_from(q, e, &p.cell, p.bin),
            _ => None,
        };
        // Support: chunks whose own evidence agrees with the (same) leading place.
        if let Some(p) = places.first() {
            let same = self
                .support
                .is_some_and(|(pose, _)| self.same_place(&pose, &p.map_from_odom));
            let mut count = if same {
                self.support.map_or(0, |s| s.1)
            } else {
                0
            };
            if chunk_llr_at_leader.is_some_and(|l| l >= SUPPORT_LLR) {
                count += 1;
            }
            self.support = Some((p.map_from_odom, count));
        }
        Ok(Assessment {
            places,
            null: self.belief.null(),
            chunk_llr_at_leader,
            chunk_llr_elsewhere,
        })
    }

    /// The null's log odds ratio for a chunk's evidence: minus the chunk's best ratio near the
    /// place that led before it (where the robot was expected; `map <- odom` is static, so its
    /// cell follows the anchor), counted in proportion to that place's share of the places'
    /// mass. A belief spread over the drawing expects nothing, so its chunks say nothing about
    /// the drawing; a held place that the chunk fits argues against "none", one it does not
    /// fit argues for it.
    fn null_log_ratio(&self, e: &LlrVolume) -> f64 {
        match self.fit_at_leader(e) {
            Some(llr) => -self.leader_share * llr,
            None => 0.0,
        }
    }

    /// The chunk's best ratio near the place that led before it (`None`: no leader, or its
    /// cell is off the drawing or unscored).
    fn fit_at_leader(&self, e: &LlrVolume) -> Option<f64> {
        let prev = self.leader?;
        let g = self.belief.grid();
        let cell = self.cell_of(&prev);
        let inside =
            cell.x >= 0.0 && cell.y >= 0.0 && cell.x < g.width as f64 && cell.y < g.height as f64;
        if !inside {
            return None;
        }
        Some(self.llr_near(e, &cell, g.bin_of(prev.yaw))).filter(|l| l.is_finite())
    }

    /// The query of the whole drawing (every cell and yaw bin) for the current anchor, when
    /// the windowed evidence of `e` (scored for the query [`Self::predict`] returned) does not
    /// fit the held fix: a robot carried elsewhere is looked for at once, not only after its
    /// fix is lost. `None` when `e` fits, or was scored on the whole drawing already.
    /// The returned query becomes the one the next [`Self::update`]'s evidence is read on.
    pub fn rescore_query(&mut self, e: &LlrVolume) -> Option<EvidenceQuery> {
        let q = self.query.as_ref()?;
        q.window?;
        if self
            .fit_at_leader(e)
            .is_some_and(|l| l >= RESCORE_BELOW_LLR)
        {
            return None;
        }
        let g = q.grid;
        let global = EvidenceQuery {
            grid: g,
            anchor_odom: q.anchor_odom,
            bins: (0..g.yaw_bins).map(|b| (b, g.yaw_of(b))).collect(),
            window: None,
        };
        self.query = Some(global.clone());
        Some(global)
    }

    /// The place of a mode.
    fn place(&self, m: &Mode) -> Place {
        let cell = Point2::new(m.i, m.j);
        let yaw = m.yaw;
        let g = self.belief.grid();
        // Cells -> floorplan px -> map metres.
        let c = g.cell_px * g.cell_px;
        let cov_px = Matrix2::new(m.cell_cov[0], m.cell_cov[2], m.cell_cov[2], m.cell_cov[1]) * c;
        let map_from_px = px_from_map(&self.geometry)
            .try_inverse()
            .unwrap_or_else(Matrix2::zeros);
        let cov_m = map_from_px * cov_px * map_from_px.transpose();
        let mut spread = Matrix3::zeros();
        spread.fixed_view_mut::<2, 2>(0, 0).copy_from(&cov_m);
        spread[(2, 2)] = m.yaw_var.max(0.0);
        Place {
            map_from_odom: self.map_from_odom_at(&cell, yaw),
            mass: m.mass,
            cell,
            bin: g.bin_of(yaw),
            spread,
        }
    }

    /// Whether two `map <- odom` put the anchor (the robot's newest position) within the mode
    /// radius of each other.
    fn same_place(&self, a: &Pose2, b: &Pose2) -> bool {
        let anchor = self.belief.anchor_odom();
        let d = a.apply(&anchor) - b.apply(&anchor);
        let dyaw = a.minus(b).z.abs();
        d.norm() <= self.params.mode_radius_m && dyaw <= self.params.mode_radius_deg.to_radians()
    }

    /// Whether a held fix's chunk, scored on the whole drawing, fits a place beyond the fix's
    /// drift window at least [`FITS_ELSEWHERE_BY_LLR`] better than the fix: the robot may have
    /// been carried.
    fn carried_off(&self, e: &LlrVolume) -> bool {
        let (Some(prev), Some(q)) = (self.leader, self.query.as_ref()) else {
            return false;
        };
        if self.state != Some(TrackerState::Localized) || q.window.is_some() {
            return false;
        }
        let cell = self.cell_of(&prev);
        let bin = self.belief.grid().bin_of(prev.yaw);
        match (self.fit_at_leader(e), self.best_away_from(q, e, &cell, bin)) {
            (Some(at), Some(elsewhere)) => elsewhere - at >= FITS_ELSEWHERE_BY_LLR,
            _ => false,
        }
    }

    /// The best ratio of `e` among the cells `q` scored (its bins, and its window when it has
    /// one) that lie beyond where drift may have taken a fix at `cell` in `bin`
    /// (`tracker.window_m` / `tracker.window_deg`, the window a held fix is scored on), in
    /// position or in yaw.
    fn best_away_from(
        &self,
        q: &EvidenceQuery,
        e: &LlrVolume,
        cell: &Point2<f64>,
        bin: usize,
    ) -> Option<f64> {
        let place_bin = bin;
        let g = self.belief.grid();
        // Near = where drift may have taken the fix: the window a held fix is scored on.
        let r = self.params.window_m / self.cell_m();
        let rb = (self.params.window_deg.to_radians() / g.bin_rad()).ceil() as i64;
        let k = g.yaw_bins as i64;
        // The window as the matcher cuts it (cells within `half` of its centre on both axes).
        let span = |centre: f64, half: f64, n: usize| {
            let lo = (centre - half).ceil().max(0.0) as usize;
            let hi = ((centre + half).floor().max(-1.0) + 1.0) as usize;
            lo..hi.min(n)
        };
        let (cols, rows) = match q.window {
            Some((c, half)) => (span(c.x, half, g.width), span(c.y, half, g.height)),
            None => (0..g.width, 0..g.height),
        };
        let mut best = f32::NEG_INFINITY;
        for &(bin, _) in &q.bins {
            let d = (bin as i64 - place_bin as i64).rem_euclid(k);
            let near_yaw = d.min(k - d) <= rb;
            for j in rows.clone() {
                for i in cols.clone() {
                    let (dx, dy) = (i as f64 - cell.x, j as f64 - cell.y);
                    if near_yaw && dx.abs().max(dy.abs()) <= r {
                        continue;
                    }
                    best = best.max(e.at(bin, i, j));
                }
            }
        }
        best.is_finite().then_some(f64::from(best))
    }

    /// The best ratio of `e` within the cell and bin quantisation of `cell` in `bin`.
    fn llr_near(&self, e: &LlrVolume, cell: &Point2<f64>, bin: usize) -> f64 {
        let g = self.belief.grid();
        let r = (CHUNK_FIT_RADIUS_M / self.cell_m()).max(1.0);
        let rb = ((CHUNK_FIT_RADIUS_DEG.to_radians() / g.bin_rad()).round() as i64).max(1);
        let (i0, i1) = (
            (cell.x - r).floor().max(0.0) as usize,
            (cell.x + r).ceil() as usize,
        );
        let (j0, j1) = (
            (cell.y - r).floor().max(0.0) as usize,
            (cell.y + r).ceil() as usize,
        );
        let mut best = f64::NEG_INFINITY;
        for db in -rb..=rb {
            let k = (bin as i64 + db).rem_euclid(g.yaw_bins as i64) as usize;
            for j in j0..=j1.min(g.height.saturating_sub(1)) {
                for i in i0..=i1.min(g.width.saturating_sub(1)) {
                    best = best.max(f64::from(e.at(k, i, j)));
                }
            }
        }
        best
    }

    /// Step 3 (module doc): the decision, with the caller's refinement of the leading place.
    pub fn decide(&mut self, a: &Assessment, refined: Option<Refined>) -> Decision {
        let p = &self.params;
        let state_before = self.state;
        let leader = a.leader().copied();
        let places_above = a
            .places
            .iter()
            .filter(|q| q.mass >= AMBIGUOUS_PROBABILITY)
            .count();
        let leader_mass = leader.map_or(0.0, |l| l.mass);
        let was_fix = matches!(
            state_before,
            Some(TrackerState::Localized | TrackerState::Lost)
        );
        let support = self.support.map_or(0, |s| s.1);
        let holding = state_before == Some(TrackerState::Localized)
            && leader_mass >= LOST_PROBABILITY
            && leader.is_some_and(|l| {
                self.published
                    .is_some_and(|p| self.same_place(&p, &l.map_from_odom))
            });
        let (state, withheld) = if a.null >= MISMATCH_PROBABILITY {
            (
                TrackerState::FloorplanMismatch,
                Some(Withheld::FloorplanMismatch { null: a.null }),
            )
        } else if leader_mass >= p.localized_probability && support >= p.min_support {
            if self.travelled_m < p.min_travel_m {
                (
                    TrackerState::NotLocalized,
                    Some(Withheld::WaitingForMotion {
                        travelled_m: self.travelled_m,
                        needed_m: p.min_travel_m,
                    }),
                )
            } else {
                (TrackerState::Localized, None)
            }
        } else if holding {
            // A held fix survives chunks that weaken it without moving the lead elsewhere.
            (TrackerState::Localized, None)
        } else if leader_mass >= p.localized_probability {
            (
                TrackerState::NotLocalized,
                Some(Withheld::Unconfirmed {
                    support,
                    needed: p.min_support,
                }),
            )
        } else if was_fix && leader_mass < LOST_PROBABILITY {
            (
                TrackerState::Lost,
                Some(Withheld::Lost {
                    leader: leader_mass,
                }),
            )
        } else if places_above >= 2 {
            (
                TrackerState::Ambiguous,
                Some(Withheld::Ambiguous {
                    places: places_above,
                    leader: leader_mass,
                }),
            )
        } else {
            (
                TrackerState::NotLocalized,
                Some(Withheld::NoPlaceYet {
                    leader: leader_mass,
                    needed: p.localized_probability,
                }),
            )
        };
        let mut withheld = withheld;
        let mut publish = None;
        if let (TrackerState::Localized, Some(l)) = (state, leader) {
            // A refinement counts when it stays at the place.
            let pose = refined
                .map(|r| r.map_from_odom)
                .filter(|r| self.same_place(r, &l.map_from_odom))
                .unwrap_or(l.map_from_odom);
            withheld = self.gate(&l, a.chunk_llr_at_leader, a.chunk_llr_elsewhere);
            if withheld.is_none() {
                publish = Some(pose);
                self.published = Some(pose);
            }
        } else {
            self.challenger = None;
            if matches!(state, TrackerState::Lost | TrackerState::FloorplanMismatch) {
                self.published = None;
            }
        }
        self.state = Some(state);
        let about = publish.or(leader.map(|l| l.map_from_odom));
        let covariance = about.map_or_else(Matrix3::zeros, |pose| self.covariance(&pose, a));
        Decision {
            state,
            places: a.places.clone(),
            null: a.null,
            publish,
            withheld,
            covariance,
            chunk_llr_at_leader: a.chunk_llr_at_leader,
        }
    }

    /// The publish gate of a LOCALIZED chunk: the chunk must not contradict the fix, nor fit
    /// another place [`FITS_ELSEWHERE_BY_LLR`] better, and a new place must lead
    /// `tracker.switch_chunks` chunks first.
    fn gate(
        &mut self,
        leader: &Place,
        chunk_llr: Option<f64>,
        elsewhere: Option<f64>,
    ) -> Option<Withheld> {
        if let Some(llr) = chunk_llr.filter(|&l| l < CONTRADICTION_LLR) {
            return Some(Withheld::ChunkContradicts { llr });
        }
        if let (Some(at_leader), Some(elsewhere)) = (chunk_llr, elsewhere) {
            if elsewhere - at_leader >= FITS_ELSEWHERE_BY_LLR {
                return Some(Withheld::ChunkFitsElsewhere {
                    at_leader,
                    elsewhere,
                });
            }
        }
        let moved = self
            .published
            .is_some_and(|p| !self.same_place(&p, &leader.map_from_odom));
        if moved {
            let led = match self.challenger {
                Some((c, n)) if self.same_place(&c, &leader.map_from_odom) => n + 1,
                _ => 1,
            };
            self.challenger = Some((leader.map_from_odom, led));
            if led < self.params.switch_chunks {
                return Some(Withheld::Switching {
                    led,
                    needed: self.params.switch_chunks,
                });
            }
        }
        self.challenger = None;
        None
    }

    /// The covariance of `map <- odom` about `pose`: the spread of the belief's mass near it
    /// (the cell and bin quantisation included), at least [`MIN_SIGMA_M`] / [`MIN_SIGMA_RAD`].
    fn covariance(&self, pose: &Pose2, a: &Assessment) -> Matrix3<f64> {
        let g = self.belief.grid();
        let cell_m = self.cell_m();
        // The leader's extent: its cells (a cell is uniform over its side: side^2 / 12) and the
        // spread the mass has beyond one place.
        let spread = a
            .places
            .iter()
            .map(|q| {
                let d = q.map_from_odom.minus(pose);
                q.mass * d.component_mul(&d)
            })
            .fold(Vector3::zeros(), |s, v| s + v);
        let quant_m = cell_m * cell_m / 12.0;
        let quant_rad = g.bin_rad() * g.bin_rad() / 12.0;
        let robot = self.belief.anchor_odom();
        // The leading place's own extent (the drift diffusion widens it between evidence).
        let own = a.leader().map_or_else(Matrix3::zeros, |l| l.spread);
        let mut cov_robot = own;
        cov_robot[(0, 0)] = (own[(0, 0)] + quant_m + spread.x).max(MIN_SIGMA_M * MIN_SIGMA_M);
        cov_robot[(1, 1)] = (own[(1, 1)] + quant_m + spread.y).max(MIN_SIGMA_M * MIN_SIGMA_M);
        cov_robot[(2, 2)] = (own[(2, 2)] + quant_rad + spread.z).max(MIN_SIGMA_RAD * MIN_SIGMA_RAD);
        map_from_odom_covariance(pose, &robot, &cov_robot)
    }
}

#[cfg(test)]
mod tests;
