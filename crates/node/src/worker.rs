//! The engine worker: one thread that owns the [`Engine`] and the
//! publishers, off the DDS I/O path. It takes inputs from the bounded [`InputQueue`] in
//! arrival order, feeds them to the same engine `replay` uses, publishes what comes out,
//! republishes the transform at `tf_publish_rate`, sends `/diagnostics` at
//! `diagnostics_rate`, applies parameter updates, resets on a backward clock jump and
//! reinitializes global localization when `~/reinitialize_global_localization` is called.

use super::clock::{ClockEvent, JumpDetector, NodeClock};
use super::logger::NodeLogger;
use super::queue::{InputQueue, Pop};
use super::tf_republish::TfRepublisher;
use fpl_core::floorplan::walls::WallMask;
use fpl_engine::params::Params;
use fpl_engine::{Engine, Input, LogLevel, Output};
use fpl_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use fpl_msgs::floorplan_localizer::ChunkAlignment;
use fpl_msgs::geometry_msgs::{PoseArray, PoseWithCovarianceStamped};
use fpl_msgs::nav_msgs::OccupancyGrid;
use fpl_msgs::sensor_msgs::Image;
use fpl_msgs::tf2_msgs::TFMessage;
use fpl_msgs::visualization_msgs::MarkerArray;
use ros2_client::Publisher;
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::time::{Duration, Instant};

/// The name of the node's own diagnostic status.
pub const NODE_STATUS_NAME: &str = "floorplan_localizer: node";

/// One received message with its receive time.
#[derive(Debug)]
pub struct Received {
    /// The decoded message.
    pub input: Input,
    /// The node clock when it arrived.
    pub receive_ns: i64,
}

/// A message from the DDS side to the worker.
#[derive(Debug)]
pub enum Control {
    /// New parameters accepted by the parameter services.
    Params(Box<Params>),
    /// A malformed message was skipped.
    Malformed {
        /// Its topic.
        topic: String,
        /// Why.
        reason: String,
    },
    /// `~/reinitialize_global_localization` was called: reinitialize, then signal the sender
    /// so that the service answers.
    Reinitialize(tokio::sync::oneshot::Sender<()>),
}

/// Where the DDS side sends [`Control`]s: the worker of the current configuration, none while
/// the node is unconfigured.
#[derive(Debug, Clone, Default)]
pub struct ControlLink(Arc<Mutex<Option<Sender<Control>>>>);

impl ControlLink {
    /// Sends to the worker of `sender` from now on (`None`: to nobody).
    pub fn connect(&self, sender: Option<Sender<Control>>) {
        *self.0.lock().unwrap_or_else(|e| e.into_inner()) = sender;
    }

    /// Sends `control`; gives it back when no worker takes it.
    pub fn send(&self, control: Control) -> Result<(), Control> {
        match &*self.0.lock().unwrap_or_else(|e| e.into_inner()) {
            Some(sender) => sender.send(control).map_err(|e| e.0),
            None => Err(control),
        }
    }
}

/// What the lifecycle tells the worker.
#[derive(Debug, Clone, Default)]
pub struct WorkerFlags {
    /// Set to stop the thread.
    pub stop: Arc<AtomicBool>,
    /// Set while the node is active: nothing is published while it is clear.
    pub active: Arc<AtomicBool>,
}

/// The node's publishers.
pub struct Publishers {
    /// `floorplan_pose`.
    pub pose: Publisher<PoseWithCovarianceStamped>,
    /// `~/alignment`.
    pub alignment: Publisher<ChunkAlignment>,
    /// `~/density_map`.
    pub density: Publisher<Image>,
    /// `/tf`.
    pub tf: Publisher<TFMessage>,
    /// `/diagnostics`.
    pub diagnostics: Publisher<DiagnosticArray>,
    /// `~/hypotheses`.
    pub hypotheses: Publisher<PoseArray>,
    /// `~/overlay`, when `publish.overlay` is on.
    pub overlay: Option<Publisher<Image>>,
    /// `~/belief`, when `publish.belief` is on.
    pub belief: Option<Publisher<Image>>,
    /// `~/walls`, when `publish.walls` is on.
    pub walls: Option<Publisher<Image>>,
    /// `map`, when `publish.map` is on.
    pub map: Option<Publisher<OccupancyGrid>>,
    /// `~/hypotheses_markers`, when `publish.hypotheses_markers` is on.
    pub markers: Option<Publisher<MarkerArray>>,
}

/// Period of a rate in Hz; `None` for 0.
fn period(rate_hz: f64) -> Option<Duration> {
    (rate_hz > 0.0).then(|| Duration::from_secs_f64(1.0 / rate_hz))
}

/// The worker's state.
pub struct Worker {
    /// The engine.
    pub engine: Engine,
    /// Where to publish.
    pub publishers: Publishers,
    /// The inputs.
    pub queue: Arc<InputQueue<Received>>,
    /// Parameter updates and reports.
    pub controls: Receiver<Control>,
    /// The log.
    pub logger: Arc<NodeLogger>,
    /// The node clock.
    pub clock: NodeClock,
    /// Stop and activity.
    pub flags: WorkerFlags,
    was_active: bool,
    tf: TfRepublisher,
    jump: JumpDetector,
    /// The engine's floorplan generation whose `~/walls` and `map` were published (0: none yet).
    drawing_generation: u64,
    newest_sensor_ns: i64,
    malformed: u64,
    last_error: String,
    tf_period: Option<Duration>,
    diag_period: Option<Duration>,
    next_tf: Instant,
    next_diag: Instant,
}

impl Worker {
    /// A worker for `engine` (its parameters set the rates and the TF mode).
    pub fn new(
        engine: Engine,
        publishers: Publishers,
        queue: Arc<InputQueue<Received>>,
        controls: Receiver<Control>,
        logger: Arc<NodeLogger>,
        clock: NodeClock,
        flags: WorkerFlags,
    ) -> Self {
        let p = engine.params().clone();
        let now = Instant::now();
        let mut engine = engine;
        engine.keep_chunk_details(publishers.overlay.is_some());
        Self {
            tf: TfRepublisher::new(p.tf_mode, p.transform_tolerance, &p.frames.base),
            engine,
            publishers,
            queue,
            controls,
            logger,
            clock,
            flags,
            was_active: false,
            jump: JumpDetector::default(),
            drawing_generation: 0,
            newest_sensor_ns: 0,
            malformed: 0,
            last_error: String::new(),
            tf_period: period(p.tf_publish_rate),
            diag_period: period(p.diagnostics_rate),
            next_tf: now,
            next_diag: now,
        }
    }

    /// Runs until stopped or the queue closes.
    pub fn run(mut self) {
        while !self.flags.stop.load(Ordering::SeqCst) {
            self.follow_activation();
            let deadline = self
                .next_tf
                .min(self.next_diag)
                .min(Instant::now() + Duration::from_millis(100));
            match self.queue.pop_until(deadline) {
                Pop::Item(received) => self.handle(received),
                Pop::Timeout => {}
                Pop::Closed => break,
            }
            self.drain_controls();
            self.timers();
        }
    }

    /// Feeds one input and publishes the outputs.
    pub fn handle(&mut self, received: Received) {
        let Received { input, receive_ns } = received;
        match &input {
            Input::Clock(clock) => {
                if let ClockEvent::JumpedBack { from_ns, to_ns } =
                    self.jump.observe(clock.clock.as_nanos())
                {
                    self.logger.warn(&format!(
                        "/clock jumped back from {:.3} s to {:.3} s: resetting the chunker and the TF buffer",
                        from_ns as f64 * 1e-9,
                        to_ns as f64 * 1e-9
                    ));
                    self.engine.reset_time();
                    self.tf.reset();
                    self.newest_sensor_ns = 0;
                }
            }
            Input::Depth(image) | Input::Image(image) => {
                self.newest_sensor_ns = self.newest_sensor_ns.max(image.header.stamp.as_nanos());
            }
            Input::CompressedImage(image) => {
                self.newest_sensor_ns = self.newest_sensor_ns.max(image.header.stamp.as_nanos());
            }
            _ => {}
        }
        let started = Instant::now();
        let outputs = self.engine.feed(input, receive_ns);
        if outputs.iter().any(|o| matches!(o, Output::Alignment(_))) {
            self.engine
                .set_processing_time_ms(started.elapsed().as_secs_f64() * 1e3);
        }
        let chunk_stamp = outputs.iter().find_map(|o| match o {
            Output::Alignment(a) => Some(a.header.stamp.as_nanos()),
            _ => None,
        });
        self.publish_all(outputs);
        self.publish_drawing();
        self.publish_overlays();
        if let Some(stamp_ns) = chunk_stamp {
            self.publish_belief(stamp_ns);
        }
    }

    /// Whether publications go out now.
    fn active(&self) -> bool {
        self.flags.active.load(Ordering::SeqCst)
    }

    /// On activation, the latched outputs (`~/walls`, `map`) go out again and the timers
    /// restart; on deactivation, nothing more is published until the next activation.
    fn follow_activation(&mut self) {
        let active = self.active();
        if active && !self.was_active {
            self.drawing_generation = 0;
            let now = Instant::now();
            (self.next_tf, self.next_diag) = (now, now);
            self.publish_drawing();
        }
        self.was_active = active;
    }

    /// `~/walls` and `map` once per new floorplan, from one wall mask.
    fn publish_drawing(&mut self) {
        let generation = self.engine.floorplan_generation();
        let wanted = self.publishers.walls.is_some() || self.publishers.map.is_some();
        if !self.active() || !wanted || generation == self.drawing_generation {
            return;
        }
        self.drawing_generation = generation;
        let Some(plan) = self.engine.floorplan() else {
            return;
        };
        let frame = self.engine.params().frames.map.clone();
        let stamp = self.newest_sensor_ns;
        let Some(mask) = WallMask::from_image(&plan.image) else {
            if self.publishers.walls.is_some() {
                self.logger.warn(&format!(
                    "~/walls: no wall found in the floorplan ({}): chunks cannot be aligned to it",
                    plan.source
                ));
            } else {
                self.logger.info(&format!(
                    "map: not published for {}: it has no wall",
                    plan.source
                ));
            }
            return;
        };
        let walls = self.publishers.walls.as_ref().map(|p| {
            p.publish(super::overlay::mask_image(&mask, stamp, &frame))
                .err()
        });
        let map = match (
            &self.publishers.map,
            super::map::map_grid_of(plan, &mask, stamp, &frame),
        ) {
            (Some(p), Some(grid)) => Some(p.publish(grid).err()),
            (Some(_), None) => {
                let line = format!(
                    "map: not published for {}: its resolution is unknown (floorplan.resolution 0)",
                    plan.source
                );
                self.logger.info(&line);
                None
            }
            (None, _) => None,
        };
        if let Some(e) = walls {
            self.report("~/walls", e);
        }
        if let Some(e) = map {
            self.report("map", e);
        }
    }

    /// `~/belief` after a chunk, when localization over time runs.
    fn publish_belief(&mut self, stamp_ns: i64) {
        if !self.active() {
            return;
        }
        let Some(publisher) = &self.publishers.belief else {
            return;
        };
        let frame = self.engine.params().frames.map.clone();
        let Some(msg) = self
            .engine
            .localization()
            .map(|l| super::overlay::belief_image(l.belief(), stamp_ns, &frame))
        else {
            return;
        };
        let e = publisher.publish(msg).err();
        self.report("~/belief", e);
    }

    /// `~/overlay` for each chunk the engine aligned since the last call.
    fn publish_overlays(&mut self) {
        let Some(publisher) = &self.publishers.overlay else {
            return;
        };
        let details = self.engine.take_chunk_details();
        if !self.active() {
            return;
        }
        let Some(plan) = self.engine.floorplan() else {
            return;
        };
        let mut errors = Vec::new();
        for detail in &details {
            if let Some(msg) = super::overlay::overlay_image(detail, plan) {
                errors.extend(publisher.publish(msg).err());
            }
        }
        for e in errors {
            self.report("~/overlay", Some(e));
        }
    }

    /// Publishes engine outputs (the TF ones through the republisher).
    pub fn publish_all(&mut self, outputs: Vec<Output>) {
        let active = self.active();
        for output in outputs {
            if !active && !matches!(output, Output::Log { .. }) {
                continue;
            }
            match output {
                Output::FloorplanPose(pose) => {
                    if let Some(tf) = self.tf.on_pose(&pose) {
                        self.send_tf(tf);
                    }
                    self.report("floorplan_pose", self.publishers.pose.publish(pose).err());
                }
                Output::Alignment(msg) => {
                    let e = self.publishers.alignment.publish(msg).err();
                    self.report("~/alignment", e);
                }
                Output::DensityMap(msg) => {
                    let e = self.publishers.density.publish(msg).err();
                    self.report("~/density_map", e);
                }
                Output::Tf(msg) => {
                    if let Some(tf) = self.tf.on_map_odom(&msg) {
                        self.send_tf(tf);
                    }
                }
                Output::Hypotheses(msg, masses) => {
                    if let Some(markers) = &self.publishers.markers {
                        let m = super::markers::hypothesis_markers(&msg, &masses);
                        let e = markers.publish(m).err();
                        self.report("~/hypotheses_markers", e);
                    }
                    let e = self.publishers.hypotheses.publish(msg).err();
                    self.report("~/hypotheses", e);
                }
                Output::Diagnostics(mut msg) => {
                    msg.status.push(self.node_status());
                    let e = self.publishers.diagnostics.publish(msg).err();
                    self.report("/diagnostics", e);
                }
                Output::Log { level, message } => {
                    if level >= LogLevel::Warn {
                        self.last_error = message.clone();
                    }
                    self.logger.log(level, &message);
                }
            }
        }
    }

    fn send_tf(&mut self, tf: TFMessage) {
        let e = self.publishers.tf.publish(tf).err();
        self.report("/tf", e);
    }

    /// Logs a failed publication.
    fn report<E: std::fmt::Debug>(&mut self, topic: &str, error: Option<E>) {
        if let Some(e) = error {
            let line = format!("{topic}: publish failed: {e:?}");
            self.logger.warn(&line);
            self.last_error = line;
        }
    }

    /// Parameter updates and malformed-message reports.
    fn drain_controls(&mut self) {
        while let Ok(control) = self.controls.try_recv() {
            match control {
                Control::Params(params) => self.apply_params(*params),
                Control::Malformed { topic, reason } => {
                    self.malformed += 1;
                    self.last_error = format!("{topic}: malformed message skipped: {reason}");
                }
                Control::Reinitialize(done) => {
                    self.reinitialize();
                    let _ = done.send(());
                }
            }
        }
    }

    /// Global localization from scratch: the broadcast map -> odom is forgotten (so the
    /// timer republishes nothing stale), then the engine forgets its hypotheses and what it
    /// outputs for that is published.
    pub fn reinitialize(&mut self) {
        self.tf.forget();
        let outputs = self.engine.reinitialize_global_localization();
        self.publish_all(outputs);
    }

    fn apply_params(&mut self, params: Params) {
        self.tf.set_tolerance(params.transform_tolerance);
        self.tf_period = period(params.tf_publish_rate);
        self.diag_period = period(params.diagnostics_rate);
        match self.engine.update_params(params) {
            Ok(()) => self.logger.info("parameters updated"),
            Err(e) => self.logger.warn(&format!("parameter update refused: {e}")),
        }
    }

    /// The TF republish and diagnostics timers.
    fn timers(&mut self) {
        if !self.active() {
            return;
        }
        let now = Instant::now();
        if now >= self.next_tf {
            if self.tf_period.is_some() {
                if let Some(tf) = self.tf.tick(self.newest_sensor_ns) {
                    self.send_tf(tf);
                }
            }
            self.next_tf = now + self.tf_period.unwrap_or(Duration::from_millis(500));
        }
        if now >= self.next_diag {
            let msg = self.periodic_diagnostics();
            let e = self.publishers.diagnostics.publish(msg).err();
            self.report("/diagnostics", e);
            self.next_diag = now + self.diag_period.unwrap_or(Duration::from_secs(1));
        }
    }

    /// The engine's status and the node's, stamped with the node clock.
    fn periodic_diagnostics(&self) -> DiagnosticArray {
        let mut msg = self.engine.diagnostics(self.clock.now_ns());
        msg.status.push(self.node_status());
        msg
    }

    /// The node's status: state, queue drops, malformed messages, last error.
    fn node_status(&self) -> DiagnosticStatus {
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        let state = if self.engine.floorplan().is_none() {
            "waiting for a floorplan"
        } else if self.engine.stats().views == 0 {
            "waiting for views"
        } else {
            "localizing"
        };
        let dropped = self.queue.total_dropped();
        let mut values = vec![
            kv("state", state.into()),
            kv("queue_dropped", dropped.to_string()),
            kv("malformed_messages", self.malformed.to_string()),
            kv("tf_mode", self.tf.mode().to_string()),
            kv("last_error", self.last_error.clone()),
        ];
        for lane in self.queue.drops() {
            values.push(kv(
                &format!("dropped.{}", lane.name),
                lane.dropped.to_string(),
            ));
            values.push(kv(
                &format!("queued.{}", lane.name),
                lane.queued.to_string(),
            ));
        }
        let level = if dropped > 0 || self.malformed > 0 {
            DiagnosticStatus::WARN
        } else {
            DiagnosticStatus::OK
        };
        DiagnosticStatus {
            level,
            name: NODE_STATUS_NAME.into(),
            message: state.into(),
            hardware_id: "floorplan_localizer".into(),
            values,
        }
    }
}
