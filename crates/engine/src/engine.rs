//! The message-driven engine: typed messages in, publications out, one call per message
//! (STYLE: "the node, the bag replayer and the CLI feed the same message-driven engine").
//!
//! A state machine with no DDS, no async, no wall clock and no file I/O: time comes from
//! message stamps and from the receive time the caller passes with each input. Per depth
//! image: [`ViewIntake`] pairs it with the latest CameraInfo and `odom_from_camera` from the
//! [`TfBuffer`]; the view goes into the [`Chunker`]; a closed chunk runs
//! [`pipeline::run_chunk`] and [`publish::chunk_outputs`] turns the outcome into messages,
//! followed by diagnostics. Problems with inputs become rate-limited `Log` warnings naming the
//! topic and the reason, never panics. Memory is bounded: the chunk holds at most
//! `chunk.max_views` views, the TF buffer, IMU and ground-truth buffers are pruned by time and
//! capped, the waiting queue is capped.

use super::Chunk;
use super::alignment::{Alignment, GroundScene};
use super::belief_step::{SceneFrame, evidence_of};
use super::chunker::{ChunkEvent, Chunker, ChunkerConfig, DropReason, View};
use super::convert::rigid_from_pose;
use super::diagnostics::{EngineStats, diagnostics, diagnostics_level};
use super::error::EngineError;
use super::floorplan_store::{self, StoredFloorplan};
use super::gravity_step::ImuSample;
use super::inputs::Input;
use super::live_hooks::{RuntimeParamError, changed_params, is_runtime_param};
use super::models::{GravityNet, Models};
use super::outputs::{ChunkVolume, LogLevel, Output};
use super::pipeline::{ChunkContext, ChunkOutcome, PlanRef, run_chunk};
use super::publish::chunk_outputs;
use super::rejection::ChunkRejection;
use super::seeds::{SeedStream, chunk_seed};
use super::stamped_buffer::StampedBuffer;
use super::submap::Submap;
use super::tf_buffer::{TfBuffer, TfBufferConfig, TfInsert, TfKind};
use super::view_intake::{IntakeEvent, PhotoBudget, ViewIntake, ViewPayload};
use super::warnings::RateLimitedWarnings;
use crate::params::{GravitySource, MatcherBackend, Params, ReconstructionBackend};
use fpl_core::correspondence::MatchingParams;
use fpl_core::floorplan::walls::{WallColours, apply_wall_colours, parse_wall_colours};
use fpl_core::frames::rigid::Rigid3;
use fpl_matcher::{
    ClassicalMatcher, ClassicalParams, GroundTruthMatcher, GroundTruthParams, LearnedMatcher,
    MatchInput, Matcher, TruthPoses, TruthSource,
};
use fpl_msgs::diagnostic_msgs::DiagnosticArray;
use fpl_msgs::geometry_msgs::PoseWithCovarianceStamped;
use fpl_msgs::tf2_msgs::TFMessage;
use fpl_reconstruction::learned::{ViewModel, ViewModelKind};
use fpl_tracking::TrackerState;
use fpl_tracking::evidence::{LlrVolume, calibration_for};
use fpl_tracking::localization::{Decision, Localization};
use fpl_tracking::localization::{EvidenceQuery, Refined};
use fpl_tracking::params::{MAX_PRIOR_SIGMA_M, MAX_PRIOR_SIGMA_RAD};
use nalgebra::{Matrix3, Vector3};
use std::sync::Mutex;

pub(super) const NANOS_PER_SEC: f64 = 1e9;
/// A leading place holding at least this mass is refined on the submap.
const REFINE_FROM_MASS: f64 = 0.5;
/// Most IMU samples kept (about 100 s at 200 Hz).
pub(super) const MAX_IMU_SAMPLES: usize = 20_000;
/// Side streams are kept this much longer than a chunk may span.
const SIDE_STREAM_MARGIN_NS: i64 = 2_000_000_000;

/// The engine.
pub struct Engine {
    params: Params,
    tf: TfBuffer,
    chunker: Chunker<ViewPayload>,
    intake: ViewIntake,
    floorplan: Option<StoredFloorplan>,
    floorplan_generation: u64,
    floorplan_from_file: bool,
    imu: StampedBuffer<ImuSample>,
    truth: Option<TruthPoses>,
    matcher: Box<dyn Matcher>,
    warnings: RateLimitedWarnings,
    stats: EngineStats,
    clock_ns: Option<i64>,
    last_receive_ns: i64,
    chunk_details: Option<Vec<super::outputs::ChunkDetail>>,
    /// The latest chunk's score volume, for its detail.
    pending_volume: Option<ChunkVolume>,
    /// Why the latest chunk's volume could not be scored, for its status.
    evidence_error: Option<fpl_matcher::MatcherError>,
    localization: Option<Localization>,
    initial_pose_pending: bool,
    pending_prior: Option<(Rigid3, Matrix3<f64>, i64)>,
    submap: Submap,
    /// Camera images are the views (a learned reconstruction backend).
    photos: bool,
    view_model: Option<Mutex<Box<dyn ViewModel>>>,
    gravity_net: Option<Mutex<Box<dyn GravityNet>>>,
}

/// Refuses a backend whose network was not handed over, or a network of the wrong kind.
fn check_models(params: &Params, models: &Models) -> Result<(), EngineError> {
    let loader = "the floorplan_localizer binary loads it from reconstruction.model_path with ONNX Runtime (docs/models.md)";
    match (params.reconstruction.backend, models.view_model.as_ref()) {
        (ReconstructionBackend::Depth, _) => {}
        (backend, None) => {
            return Err(EngineError::ModelMissing {
                parameter: "reconstruction.backend",
                value: backend.to_string(),
                hint: loader,
            });
        }
        (backend, Some(model)) => {
            let wanted = match backend {
                ReconstructionBackend::Vggt => ViewModelKind::Vggt,
                _ => ViewModelKind::Pi3,
            };
            if model.kind() != wanted {
                return Err(EngineError::ModelKind {
                    parameter: "reconstruction.backend",
                    value: backend.to_string(),
                    got: model.kind().name(),
                });
            }
        }
    }
    if params.gravity.source == GravitySource::Geocalib {
        if models.gravity_net.is_none() {
            return Err(EngineError::ModelMissing {
                parameter: "gravity.source",
                value: params.gravity.source.to_string(),
                hint: "the floorplan_localizer binary loads it from gravity.model_path with ONNX Runtime (docs/models.md)",
            });
        }
        if params.reconstruction.backend == ReconstructionBackend::Depth {
            return Err(EngineError::NeedsPhotos {
                parameter: "gravity.source",
                value: params.gravity.source.to_string(),
            });
        }
    }
    Ok(())
}

/// A matcher and, for the ground-truth instrument, the store its truth comes from.
pub struct MatcherSetup {
    /// The backend.
    pub matcher: Box<dyn Matcher>,
    /// Where ground-truth poses go (only the `ground_truth` instrument reads them).
    pub truth: Option<TruthPoses>,
}

/// The `classical` matcher (the default).
fn classical_matcher(params: &Params) -> Result<MatcherSetup, EngineError> {
    let matcher = ClassicalMatcher::new(ClassicalParams {
        known_scale: params.alignment.known_scale,
        threads: params.matcher.threads,
        ..ClassicalParams::default()
    })?;
    Ok(MatcherSetup {
        matcher: Box::new(matcher),
        truth: None,
    })
}

/// The `ground_truth` test instrument, fed by `topics.ground_truth`.
fn ground_truth_matcher(_params: &Params) -> Result<MatcherSetup, EngineError> {
    let truth = TruthPoses::new();
    let matcher = GroundTruthMatcher::new(
        GroundTruthParams::default(),
        TruthSource::Poses(truth.clone()),
    )?;
    Ok(MatcherSetup {
        matcher: Box::new(matcher),
        truth: Some(truth),
    })
}

/// The `learned` matcher around the encoder taken from `models`.
fn learned_matcher(params: &Params, models: &mut Models) -> Result<MatcherSetup, EngineError> {
    let encoder = models.encoder.take().ok_or(EngineError::ModelMissing {
        parameter: "matcher.backend",
        value: params.matcher.backend.to_string(),
        hint: "the floorplan_localizer binary loads it from matcher.model_path with ONNX Runtime (docs/models.md)",
    })?;
    let matcher = LearnedMatcher::new(encoder, MatchingParams::default())?;
    Ok(MatcherSetup {
        matcher: Box::new(matcher),
        truth: None,
    })
}

/// The matcher of `matcher.backend`: one small constructor per backend (`learned` takes its
/// encoder out of `models`).
pub fn make_matcher(params: &Params, models: &mut Models) -> Result<MatcherSetup, EngineError> {
    match params.matcher.backend {
        MatcherBackend::Classical => classical_matcher(params),
        MatcherBackend::GroundTruth => ground_truth_matcher(params),
        MatcherBackend::Learned => learned_matcher(params, models),
    }
}

/// The window of the IMU and ground-truth buffers.
pub(super) fn side_stream_window_ns(params: &Params) -> i64 {
    let span = params
        .chunk
        .max_time_span_s
        .max(params.tf.buffer_duration_s);
    ((span * NANOS_PER_SEC).round() as i64).saturating_add(SIDE_STREAM_MARGIN_NS)
}

impl Engine {
    /// An engine for validated `params` whose backends need no model file.
    pub fn new(params: Params) -> Result<Self, EngineError> {
        Self::with_models(params, Models::default())
    }

    /// An engine for validated `params` with the networks its learned backends need.
    pub fn with_models(params: Params, mut models: Models) -> Result<Self, EngineError> {
        params.validate()?;
        check_models(&params, &models)?;
        let tf = TfBuffer::new(TfBufferConfig::from_params(&params.tf))?;
        let chunker = Chunker::new(ChunkerConfig::from_params(&params.chunk))?;
        let wait_ns = (params.tf.message_wait_s * NANOS_PER_SEC).round() as i64;
        let window_ns = side_stream_window_ns(&params);
        let setup = make_matcher(&params, &mut models)?;
        let photos = params.reconstruction.backend != ReconstructionBackend::Depth;
        let mut intake = ViewIntake::new(&params.frames.odom, wait_ns);
        if let Some(model) = &models.view_model {
            intake = intake.with_photo_budget(PhotoBudget {
                long_side_px: model.input_side(),
                min_short_side_px: if models.gravity_net.is_some() {
                    fpl_core::gravity::GEOCALIB_SHORT_SIDE as u32
                } else {
                    0
                },
            });
        }
        Ok(Self {
            photos,
            view_model: models.view_model.map(Mutex::new),
            gravity_net: models.gravity_net.map(Mutex::new),
            intake,
            tf,
            chunker,
            floorplan: None,
            floorplan_generation: 0,
            floorplan_from_file: false,
            imu: StampedBuffer::new(window_ns, MAX_IMU_SAMPLES),
            truth: setup.truth,
            matcher: setup.matcher,
            warnings: RateLimitedWarnings::default(),
            stats: EngineStats::default(),
            clock_ns: None,
            last_receive_ns: 0,
            chunk_details: None,
            pending_volume: None,
            evidence_error: None,
            localization: None,
            initial_pose_pending: params.tracker.set_initial_pose,
            pending_prior: None,
            submap: Submap::new(params.tracker.submap_chunks),
            params,
        })
    }

    /// Keep a [`super::outputs::ChunkDetail`] per processed chunk (density map and
    /// `plan_from_density`, not published) until [`Self::take_chunk_details`]; off by default.
    pub fn keep_chunk_details(&mut self, keep: bool) {
        self.chunk_details = keep.then(Vec::new);
    }

    /// The chunk details kept since the last call (empty unless enabled).
    pub fn take_chunk_details(&mut self) -> Vec<super::outputs::ChunkDetail> {
        self.chunk_details
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Counts so far.
    pub fn stats(&self) -> &EngineStats {
        &self.stats
    }

    /// The floorplan in use, if any.
    pub fn floorplan(&self) -> Option<&StoredFloorplan> {
        self.floorplan.as_ref()
    }

    /// Counts the drawings stored so far (0 before the first; a repeated identical drawing does
    /// not count): what a consumer compares to notice a new floorplan.
    pub fn floorplan_generation(&self) -> u64 {
        self.floorplan_generation
    }

    /// The latest `/clock` time, if any arrived.
    pub fn clock_ns(&self) -> Option<i64> {
        self.clock_ns
    }

    /// A processing time measured by the caller, reported in the next diagnostics.
    pub fn set_processing_time_ms(&mut self, ms: f64) {
        self.stats.processing_time_ms = Some(ms);
    }

    /// Feeds one message received at `receive_time_ns`; returns what to publish and log.
    pub fn feed(&mut self, input: Input, receive_time_ns: i64) -> Vec<Output> {
        self.stats.inputs += 1;
        self.last_receive_ns = receive_time_ns;
        let mut out = Vec::new();
        let events = match input {
            Input::Depth(image) if !self.photos => {
                self.stats.depth_images += 1;
                self.intake.push_depth(&image, receive_time_ns, &self.tf)
            }
            Input::Image(image) if self.photos => {
                self.stats.photos += 1;
                self.intake.push_photo(&image, receive_time_ns, &self.tf)
            }
            Input::CompressedImage(image) if self.photos => {
                self.stats.photos += 1;
                self.intake
                    .push_compressed_photo(&image, receive_time_ns, &self.tf)
            }
            Input::Tf(msg) => {
                self.insert_tf(&msg, TfKind::Dynamic, &mut out);
                self.intake.resolve(receive_time_ns, &self.tf, false)
            }
            Input::TfStatic(msg) => {
                self.insert_tf(&msg, TfKind::Static, &mut out);
                self.intake.resolve(receive_time_ns, &self.tf, false)
            }
            other => {
                self.feed_side(other, &mut out);
                self.intake.resolve(receive_time_ns, &self.tf, false)
            }
        };
        self.handle_intake(events, &mut out);
        out
    }

    /// Ends the input: resolves or drops waiting images, flushes the open chunk, reports the
    /// repeated warnings and the final diagnostics.
    pub fn finish(&mut self) -> Vec<Output> {
        let mut out = Vec::new();
        let events = self.intake.resolve(self.last_receive_ns, &self.tf, true);
        self.handle_intake(events, &mut out);
        if let Some(chunk) = self.chunker.flush() {
            self.process_chunk(chunk, &mut out);
        }
        for line in self.warnings.repeat_summary() {
            out.push(log(LogLevel::Warn, line));
        }
        self.stats.warnings_suppressed = self.warnings.suppressed();
        out.push(Output::Diagnostics(self.diagnostics(self.last_receive_ns)));
        out
    }

    /// Inputs that do not make views.
    fn feed_side(&mut self, input: Input, out: &mut Vec<Output>) {
        match input {
            Input::Image(_) => {}
            Input::CameraInfo(info) => self.intake.set_camera_info(info),
            Input::Imu(imu) => {
                let a = &imu.linear_acceleration;
                self.imu.insert(
                    imu.header.stamp.as_nanos(),
                    ImuSample {
                        frame_id: imu.header.frame_id.trim_start_matches('/').to_string(),
                        linear_acceleration_mps2: Vector3::new(a.x, a.y, a.z),
                    },
                );
            }
            Input::Clock(clock) => self.clock_ns = Some(clock.clock.as_nanos()),
            Input::GroundTruth(pose) => match (&self.truth, rigid_from_pose(&pose.pose)) {
                // Only the ground-truth instrument reads the truth.
                (None, _) => {}
                (Some(truth), Ok(map_from_camera)) => {
                    truth.insert(pose.header.stamp.as_nanos(), map_from_camera);
                }
                (Some(_), Err(e)) => self.warn(
                    out,
                    &self.params.topics.ground_truth.clone(),
                    "bad pose",
                    format!(
                        "{}: ground-truth pose skipped: {e}",
                        self.params.topics.ground_truth
                    ),
                ),
            },
            Input::Floorplan(image) => {
                let topic = format!("topic {}", self.params.topics.floorplan);
                let result = floorplan_store::from_image(&image, &self.params.floorplan, &topic);
                self.set_floorplan(result, false, out);
            }
            Input::FloorplanGrid(grid) => {
                let topic = format!("topic {}", self.params.topics.floorplan);
                self.set_floorplan(floorplan_store::from_grid(&grid, &topic), false, out);
            }
            Input::FloorplanFile(file) => {
                let result = floorplan_store::from_file(&file, &self.params.floorplan);
                self.set_floorplan(result, true, out);
            }
            Input::InitialPose(pose) => self.initial_pose(&pose, out),
            Input::CompressedImage(_) | Input::Depth(_) | Input::Tf(_) | Input::TfStatic(_) => {}
        }
    }

    /// The tracker's state after the latest chunk; `None` without the tracker or before its
    /// first chunk.
    pub fn localization(&self) -> Option<&Localization> {
        self.localization.as_ref()
    }

    /// The state of localization over time after the latest chunk (`None` without it).
    pub fn localization_state(&self) -> Option<TrackerState> {
        self.localization.as_ref().and_then(Localization::state)
    }

    /// A pose prior for the tracker: `frames.base` in `frames.map` at the message's stamp
    /// (the latest odometry when the stamp is 0 or not buffered).
    fn initial_pose(&mut self, pose: &PoseWithCovarianceStamped, out: &mut Vec<Output>) {
        let topic = self.params.topics.initial_pose.clone();
        let frame = pose.header.frame_id.trim_start_matches('/');
        if !frame.is_empty() && frame != self.params.frames.map.trim_start_matches('/') {
            let why = format!(
                "{topic}: initial pose ignored: frame '{frame}' is not frames.map '{}'",
                self.params.frames.map
            );
            self.warn(out, &topic, "wrong frame", why);
            return;
        }
        let map_from_base = match rigid_from_pose(&pose.pose.pose) {
            Ok(p) => p,
            Err(e) => {
                self.warn(
                    out,
                    &topic,
                    "bad pose",
                    format!("{topic}: initial pose ignored: {e}"),
                );
                return;
            }
        };
        let c = &pose.pose.covariance;
        let cov = Matrix3::new(c[0], c[1], c[5], c[6], c[7], c[11], c[30], c[31], c[35]);
        let cov = if usable_prior_covariance(&cov) {
            cov
        } else {
            let fallback = initial_pose_covariance(&self.params.tracker);
            if cov.iter().any(|v| *v != 0.0) {
                let why = format!(
                    "{topic}: initial pose covariance ignored (not finite, not positive definite, \
                     or a standard deviation above {MAX_PRIOR_SIGMA_M} m / {MAX_PRIOR_SIGMA_RAD} rad): \
                     using tracker.initial_pose_sigma_m / _rad"
                );
                self.warn(out, &topic, "bad covariance", why);
            }
            fallback
        };
        let stamp_ns = pose.header.stamp.as_nanos();
        let may_defer = self.pending_prior.is_none();
        self.apply_initial_pose(&map_from_base, &cov, stamp_ns, may_defer, out);
    }

    /// Puts an operator's pose of the base into the tracker; without odometry yet it is kept
    /// for the next chunk when `may_defer`, and ignored with a warning otherwise.
    fn apply_initial_pose(
        &mut self,
        map_from_base: &Rigid3,
        cov: &Matrix3<f64>,
        stamp_ns: i64,
        may_defer: bool,
        out: &mut Vec<Output>,
    ) {
        let topic = self.params.topics.initial_pose.clone();
        let (odom, base) = (&self.params.frames.odom, &self.params.frames.base);
        let odom_from_base = match self.tf.lookup(odom, base, stamp_ns) {
            Ok(t) => Ok(t),
            Err(_) => self
                .tf
                .lookup_latest(odom, base)
                .map(|l| l.target_from_source),
        };
        let odom_from_base = match odom_from_base {
            Ok(t) => t,
            Err(e) => {
                if may_defer {
                    out.push(log(
                        LogLevel::Info,
                        format!(
                            "{topic}: initial pose kept until odometry arrives (no {odom} -> \
                             {base} yet: {e})"
                        ),
                    ));
                    self.pending_prior = Some((*map_from_base, *cov, stamp_ns));
                } else {
                    let why = format!("{topic}: initial pose ignored: no {odom} -> {base}: {e}");
                    self.warn(out, &topic, "no odometry", why);
                }
                return;
            }
        };
        let Some(loc) = self.localization.as_mut() else {
            let why = format!(
                "{topic}: initial pose ignored: the tracker needs a floorplan with a known \
                 resolution and tracker.enabled"
            );
            self.warn(out, &topic, "no tracker", why);
            return;
        };
        match loc.initial_pose(map_from_base, cov, &odom_from_base) {
            Ok(()) => {
                let t = map_from_base.translation.vector;
                out.push(log(
                    LogLevel::Info,
                    format!(
                        "initial pose ({:.2}, {:.2}) accepted as a prior of the tracker",
                        t.x, t.y
                    ),
                ));
            }
            Err(e) => self.warn(
                out,
                &topic,
                "bad prior",
                format!("{topic}: initial pose ignored: {e}"),
            ),
        }
    }

    /// Forgets every hypothesis: the next chunks localize from scratch (amcl's
    /// `reinitialize_global_localization`).
    pub fn reinitialize_global_localization(&mut self) -> Vec<Output> {
        self.pending_prior = None;
        let message = match self.localization.as_mut() {
            Some(loc) => {
                loc.reset();
                self.submap.clear();
                "global localization reinitialized: every hypothesis forgotten".to_string()
            }
            None => "global localization reinitialized (no tracker is running)".to_string(),
        };
        vec![log(LogLevel::Info, message)]
    }

    /// A new tracker for the floorplan in use, when the robot mode applies: `tracker.enabled`
    /// and a metric floorplan (odometry is in metres).
    fn restart_localization(&mut self, out: &mut Vec<Output>) {
        self.localization = None;
        self.submap.clear();
        let Some(plan) = self.floorplan.as_ref() else {
            return;
        };
        let g = &plan.geometry;
        if !self.params.tracker.enabled || !g.has_metric_scale() {
            return;
        }
        if self.photos {
            out.push(log(
                LogLevel::Info,
                format!(
                    "reconstruction.backend {} is not metric: chunks are judged one by one (the tracker needs depth and odometry)",
                    self.params.reconstruction.backend
                ),
            ));
            return;
        }
        match Localization::new(&self.params.tracker, g) {
            Ok(loc) => self.localization = Some(loc),
            Err(e) => out.push(log(
                LogLevel::Error,
                format!("tracker not started: {e}; chunks are judged one by one"),
            )),
        }
    }

    /// Stores a new floorplan, or logs why it was refused. A file given by `floorplan.path`
    /// wins over the topic (method.md §3.3: "used instead of the topic").
    fn set_floorplan(
        &mut self,
        result: Result<StoredFloorplan, floorplan_store::FloorplanStoreError>,
        from_file: bool,
        out: &mut Vec<Output>,
    ) {
        let topic = self.params.topics.floorplan.clone();
        if self.floorplan_from_file && !from_file {
            self.warn(
                out,
                &topic,
                "ignored",
                format!("{topic}: floorplan message ignored: floorplan.path is set"),
            );
            return;
        }
        match result {
            Ok(mut stored) => {
                let setting = parse_wall_colours(&self.params.floorplan.wall_colours)
                    .unwrap_or(WallColours::All);
                if let Some(line) = apply_wall_colours(&mut stored.image, &setting) {
                    out.push(log(LogLevel::Info, format!("floorplan: {line}")));
                }
                let g = &stored.geometry;
                out.push(log(
                    LogLevel::Info,
                    format!(
                        "floorplan from {}: {} x {} px, resolution {} m/px, origin [{}, {}, {}]",
                        stored.source,
                        g.width_px,
                        g.height_px,
                        g.resolution_m_per_px,
                        g.origin[0],
                        g.origin[1],
                        g.origin[2]
                    ),
                ));
                let replaced = self.floorplan.as_ref().is_some_and(|old| {
                    old.image != stored.image || old.geometry != stored.geometry
                });
                if replaced {
                    out.push(log(
                        LogLevel::Info,
                        "floorplan replaced: localization starts from scratch".into(),
                    ));
                }
                let first = self.floorplan.is_none();
                self.floorplan = Some(stored);
                self.floorplan_from_file |= from_file;
                if first || replaced {
                    self.floorplan_generation += 1;
                    self.restart_localization(out);
                }
            }
            Err(e) => {
                let source = if from_file {
                    "floorplan.path"
                } else {
                    topic.as_str()
                };
                let source = source.to_string();
                self.warn(
                    out,
                    &source,
                    "bad floorplan",
                    format!("{source}: floorplan refused: {e}"),
                );
            }
        }
    }

    /// Inserts the transforms of a TF message; refused ones are warned about.
    fn insert_tf(&mut self, msg: &TFMessage, kind: TfKind, out: &mut Vec<Output>) {
        let topic = match kind {
            TfKind::Dynamic => "/tf",
            TfKind::Static => "/tf_static",
        };
        for result in self.tf.insert_all(&msg.transforms, kind) {
            match result {
                Ok(TfInsert::Stored) | Ok(TfInsert::TooOld { .. }) => {}
                Ok(TfInsert::Replaced {
                    child,
                    old_parent,
                    new_parent,
                }) => self.warn(
                    out,
                    topic,
                    "parent changed",
                    format!(
                        "{topic}: frame {child} changed parent from {old_parent} to {new_parent}"
                    ),
                ),
                Err(e) => self.warn(
                    out,
                    topic,
                    "invalid transform",
                    format!("{topic}: transform ignored: {e}"),
                ),
            }
        }
    }

    /// Views into the chunker, skipped images into warnings, closed chunks into outputs.
    fn handle_intake(&mut self, events: Vec<IntakeEvent>, out: &mut Vec<Output>) {
        let (topic, what) = self.view_topic();
        for event in events {
            match event {
                IntakeEvent::Ready(view) => {
                    self.stats.views += 1;
                    let stamp_ns = view.stamp_ns;
                    let chunk_events = self.chunker.push(View {
                        stamp_ns,
                        odom_from_camera: view.odom_from_camera,
                        motion_known: view.payload.odometry,
                        payload: view.payload,
                    });
                    self.handle_chunk_events(chunk_events, stamp_ns, out);
                }
                IntakeEvent::Skipped { stamp_ns, error } => {
                    self.stats.views_skipped += 1;
                    let message = format!(
                        "{topic}: {what} at {:.3} s skipped: {error}",
                        stamp_ns as f64 / NANOS_PER_SEC
                    );
                    self.warn(out, &topic, error.reason_key(), message);
                }
            }
        }
    }

    /// Chunker events: closed chunks run the pipeline; a stopped robot closes stale chunks.
    fn handle_chunk_events(
        &mut self,
        events: Vec<ChunkEvent<ViewPayload>>,
        stamp_ns: i64,
        out: &mut Vec<Output>,
    ) {
        let (topic, _) = self.view_topic();
        for event in events {
            match event {
                ChunkEvent::Closed(chunk) => self.process_chunk(chunk, out),
                ChunkEvent::Skipped { .. } => {
                    if let Some(chunk) = self.chunker.close_stale(stamp_ns) {
                        self.process_chunk(chunk, out);
                    }
                }
                ChunkEvent::Dropped { reason, .. } => {
                    let why = match reason {
                        DropReason::OutOfOrder { .. } => "stamped before the previous view",
                        DropReason::RepeatedStamp => "stamped at the previous view's stamp",
                    };
                    self.warn(out, &topic, why, format!("{topic}: view dropped: {why}"));
                }
                ChunkEvent::Kept { .. } => {}
            }
        }
    }

    /// The topic the views come from and what they are: photos on `topics.image` for the
    /// learned backends, depth images on `topics.depth` otherwise.
    fn view_topic(&self) -> (String, &'static str) {
        if self.photos {
            (self.params.topics.image.clone(), "photo")
        } else {
            (self.params.topics.depth.clone(), "depth image")
        }
    }

    /// Runs a chunk and publishes its outcome and the diagnostics.
    fn process_chunk(&mut self, chunk: Chunk<ViewPayload>, out: &mut Vec<Output>) {
        let metric_map = self
            .floorplan
            .as_ref()
            .is_some_and(|f| f.geometry.has_metric_scale());
        let mut outcome = {
            let ctx = ChunkContext {
                params: &self.params,
                floorplan: self.floorplan.as_ref().map(|f| PlanRef {
                    image: &f.image,
                    geometry: &f.geometry,
                }),
                tf: &self.tf,
                imu: &self.imu,
                matcher: self.matcher.as_ref(),
                view_model: self.view_model.as_ref(),
                gravity_net: self.gravity_net.as_ref(),
                tracking: self.localization.is_some(),
            };
            run_chunk(chunk, &ctx)
        };
        let decision = self.track(&outcome, out);
        // A published chunk is aligned by the published place: its density map, cameras and
        // Sim(2) on the drawing (`~/alignment`'s pose fields, the overlay).
        let placed = decision
            .as_ref()
            .and_then(|d| d.publish)
            .filter(|_| matches!(outcome.result, Err(ChunkRejection::ScoredForBelief)))
            .and_then(|p| self.placed_alignment(&outcome, &p));
        if let Some(a) = placed {
            outcome.result = Ok(a);
        }
        if let Some(e) = self.evidence_error.take() {
            // The chunk brought no evidence: its status says why, before the tracker's reason.
            if matches!(outcome.result, Err(ChunkRejection::ScoredForBelief)) {
                outcome.result = Err(ChunkRejection::Matcher(e));
            }
        }
        out.extend(chunk_outputs(
            &outcome,
            &self.params,
            &self.tf,
            metric_map,
            decision.as_ref(),
        ));
        if let Some(details) = self.chunk_details.as_mut() {
            details.push(super::outputs::ChunkDetail {
                chunk_id: outcome.views.chunk_id,
                num_views: outcome.views.stamps_ns.len(),
                density: outcome.density.clone(),
                plan_from_density: outcome.result.as_ref().ok().map(|a| a.plan_from_density),
                status: match (&outcome.result, decision.as_ref()) {
                    (_, Some(d)) => super::publish::tracked_status(&outcome, d),
                    (Ok(_), None) => super::publish::STATUS_OK.to_string(),
                    (Err(r), None) => r.to_string(),
                },
                score: decision
                    .as_ref()
                    .map_or(outcome.fit.matcher_score, Decision::leader_probability),
                stamps_ns: outcome.views.stamps_ns.clone(),
                odom_from_cameras: outcome.views.odom_from_cameras.clone(),
                candidates: outcome.candidates.clone(),
                volume: self.pending_volume.take(),
                decision: decision.clone(),
                belief_top: self.localization.as_ref().map(|l| {
                    let g = l.belief().grid();
                    super::outputs::BeliefTop {
                        width: g.width,
                        height: g.height,
                        cell_px: g.cell_px,
                        pixels: l.belief().top_view(),
                    }
                }),
                truth_evidence: None,
            });
        }
        self.record(&outcome, decision.as_ref(), out);
        out.push(Output::Diagnostics(self.diagnostics(
            outcome.views.stamps_ns.last().copied().unwrap_or(0),
        )));
    }

    /// Localization's decision on a chunk; `None` without localization over time.
    fn track(&mut self, outcome: &ChunkOutcome, out: &mut Vec<Output>) -> Option<Decision> {
        if let Some(chunk) = &outcome.submap_chunk {
            self.submap.push(chunk.clone());
        }
        let poses = self.odom_from_bases(outcome);
        let query = match self.localization.as_mut()?.predict(&poses) {
            Ok(q) => q,
            Err(e) => {
                out.push(log(
                    LogLevel::Error,
                    format!("chunk {}: localization failed: {e}", outcome.views.chunk_id),
                ));
                return None;
            }
        };
        if self.initial_pose_pending {
            self.initial_pose_pending = false;
            let [x, y, yaw] = self.params.tracker.initial_pose;
            let map_from_base = fpl_tracking::rigid_of(&fpl_tracking::Pose2::new(x, y, yaw));
            let cov = initial_pose_covariance(&self.params.tracker);
            let stamp = outcome.views.stamps_ns.first().copied().unwrap_or(0);
            self.apply_initial_pose(&map_from_base, &cov, stamp, false, out);
        }
        if let Some((map_from_base, cov, stamp)) = self.pending_prior.take() {
            // Odometry has arrived with the chunk's views: a second miss is a warning.
            self.apply_initial_pose(&map_from_base, &cov, stamp, false, out);
        }
        let mut evidence = self.chunk_evidence(outcome, &query, out);
        let rescore = evidence
            .as_ref()
            .and_then(|e| self.localization.as_mut()?.rescore_query(e));
        if let Some(global) = rescore {
            evidence = self.chunk_evidence(outcome, &global, out);
        }
        let assessment = match self.localization.as_mut()?.update(evidence.as_ref()) {
            Ok(a) => a,
            Err(e) => {
                out.push(log(
                    LogLevel::Error,
                    format!("chunk {}: localization failed: {e}", outcome.views.chunk_id),
                ));
                return None;
            }
        };
        let refined = assessment
            .leader()
            .filter(|l| l.mass >= REFINE_FROM_MASS)
            .and_then(|l| self.refine(outcome, &l.map_from_odom));
        Some(self.localization.as_mut()?.decide(&assessment, refined))
    }

    /// `frames.base` in odom at each view's stamp (the camera itself where TF has no base):
    /// localization measures travel, and anchors its belief, at the base.
    fn odom_from_bases(&self, outcome: &ChunkOutcome) -> Vec<Rigid3> {
        let v = &outcome.views;
        v.stamps_ns
            .iter()
            .zip(&v.odom_from_cameras)
            .zip(&v.camera_frames)
            .map(|((&stamp, odom_from_camera), frame)| {
                match self.tf.lookup(frame, &self.params.frames.base, stamp) {
                    Ok(camera_from_base) => odom_from_camera * camera_from_base,
                    Err(_) => *odom_from_camera,
                }
            })
            .collect()
    }

    /// The chunk aligned by a published `map <- odom`: the density map -> floorplan similarity
    /// it implies and the chain to the map (no correspondences: no residuals).
    fn placed_alignment(
        &self,
        outcome: &ChunkOutcome,
        map_from_odom: &fpl_tracking::Pose2,
    ) -> Option<Alignment> {
        let scene = outcome.scene.as_ref()?;
        let camera0 = outcome.views.odom_from_cameras.first()?;
        let (frame, plan) = self.scene_frame(scene, camera0)?;
        let plan_from_density = frame.plan_from_density_of(map_from_odom)?;
        super::alignment::placed(scene, &plan.geometry, plan_from_density)
    }

    /// The chunk's scene placed in odom for the matcher, with the floorplan it is matched to.
    fn scene_frame<'a>(
        &'a self,
        scene: &'a GroundScene,
        odom_from_camera0: &'a Rigid3,
    ) -> Option<(SceneFrame<'a>, &'a StoredFloorplan)> {
        let plan = self.floorplan.as_ref()?;
        let scale = plan
            .geometry
            .known_plan_from_density_scale(scene.density.projection.scale)?;
        Some((
            SceneFrame {
                scene,
                odom_from_camera0,
                geometry: &plan.geometry,
                scale,
            },
            plan,
        ))
    }

    /// What the matcher looks at for `scene`.
    fn match_input<'a>(
        &self,
        scene: &'a GroundScene,
        plan: &'a StoredFloorplan,
        positions: &'a [nalgebra::Point2<f64>],
        chunk_id: u32,
    ) -> MatchInput<'a> {
        MatchInput {
            density: &scene.density,
            floorplan: &plan.image,
            geometry: &plan.geometry,
            view_positions_px: positions,
            view_stamps_ns: &scene.view_stamps_ns,
            ground_from_cameras: &scene.ground_from_cameras,
            metric: scene.metric,
            seed: chunk_seed(self.params.random_seed, chunk_id, SeedStream::Matcher),
        }
    }

    /// The chunk's calibrated evidence for `query` (`None` when the chunk has no scene, its
    /// matcher scores no volume or the scores do not fit the query).
    fn chunk_evidence(
        &mut self,
        outcome: &ChunkOutcome,
        query: &EvidenceQuery,
        out: &mut Vec<Output>,
    ) -> Option<LlrVolume> {
        let scene = outcome.scene.as_ref()?;
        let camera0 = outcome.views.odom_from_cameras.first()?;
        let (frame, plan) = self.scene_frame(scene, camera0)?;
        let request = frame.volume_request(query)?;
        let positions = scene.view_positions_px();
        let input = self.match_input(scene, plan, &positions, outcome.views.chunk_id);
        let calibration = calibration_for(self.matcher.name())?;
        let result = self.matcher.score_volume(&input, &request);
        let volume = match result {
            Ok(v) => v,
            Err(e) => {
                let why = format!(
                    "chunk {}: no evidence for localization: {e}",
                    outcome.views.chunk_id
                );
                let topic = self.params.topics.depth.clone();
                self.warn(out, &topic, "no evidence", why);
                self.evidence_error = Some(e);
                return None;
            }
        };
        let weight = self.params.tracker.evidence_weight as f32;
        let evidence = evidence_of(query, &volume, &calibration, weight);
        if self.chunk_details.is_some() {
            self.pending_volume = Some(ChunkVolume {
                chunk_id: outcome.views.chunk_id,
                query: query.clone(),
                volume,
                geometry: plan.geometry,
                calibration,
            });
        }
        evidence
    }

    /// The leading place refined on the accumulated submap (the chunk alone while the submap
    /// holds one chunk): a windowed match around it.
    fn refine(&self, outcome: &ChunkOutcome, leader: &fpl_tracking::Pose2) -> Option<Refined> {
        let submap_scene = self.submap.scene(&self.params.density).and_then(Result::ok);
        let submap_cameras = self.submap.odom_from_cameras();
        let (scene, cameras) = match (&submap_scene, submap_cameras.first()) {
            (Some(s), Some(_)) if self.submap.len() >= 2 => (s, &submap_cameras),
            _ => (outcome.scene.as_ref()?, &outcome.views.odom_from_cameras),
        };
        let camera0 = cameras.first()?;
        let (frame, plan) = self.scene_frame(scene, camera0)?;
        let initial = frame.plan_from_density_of(leader)?;
        let positions = scene.view_positions_px();
        let input = self.match_input(scene, plan, &positions, outcome.views.chunk_id);
        let refined = self.matcher.refine(&input, &initial).ok()??;
        let map_from_odom = frame.map_from_odom_of(&refined.plan_from_density)?;
        Some(Refined { map_from_odom })
    }

    /// Updates the statistics with a chunk's outcome and logs a rejection.
    fn record(
        &mut self,
        outcome: &ChunkOutcome,
        decision: Option<&Decision>,
        out: &mut Vec<Output>,
    ) {
        let stamps = &outcome.views.stamps_ns;
        let (first, last) = (
            stamps.first().copied().unwrap_or(0),
            stamps.last().copied().unwrap_or(0),
        );
        self.stats.last_chunk_span_s = (last - first) as f64 / NANOS_PER_SEC;
        self.stats.last_chunk_latency_s = (self.last_receive_ns - last) as f64 / NANOS_PER_SEC;
        self.stats.warnings_suppressed = self.warnings.suppressed();
        if let Some(d) = decision {
            self.record_tracked(outcome, d, out);
            return;
        }
        match &outcome.result {
            Ok(_) => {
                self.stats.chunks_ok += 1;
                self.stats.last_status = super::publish::STATUS_OK.into();
            }
            Err(rejection) => {
                self.stats.chunks_rejected += 1;
                let status = rejection.to_string();
                self.stats.last_status = status.clone();
                self.stats.last_error = status.clone();
                out.push(log(
                    rejection.log_level(),
                    format!(
                        "chunk {} ({} views) rejected: {status}",
                        outcome.views.chunk_id,
                        stamps.len()
                    ),
                ));
            }
        }
    }

    /// The statistics and the log line of a chunk the tracker judged.
    fn record_tracked(&mut self, outcome: &ChunkOutcome, d: &Decision, out: &mut Vec<Output>) {
        self.stats.localization_state = d.state.to_string();
        self.stats.leader_probability = d.leader_probability();
        self.stats.hypotheses = d.places.len();
        let status = super::publish::tracked_status(outcome, d);
        self.stats.last_status = status.clone();
        if d.publish.is_some() {
            self.stats.chunks_ok += 1;
            return;
        }
        self.stats.chunks_rejected += 1;
        self.stats.last_error = status.clone();
        // Faults are errors; a lost robot or the wrong floorplan a warning; a chunk that only
        // adds evidence while the tracker is not sure yet is expected, so INFO.
        let level = match (&outcome.result, d.state) {
            (Err(r), _) if r.log_level() == LogLevel::Error => LogLevel::Error,
            (_, TrackerState::Lost | TrackerState::FloorplanMismatch) => LogLevel::Warn,
            _ => LogLevel::Info,
        };
        out.push(log(
            level,
            format!(
                "chunk {} ({} views) not published: {status}",
                outcome.views.chunk_id,
                outcome.views.stamps_ns.len()
            ),
        ));
    }

    /// The engine's `/diagnostics` stamped `stamp_ns`, with the level of its current state
    /// ([`diagnostics_level`]): the same after a chunk and from the live node's timer.
    pub fn diagnostics(&self, stamp_ns: i64) -> DiagnosticArray {
        let level = diagnostics_level(
            self.localization_state(),
            self.stats.last_status == super::publish::STATUS_OK,
        );
        diagnostics(&self.stats, stamp_ns, level)
    }

    /// A rate-limited warning about `topic`.
    fn warn(&mut self, out: &mut Vec<Output>, topic: &str, reason: &str, message: String) {
        self.stats.last_error = message.clone();
        if let Some(line) = self.warnings.warn(topic, reason, message) {
            out.push(log(LogLevel::Warn, line));
        }
    }
}

/// The covariance (x, y, yaw) of an initial pose from `tracker.initial_pose_sigma_*`.
/// A covariance of (x, y, yaw) that the tracker can use: finite, positive definite, and no
/// standard deviation beyond [`MAX_PRIOR_SIGMA_M`] / [`MAX_PRIOR_SIGMA_RAD`] (larger ones
/// overflow the Gaussian's products into NaN poses).
fn usable_prior_covariance(cov: &Matrix3<f64>) -> bool {
    let (m2, r2) = (MAX_PRIOR_SIGMA_M.powi(2), MAX_PRIOR_SIGMA_RAD.powi(2));
    cov.iter().all(|v| v.is_finite())
        && cov[(0, 0)] <= m2
        && cov[(1, 1)] <= m2
        && cov[(2, 2)] <= r2
        && cov.cholesky().is_some()
}

fn initial_pose_covariance(t: &crate::params::TrackingParams) -> Matrix3<f64> {
    let (m, r) = (t.initial_pose_sigma_m, t.initial_pose_sigma_rad);
    Matrix3::from_diagonal(&Vector3::new(m * m, m * m, r * r))
}

/// A log output.
fn log(level: LogLevel, message: String) -> Output {
    Output::Log { level, message }
}

impl Engine {
    /// Checks that `candidate` differs from the current parameters only in runtime
    /// parameters and validates it.
    pub fn check_update(&self, candidate: &Params) -> Result<(), RuntimeParamError> {
        if let Some(name) = changed_params(&self.params, candidate)
            .into_iter()
            .find(|n| !is_runtime_param(n))
        {
            return Err(RuntimeParamError::ReadOnly { name });
        }
        candidate.validate()?;
        Ok(())
    }

    /// Replaces the parameters with `candidate` (see [`Engine::check_update`]); the next
    /// chunk uses them.
    pub fn update_params(&mut self, candidate: Params) -> Result<(), RuntimeParamError> {
        self.check_update(&candidate)?;
        self.params = candidate;
        Ok(())
    }

    /// Time jumped back: forgets the open chunk, the waiting images, dynamic transforms,
    /// IMU and ground-truth samples and the clock; keeps static transforms, the floorplan
    /// and the counters. The intrinsics come back with the next CameraInfo.
    pub fn reset_time(&mut self) {
        self.tf.clear_dynamic();
        self.chunker.discard_open();
        self.intake.clear();
        self.imu.clear();
        if let Some(truth) = &self.truth {
            truth.clear();
        }
        self.clock_ns = None;
        self.last_receive_ns = 0;
        if let Some(loc) = self.localization.as_mut() {
            loc.reset();
        }
        self.submap.clear();
    }
}
