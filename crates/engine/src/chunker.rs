//! Groups the stream of views into chunks, the unit the method reconstructs and aligns
//! (SceneAligner Sec. 3; method.md §1.1: at most 150 views per reconstruction, best <= 10).
//!
//! A chunk closes when it holds `max_views` views, or before a view would make it span more
//! than `max_time_span`. A view that moved less than `min_translation_m` *and* turned less than
//! `min_rotation` since the last kept view adds nothing to the reconstruction and is skipped; a
//! view stamped at or before the last kept view (out of order, or repeated) is dropped. Both
//! are counted and reported. The chunker never holds more than `max_views` views, and
//! [`Chunker::flush`] returns the partial chunk at the end of a bag. Every call returns typed
//! events for the engine to log; nothing here reads a clock.

use crate::params::{ChunkParams, MAX_VIEWS_PER_CHUNK};
use fpl_core::frames::rigid::Rigid3;
use thiserror::Error;

/// Why a chunker configuration is refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChunkerError {
    /// `max_views` outside 1..=150.
    #[error("max_views = {got} must be in 1..={max}")]
    MaxViews {
        /// The value given.
        got: usize,
        /// The largest allowed.
        max: usize,
    },
    /// A negative or non-finite threshold.
    #[error("{name} = {got} must be finite and >= 0")]
    Threshold {
        /// Which threshold.
        name: &'static str,
        /// The value given.
        got: f64,
    },
}

/// The chunking rules, in SI units and nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChunkerConfig {
    /// A chunk closes when it holds this many views.
    pub max_views: usize,
    /// Skip a view that moved less than this ...
    pub min_translation_m: f64,
    /// ... and turned less than this since the last kept view.
    pub min_rotation_rad: f64,
    /// A chunk closes before its views would span more than this; 0 = no limit.
    pub max_time_span_ns: i64,
}

impl Default for ChunkerConfig {
    fn default() -> Self {
        Self::from_params(&ChunkParams::default())
    }
}

impl ChunkerConfig {
    /// The configuration of the `chunk.*` parameters.
    pub fn from_params(params: &ChunkParams) -> Self {
        Self {
            max_views: params.max_views,
            min_translation_m: params.min_translation_m,
            min_rotation_rad: params.min_rotation_deg.to_radians(),
            max_time_span_ns: (params.max_time_span_s * 1e9).round() as i64,
        }
    }

    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), ChunkerError> {
        if !(1..=MAX_VIEWS_PER_CHUNK).contains(&self.max_views) {
            return Err(ChunkerError::MaxViews {
                got: self.max_views,
                max: MAX_VIEWS_PER_CHUNK,
            });
        }
        let thresholds = [
            ("min_translation_m", self.min_translation_m),
            ("min_rotation_rad", self.min_rotation_rad),
            ("max_time_span_ns", self.max_time_span_ns as f64),
        ];
        for (name, got) in thresholds {
            if !got.is_finite() || got < 0.0 {
                return Err(ChunkerError::Threshold { name, got });
            }
        }
        Ok(())
    }
}

/// One view: a stamp, the camera pose in the odometry frame and a payload (images, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct View<P> {
    /// Image stamp (nanoseconds).
    pub stamp_ns: i64,
    /// The camera (optical frame) in the odometry frame.
    pub odom_from_camera: Rigid3,
    /// What the reconstruction needs of the view.
    pub payload: P,
    /// False when `odom_from_camera` is not a measurement (photos without odometry): the view
    /// is never skipped for lack of motion.
    pub motion_known: bool,
}

/// Why a chunk closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CloseReason {
    /// It reached `max_views`.
    MaxViews,
    /// The next view would have exceeded `max_time_span`.
    TimeSpan,
    /// [`Chunker::close_stale`] found it older than `max_time_span`.
    Stale,
    /// [`Chunker::flush`] (end of the input).
    Flush,
}

/// A closed chunk.
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk<P> {
    /// Sequence number, from 0.
    pub id: u32,
    /// The views, in stamp order.
    pub views: Vec<View<P>>,
    /// Why it closed.
    pub reason: CloseReason,
    /// Views skipped for too little motion while it was open.
    pub skipped: usize,
}

/// Why a view was dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DropReason {
    /// Stamped before the last kept view.
    OutOfOrder {
        /// The last kept view's stamp.
        last_kept_ns: i64,
    },
    /// Stamped exactly at the last kept view.
    RepeatedStamp,
}

/// What happened to a view or a chunk.
#[derive(Debug, Clone, PartialEq)]
pub enum ChunkEvent<P> {
    /// The view joined the open chunk at `index`.
    Kept {
        /// The view's stamp.
        stamp_ns: i64,
        /// Its position in the chunk.
        index: usize,
    },
    /// The view moved too little since the last kept view.
    Skipped {
        /// The view's stamp.
        stamp_ns: i64,
        /// Distance to the last kept view (m).
        translation_m: f64,
        /// Rotation from the last kept view (rad).
        rotation_rad: f64,
    },
    /// The view was dropped.
    Dropped {
        /// The view's stamp.
        stamp_ns: i64,
        /// Why.
        reason: DropReason,
    },
    /// A chunk closed and is ready for reconstruction.
    Closed(Chunk<P>),
}

/// Counts since the chunker was made.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ChunkerStats {
    /// Views kept.
    pub kept: usize,
    /// Views skipped for too little motion.
    pub skipped: usize,
    /// Views dropped (out of order, repeated stamp).
    pub dropped: usize,
    /// Chunks closed.
    pub chunks: usize,
}

/// The last kept view's stamp and pose.
#[derive(Debug, Clone, Copy)]
struct LastKept {
    stamp_ns: i64,
    odom_from_camera: Rigid3,
}

/// Accumulates views into chunks.
#[derive(Debug, Clone)]
pub struct Chunker<P> {
    config: ChunkerConfig,
    open: Vec<View<P>>,
    skipped_in_open: usize,
    last_kept: Option<LastKept>,
    next_id: u32,
    stats: ChunkerStats,
}

impl<P> Chunker<P> {
    /// An empty chunker.
    pub fn new(config: ChunkerConfig) -> Result<Self, ChunkerError> {
        config.validate()?;
        Ok(Self {
            config,
            open: Vec::with_capacity(config.max_views),
            skipped_in_open: 0,
            last_kept: None,
            next_id: 0,
            stats: ChunkerStats::default(),
        })
    }

    /// Forgets the open chunk and the last kept view (time jumped back); chunk ids go on
    /// counting and the statistics are kept.
    pub fn discard_open(&mut self) {
        self.open.clear();
        self.skipped_in_open = 0;
        self.last_kept = None;
    }

    /// The counts so far.
    pub fn stats(&self) -> ChunkerStats {
        self.stats
    }

    /// The number of views in the open chunk (never more than `max_views`).
    pub fn open_len(&self) -> usize {
        self.open.len()
    }

    /// Offers a view; returns what happened (a `Closed` event comes before the `Kept` of the
    /// view that starts the next chunk, or after the `Kept` of the view that fills one).
    pub fn push(&mut self, view: View<P>) -> Vec<ChunkEvent<P>> {
        let stamp_ns = view.stamp_ns;
        if let Some(last) = self.last_kept {
            if let Some(reason) = drop_reason(stamp_ns, last.stamp_ns) {
                self.stats.dropped += 1;
                return vec![ChunkEvent::Dropped { stamp_ns, reason }];
            }
            let translation_m = (view.odom_from_camera.translation.vector
                - last.odom_from_camera.translation.vector)
                .norm();
            let rotation_rad = last
                .odom_from_camera
                .rotation
                .angle_to(&view.odom_from_camera.rotation);
            if view.motion_known
                && translation_m < self.config.min_translation_m
                && rotation_rad < self.config.min_rotation_rad
            {
                self.stats.skipped += 1;
                self.skipped_in_open += 1;
                return vec![ChunkEvent::Skipped {
                    stamp_ns,
                    translation_m,
                    rotation_rad,
                }];
            }
        }
        let mut events = Vec::with_capacity(2);
        if self.would_exceed_span(stamp_ns) {
            events.extend(self.close(CloseReason::TimeSpan).map(ChunkEvent::Closed));
        }
        self.last_kept = Some(LastKept {
            stamp_ns,
            odom_from_camera: view.odom_from_camera,
        });
        self.open.push(view);
        self.stats.kept += 1;
        events.push(ChunkEvent::Kept {
            stamp_ns,
            index: self.open.len() - 1,
        });
        if self.open.len() >= self.config.max_views {
            events.extend(self.close(CloseReason::MaxViews).map(ChunkEvent::Closed));
        }
        events
    }

    /// Closes the open chunk if its first view is more than `max_time_span` before `now_ns`
    /// (for a robot that stopped moving: its views are all skipped, the chunk would wait).
    pub fn close_stale(&mut self, now_ns: i64) -> Option<Chunk<P>> {
        if self.would_exceed_span(now_ns) {
            return self.close(CloseReason::Stale);
        }
        None
    }

    /// The partial chunk, if any (end of a bag or shutdown).
    pub fn flush(&mut self) -> Option<Chunk<P>> {
        self.close(CloseReason::Flush)
    }

    /// Whether a view at `stamp_ns` would make the open chunk span more than the limit.
    fn would_exceed_span(&self, stamp_ns: i64) -> bool {
        let limit = self.config.max_time_span_ns;
        match self.open.first() {
            Some(first) if limit > 0 => stamp_ns.saturating_sub(first.stamp_ns) > limit,
            _ => false,
        }
    }

    /// Closes the open chunk, if it has views.
    fn close(&mut self, reason: CloseReason) -> Option<Chunk<P>> {
        if self.open.is_empty() {
            return None;
        }
        let views = std::mem::replace(&mut self.open, Vec::with_capacity(self.config.max_views));
        let chunk = Chunk {
            id: self.next_id,
            views,
            reason,
            skipped: std::mem::take(&mut self.skipped_in_open),
        };
        self.next_id = self.next_id.wrapping_add(1);
        self.stats.chunks += 1;
        Some(chunk)
    }
}

/// Why a view at `stamp_ns` must be dropped after a kept view at `last_ns`, if it must.
fn drop_reason(stamp_ns: i64, last_ns: i64) -> Option<DropReason> {
    match stamp_ns.cmp(&last_ns) {
        std::cmp::Ordering::Less => Some(DropReason::OutOfOrder {
            last_kept_ns: last_ns,
        }),
        std::cmp::Ordering::Equal => Some(DropReason::RepeatedStamp),
        std::cmp::Ordering::Greater => None,
    }
}

#[cfg(test)]
mod tests;
