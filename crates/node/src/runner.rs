//! Starting and stopping the node: `--ros-args` parsed and resolved as rcl does
//! ([`crate::ros_args`]), parameters from params files and `-p` in order, the DDS
//! entities of [`super::dds`], one tokio task per subscription feeding the bounded
//! [`InputQueue`], the [`Worker`] thread running the engine, the node's own services
//! ([`super::services`]), ros2-client's spinner for the parameter services, and a clean exit
//! on SIGINT / SIGTERM within 2 s.

use super::clock::NodeClock;
use super::dds::{self, DISCOVERY_RANGE_ENV};
use super::error::NodeError;
use super::logger::{NodeLogger, output_enabled};
use super::overlay::{BELIEF_TOPIC, OVERLAY_TOPIC, WALLS_TOPIC};
use super::parameters::{ParamGate, declarations};
use super::qos::{input_qos, output_qos};
use super::queue::InputQueue;
use super::services::{self, ServiceNames};
use super::worker::{Control, Publishers, Received, Worker};
use crate::ros_args::{
    LogOutput, ParamSource as RosParamSource, RosArgs, parse_command_line, parse_domain_id,
};
use fpl_app::ParamSource;
use fpl_engine::params::Params;
use fpl_engine::params::names::{NodeIdentity, RemapKind, resolve_name};
use fpl_engine::{Input, InputTopic, InputTopics, NODE_NAME, OutputTopic, OutputTopics};
use fpl_msgs::RosMessage;
use fpl_msgs::qos::TopicQos;
use ros2_client::{Context, Node, NodeOptions, Subscription};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Sender};
use std::time::Duration;
use tokio::task::LocalSet;

/// How long shutdown waits for the worker before the process leaves anyway.
pub const SHUTDOWN_GRACE: Duration = Duration::from_millis(1500);

/// The queue lanes: `(name, capacity)`; indices are [`lane`]'s.
fn lanes(depth: usize) -> Vec<(&'static str, usize)> {
    vec![
        ("image", depth),
        ("depth", depth),
        ("camera_info", depth),
        ("floorplan", 1),
        ("imu", depth.saturating_mul(20)),
        ("ground_truth", depth.saturating_mul(10)),
        ("tf", 1000),
        ("tf_static", 100),
        ("clock", 10),
        ("initial_pose", 10),
    ]
}

/// The lane of an input topic.
fn lane(topic: InputTopic) -> usize {
    match topic {
        InputTopic::Image => 0,
        InputTopic::Depth => 1,
        InputTopic::CameraInfo => 2,
        InputTopic::Floorplan => 3,
        InputTopic::Imu => 4,
        InputTopic::GroundTruth => 5,
        InputTopic::Tf => 6,
        InputTopic::TfStatic => 7,
        InputTopic::Clock => 8,
        InputTopic::InitialPose => 9,
    }
}

/// What the command line asks for, resolved: identity, parameters, domain, loopback.
#[derive(Debug, Clone)]
pub struct NodeSetup {
    /// The ROS arguments.
    pub ros_args: RosArgs,
    /// Name and namespace after `__node` / `__ns`.
    pub identity: NodeIdentity,
    /// The validated parameters.
    pub params: Params,
    /// `ROS_DOMAIN_ID`.
    pub domain_id: u32,
    /// Restrict DDS to 127.0.0.1.
    pub loopback_only: bool,
    /// Resolved input topics.
    pub inputs: InputTopics,
    /// Resolved output topics.
    pub outputs: OutputTopics,
    /// The resolved `~/overlay`, when `publish.overlay` is on.
    pub overlay: Option<String>,
    /// The resolved `~/belief`, when `publish.belief` is on.
    pub belief: Option<String>,
    /// The resolved `~/walls`, when `publish.walls` is on.
    pub walls: Option<String>,
    /// Resolved service names.
    pub services: ServiceNames,
}

impl NodeSetup {
    /// Resolves a command line (without the program name) with the environment lookup `env`.
    pub fn from_args<S: AsRef<str>>(
        args: &[S],
        env: impl Fn(&str) -> Option<String>,
    ) -> Result<Self, NodeError> {
        let command_line = parse_command_line(args)?;
        if let Some(argument) = command_line.other_args.first() {
            return Err(NodeError::UnexpectedArgument {
                argument: argument.clone(),
            });
        }
        let ros_args = command_line.ros_args;
        let identity = ros_args.node_identity(NODE_NAME, "/")?;
        let params = params_from_ros_args(&ros_args, &identity)?;
        let domain_id = parse_domain_id(env("ROS_DOMAIN_ID").as_deref())?;
        let loopback_only = dds::loopback_only(
            params.dds.only_loopback,
            env(DISCOVERY_RANGE_ENV).as_deref(),
        );
        let inputs = InputTopics::resolve(&params.topics, &identity, &ros_args.remaps)?;
        let outputs = OutputTopics::resolve(&identity, &ros_args.remaps)?;
        // The optional image topics, resolved only when switched on.
        let optional = |on: bool, name: &str| {
            on.then(|| resolve_name(name, &identity, &ros_args.remaps, RemapKind::Topic))
                .transpose()
        };
        let overlay = optional(params.publish.overlay, OVERLAY_TOPIC)?;
        let belief = optional(params.publish.belief, BELIEF_TOPIC)?;
        let walls = optional(params.publish.walls, WALLS_TOPIC)?;
        let services = ServiceNames::resolve(&identity, &ros_args.remaps)?;
        Ok(Self {
            ros_args,
            identity,
            params,
            domain_id,
            loopback_only,
            inputs,
            outputs,
            overlay,
            belief,
            walls,
            services,
        })
    }
}

/// The parameters a node started with `args` gets: defaults, then the params files and the
/// `-p` overrides that apply to `node`, in command-line order ([`fpl_app::setup`] resolves
/// paths and validates).
pub fn params_from_ros_args(args: &RosArgs, node: &NodeIdentity) -> Result<Params, NodeError> {
    let sources: Vec<ParamSource> = args
        .param_sources
        .iter()
        .filter_map(|source| match source {
            RosParamSource::File(path) => Some(ParamSource::File(path.clone())),
            RosParamSource::Override(rule) if rule.applies_to(&node.name) => Some(
                ParamSource::Override(format!("{}:={}", rule.name, rule.value)),
            ),
            RosParamSource::Override(_) => None,
        })
        .collect();
    Ok(fpl_app::setup::load_params(
        &sources,
        &node.fully_qualified_name(),
    )?)
}

/// Runs the node for a command line (without the program name) until SIGINT / SIGTERM.
pub fn run<S: AsRef<str>>(args: &[S]) -> Result<(), NodeError> {
    let setup = NodeSetup::from_args(args, |k| std::env::var(k).ok())?;
    let fpl_app::Setup {
        mut engine,
        floorplan,
        notes: model_notes,
    } = fpl_app::setup::build(setup.params.clone())?;
    let clock = NodeClock::new(setup.params.use_sim_time);
    let context = dds::context(setup.domain_id, setup.loopback_only)?;
    let (control_tx, control_rx) = mpsc::channel();
    let gate = ParamGate::new(setup.params.clone());
    let mut node = dds::node(
        &context,
        &setup.identity,
        node_options(&setup, &gate, &control_tx),
    )?;
    let mut logger = NodeLogger::new(&setup.identity.fully_qualified_name(), &setup.ros_args);
    if output_enabled(&setup.ros_args, LogOutput::Rosout) {
        logger = logger.with_rosout(node.logging_handle());
    }
    let logger = Arc::new(logger);
    let publishers = make_publishers(
        &context,
        &mut node,
        &setup.outputs,
        setup.overlay.as_deref(),
        setup.belief.as_deref(),
        setup.walls.as_deref(),
    )?;
    let queue = Arc::new(InputQueue::new(&lanes(setup.params.queue.depth)));
    let readers = Readers {
        queue: Arc::clone(&queue),
        clock: clock.clone(),
        logger: Arc::clone(&logger),
        controls: control_tx.clone(),
    };
    let local = LocalSet::new();
    subscribe_all(&local, &context, &mut node, &setup, &readers)?;
    services::serve_all(&local, &mut node, &setup.services, &control_tx, &logger)?;
    let spinner = node.spinner().map_err(|e| NodeError::dds("spinner", e))?;
    let spin_logger = Arc::clone(&logger);
    local.spawn_local(async move {
        if let Err(e) = spinner.spin().await {
            spin_logger.warn(&format!("parameter services stopped: {e:?}"));
        }
    });
    for note in &model_notes {
        logger.info(note);
    }
    if let Some(file) = floorplan {
        let receive_ns = clock.now_ns();
        for line in engine.feed(Input::FloorplanFile(file), receive_ns) {
            if let fpl_engine::Output::Log { level, message } = line {
                logger.log(level, &message);
            }
        }
    }
    logger.info(&format!(
        "started: node {}, domain {}, {}, floorplan_pose on {}, tf_mode {}",
        setup.identity.fully_qualified_name(),
        setup.domain_id,
        if setup.loopback_only {
            "loopback only"
        } else {
            "all interfaces"
        },
        setup.outputs.floorplan_pose,
        setup.params.tf_mode,
    ));
    if setup.params.tf_mode == fpl_engine::params::TfMode::MapBase {
        logger.warn(&format!(
            "tf_mode map_base: publishing map -> {} (REP-105 allows this only for robots without odometry)",
            setup.params.frames.base
        ));
    }
    let stop = Arc::new(AtomicBool::new(false));
    let worker = Worker::new(
        engine,
        publishers,
        Arc::clone(&queue),
        control_rx,
        Arc::clone(&logger),
        clock,
        Arc::clone(&stop),
    );
    let (done_tx, done_rx) = mpsc::channel::<()>();
    std::thread::Builder::new()
        .name("floorplan_localizer-engine".into())
        .spawn(move || {
            worker.run();
            let _ = done_tx.send(());
        })
        .map_err(NodeError::Runtime)?;
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(NodeError::Runtime)?;
    let signal = local.block_on(&runtime, wait_for_signal());
    logger.info(&format!("{signal}: shutting down"));
    stop.store(true, Ordering::SeqCst);
    queue.close_and_clear();
    if done_rx.recv_timeout(SHUTDOWN_GRACE).is_err() {
        logger.warn("the engine is still busy with a chunk: leaving without it");
        // The worker still holds publishers: tearing the DDS entities down under it would
        // wait for the chunk. The process is about to end, which releases them.
        std::mem::forget(local);
        std::mem::forget(node);
        std::mem::forget(context);
        return Ok(());
    }
    drop(local);
    drop(node);
    drop(context);
    Ok(())
}

/// Waits for SIGINT or SIGTERM; returns its name.
async fn wait_for_signal() -> &'static str {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        if let Ok(mut term) = signal(SignalKind::terminate()) {
            return tokio::select! {
                _ = tokio::signal::ctrl_c() => "SIGINT",
                _ = term.recv() => "SIGTERM",
            };
        }
    }
    let _ = tokio::signal::ctrl_c().await;
    "SIGINT"
}

/// Node options: rosout, the parameter services with every parameter declared, validated
/// by `gate`, accepted changes sent to the worker.
fn node_options(setup: &NodeSetup, gate: &ParamGate, controls: &Sender<Control>) -> NodeOptions {
    let mut options = NodeOptions::new()
        .enable_rosout(output_enabled(&setup.ros_args, LogOutput::Rosout))
        .start_parameter_services(true);
    for (name, value) in declarations(&setup.params) {
        options = options.declare_parameter(&name, value);
    }
    let check = gate.clone();
    let apply = gate.clone();
    let controls = controls.clone();
    options
        .parameter_validator(Box::new(move |name, value| {
            check.check(name, value).map(|_| ())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            if let Some(params) = apply.apply(name, value)? {
                let _ = controls.send(Control::Params(Box::new(params)));
            }
            Ok(())
        }))
}

/// The publishers of method.md §3.2.
fn make_publishers(
    context: &Context,
    node: &mut Node,
    outputs: &OutputTopics,
    overlay: Option<&str>,
    belief: Option<&str>,
    walls: Option<&str>,
) -> Result<Publishers, NodeError> {
    let qos = |t: OutputTopic| output_qos(t);
    Ok(Publishers {
        pose: dds::publisher(
            context,
            node,
            &outputs.floorplan_pose,
            &qos(OutputTopic::FloorplanPose),
        )?,
        alignment: dds::publisher(
            context,
            node,
            &outputs.alignment,
            &qos(OutputTopic::Alignment),
        )?,
        density: dds::publisher(
            context,
            node,
            &outputs.density_map,
            &qos(OutputTopic::DensityMap),
        )?,
        tf: dds::publisher(context, node, &outputs.tf, &qos(OutputTopic::Tf))?,
        diagnostics: dds::publisher(
            context,
            node,
            &outputs.diagnostics,
            &qos(OutputTopic::Diagnostics),
        )?,
        hypotheses: dds::publisher(
            context,
            node,
            &outputs.hypotheses,
            &qos(OutputTopic::Hypotheses),
        )?,
        // Volatile and reliable, as ~/density_map.
        overlay: overlay
            .map(|name| dds::publisher(context, node, name, &qos(OutputTopic::DensityMap)))
            .transpose()?,
        belief: belief
            .map(|name| dds::publisher(context, node, name, &qos(OutputTopic::DensityMap)))
            .transpose()?,
        // Latched, as a map: a late subscriber gets the drawing's mask.
        walls: walls
            .map(|name| dds::publisher(context, node, name, &TopicQos::latched()))
            .transpose()?,
    })
}

/// What every reader task shares.
#[derive(Clone)]
struct Readers {
    queue: Arc<InputQueue<Received>>,
    clock: NodeClock,
    logger: Arc<NodeLogger>,
    controls: Sender<Control>,
}

/// Malformed messages logged per topic before only every 100th is.
const MALFORMED_LOGGED: u64 = 10;

impl Readers {
    /// A task that takes `M`s from `sub`, wraps them and queues them in `lane`.
    fn spawn<M: RosMessage + 'static>(
        &self,
        local: &LocalSet,
        sub: Subscription<M>,
        topic: String,
        lane: usize,
        wrap: impl Fn(M) -> Input + 'static,
    ) {
        let shared = self.clone();
        local.spawn_local(async move {
            let mut malformed = 0_u64;
            loop {
                match sub.async_take().await {
                    Ok((msg, _info)) => {
                        let input = wrap(msg);
                        let receive_ns = shared.clock.now_ns();
                        shared.queue.push(lane, Received { input, receive_ns });
                    }
                    Err(e) => {
                        malformed += 1;
                        let reason = format!("{e:?}");
                        if malformed <= MALFORMED_LOGGED || malformed % 100 == 0 {
                            shared.logger.warn(&format!(
                                "{topic}: malformed {} skipped ({malformed} so far): {reason}",
                                M::ROS_NAME
                            ));
                        }
                        let _ = shared.controls.send(Control::Malformed {
                            topic: topic.clone(),
                            reason,
                        });
                        tokio::time::sleep(Duration::from_millis(1)).await;
                    }
                }
            }
        });
    }
}

/// Subscribes every input of method.md §3.1 with its QoS.
fn subscribe_all(
    local: &LocalSet,
    context: &Context,
    node: &mut Node,
    setup: &NodeSetup,
    readers: &Readers,
) -> Result<(), NodeError> {
    use fpl_msgs::{
        geometry_msgs::PoseStamped, geometry_msgs::PoseWithCovarianceStamped,
        nav_msgs::OccupancyGrid, rosgraph_msgs::Clock, sensor_msgs::CameraInfo,
        sensor_msgs::CompressedImage, sensor_msgs::Image, sensor_msgs::Imu, tf2_msgs::TFMessage,
    };
    let depth = u32::try_from(setup.params.queue.depth).unwrap_or(u32::MAX);
    let name = |t: InputTopic| setup.inputs.name(t).to_string();
    let qos = |t: InputTopic| input_qos(t, depth);
    macro_rules! sub {
        ($ty:ty, $topic:expr, $wrap:expr) => {{
            if $topic.is_read(&setup.params) {
                let topic_name = name($topic);
                let sub = dds::subscription::<$ty>(context, node, &topic_name, &qos($topic))?;
                readers.spawn(local, sub, topic_name, lane($topic), $wrap);
            }
        }};
    }
    if name(InputTopic::Image).ends_with("/compressed") {
        sub!(CompressedImage, InputTopic::Image, Input::CompressedImage);
    } else {
        sub!(Image, InputTopic::Image, Input::Image);
    }
    sub!(Image, InputTopic::Depth, Input::Depth);
    sub!(CameraInfo, InputTopic::CameraInfo, Input::CameraInfo);
    sub!(Image, InputTopic::Floorplan, Input::Floorplan);
    sub!(OccupancyGrid, InputTopic::Floorplan, Input::FloorplanGrid);
    sub!(Imu, InputTopic::Imu, Input::Imu);
    sub!(PoseStamped, InputTopic::GroundTruth, Input::GroundTruth);
    sub!(
        PoseWithCovarianceStamped,
        InputTopic::InitialPose,
        Input::InitialPose
    );
    sub!(TFMessage, InputTopic::Tf, Input::Tf);
    sub!(TFMessage, InputTopic::TfStatic, Input::TfStatic);
    let clock = readers.clock.clone();
    sub!(Clock, InputTopic::Clock, move |c: Clock| {
        clock.set_sim_ns(c.clock.as_nanos());
        Input::Clock(c)
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env_of(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let pairs: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |key| pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
    }

    #[test]
    fn a_ros2_launch_command_line_resolves() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("launch_params_xyz");
        std::fs::write(
            &file,
            "/**:\n  ros__parameters:\n    chunk:\n      max_views: 4\n/robot1/loc:\n  ros__parameters:\n    frames:\n      base: base_footprint\n",
        )
        .unwrap();
        let file = file.display().to_string();
        let args = [
            "--ros-args",
            "-r",
            "__node:=loc",
            "-r",
            "__ns:=/robot1",
            "--params-file",
            &file,
            "-p",
            "use_sim_time:=True",
            "-p",
            "matcher.backend:=ground_truth",
            "-r",
            "floorplan_pose:=/global_pose",
            "--log-level",
            "debug",
        ];
        let setup = NodeSetup::from_args(
            &args,
            env_of(&[("ROS_DOMAIN_ID", "7"), (DISCOVERY_RANGE_ENV, "LOCALHOST")]),
        )
        .unwrap();
        assert_eq!(setup.identity.fully_qualified_name(), "/robot1/loc");
        assert!(setup.params.use_sim_time);
        assert_eq!(setup.params.chunk.max_views, 4);
        assert_eq!(setup.params.frames.base, "base_footprint");
        assert_eq!(setup.domain_id, 7);
        assert!(setup.loopback_only);
        assert_eq!(setup.outputs.floorplan_pose, "/global_pose");
        assert_eq!(setup.outputs.alignment, "/robot1/loc/alignment");
        assert_eq!(setup.outputs.hypotheses, "/robot1/loc/hypotheses");
        assert_eq!(setup.overlay, None, "publish.overlay is off by default");
        assert_eq!(
            setup.services.reinitialize,
            "/robot1/loc/reinitialize_global_localization"
        );
        assert_eq!(setup.inputs.name(InputTopic::InitialPose), "/initialpose");
        assert_eq!(
            setup.inputs.name(InputTopic::Depth),
            "/robot1/camera/depth/image_raw"
        );
    }

    #[test]
    fn bad_command_lines_are_one_line_errors() {
        let none = env_of(&[]);
        let err = NodeSetup::from_args(&["--ros-args", "-p", "chunk.max_viewz:=3"], &none)
            .unwrap_err()
            .to_string();
        assert!(err.contains("max_views"), "{err}");
        let err = NodeSetup::from_args(&["extra"], &none)
            .unwrap_err()
            .to_string();
        assert!(err.contains("unexpected argument `extra`"), "{err}");
        let err = NodeSetup::from_args(&["--ros-args"], env_of(&[("ROS_DOMAIN_ID", "999")]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("ROS_DOMAIN_ID"), "{err}");
        let ok =
            NodeSetup::from_args(&["--ros-args", "-p", "dds.only_loopback:=true"], &none).unwrap();
        assert!(ok.loopback_only);
        assert_eq!(ok.domain_id, 0);
        assert_eq!(lanes(5).len(), 10);
        assert_eq!(lane(InputTopic::Clock), 8);
        assert_eq!(lanes(5)[lane(InputTopic::InitialPose)].0, "initial_pose");
    }

    #[test]
    fn publish_overlay_resolves_the_overlay_topic_with_remaps() {
        let none = env_of(&[]);
        let on = |extra: &[&str]| {
            let mut args = vec![
                "--ros-args",
                "-r",
                "__ns:=/robot1",
                "-p",
                "publish.overlay:=true",
            ];
            args.extend_from_slice(extra);
            NodeSetup::from_args(&args, &none).unwrap().overlay
        };
        assert_eq!(
            on(&[]).as_deref(),
            Some("/robot1/floorplan_localizer/overlay")
        );
        assert_eq!(
            on(&["-r", "~/overlay:=/viz/overlay"]).as_deref(),
            Some("/viz/overlay")
        );
    }
}
