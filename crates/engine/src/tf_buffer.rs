//! A pure TF buffer: the transform tree of `/tf` and `/tf_static`, looked up at message
//! stamps, with no DDS and no wall clock (STYLE: time comes from message stamps).
//!
//! It follows tf2's `BufferCore`: every frame has one parent; `/tf` samples are kept for
//! `buffer_duration` back from each edge's newest stamp (tf2's `TimeCache`), `/tf_static`
//! forever; a lookup walks both frames up to their common ancestor and evaluates only the
//! edges on that path, interpolating each dynamic edge between its two neighbouring stamps
//! (linear translation, slerp rotation, as tf2 does), exact at a stored stamp. Unlike tf2, a
//! stamp up to `tolerance` outside an edge's stored range uses the nearest sample (cameras
//! often stamp a few ms past the last odometry), a parent change replaces the edge and is
//! reported, and memory has hard bounds (samples per edge, number of frames).

use crate::params::TfParams;
use fpl_core::frames::rigid::Rigid3;
use fpl_msgs::geometry_msgs::TransformStamped;
use nalgebra::{Quaternion, Translation3, UnitQuaternion};
use std::collections::{BTreeMap, HashMap};

mod error;

pub use error::TfError;

const NANOS_PER_SEC: f64 = 1e9;

/// A quaternion whose squared norm is this far from 1 is refused (tf2's check).
const QUATERNION_NORM_TOLERANCE: f64 = 1e-2;

/// Whether a transform came from `/tf` or `/tf_static`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TfKind {
    /// `/tf`: valid at its stamp, interpolated between stamps.
    Dynamic,
    /// `/tf_static`: valid at any time.
    Static,
}

/// What an insertion did (for the engine's log).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TfInsert {
    /// Stored.
    Stored,
    /// The child had another parent or kind; its old edge was dropped (tf2 warns too).
    Replaced {
        /// The child frame.
        child: String,
        /// Its previous parent.
        old_parent: String,
        /// Its new parent.
        new_parent: String,
    },
    /// Older than the edge's buffer window: ignored (tf2's `TF_OLD_DATA`).
    TooOld {
        /// The child frame.
        child: String,
        /// The sample's stamp.
        stamp_ns: i64,
        /// The oldest stamp still kept for the edge.
        oldest_kept_ns: i64,
    },
}

/// Limits of the buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TfBufferConfig {
    /// How long dynamic samples are kept, back from each edge's newest stamp.
    pub buffer_duration_ns: i64,
    /// A lookup this far outside an edge's samples uses the nearest one.
    pub tolerance_ns: i64,
    /// Hard cap on the samples of one dynamic edge (the oldest go first).
    pub max_samples_per_edge: usize,
    /// Hard cap on the number of child frames.
    pub max_frames: usize,
}

impl Default for TfBufferConfig {
    fn default() -> Self {
        Self::from_params(&TfParams::default())
    }
}

impl TfBufferConfig {
    /// The configuration of the `tf.*` parameters (with default caps).
    pub fn from_params(params: &TfParams) -> Self {
        Self {
            buffer_duration_ns: (params.buffer_duration_s * NANOS_PER_SEC).round() as i64,
            tolerance_ns: (params.tolerance_s * NANOS_PER_SEC).round() as i64,
            max_samples_per_edge: 100_000,
            max_frames: 10_000,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), TfError> {
        let reason = if self.buffer_duration_ns <= 0 {
            "buffer_duration_ns must be > 0"
        } else if self.tolerance_ns < 0 {
            "tolerance_ns must be >= 0"
        } else if self.max_samples_per_edge < 2 || self.max_frames < 1 {
            "max_samples_per_edge must be >= 2 and max_frames >= 1"
        } else {
            return Ok(());
        };
        Err(TfError::InvalidConfig {
            reason: reason.to_string(),
        })
    }
}

/// The samples of one edge.
#[derive(Debug, Clone)]
enum Samples {
    /// One transform for all time.
    Static(Rigid3),
    /// `parent_from_child` by stamp; never empty.
    Dynamic(BTreeMap<i64, Rigid3>),
}

/// The link from a child frame to its parent.
#[derive(Debug, Clone)]
struct Edge {
    parent: String,
    samples: Samples,
}

/// The result of [`TfBuffer::lookup_latest`].
#[derive(Debug, Clone, PartialEq)]
pub struct LatestTransform {
    /// The transform.
    pub target_from_source: Rigid3,
    /// The newest stamp at which every edge of the path has data (`None`: all static).
    pub stamp_ns: Option<i64>,
}

/// The TF tree.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    config: TfBufferConfig,
    edges: HashMap<String, Edge>,
}

/// A frame id without its leading `/` (tf2's `stripSlash`).
pub fn normalize_frame_id(frame_id: &str) -> &str {
    frame_id.strip_prefix('/').unwrap_or(frame_id)
}

/// The `parent_from_child` transform of a message, checked and normalised.
fn rigid_of(tf: &TransformStamped, parent: &str, child: &str) -> Result<Rigid3, TfError> {
    let invalid = |reason: &str| TfError::InvalidTransform {
        parent: parent.to_string(),
        child: child.to_string(),
        reason: reason.to_string(),
    };
    let t = &tf.transform.translation;
    let q = &tf.transform.rotation;
    let values = [t.x, t.y, t.z, q.x, q.y, q.z, q.w];
    if values.iter().any(|v| !v.is_finite()) {
        return Err(invalid("non-finite value"));
    }
    let quaternion = Quaternion::new(q.w, q.x, q.y, q.z);
    if (quaternion.norm_squared() - 1.0).abs() > QUATERNION_NORM_TOLERANCE {
        return Err(invalid("quaternion is not unit length"));
    }
    Ok(Rigid3::from_parts(
        Translation3::new(t.x, t.y, t.z),
        UnitQuaternion::from_quaternion(quaternion),
    ))
}

/// Interpolates between two poses: linear translation, shortest-path slerp rotation.
fn interpolate(a: &Rigid3, b: &Rigid3, ratio: f64) -> Rigid3 {
    let translation = a.translation.vector.lerp(&b.translation.vector, ratio);
    let rotation = a
        .rotation
        .try_slerp(&b.rotation, ratio, 1e-12)
        .unwrap_or(a.rotation);
    Rigid3::from_parts(Translation3::from(translation), rotation)
}

impl TfBuffer {
    /// An empty buffer.
    pub fn new(config: TfBufferConfig) -> Result<Self, TfError> {
        config.validate()?;
        Ok(Self {
            config,
            edges: HashMap::new(),
        })
    }

    /// Inserts one transform of `/tf` (`Dynamic`) or `/tf_static` (`Static`).
    pub fn insert(&mut self, tf: &TransformStamped, kind: TfKind) -> Result<TfInsert, TfError> {
        let parent = normalize_frame_id(&tf.header.frame_id);
        let child = normalize_frame_id(&tf.child_frame_id);
        if parent.is_empty() {
            return Err(TfError::EmptyFrameId { which: "parent" });
        }
        if child.is_empty() {
            return Err(TfError::EmptyFrameId { which: "child" });
        }
        if parent == child {
            return Err(TfError::SelfTransform {
                frame: child.to_string(),
            });
        }
        let pose = rigid_of(tf, parent, child)?;
        let stamp_ns = tf.header.stamp.as_nanos();
        let Some(edge) = self.edges.get_mut(child) else {
            if self.edges.len() >= self.config.max_frames {
                return Err(TfError::TooManyFrames {
                    limit: self.config.max_frames,
                    child: child.to_string(),
                });
            }
            self.edges
                .insert(child.to_string(), new_edge(parent, kind, stamp_ns, pose));
            return Ok(TfInsert::Stored);
        };
        let same_kind = matches!(
            (&edge.samples, kind),
            (Samples::Static(_), TfKind::Static) | (Samples::Dynamic(_), TfKind::Dynamic)
        );
        if edge.parent != parent || !same_kind {
            let old_parent = std::mem::replace(edge, new_edge(parent, kind, stamp_ns, pose)).parent;
            return Ok(TfInsert::Replaced {
                child: child.to_string(),
                old_parent,
                new_parent: parent.to_string(),
            });
        }
        match &mut edge.samples {
            Samples::Static(stored) => {
                *stored = pose;
                Ok(TfInsert::Stored)
            }
            Samples::Dynamic(samples) => {
                Ok(insert_sample(samples, &self.config, child, stamp_ns, pose))
            }
        }
    }

    /// Inserts every transform of a `TFMessage`, returning one result per transform.
    pub fn insert_all(
        &mut self,
        transforms: &[TransformStamped],
        kind: TfKind,
    ) -> Vec<Result<TfInsert, TfError>> {
        transforms.iter().map(|tf| self.insert(tf, kind)).collect()
    }

    /// Forgets everything (e.g. when sim time jumps back).
    pub fn clear(&mut self) {
        self.edges.clear();
    }

    /// Forgets the dynamic transforms and keeps `/tf_static` (a bag loop: time jumped back,
    /// but a latched static transform is not sent again).
    pub fn clear_dynamic(&mut self) {
        self.edges
            .retain(|_, edge| matches!(edge.samples, Samples::Static(_)));
    }

    /// True when no transform has been stored.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// The known frames, sorted.
    pub fn frames(&self) -> Vec<String> {
        let mut frames: Vec<String> = self
            .edges
            .iter()
            .flat_map(|(child, edge)| [child.clone(), edge.parent.clone()])
            .collect();
        frames.sort_unstable();
        frames.dedup();
        frames
    }

    /// The number of dynamic samples held (all edges).
    pub fn dynamic_sample_count(&self) -> usize {
        self.edges
            .values()
            .map(|e| match &e.samples {
                Samples::Static(_) => 0,
                Samples::Dynamic(s) => s.len(),
            })
            .sum()
    }

    /// `target_from_source` at `stamp_ns`.
    pub fn lookup(&self, target: &str, source: &str, stamp_ns: i64) -> Result<Rigid3, TfError> {
        let path = self.path(target, source)?;
        let target_side = self.compose(&path.target_side, stamp_ns)?;
        let source_side = self.compose(&path.source_side, stamp_ns)?;
        Ok(target_side.inverse() * source_side)
    }

    /// `target_from_source` at the newest stamp every edge of the path has (tf2's time 0).
    pub fn lookup_latest(&self, target: &str, source: &str) -> Result<LatestTransform, TfError> {
        let path = self.path(target, source)?;
        let stamp_ns = path
            .target_side
            .iter()
            .chain(&path.source_side)
            .filter_map(|child| match &self.edges.get(*child)?.samples {
                Samples::Static(_) => None,
                Samples::Dynamic(s) => s.keys().next_back().copied(),
            })
            .min();
        let at = stamp_ns.unwrap_or(0);
        Ok(LatestTransform {
            target_from_source: self.lookup(target, source, at)?,
            stamp_ns,
        })
    }

    /// Whether a frame appears as a child or a parent.
    fn is_known(&self, frame: &str) -> bool {
        self.edges.contains_key(frame) || self.edges.values().any(|e| e.parent == frame)
    }

    /// `frame` and its ancestors up to the root.
    fn ancestors<'a>(&'a self, frame: &'a str) -> Result<Vec<&'a str>, TfError> {
        let mut chain = vec![frame];
        let mut current = frame;
        while let Some(edge) = self.edges.get(current) {
            if chain.len() > self.edges.len() {
                return Err(TfError::Loop {
                    frame: current.to_string(),
                });
            }
            current = edge.parent.as_str();
            chain.push(current);
        }
        Ok(chain)
    }

    /// The child frames whose edges lead from each frame up to the common ancestor.
    fn path<'a>(&'a self, target: &'a str, source: &'a str) -> Result<TfPath<'a>, TfError> {
        let target = normalize_frame_id(target);
        let source = normalize_frame_id(source);
        for frame in [target, source] {
            if !self.is_known(frame) {
                return Err(TfError::UnknownFrame {
                    frame: frame.to_string(),
                });
            }
        }
        let target_chain = self.ancestors(target)?;
        let source_chain = self.ancestors(source)?;
        let common = source_chain.iter().enumerate().find_map(|(i, frame)| {
            let j = target_chain.iter().position(|f| f == frame)?;
            Some((i, j))
        });
        let Some((i, j)) = common else {
            return Err(TfError::NoPath {
                target: target.to_string(),
                target_root: target_chain.last().unwrap_or(&target).to_string(),
                source_frame: source.to_string(),
                source_root: source_chain.last().unwrap_or(&source).to_string(),
            });
        };
        Ok(TfPath {
            target_side: target_chain.into_iter().take(j).collect(),
            source_side: source_chain.into_iter().take(i).collect(),
        })
    }

    /// `ancestor_from_first` along a chain of child frames.
    fn compose(&self, chain: &[&str], stamp_ns: i64) -> Result<Rigid3, TfError> {
        let mut ancestor_from_frame = Rigid3::identity();
        for child in chain {
            let Some(edge) = self.edges.get(*child) else {
                continue;
            };
            let parent_from_child = self.evaluate(edge, child, stamp_ns)?;
            ancestor_from_frame = parent_from_child * ancestor_from_frame;
        }
        Ok(ancestor_from_frame)
    }

    /// An edge's `parent_from_child` at `stamp_ns`.
    fn evaluate(&self, edge: &Edge, child: &str, stamp_ns: i64) -> Result<Rigid3, TfError> {
        let samples = match &edge.samples {
            Samples::Static(pose) => return Ok(*pose),
            Samples::Dynamic(samples) => samples,
        };
        let before = samples.range(..=stamp_ns).next_back();
        let after = samples.range(stamp_ns..).next();
        match (before, after) {
            (Some((t0, a)), Some((t1, b))) if t1 > t0 => {
                let ratio = (stamp_ns - t0) as f64 / (t1 - t0) as f64;
                Ok(interpolate(a, b, ratio))
            }
            (Some((_, a)), Some(_)) => Ok(*a),
            (Some((newest, a)), None) => {
                let by_ns = stamp_ns - newest;
                if by_ns <= self.config.tolerance_ns {
                    return Ok(*a);
                }
                Err(TfError::ExtrapolationFuture {
                    parent: edge.parent.clone(),
                    child: child.to_string(),
                    requested_ns: stamp_ns,
                    newest_ns: *newest,
                    by_ns,
                })
            }
            (None, Some((oldest, b))) => {
                let by_ns = oldest - stamp_ns;
                if by_ns <= self.config.tolerance_ns {
                    return Ok(*b);
                }
                Err(TfError::ExtrapolationPast {
                    parent: edge.parent.clone(),
                    child: child.to_string(),
                    requested_ns: stamp_ns,
                    oldest_ns: *oldest,
                    by_ns,
                })
            }
            (None, None) => Err(TfError::UnknownFrame {
                frame: child.to_string(),
            }),
        }
    }
}

/// The edges between two frames and their common ancestor.
struct TfPath<'a> {
    /// Child frames from the target up to (not including) the common ancestor.
    target_side: Vec<&'a str>,
    /// Child frames from the source up to (not including) the common ancestor.
    source_side: Vec<&'a str>,
}

/// A fresh edge holding one sample.
fn new_edge(parent: &str, kind: TfKind, stamp_ns: i64, pose: Rigid3) -> Edge {
    let samples = match kind {
        TfKind::Static => Samples::Static(pose),
        TfKind::Dynamic => Samples::Dynamic(BTreeMap::from([(stamp_ns, pose)])),
    };
    Edge {
        parent: parent.to_string(),
        samples,
    }
}

/// Adds a sample to a dynamic edge, then drops what is out of the window or over the cap.
fn insert_sample(
    samples: &mut BTreeMap<i64, Rigid3>,
    config: &TfBufferConfig,
    child: &str,
    stamp_ns: i64,
    pose: Rigid3,
) -> TfInsert {
    let newest = samples.keys().next_back().copied().unwrap_or(stamp_ns);
    let oldest_kept_ns = newest
        .max(stamp_ns)
        .saturating_sub(config.buffer_duration_ns);
    if stamp_ns < oldest_kept_ns {
        return TfInsert::TooOld {
            child: child.to_string(),
            stamp_ns,
            oldest_kept_ns,
        };
    }
    samples.insert(stamp_ns, pose);
    *samples = samples.split_off(&oldest_kept_ns);
    while samples.len() > config.max_samples_per_edge {
        samples.pop_first();
    }
    TfInsert::Stored
}

#[cfg(test)]
mod tests;
