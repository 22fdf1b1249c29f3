//! Starting and stopping the node: `--ros-args` parsed and resolved as rcl does
//! ([`crate::ros_args`]), parameters from params files and `-p` in order, the DDS
//! participant of [`super::dds`], the parameter, lifecycle and node services, ros2-client's
//! spinner (discovery), and [`Managed`], which configures and activates the node at start
//! (`lifecycle.autostart`) or when a lifecycle manager asks. A configuration has one tokio
//! task per subscription feeding the bounded [`InputQueue`] and the [`Worker`] thread running
//! the engine. SIGINT / SIGTERM end the process within 2 s.

use super::clock::NodeClock;
use super::dds::{self, DISCOVERY_RANGE_ENV};
use super::error::NodeError;
use super::logger::{NodeLogger, output_enabled};
use super::managed::{self, LifecycleNames, Managed};
use super::map::MAP_TOPIC;
use super::markers::MARKERS_TOPIC;
use super::overlay::{BELIEF_TOPIC, OVERLAY_TOPIC, WALLS_TOPIC};
use super::param_services;
use super::parameters::{ParamGate, declarations};
use super::qos::{input_qos, output_qos};
use super::queue::InputQueue;
use super::services::{self, ServiceNames};
use super::worker::{Control, ControlLink, Publishers, Received};
use crate::ros_args::{
    LogOutput, ParamSource as RosParamSource, RosArgs, parse_command_line, parse_domain_id,
};
use fpl_app::ParamSource;
use fpl_engine::params::Params;
use fpl_engine::params::names::{NameError, NodeIdentity, RemapKind, RemapRule, resolve_name};
use fpl_engine::{Input, InputTopic, InputTopics, NODE_NAME, OutputTopic, OutputTopics};
use fpl_msgs::RosMessage;
use fpl_msgs::qos::TopicQos;
use ros2_client::{Context, Node, NodeOptions, Subscription};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::time::Duration;
use tokio::task::{JoinHandle, LocalSet};

/// How long shutdown waits for the worker before the process leaves anyway.
pub const SHUTDOWN_GRACE: Duration = managed::WORKER_GRACE;

/// The queue lanes: `(name, capacity)`; indices are [`lane`]'s.
pub fn lanes(depth: usize) -> Vec<(&'static str, usize)> {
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

/// The resolved topic names of one configuration (they follow `topics.*` and `publish.*`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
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
    /// The resolved `map`, when `publish.map` is on.
    pub map: Option<String>,
    /// The resolved `~/hypotheses_markers`, when `publish.hypotheses_markers` is on.
    pub markers: Option<String>,
}

impl Topics {
    /// The names for `params` under `identity` after the remap `rules`.
    pub fn resolve(
        params: &Params,
        identity: &NodeIdentity,
        rules: &[RemapRule],
    ) -> Result<Self, NameError> {
        // The optional topics, resolved only when switched on.
        let optional = |on: bool, name: &str| {
            on.then(|| resolve_name(name, identity, rules, RemapKind::Topic))
                .transpose()
        };
        Ok(Self {
            inputs: InputTopics::resolve(&params.topics, identity, rules)?,
            outputs: OutputTopics::resolve(identity, rules)?,
            overlay: optional(params.publish.overlay, OVERLAY_TOPIC)?,
            belief: optional(params.publish.belief, BELIEF_TOPIC)?,
            walls: optional(params.publish.walls, WALLS_TOPIC)?,
            map: optional(params.publish.map, MAP_TOPIC)?,
            markers: optional(params.publish.hypotheses_markers, MARKERS_TOPIC)?,
        })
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
    /// The topics of the start parameters.
    pub topics: Topics,
    /// Resolved service names.
    pub services: ServiceNames,
    /// Resolved lifecycle services and topic.
    pub lifecycle: LifecycleNames,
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
        let topics = Topics::resolve(&params, &identity, &ros_args.remaps)?;
        let services = ServiceNames::resolve(&identity, &ros_args.remaps)?;
        let lifecycle = LifecycleNames::resolve(&identity, &ros_args.remaps)?;
        Ok(Self {
            ros_args,
            identity,
            params,
            domain_id,
            loopback_only,
            topics,
            services,
            lifecycle,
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
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(NodeError::Runtime)?;
    let local = LocalSet::new();
    let clean = local.block_on(&runtime, run_node(setup))?;
    if !clean {
        // A worker still holds publishers: tearing the DDS entities (held by the tasks) down
        // under it would wait for its chunk. The process is about to end, which releases them.
        std::mem::forget(local);
    }
    Ok(())
}

/// The node on the current [`LocalSet`]; whether it stopped cleanly.
async fn run_node(setup: NodeSetup) -> Result<bool, NodeError> {
    let context = dds::context(setup.domain_id, setup.loopback_only)?;
    let gate = ParamGate::new(setup.params.clone());
    let controls = ControlLink::default();
    let node = dds::node(
        &context,
        &setup.identity,
        node_options(&setup, &gate, &controls),
    )?;
    let fqn = setup.identity.fully_qualified_name();
    let mut logger = NodeLogger::new(&fqn, &setup.ros_args);
    if output_enabled(&setup.ros_args, LogOutput::Rosout) {
        logger = logger.with_rosout(node.logging_handle());
    }
    let logger = Arc::new(logger);
    let node: param_services::SharedNode = Rc::new(RefCell::new(node));
    param_services::serve(&node, &fqn, &logger)?;
    services::serve_all(&mut node.borrow_mut(), &setup.services, &controls, &logger)?;
    let autostart = setup.params.lifecycle.autostart;
    let names = setup.lifecycle.clone();
    let (domain_id, loopback_only) = (setup.domain_id, setup.loopback_only);
    let managed = Rc::new(RefCell::new(Managed::new(
        context,
        Rc::clone(&node),
        setup,
        gate,
        controls,
        Arc::clone(&logger),
        &names,
    )?));
    managed::serve(&node, &managed, &names, &logger)?;
    let spinner = node
        .borrow_mut()
        .spinner()
        .map_err(|e| NodeError::dds("spinner", e))?;
    let spin_logger = Arc::clone(&logger);
    tokio::task::spawn_local(async move {
        if let Err(e) = spinner.spin().await {
            spin_logger.warn(&format!("discovery spinner stopped: {e:?}"));
        }
    });
    logger.info(&format!(
        "started: node {fqn}, domain {domain_id}, {}",
        if loopback_only {
            "loopback only"
        } else {
            "all interfaces"
        },
    ));
    if autostart {
        managed.borrow_mut().autostart()?;
    } else {
        logger.info(&format!(
            "unconfigured (lifecycle.autostart false): waiting for {}",
            names.change_state
        ));
    }
    let signal = wait_for_signal().await;
    logger.info(&format!("{signal}: shutting down"));
    let clean = managed.borrow_mut().stop_for_exit();
    Ok(clean)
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

/// Node options: rosout, every parameter declared (its services are
/// [`param_services`]'), validated by `gate`, accepted changes sent to the worker.
fn node_options(setup: &NodeSetup, gate: &ParamGate, controls: &ControlLink) -> NodeOptions {
    let mut options = NodeOptions::new()
        .enable_rosout(output_enabled(&setup.ros_args, LogOutput::Rosout))
        .start_parameter_services(false);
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
                // Unconfigured: nobody to tell; configure reads the gate.
                let _ = controls.send(Control::Params(Box::new(params)));
            }
            Ok(())
        }))
}

/// The publishers of method.md §3.2 and the optional ones switched on.
pub fn make_publishers(
    context: &Context,
    node: &mut Node,
    topics: &Topics,
) -> Result<Publishers, NodeError> {
    let qos = |t: OutputTopic| output_qos(t);
    let outputs = &topics.outputs;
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
        overlay: topics
            .overlay
            .as_deref()
            .map(|name| dds::publisher(context, node, name, &qos(OutputTopic::DensityMap)))
            .transpose()?,
        belief: topics
            .belief
            .as_deref()
            .map(|name| dds::publisher(context, node, name, &qos(OutputTopic::DensityMap)))
            .transpose()?,
        // Latched, as a map: a late subscriber gets the drawing's mask.
        walls: topics
            .walls
            .as_deref()
            .map(|name| dds::publisher(context, node, name, &TopicQos::latched()))
            .transpose()?,
        // Reliable + transient local, depth 1: map_server's QoS.
        map: topics
            .map
            .as_deref()
            .map(|name| dds::publisher(context, node, name, &TopicQos::latched()))
            .transpose()?,
        markers: topics
            .markers
            .as_deref()
            .map(|name| dds::publisher(context, node, name, &qos(OutputTopic::Hypotheses)))
            .transpose()?,
    })
}

/// What every reader task shares.
#[derive(Clone)]
pub struct Readers {
    /// Where messages go.
    pub queue: Arc<InputQueue<Received>>,
    /// The node clock (stamps arrivals; `/clock` sets it).
    pub clock: NodeClock,
    /// The log.
    pub logger: Arc<NodeLogger>,
    /// Malformed-message reports.
    pub controls: Sender<Control>,
    /// Messages are queued only while set (the node is active).
    pub active: Arc<AtomicBool>,
}

/// Malformed messages logged per topic before only every 100th is.
const MALFORMED_LOGGED: u64 = 10;

impl Readers {
    /// A task that takes `M`s from `sub`, wraps them and queues them in `lane` while active.
    fn spawn<M: RosMessage + 'static>(
        &self,
        sub: Subscription<M>,
        topic: String,
        lane: usize,
        wrap: impl Fn(M) -> Input + 'static,
    ) -> JoinHandle<()> {
        let shared = self.clone();
        tokio::task::spawn_local(async move {
            let mut malformed = 0_u64;
            loop {
                match sub.async_take().await {
                    Ok((msg, _info)) => {
                        if !shared.active.load(Ordering::SeqCst) {
                            continue;
                        }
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
        })
    }
}

/// Subscribes every input of method.md §3.1 the engine reads, with its QoS; the reader tasks.
pub fn subscribe_all(
    context: &Context,
    node: &mut Node,
    params: &Params,
    topics: &Topics,
    readers: &Readers,
) -> Result<Vec<JoinHandle<()>>, NodeError> {
    use fpl_msgs::{
        geometry_msgs::PoseStamped, geometry_msgs::PoseWithCovarianceStamped,
        nav_msgs::OccupancyGrid, rosgraph_msgs::Clock, sensor_msgs::CameraInfo,
        sensor_msgs::CompressedImage, sensor_msgs::Image, sensor_msgs::Imu, tf2_msgs::TFMessage,
    };
    let depth = u32::try_from(params.queue.depth).unwrap_or(u32::MAX);
    let name = |t: InputTopic| topics.inputs.name(t).to_string();
    let qos = |t: InputTopic| input_qos(t, depth);
    let mut handles = Vec::new();
    let mut result = Ok(());
    macro_rules! sub {
        ($ty:ty, $topic:expr, $wrap:expr) => {{
            if result.is_ok() && $topic.is_read(params) {
                let topic_name = name($topic);
                match dds::subscription::<$ty>(context, node, &topic_name, &qos($topic)) {
                    Ok(sub) => handles.push(readers.spawn(sub, topic_name, lane($topic), $wrap)),
                    Err(e) => result = Err(e),
                }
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
    if let Err(e) = result {
        for h in &handles {
            h.abort();
        }
        return Err(e);
    }
    Ok(handles)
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
        assert_eq!(setup.topics.outputs.floorplan_pose, "/global_pose");
        assert_eq!(setup.topics.outputs.alignment, "/robot1/loc/alignment");
        assert_eq!(setup.topics.outputs.hypotheses, "/robot1/loc/hypotheses");
        assert_eq!(
            setup.topics.overlay, None,
            "publish.overlay is off by default"
        );
        assert_eq!(
            setup.services.reinitialize,
            "/robot1/loc/reinitialize_global_localization"
        );
        assert_eq!(
            setup.topics.inputs.name(InputTopic::InitialPose),
            "/initialpose"
        );
        assert_eq!(
            setup.topics.inputs.name(InputTopic::Depth),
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
            NodeSetup::from_args(&args, &none).unwrap().topics.overlay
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
