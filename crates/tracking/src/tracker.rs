//! Localization over time: a mixture of hypotheses of `map <- odom` that chunk alignments
//! update and odometry predicts, plus a null hypothesis ("no hypothesis is right": not yet
//! seen, or the wrong floorplan). Pure: no ROS types, no clock; the caller passes the
//! odometry travelled between chunks and each chunk's candidates.
//!
//! The model (a Gaussian-mixture multi-hypothesis filter, as amcl's particle clusters or
//! MHT trackers keep several modes alive):
//! - **state**: hypotheses `h` with a planar pose `map <- odom` (x, y, yaw), a 3 x 3
//!   covariance and a weight; the weights and the null weight sum to one.
//! - **predict** ([`Tracker::predict`]): odometry drifts, so each covariance grows by
//!   `(drift_m_per_m d)^2` on x and y and `(drift_rad_per_rad |turn| + drift_rad_per_m d)^2`
//!   on yaw for `d` metres travelled and `turn` radians turned since the last chunk.
//! - **update** ([`Tracker::update`]): a chunk gives candidates `c_i`, each an implied
//!   `map <- odom` with a covariance `R_i` and a probability `p_i` of being right (the
//!   matcher's calibrated score; `sum p_i <= 1`, the rest is "none of them"). With `u` the
//!   uniform density of a wrong candidate over the map (`1 / (area 2 pi)`), the chunk's
//!   likelihood under `h` is `(1 - sum p) + sum_i p_i N(c_i - h; 0, P_h + R_i) / u`, and
//!   under the null `(1 - sum p) + sum p * null_candidate_ratio`. Consecutive chunks overlap,
//!   so their evidence is not independent: log-likelihoods are tempered by
//!   `evidence_exponent` (< 1). A hypothesis takes the Kalman update of its best gated
//!   candidate (yaw innovation wrapped to (-pi, pi]); a candidate no hypothesis gates is born
//!   as a new hypothesis with weight `birth_weight p_i` (this is how a kidnapped robot
//!   recovers). Then hypotheses closer than the merge distances are merged (moment matching,
//!   circular yaw), those below `prune_ratio` of the leader and beyond `max_hypotheses` are
//!   dropped, and the weights are normalised.
//! - **decide** ([`Tracker::status`]): LOCALIZED when the leader's probability and its ratio
//!   over the runner-up (the null included) pass their thresholds and it has been supported by
//!   enough chunks; LOST when a localized leader falls below `lost_probability`;
//!   FLOORPLAN_MISMATCH when `mismatch_min_chunks` consecutive chunks brought candidates of
//!   which none agreed with a hypothesis the tracker held (on another building's drawing
//!   candidates keep appearing, but odometry never confirms them);
//!   AMBIGUOUS when the two leading hypotheses both hold `ambiguous_probability`;
//!   NOT_LOCALIZED otherwise.

use crate::params::TrackingParams;
use fpl_core::params::ParamError;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;
use thiserror::Error;

/// Wraps an angle to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI { w - 2.0 * PI } else { w }
}

/// A planar pose: `map <- odom` as x, y (map units) and yaw (radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose2 {
    /// Translation x.
    pub x: f64,
    /// Translation y.
    pub y: f64,
    /// Rotation, radians.
    pub yaw: f64,
}

impl Pose2 {
    /// A pose with its yaw wrapped.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self {
            x,
            y,
            yaw: wrap(yaw),
        }
    }

    /// `self - other` as a vector, yaw wrapped.
    pub fn minus(&self, other: &Pose2) -> Vector3<f64> {
        Vector3::new(
            self.x - other.x,
            self.y - other.y,
            wrap(self.yaw - other.yaw),
        )
    }

    /// `self + v`, yaw wrapped.
    fn plus(&self, v: &Vector3<f64>) -> Pose2 {
        Pose2::new(self.x + v.x, self.y + v.y, self.yaw + v.z)
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }
}

/// The planar `map <- odom` implied by views whose cameras are known both in the map (an
/// alignment) and in odometry: per view `map_from_camera * inverse(odom_from_camera)`,
/// reduced to x, y and the yaw about map z (REP-103/105 frames are z-up), averaged over the
/// views (yaw on the circle). `None` without views, for lists of different lengths, or for
/// non-finite poses.
pub fn implied_map_from_odom(
    map_from_cameras: &[fpl_core::frames::Rigid3],
    odom_from_cameras: &[fpl_core::frames::Rigid3],
) -> Option<Pose2> {
    if map_from_cameras.is_empty() || map_from_cameras.len() != odom_from_cameras.len() {
        return None;
    }
    let n = map_from_cameras.len() as f64;
    let (mut x, mut y, mut c, mut s) = (0.0, 0.0, 0.0, 0.0);
    for (m, o) in map_from_cameras.iter().zip(odom_from_cameras) {
        let map_from_odom = m * o.inverse();
        let t = map_from_odom.translation.vector;
        let yaw = fpl_core::frames::yaw_of(&map_from_odom.rotation);
        x += t.x;
        y += t.y;
        c += yaw.cos();
        s += yaw.sin();
    }
    let pose = Pose2::new(x / n, y / n, s.atan2(c));
    pose.is_finite().then_some(pose)
}

/// The tracker's parameters (see the module doc for their roles).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerParams {
    /// Translation drift, standard deviation per metre travelled.
    pub drift_m_per_m: f64,
    /// Yaw drift, standard deviation per radian turned.
    pub drift_rad_per_rad: f64,
    /// Yaw drift, standard deviation per metre travelled.
    pub drift_rad_per_m: f64,
    /// Squared Mahalanobis distance under which a candidate belongs to a hypothesis (3 dof;
    /// 11.34 is the 99 % quantile).
    pub gate_chi2: f64,
    /// Weight of a hypothesis born from a candidate of probability `p`: `birth_weight p`.
    pub birth_weight: f64,
    /// Exponent tempering each chunk's log-likelihood (overlapping chunks are correlated).
    pub evidence_exponent: f64,
    /// Likelihood ratio a candidate's probability mass carries under the null hypothesis.
    pub null_candidate_ratio: f64,
    /// Area of the map, square map units (sets the density of a wrong candidate).
    pub map_area: f64,
    /// Hypotheses closer than this (map units) and `merge_rad` are merged.
    pub merge_distance: f64,
    /// Yaw closeness for merging, radians.
    pub merge_rad: f64,
    /// Hypotheses whose weight is below this fraction of the leader's are dropped.
    pub prune_ratio: f64,
    /// Most hypotheses kept.
    pub max_hypotheses: usize,
    /// LOCALIZED needs the leader's probability at least this.
    pub localized_probability: f64,
    /// LOCALIZED needs the leader's weight this many times the runner-up's (null included).
    pub localized_ratio: f64,
    /// LOCALIZED needs the leader matched by at least this many chunks.
    pub min_support: u32,
    /// A localized leader below this probability makes the state LOST.
    pub lost_probability: f64,
    /// AMBIGUOUS when the two most probable hypotheses each have at least this.
    pub ambiguous_probability: f64,
    /// FLOORPLAN_MISMATCH after this many consecutive chunks whose candidates agreed with no
    /// hypothesis held.
    pub mismatch_min_chunks: u32,
}

impl From<&TrackingParams> for TrackerParams {
    /// The `tracker.*` parameters with the tracker's own constants: a 99 % gate, chunks'
    /// evidence tempered by 0.5, a 2,500 m^2 map (the engine sets the floorplan's).
    fn from(p: &TrackingParams) -> Self {
        Self {
            drift_m_per_m: p.drift_m_per_m,
            drift_rad_per_rad: p.drift_rad_per_rad,
            drift_rad_per_m: p.drift_rad_per_m,
            gate_chi2: 11.34,
            birth_weight: 0.5,
            evidence_exponent: 0.5,
            null_candidate_ratio: 1.0,
            map_area: 2500.0,
            merge_distance: 0.3,
            merge_rad: 0.1,
            prune_ratio: 1e-4,
            max_hypotheses: p.max_hypotheses,
            localized_probability: p.localized_probability,
            localized_ratio: p.localized_ratio,
            min_support: u32::try_from(p.min_support).unwrap_or(u32::MAX),
            lost_probability: 0.5,
            ambiguous_probability: 0.15,
            mismatch_min_chunks: 4,
        }
    }
}

impl Default for TrackerParams {
    /// The shipped `tracker.*` defaults.
    fn default() -> Self {
        Self::from(&TrackingParams::default())
    }
}

/// Why tracker parameters or an input were refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackerError {
    /// A parameter is out of range.
    #[error("tracker parameter {0}")]
    InvalidParam(#[from] ParamError),
    /// A candidate is not finite, has a probability outside [0, 1] or a covariance that is
    /// not positive definite.
    #[error("candidate {index} is invalid: {reason}")]
    InvalidCandidate {
        /// Its index in the chunk.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// The odometry between chunks is not finite or negative.
    #[error("odometry travelled {travelled_m} m, turned {turned_rad} rad: must be finite and >= 0")]
    InvalidOdometry {
        /// Metres.
        travelled_m: f64,
        /// Radians.
        turned_rad: f64,
    },
}

impl TrackerParams {
    /// Checks every range.
    pub fn validate(&self) -> Result<(), TrackerError> {
        fpl_core::params::ParamGroup::validate(&self.exposed())?;
        let check = |name: &str, value: f64, ok: bool, expected: &str| {
            ParamError::check(
                ok && value.is_finite(),
                name,
                value,
                format!("must be {expected}"),
            )
        };
        let nonneg = |name, v: f64| check(name, v, v >= 0.0, ">= 0");
        let unit = |name, v: f64| check(name, v, v > 0.0 && v <= 1.0, "in (0, 1]");
        check("gate_chi2", self.gate_chi2, self.gate_chi2 > 0.0, "> 0")?;
        unit("birth_weight", self.birth_weight)?;
        unit("evidence_exponent", self.evidence_exponent)?;
        nonneg("null_candidate_ratio", self.null_candidate_ratio)?;
        check("map_area", self.map_area, self.map_area > 0.0, "> 0")?;
        nonneg("merge_distance", self.merge_distance)?;
        nonneg("merge_rad", self.merge_rad)?;
        check(
            "prune_ratio",
            self.prune_ratio,
            (0.0..1.0).contains(&self.prune_ratio),
            "in [0, 1)",
        )?;
        unit("lost_probability", self.lost_probability)?;
        unit("ambiguous_probability", self.ambiguous_probability)?;
        Ok(())
    }

    /// The fields that come from `tracker.*`, as that group (whose ranges check them).
    fn exposed(&self) -> TrackingParams {
        TrackingParams {
            drift_m_per_m: self.drift_m_per_m,
            drift_rad_per_rad: self.drift_rad_per_rad,
            drift_rad_per_m: self.drift_rad_per_m,
            max_hypotheses: self.max_hypotheses,
            localized_probability: self.localized_probability,
            localized_ratio: self.localized_ratio,
            min_support: self.min_support as usize,
            ..TrackingParams::default()
        }
    }
}

/// One candidate alignment of a chunk, as an implied `map <- odom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The implied `map <- odom`.
    pub map_from_odom: Pose2,
    /// Its covariance (x, y, yaw).
    pub covariance: Matrix3<f64>,
    /// Probability that it is right, in [0, 1].
    pub probability: f64,
}

/// A hypothesis of `map <- odom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis {
    /// A number that stays with the hypothesis (merges keep the heavier one's).
    pub id: u64,
    /// The mean.
    pub map_from_odom: Pose2,
    /// The covariance (x, y, yaw).
    pub covariance: Matrix3<f64>,
    /// Its probability (weights and the null's sum to one).
    pub probability: f64,
    /// Chunks whose candidates it was matched to.
    pub support: u32,
}

/// What the tracker would let a robot act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerState {
    /// No hypothesis is trusted yet.
    NotLocalized,
    /// Several hypotheses share the probability.
    Ambiguous,
    /// The leader can be published.
    Localized,
    /// A published leader lost its support.
    Lost,
    /// No hypothesis explains the chunks: probably the wrong floorplan.
    FloorplanMismatch,
}

/// The state with the numbers behind it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerStatus {
    /// The state.
    pub state: TrackerState,
    /// The leading hypothesis, if any.
    pub leader: Option<Hypothesis>,
    /// The null hypothesis' probability.
    pub null_probability: f64,
    /// Hypotheses kept.
    pub hypotheses: usize,
}

/// The multi-hypothesis tracker (module doc).
#[derive(Debug, Clone)]
pub struct Tracker {
    params: TrackerParams,
    hypotheses: Vec<Hypothesis>,
    null_probability: f64,
    next_id: u64,
    chunks_with_candidates: u32,
    unconfirmed_chunks: u32,
    was_localized: bool,
}

/// `ln N(v; 0, S)` and the squared Mahalanobis distance, `None` when `S` is not positive
/// definite.
fn log_gaussian(v: &Vector3<f64>, s: &Matrix3<f64>) -> Option<(f64, f64)> {
    let chol = s.cholesky()?;
    let d2 = v.dot(&chol.solve(v));
    let log_det = 2.0 * chol.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
    Some((-0.5 * (d2 + log_det + 3.0 * (2.0 * PI).ln()), d2))
}

impl Tracker {
    /// A tracker with checked parameters and no hypothesis (all mass on the null).
    pub fn new(params: TrackerParams) -> Result<Self, TrackerError> {
        params.validate()?;
        Ok(Self {
            params,
            hypotheses: Vec::new(),
            null_probability: 1.0,
            next_id: 0,
            chunks_with_candidates: 0,
            unconfirmed_chunks: 0,
            was_localized: false,
        })
    }

    /// The hypotheses, most probable first.
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hypotheses
    }

    /// The parameters.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// A pose prior (an operator's initial pose): every hypothesis is reweighted by how well it
    /// agrees with the prior (`N(h - prior; P_h + P_prior) / u`), then the prior itself joins as
    /// a hypothesis holding `prior.probability` of the mass, credited with `min_support - 1`
    /// chunks so that one agreeing chunk localizes it. Nothing is published on the prior alone.
    pub fn apply_prior(&mut self, prior: &Candidate) -> Result<(), TrackerError> {
        let bad = |reason| Err(TrackerError::InvalidCandidate { index: 0, reason });
        if !prior.map_from_odom.is_finite() {
            return bad("pose not finite");
        }
        if !(prior.probability > 0.0 && prior.probability < 1.0) {
            return bad("prior probability outside (0, 1)");
        }
        if prior.covariance.cholesky().is_none() {
            return bad("covariance not positive definite");
        }
        let log_u = -(self.params.map_area * 2.0 * PI).ln();
        let mut log_weights = Vec::with_capacity(self.hypotheses.len());
        for h in &self.hypotheses {
            let v = h.map_from_odom.minus(&prior.map_from_odom);
            let ratio = log_gaussian(&v, &(h.covariance + prior.covariance))
                .map_or(f64::NEG_INFINITY, |(log_n, _)| log_n - log_u);
            log_weights.push(h.probability.max(f64::MIN_POSITIVE).ln() + ratio);
        }
        let log_null = self.null_probability.max(f64::MIN_POSITIVE).ln();
        self.normalise(&log_weights, log_null);
        let keep = 1.0 - prior.probability;
        for h in &mut self.hypotheses {
            h.probability *= keep;
        }
        self.null_probability *= keep;
        self.hypotheses.push(Hypothesis {
            id: self.next_id,
            map_from_odom: prior.map_from_odom,
            covariance: prior.covariance,
            probability: prior.probability,
            support: self.params.min_support.saturating_sub(1),
        });
        self.next_id += 1;
        self.sort();
        self.merge();
        self.prune();
        Ok(())
    }

    /// The covariance of the whole mixture about `about` (its hypotheses weighted by their
    /// share of the non-null mass, yaw differences wrapped): spread between hypotheses counts
    /// as uncertainty. `None` without hypotheses.
    pub fn mixture_covariance(&self, about: &Pose2) -> Option<Matrix3<f64>> {
        let total: f64 = self.hypotheses.iter().map(|h| h.probability).sum();
        if self.hypotheses.is_empty() || total <= 0.0 {
            return None;
        }
        let mut c = Matrix3::zeros();
        for h in &self.hypotheses {
            let d = h.map_from_odom.minus(about);
            c += (h.covariance + d * d.transpose()) * (h.probability / total);
        }
        Some(c)
    }

    /// Forgets every hypothesis (global localization from scratch).
    pub fn reset(&mut self) {
        self.hypotheses.clear();
        self.null_probability = 1.0;
        self.chunks_with_candidates = 0;
        self.unconfirmed_chunks = 0;
        self.was_localized = false;
    }

    /// Grows every covariance by the drift of `travelled_m` metres and `turned_rad` radians of
    /// odometry since the last chunk.
    pub fn predict(&mut self, travelled_m: f64, turned_rad: f64) -> Result<(), TrackerError> {
        if !(travelled_m.is_finite() && travelled_m >= 0.0 && turned_rad.is_finite()) {
            return Err(TrackerError::InvalidOdometry {
                travelled_m,
                turned_rad,
            });
        }
        let p = &self.params;
        let sd_xy = p.drift_m_per_m * travelled_m;
        let sd_yaw = p.drift_rad_per_rad * turned_rad.abs() + p.drift_rad_per_m * travelled_m;
        let q =
            Matrix3::from_diagonal(&Vector3::new(sd_xy * sd_xy, sd_xy * sd_xy, sd_yaw * sd_yaw));
        for h in &mut self.hypotheses {
            h.covariance += q;
        }
        Ok(())
    }

    /// Updates the mixture with one chunk's candidates (module doc).
    pub fn update(&mut self, candidates: &[Candidate]) -> Result<(), TrackerError> {
        self.weigh(candidates, true)
    }

    /// Reweights the hypotheses with the candidates of a larger view of the same places (the
    /// accumulated submap): the same likelihood and Kalman update as [`Tracker::update`], but
    /// no births, no support and no chunk counted, since the submap repeats the chunks'
    /// evidence from a wider view.
    pub fn verify(&mut self, candidates: &[Candidate]) -> Result<(), TrackerError> {
        self.weigh(candidates, false)
    }

    fn weigh(&mut self, candidates: &[Candidate], chunk: bool) -> Result<(), TrackerError> {
        for (index, c) in candidates.iter().enumerate() {
            let bad = |reason| Err(TrackerError::InvalidCandidate { index, reason });
            if !c.map_from_odom.is_finite() {
                return bad("pose not finite");
            }
            if !(0.0..=1.0).contains(&c.probability) {
                return bad("probability outside [0, 1]");
            }
            if c.covariance.cholesky().is_none() {
                return bad("covariance not positive definite");
            }
        }
        let p = self.params;
        let had_hypotheses = !self.hypotheses.is_empty();
        let total: f64 = candidates
            .iter()
            .map(|c| c.probability)
            .sum::<f64>()
            .min(1.0);
        let scale = if total > 0.0 {
            total / candidates.iter().map(|c| c.probability).sum::<f64>()
        } else {
            0.0
        };
        let none = 1.0 - total;
        let log_u = -(p.map_area * 2.0 * PI).ln();
        let mut gated = vec![false; candidates.len()];
        let mut log_weights: Vec<f64> =
            Vec::with_capacity(self.hypotheses.len() + candidates.len());
        for h in &mut self.hypotheses {
            let mut likelihood = none;
            let mut best: Option<(f64, usize)> = None;
            for (i, c) in candidates.iter().enumerate() {
                let s = h.covariance + c.covariance;
                let v = c.map_from_odom.minus(&h.map_from_odom);
                let Some((log_n, d2)) = log_gaussian(&v, &s) else {
                    continue;
                };
                if d2 > p.gate_chi2 {
                    continue;
                }
                gated[i] = true;
                let term = c.probability * scale * (log_n - log_u).exp();
                likelihood += term;
                if best.is_none_or(|(b, _)| term > b) {
                    best = Some((term, i));
                }
            }
            if let Some((_, i)) = best {
                kalman_update(h, &candidates[i]);
                if chunk {
                    h.support += 1;
                }
            }
            let log_prior = h.probability.max(f64::MIN_POSITIVE).ln();
            log_weights.push(log_prior + p.evidence_exponent * likelihood.max(1e-300).ln());
        }
        let null_likelihood = none + total * p.null_candidate_ratio;
        let log_null = self.null_probability.max(f64::MIN_POSITIVE).ln()
            + p.evidence_exponent * null_likelihood.max(1e-300).ln();
        for (i, c) in candidates.iter().enumerate() {
            if !chunk || gated[i] || c.probability <= 0.0 {
                continue;
            }
            self.hypotheses.push(Hypothesis {
                id: self.next_id,
                map_from_odom: c.map_from_odom,
                covariance: c.covariance,
                probability: 0.0,
                support: 1,
            });
            self.next_id += 1;
            log_weights.push((p.birth_weight * c.probability * scale).ln());
        }
        if chunk && !candidates.is_empty() {
            self.chunks_with_candidates += 1;
            if gated.iter().any(|&g| g) {
                self.unconfirmed_chunks = 0;
            } else if had_hypotheses {
                self.unconfirmed_chunks += 1;
            }
        }
        self.normalise(&log_weights, log_null);
        self.merge();
        self.prune();
        Ok(())
    }

    /// Sets the probabilities from log-weights (hypotheses in order, then the null).
    fn normalise(&mut self, log_weights: &[f64], log_null: f64) {
        let max = log_weights.iter().copied().fold(log_null, f64::max);
        let mut sum = (log_null - max).exp();
        for (h, lw) in self.hypotheses.iter_mut().zip(log_weights) {
            h.probability = (lw - max).exp();
            sum += h.probability;
        }
        for h in &mut self.hypotheses {
            h.probability /= sum;
        }
        self.null_probability = (log_null - max).exp() / sum;
        self.sort();
    }

    fn sort(&mut self) {
        self.hypotheses.sort_by(|a, b| {
            b.probability
                .total_cmp(&a.probability)
                .then(a.id.cmp(&b.id))
        });
    }

    /// Merges hypotheses within the merge distances into the more probable one.
    fn merge(&mut self) {
        let p = self.params;
        let mut kept: Vec<Hypothesis> = Vec::with_capacity(self.hypotheses.len());
        for h in self.hypotheses.drain(..) {
            let close = kept.iter_mut().find(|k| {
                let d = h.map_from_odom.minus(&k.map_from_odom);
                d.xy().norm() <= p.merge_distance && d.z.abs() <= p.merge_rad
            });
            match close {
                Some(k) => *k = moment_match(k, &h),
                None => kept.push(h),
            }
        }
        self.hypotheses = kept;
        self.sort();
    }

    /// Drops hypotheses far below the leader and beyond the most kept; the null absorbs
    /// their probability.
    fn prune(&mut self) {
        let Some(leader) = self.hypotheses.first().map(|h| h.probability) else {
            return;
        };
        let floor = leader * self.params.prune_ratio;
        let max = self.params.max_hypotheses;
        let mut dropped = 0.0;
        let mut i = 0;
        self.hypotheses.retain(|h| {
            i += 1;
            let keep = i <= max && h.probability >= floor;
            if !keep {
                dropped += h.probability;
            }
            keep
        });
        self.null_probability += dropped;
    }

    /// The state and its numbers after the last update.
    pub fn status(&mut self) -> TrackerStatus {
        let p = self.params;
        let leader = self.hypotheses.first().copied();
        let runner_up = self
            .hypotheses
            .get(1)
            .map_or(0.0, |h| h.probability)
            .max(self.null_probability);
        let state = match leader {
            Some(l)
                if l.probability >= p.localized_probability
                    && l.probability >= p.localized_ratio * runner_up
                    && l.support >= p.min_support =>
            {
                TrackerState::Localized
            }
            Some(l) if self.was_localized && l.probability < p.lost_probability => {
                TrackerState::Lost
            }
            _ if self.unconfirmed_chunks >= p.mismatch_min_chunks => {
                TrackerState::FloorplanMismatch
            }
            _ if self
                .hypotheses
                .get(1)
                .is_some_and(|h| h.probability >= p.ambiguous_probability) =>
            {
                TrackerState::Ambiguous
            }
            _ => TrackerState::NotLocalized,
        };
        match state {
            TrackerState::Localized => self.was_localized = true,
            TrackerState::FloorplanMismatch => self.was_localized = false,
            _ => {}
        }
        TrackerStatus {
            state,
            leader,
            null_probability: self.null_probability,
            hypotheses: self.hypotheses.len(),
        }
    }
}

/// The Kalman update of `h` with candidate `c` (the measurement is the pose itself).
fn kalman_update(h: &mut Hypothesis, c: &Candidate) {
    let s = h.covariance + c.covariance;
    let Some(s_inv) = s.try_inverse() else {
        return;
    };
    let k = h.covariance * s_inv;
    let v = c.map_from_odom.minus(&h.map_from_odom);
    h.map_from_odom = h.map_from_odom.plus(&(k * v));
    let covariance = (Matrix3::identity() - k) * h.covariance;
    h.covariance = (covariance + covariance.transpose()) * 0.5;
}

/// One Gaussian with the mass, mean and spread of `a` and `b` (yaw averaged on the circle,
/// relative to `a`); keeps `a`'s id and the larger support.
fn moment_match(a: &Hypothesis, b: &Hypothesis) -> Hypothesis {
    let w = a.probability + b.probability;
    if w <= 0.0 {
        return *a;
    }
    let (wa, wb) = (a.probability / w, b.probability / w);
    let db = b.map_from_odom.minus(&a.map_from_odom);
    let mean_offset = db * wb;
    let mean = a.map_from_odom.plus(&mean_offset);
    let da = -mean_offset;
    let db_mean = db - mean_offset;
    let covariance = (a.covariance + da * da.transpose()) * wa
        + (b.covariance + db_mean * db_mean.transpose()) * wb;
    Hypothesis {
        id: a.id,
        map_from_odom: mean,
        covariance,
        probability: w,
        support: a.support.max(b.support),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_prior_favours_the_hypothesis_it_agrees_with() {
        let mut t = tracker();
        let a = Pose2::new(5.0, 5.0, 0.0);
        let b = Pose2::new(-20.0, 8.0, 3.0);
        t.update(&[
            Candidate {
                map_from_odom: a,
                covariance: cov(0.2, 0.03),
                probability: 0.4,
            },
            Candidate {
                map_from_odom: b,
                covariance: cov(0.2, 0.03),
                probability: 0.4,
            },
        ])
        .unwrap();
        let before = t.hypotheses().len();
        assert_eq!(before, 2);
        t.apply_prior(&Candidate {
            map_from_odom: Pose2::new(5.3, 4.8, 0.05),
            covariance: cov(0.5, 0.2),
            probability: 0.5,
        })
        .unwrap();
        let leader = t.hypotheses()[0];
        assert!(
            leader.map_from_odom.minus(&a).xy().norm() < 0.5,
            "{leader:?}"
        );
        let other = t
            .hypotheses()
            .iter()
            .find(|h| h.map_from_odom.minus(&b).xy().norm() < 0.5)
            .map_or(0.0, |h| h.probability);
        assert!(leader.probability > 20.0 * other, "{:?}", t.hypotheses());
        let sum: f64 =
            t.hypotheses().iter().map(|h| h.probability).sum::<f64>() + t.status().null_probability;
        assert!((sum - 1.0).abs() < 1e-9);
        let mix = t.mixture_covariance(&leader.map_from_odom).unwrap();
        assert!(mix[(0, 0)] >= leader.covariance[(0, 0)] * 0.5);
        assert!(
            t.apply_prior(&Candidate {
                map_from_odom: Pose2::new(f64::NAN, 0.0, 0.0),
                covariance: cov(0.5, 0.2),
                probability: 0.5,
            })
            .is_err()
        );
    }

    fn cov(sd_xy: f64, sd_yaw: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&Vector3::new(sd_xy * sd_xy, sd_xy * sd_xy, sd_yaw * sd_yaw))
    }

    fn candidate(x: f64, y: f64, yaw: f64, probability: f64) -> Candidate {
        Candidate {
            map_from_odom: Pose2::new(x, y, yaw),
            covariance: cov(0.2, 0.03),
            probability,
        }
    }

    fn tracker() -> Tracker {
        Tracker::new(TrackerParams::default()).unwrap()
    }

    #[test]
    fn consistent_chunks_localize_and_converge() {
        let mut t = tracker();
        let truth = Pose2::new(12.0, -3.0, 0.7);
        let mut states = Vec::new();
        for k in 0..4 {
            t.predict(3.0, 0.5).unwrap();
            // The right candidate, slightly noisy, and a wrong one elsewhere each chunk.
            let e = if k % 2 == 0 { 0.05 } else { -0.05 };
            t.update(&[
                candidate(truth.x + e, truth.y - e, truth.yaw + e / 10.0, 0.5),
                candidate(30.0 - 5.0 * f64::from(k), 20.0, 2.0, 0.2),
            ])
            .unwrap();
            states.push(t.status().state);
        }
        assert_ne!(states[0], TrackerState::Localized, "{states:?}");
        assert_eq!(
            *states.last().unwrap(),
            TrackerState::Localized,
            "{states:?}"
        );
        let s = t.status();
        let leader = s.leader.unwrap();
        let d = leader.map_from_odom.minus(&truth);
        assert!(d.xy().norm() < 0.1 && d.z.abs() < 0.02, "{leader:?}");
        assert!(
            leader.probability > 0.9 && leader.support >= 3,
            "{leader:?}"
        );
        assert!(leader.covariance[(0, 0)] < 0.2 * 0.2, "{leader:?}");
    }

    #[test]
    fn twin_rooms_stay_ambiguous_until_one_stops_fitting() {
        let mut t = tracker();
        let right = Pose2::new(5.0, 5.0, 0.0);
        let twin = Pose2::new(15.0, 5.0, 0.0);
        for k in 0..4 {
            t.predict(2.0, 0.3).unwrap();
            t.update(&[
                candidate(right.x, right.y, right.yaw, 0.4),
                candidate(twin.x, twin.y, twin.yaw, 0.4),
            ])
            .unwrap();
            let s = t.status();
            // Seen once: not yet trusted; seen again: two equal explanations.
            let want = if k == 0 {
                TrackerState::NotLocalized
            } else {
                TrackerState::Ambiguous
            };
            assert_eq!(s.state, want, "chunk {k}: {s:?}");
        }
        // Leaving the twin rooms: only the right hypothesis keeps explaining the chunks.
        let mut localized = None;
        for k in 0..6 {
            t.predict(2.0, 0.3).unwrap();
            t.update(&[
                candidate(right.x, right.y, right.yaw, 0.6),
                candidate(40.0, -10.0 + 4.0 * f64::from(k), 1.0, 0.1),
            ])
            .unwrap();
            if t.status().state == TrackerState::Localized {
                localized = Some(k);
                break;
            }
        }
        assert!(localized.is_some(), "never localized: {:?}", t.status());
        let leader = t.status().leader.unwrap();
        assert!(
            leader.map_from_odom.minus(&right).xy().norm() < 0.1,
            "{leader:?}"
        );
    }

    #[test]
    fn scattered_candidates_of_a_wrong_floorplan_are_never_trusted() {
        let mut t = tracker();
        let mut states = Vec::new();
        for k in 0..10 {
            let k = f64::from(k);
            t.predict(2.0, 0.4).unwrap();
            // What a matcher finds on another building's drawing: confident-looking
            // candidates that odometry never confirms.
            t.update(&[
                candidate(7.0 * k, 3.0 + 5.0 * k, 0.3 * k, 0.3),
                candidate(40.0 - 6.0 * k, 2.0 * k, -0.5 * k, 0.2),
            ])
            .unwrap();
            states.push(t.status().state);
        }
        assert!(!states.contains(&TrackerState::Localized), "{states:?}");
        assert_eq!(
            *states.last().unwrap(),
            TrackerState::FloorplanMismatch,
            "{states:?}"
        );
    }

    #[test]
    fn a_kidnapped_robot_is_lost_then_found_again() {
        let mut t = tracker();
        let before = Pose2::new(10.0, 10.0, 0.0);
        for _ in 0..4 {
            t.predict(2.0, 0.2).unwrap();
            t.update(&[candidate(before.x, before.y, before.yaw, 0.7)])
                .unwrap();
        }
        assert_eq!(t.status().state, TrackerState::Localized);
        // Carried elsewhere: odometry does not see it, the chunks now say `after`.
        let after = Pose2::new(-20.0, 5.0, 2.5);
        let mut seen = Vec::new();
        for _ in 0..6 {
            t.predict(2.0, 0.2).unwrap();
            t.update(&[candidate(after.x, after.y, after.yaw, 0.7)])
                .unwrap();
            let s = t.status();
            seen.push(s.state);
            if s.state == TrackerState::Localized
                && s.leader.unwrap().map_from_odom.minus(&after).xy().norm() < 0.1
            {
                break;
            }
        }
        let s = t.status();
        assert_eq!(s.state, TrackerState::Localized, "{seen:?}");
        assert!(s.leader.unwrap().map_from_odom.minus(&after).xy().norm() < 0.1);
        assert!(
            seen.len() <= 3,
            "recovered after {} chunks: {seen:?}",
            seen.len()
        );
    }

    #[test]
    fn yaw_wraps_through_pi_in_gating_update_and_merge() {
        let mut t = tracker();
        t.update(&[candidate(1.0, 1.0, PI - 0.01, 0.6)]).unwrap();
        t.update(&[candidate(1.0, 1.0, -PI + 0.01, 0.6)]).unwrap();
        assert_eq!(t.hypotheses().len(), 1, "{:?}", t.hypotheses());
        let h = t.hypotheses()[0];
        assert!(wrap(h.map_from_odom.yaw - PI).abs() < 0.02, "{h:?}");
        assert_eq!(h.support, 2);
    }

    #[test]
    fn odometry_grows_the_covariance_with_distance_and_turn() {
        let mut t = tracker();
        t.update(&[candidate(0.0, 0.0, 0.0, 0.5)]).unwrap();
        let before = t.hypotheses()[0].covariance;
        t.predict(10.0, 1.0).unwrap();
        let after = t.hypotheses()[0].covariance;
        let p = TrackerParams::default();
        let sd_xy = p.drift_m_per_m * 10.0;
        let sd_yaw = p.drift_rad_per_rad * 1.0 + p.drift_rad_per_m * 10.0;
        assert!((after[(0, 0)] - before[(0, 0)] - sd_xy * sd_xy).abs() < 1e-12);
        assert!((after[(2, 2)] - before[(2, 2)] - sd_yaw * sd_yaw).abs() < 1e-12);
        assert!(t.predict(f64::NAN, 0.0).is_err());
        assert!(t.predict(-1.0, 0.0).is_err());
    }

    #[test]
    fn implied_map_from_odom_recovers_the_offset_of_the_views() {
        use fpl_core::frames::Rigid3;
        use nalgebra::{Translation3, UnitQuaternion};
        let map_from_odom = Rigid3::from_parts(
            Translation3::new(4.0, -2.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 3.0),
        );
        // Optical frames (z forward) looking around at different places and tilts.
        let odom_from_cameras: Vec<Rigid3> = (0..5)
            .map(|i| {
                let i = f64::from(i);
                Rigid3::from_parts(
                    Translation3::new(i, 0.5 * i, 1.0),
                    UnitQuaternion::from_euler_angles(-1.5 + 0.02 * i, 0.01, 0.7 * i),
                )
            })
            .collect();
        let map_from_cameras: Vec<Rigid3> = odom_from_cameras
            .iter()
            .map(|o| map_from_odom * o)
            .collect();
        let got = implied_map_from_odom(&map_from_cameras, &odom_from_cameras).unwrap();
        assert!(
            (got.x - 4.0).abs() < 1e-9 && (got.y + 2.0).abs() < 1e-9,
            "{got:?}"
        );
        assert!(wrap(got.yaw - 3.0).abs() < 1e-9, "{got:?}");
        assert!(implied_map_from_odom(&map_from_cameras[..2], &odom_from_cameras).is_none());
        assert!(implied_map_from_odom(&[], &[]).is_none());
    }

    #[test]
    fn bad_inputs_and_parameters_are_refused() {
        let mut t = tracker();
        let mut c = candidate(0.0, 0.0, 0.0, 1.5);
        assert!(matches!(
            t.update(&[c]),
            Err(TrackerError::InvalidCandidate { index: 0, .. })
        ));
        c.probability = 0.5;
        c.covariance = Matrix3::zeros();
        assert!(t.update(&[c]).is_err());
        c.covariance = cov(0.1, 0.1);
        c.map_from_odom.x = f64::NAN;
        assert!(t.update(&[c]).is_err());
        assert!(t.hypotheses().is_empty());
        let bad = TrackerParams {
            localized_ratio: 0.5,
            ..TrackerParams::default()
        };
        assert!(Tracker::new(bad).is_err());
        assert!(
            Tracker::new(TrackerParams {
                max_hypotheses: 0,
                ..TrackerParams::default()
            })
            .is_err()
        );
    }

    #[test]
    fn probabilities_sum_to_one_and_reset_forgets() {
        let mut t = tracker();
        for k in 0..5 {
            t.predict(1.0, 0.1).unwrap();
            let k = f64::from(k);
            t.update(&[
                candidate(k, 0.0, 0.0, 0.3),
                candidate(20.0, k * 3.0, 1.0, 0.3),
            ])
            .unwrap();
            let s = t.status();
            let total: f64 =
                t.hypotheses().iter().map(|h| h.probability).sum::<f64>() + s.null_probability;
            assert!((total - 1.0).abs() < 1e-9, "{total}");
            assert!(t.hypotheses().len() <= TrackerParams::default().max_hypotheses);
        }
        t.reset();
        assert!(t.hypotheses().is_empty());
        assert_eq!(t.status().state, TrackerState::NotLocalized);
    }
}
