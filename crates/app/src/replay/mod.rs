//! `floorplan_localizer replay BAG --params FILE [-p name:=value]... --output OUT [--report DIR]`
//! (method.md §3.4): a recorded run through the very engine the live node runs
//! ([`fpl_engine::Engine`]), faster than real time and reproducibly, written as the
//! rosbag2 the node would have published.
//!
//! Records are read in log-time order ([`BagReader`]), routed by the resolved topic names of
//! `params.topics` for the node `floorplan_localizer` in the root namespace (plus `/tf`,
//! `/tf_static`, `/clock`; [`router`]), decoded once by [`fpl_msgs`], and fed to the
//! engine with their log time as receive time. Every publication is written to OUT at the log
//! time of the input that produced it ([`output_bag`]); log lines go to stderr and into the
//! summary. `floorplan.path` is loaded here ([`floorplan_file`]) and fed first. If the bag
//! ends in an error, everything before it is processed, the engine is finished, OUT is
//! closed, and [`run`] returns [`ReplayError::BagRead`] with the reader's reason and the
//! summary. With a report and a known resolution, the report folder also gets the timeline
//! of localization over time ([`fpl_report::TIMELINE_PNG`]). Same bag, same parameters: byte-identical OUT (the engine has no clock and no
//! unseeded randomness; the writer is deterministic).

pub mod output_bag;
pub mod progress;
pub mod report_collect;
pub mod router;

use crate::setup::{Setup, SetupError};
use fpl_core::frames::rigid::Rigid3;
use fpl_engine::convert::rigid_from_pose;
use fpl_engine::params::Params;
use fpl_engine::params::names::{NameError, NodeIdentity};
use fpl_engine::{
    ChunkDetail, Engine, Input, InputTopics, LogLevel, NODE_NAME, Output, OutputTopics,
    TruthEvidence,
};
use fpl_io::bag::{BagError, BagReader};
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_report::{OnlineChunk, OnlineInput, ReportError};
use output_bag::OutputBag;
use progress::Progress;
use report_collect::ReportCollector;
use router::{Routed, Router};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Most log lines kept in the summary (the engine rate-limits its warnings already).
pub const MAX_SUMMARY_LOGS: usize = 1000;
/// Skipped records of one kind on one topic logged before they are only counted.
const MAX_SKIP_LOGS_PER_TOPIC: u64 = 5;

/// What to replay and where to write.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReplayOptions {
    /// The input bag (rosbag2 directory, `.mcap` or `.db3`).
    pub bag: PathBuf,
    /// The params file.
    pub params_file: PathBuf,
    /// `name:=value` overrides, applied after the file in order.
    pub overrides: Vec<String>,
    /// The output bag directory (must not exist or be empty).
    pub output: PathBuf,
    /// Where to write the report, if wanted.
    pub report: Option<PathBuf>,
    /// Draw a progress bar when stderr is a terminal.
    pub progress: bool,
    /// Print log lines to stderr as they come.
    pub echo_logs: bool,
}

/// One log line of the run.
#[derive(Debug, Clone, PartialEq)]
pub struct LogLine {
    /// Log time of the input that caused it (ns).
    pub log_time_ns: i64,
    /// Severity.
    pub level: LogLevel,
    /// The line.
    pub message: String,
}

/// What a replay did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReplaySummary {
    /// Records read from the bag.
    pub messages_read: u64,
    /// Records fed to the engine.
    pub messages_fed: u64,
    /// Records skipped (wrong type, payload that does not decode).
    pub messages_skipped: u64,
    /// Depth images that became views.
    pub views: u64,
    /// Chunks aligned.
    pub chunks_ok: u64,
    /// Chunks rejected.
    pub chunks_rejected: u64,
    /// Messages written to the output bag.
    pub messages_written: u64,
    /// The output bag.
    pub output: PathBuf,
    /// The report files written.
    pub report_files: Vec<PathBuf>,
    /// Log lines (at most [`MAX_SUMMARY_LOGS`]).
    pub logs: Vec<LogLine>,
}

impl ReplaySummary {
    /// The final one-line summary.
    pub fn line(&self) -> String {
        format!(
            "replay: {} messages read, {} views, {} chunks ({} ok, {} rejected), {} messages written to {}",
            self.messages_read,
            self.views,
            self.chunks_ok + self.chunks_rejected,
            self.chunks_ok,
            self.chunks_rejected,
            self.messages_written,
            self.output.display()
        )
    }
}

impl From<NameError> for ReplayError {
    fn from(err: NameError) -> Self {
        Self::TopicName(err)
    }
}

impl From<ReportError> for ReplayError {
    fn from(err: ReportError) -> Self {
        Self::Report(err)
    }
}

/// Why a replay failed.
#[derive(Debug, Error)]
pub enum ReplayError {
    /// The parameters, the floorplan file, the models or the engine did not load.
    #[error(transparent)]
    Setup(#[from] SetupError),
    /// A topic name does not resolve (the message includes the cause; not a `source`, so
    /// `{:#}` does not print it twice).
    #[error("topic name: {0}")]
    TopicName(NameError),
    /// The input bag could not be opened.
    #[error("cannot open bag: {0}")]
    BagOpen(BagError),
    /// The output bag could not be written.
    #[error("cannot write output bag: {0}")]
    Output(BagError),
    /// The report could not be made (the message includes the cause).
    #[error("report: {0}")]
    Report(ReportError),
    /// `--report` was given but no floorplan arrived, so there is no plan to report on.
    #[error("report: no floorplan was received or loaded (floorplan.path or topics.floorplan)")]
    ReportWithoutFloorplan,
    /// The bag ended in an error after the records before it were replayed and the output
    /// was closed.
    #[error("bag read failed after {} messages: {reason}", summary.messages_read)]
    BagRead {
        /// The reader's one-line reason.
        reason: String,
        /// What was done before it.
        summary: Box<ReplaySummary>,
    },
}

/// The wall time of the engine call that closed a chunk (measured here, in the replay
/// layer; the engine has no clock).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChunkTiming {
    /// The chunk id (as in `~/alignment`).
    pub chunk_id: u32,
    /// Wall time of that `Engine::feed` (or `finish`) call, milliseconds.
    pub processing_ms: f64,
}

/// What [`run_detailed`] returns besides the summary.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReplayDetail {
    /// One per chunk, in order.
    pub chunk_timings: Vec<ChunkTiming>,
    /// One per chunk (not published): with details asked for, density map,
    /// `plan_from_density`, candidates and score volume too; always the views' stamps and odom
    /// poses and localization's decision.
    pub chunk_details: Vec<ChunkDetail>,
    /// Every `~/alignment` in publication order (for the online metrics).
    pub alignments: Vec<OnlineChunk>,
    /// The ground-truth camera poses read, with their stamps.
    pub ground_truth: Vec<(i64, Rigid3)>,
}

impl ReplayDetail {
    /// The online metrics' input of this run (`kidnap_stamp_ns`: the first view after a
    /// kidnapping; positions in map units of `metres_per_unit` metres).
    pub fn online_input(&self, kidnap_stamp_ns: Option<i64>, metres_per_unit: f64) -> OnlineInput {
        OnlineInput {
            truth: self.ground_truth.clone(),
            chunks: self.alignments.clone(),
            kidnap_stamp_ns,
            metres_per_unit,
        }
    }
}

/// The parameters of a replay: the file, then the overrides, validated (paths resolved
/// as [`crate::setup`] says).
pub fn load_params(options: &ReplayOptions) -> Result<Params, SetupError> {
    crate::setup::load_params_file(&options.params_file, &options.overrides)
}

/// The replay's running state.
struct Session {
    engine: Engine,
    bag: OutputBag,
    collector: Option<ReportCollector>,
    summary: ReplaySummary,
    echo_logs: bool,
    skip_counts: BTreeMap<(String, &'static str), u64>,
    detail: ReplayDetail,
    keep_details: bool,
}

/// A place counts as the truth within this distance at the anchor, metres ...
pub const TRUTH_RADIUS_M: f64 = 1.0;
/// ... and this yaw, degrees.
pub const TRUTH_RADIUS_DEG: f64 = 15.0;

/// The chunk's evidence at the true `map <- odom` and away from it: the truth implied by the
/// newest of its views whose ground truth the bag has given so far (a view's truth may come
/// after the chunk closes; odometry drifts little within a chunk).
fn truth_evidence(d: &ChunkDetail, truth: &[(i64, Rigid3)]) -> Option<TruthEvidence> {
    let volume = d.volume.as_ref()?;
    let (map_from_camera, odom_from_camera) = d
        .stamps_ns
        .iter()
        .zip(&d.odom_from_cameras)
        .rev()
        .find_map(|(stamp, odom_from_camera)| {
            let map_from_camera = truth.iter().rev().find(|(s, _)| s == stamp)?.1;
            Some((map_from_camera, odom_from_camera))
        })?;
    let map_from_odom = fpl_tracking::pose2_of(&(map_from_camera * odom_from_camera.inverse()));
    Some(volume.evidence_at(&map_from_odom, TRUTH_RADIUS_M, TRUTH_RADIUS_DEG))
}

impl Session {
    /// Feeds one input at `log_time_ns` and writes what comes out.
    fn feed(&mut self, input: Input, log_time_ns: i64) -> Result<(), ReplayError> {
        if let Some(c) = self.collector.as_mut() {
            c.observe_input(&input);
        }
        if let Input::GroundTruth(pose) = &input {
            if let Ok(map_from_camera) = rigid_from_pose(&pose.pose) {
                self.detail
                    .ground_truth
                    .push((pose.header.stamp.as_nanos(), map_from_camera));
            }
        }
        self.summary.messages_fed += 1;
        let started = std::time::Instant::now();
        let outputs = self.engine.feed(input, log_time_ns);
        self.time_chunks(&outputs, started);
        self.emit(outputs, log_time_ns)
    }

    /// Records the wall time of the call that produced `outputs` for each chunk in them,
    /// and moves the engine's chunk details over.
    fn time_chunks(&mut self, outputs: &[Output], started: std::time::Instant) {
        let ms = started.elapsed().as_secs_f64() * 1e3;
        for output in outputs {
            if let Output::Alignment(a) = output {
                self.detail.chunk_timings.push(ChunkTiming {
                    chunk_id: a.chunk_id,
                    processing_ms: ms,
                });
                self.detail.alignments.push(online_chunk(a));
            }
        }
        let light = !self.keep_details;
        let truth = &self.detail.ground_truth;
        let details = self.engine.take_chunk_details().into_iter().map(|mut d| {
            d.truth_evidence = truth_evidence(&d, truth);
            // Without details asked for, only what the belief's evaluation reads stays.
            if light {
                d.density = None;
                d.volume = None;
                d.belief_top = None;
                d.candidates.clear();
            }
            d
        });
        self.detail.chunk_details.extend(details);
    }

    /// Writes publications, records logs.
    fn emit(&mut self, outputs: Vec<Output>, log_time_ns: i64) -> Result<(), ReplayError> {
        for output in outputs {
            if let Some(c) = self.collector.as_mut() {
                c.observe_output(&output);
            }
            match output {
                Output::Log { level, message } => self.log(log_time_ns, level, message),
                other => self
                    .bag
                    .write(&other, log_time_ns)
                    .map_err(ReplayError::Output)?,
            }
        }
        Ok(())
    }

    fn log(&mut self, log_time_ns: i64, level: LogLevel, message: String) {
        if self.echo_logs {
            eprintln!("[{level}] {message}");
        }
        if self.summary.logs.len() < MAX_SUMMARY_LOGS {
            self.summary.logs.push(LogLine {
                log_time_ns,
                level,
                message,
            });
        }
    }

    /// Logs a skipped record (the first few per topic and kind, then counts).
    fn skipped(&mut self, topic: &str, kind: &'static str, message: String, log_time_ns: i64) {
        self.summary.messages_skipped += 1;
        let count = self
            .skip_counts
            .entry((topic.to_string(), kind))
            .or_insert(0);
        *count += 1;
        if *count <= MAX_SKIP_LOGS_PER_TOPIC {
            self.log(log_time_ns, LogLevel::Warn, message);
        }
    }
}

/// An alignment as the online metrics read it.
fn online_chunk(a: &ChunkAlignment) -> OnlineChunk {
    OnlineChunk {
        chunk_id: a.chunk_id,
        stamp_ns: a.header.stamp.as_nanos(),
        status: a.status.clone(),
        state: a.state.clone(),
        view_poses: a
            .view_poses
            .iter()
            .filter_map(|p| {
                rigid_from_pose(&p.pose)
                    .ok()
                    .map(|pose| (p.header.stamp.as_nanos(), pose))
            })
            .collect(),
    }
}

/// Replays `options.bag` into `options.output` (and the report); see the module doc.
pub fn run(options: &ReplayOptions) -> Result<ReplaySummary, ReplayError> {
    run_detailed(options, false).map(|(summary, _)| summary)
}

/// [`run`], also returning per-chunk wall times and, with `keep_details`, each chunk's
/// [`ChunkDetail`] (for overlays; nothing extra is written to the output bag).
pub fn run_detailed(
    options: &ReplayOptions,
    keep_details: bool,
) -> Result<(ReplaySummary, ReplayDetail), ReplayError> {
    let params = load_params(options)?;
    let node = NodeIdentity::new(NODE_NAME, "/")?;
    let input_topics = InputTopics::resolve(&params.topics, &node, &[])?;
    let Setup {
        mut engine,
        floorplan,
        notes: model_notes,
    } = crate::setup::build(params)?;
    let router = Router::new(input_topics, floorplan.is_none());
    let reader = BagReader::open(&options.bag).map_err(ReplayError::BagOpen)?;
    let total: u64 = reader.topics().iter().filter_map(|t| t.message_count).sum();
    // Kept always: the decisions let a report judge the belief against the truth.
    engine.keep_chunk_details(true);
    let bag = OutputBag::create(&options.output, OutputTopics::resolve(&node, &[])?)
        .map_err(ReplayError::Output)?;
    let mut session = Session {
        engine,
        bag,
        collector: options.report.as_ref().map(|_| ReportCollector::default()),
        summary: ReplaySummary {
            output: options.output.clone(),
            ..ReplaySummary::default()
        },
        echo_logs: options.echo_logs,
        skip_counts: BTreeMap::new(),
        keep_details,
        detail: ReplayDetail::default(),
    };
    for note in model_notes {
        session.log(0, LogLevel::Info, note);
    }
    let mut progress = Progress::new(total, options.progress);
    let mut first_log_time = true;
    let mut last_log_time_ns = 0;
    let mut read_error = None;
    let mut pending_floorplan = floorplan.map(|f| Box::new(Input::FloorplanFile(f)));
    for item in reader {
        let record = match item {
            Ok(record) => record,
            Err(e) => {
                read_error = Some(e.to_string());
                break;
            }
        };
        session.summary.messages_read += 1;
        last_log_time_ns = record.log_time_ns;
        if first_log_time {
            first_log_time = false;
            if let Some(input) = pending_floorplan.take() {
                session.feed(*input, record.log_time_ns)?;
            }
        }
        match router.route(&record) {
            Routed::Input(input) => session.feed(*input, record.log_time_ns)?,
            Routed::Ignored => {}
            Routed::Skipped { kind, message } => {
                session.skipped(&record.topic, kind, message, record.log_time_ns)
            }
        }
        progress.update(session.summary.messages_read);
    }
    progress.finish();
    if let Some(input) = pending_floorplan.take() {
        session.feed(*input, 0)?;
    }
    let started = std::time::Instant::now();
    let outputs = session.engine.finish();
    session.time_chunks(&outputs, started);
    session.emit(outputs, last_log_time_ns)?;
    let detail = std::mem::take(&mut session.detail);
    let metric = session
        .engine
        .floorplan()
        .is_some_and(|f| f.geometry.has_metric_scale());
    let mut summary = finish(session, options, read_error)?;
    if let (Some(dir), true) = (&options.report, metric) {
        let online = fpl_report::online_metrics(&detail.online_input(None, 1.0));
        summary
            .report_files
            .push(fpl_report::write_timeline(&online, dir)?);
    }
    Ok((summary, detail))
}

/// Closes the output, writes the report, and turns a read error into the result.
fn finish(
    session: Session,
    options: &ReplayOptions,
    read_error: Option<String>,
) -> Result<ReplaySummary, ReplayError> {
    let Session {
        engine,
        bag,
        collector,
        mut summary,
        ..
    } = session;
    let stats = engine.stats();
    summary.views = stats.views;
    summary.chunks_ok = stats.chunks_ok;
    summary.chunks_rejected = stats.chunks_rejected;
    summary.messages_written = bag.written();
    bag.finish().map_err(ReplayError::Output)?;
    if let Some(reason) = read_error {
        return Err(ReplayError::BagRead {
            reason,
            summary: Box::new(summary),
        });
    }
    if let (Some(dir), Some(collector)) = (&options.report, collector) {
        summary.report_files = write_report(&engine, collector, options, dir)?;
    }
    Ok(summary)
}

/// Builds and writes the report for the floorplan the engine used.
fn write_report(
    engine: &Engine,
    collector: ReportCollector,
    options: &ReplayOptions,
    dir: &Path,
) -> Result<Vec<PathBuf>, ReplayError> {
    let Some(floorplan) = engine.floorplan() else {
        return Err(ReplayError::ReportWithoutFloorplan);
    };
    let scene = options
        .bag
        .file_name()
        .map_or_else(|| "bag".to_string(), |n| n.to_string_lossy().into_owned());
    let mut notes = vec![
        format!("bag: {}", options.bag.display()),
        format!("params: {}", options.params_file.display()),
        format!("random_seed: {}", engine.params().random_seed),
        format!("matcher.backend: {}", engine.params().matcher.backend),
    ];
    notes.extend(options.overrides.iter().map(|o| format!("override: {o}")));
    if engine.localization().is_some() {
        notes.push(
            "robot mode: chunks are scored on the belief, not aligned on their own: a chunk's \
             score is the leading place's probability, and it has no RANSAC inliers (0)."
                .to_string(),
        );
    }
    let input = collector.into_input(
        scene,
        Some(floorplan.image.clone()),
        floorplan.geometry,
        notes,
    );
    let report = fpl_report::build_report(&input)?;
    Ok(fpl_report::write_report(&report, &input, dir)?)
}
