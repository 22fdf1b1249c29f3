//! The managed (lifecycle) node: what each transition of [`super::lifecycle`] does, and the
//! lifecycle services and `~/transition_event` that drive and report it (REP-2002, as nav2's
//! lifecycle_manager uses them).
//!
//! - configure: the parameters as they are now are validated, the floorplan and models
//!   loaded and the engine built ([`fpl_app::setup::build`]), the publishers and
//!   subscriptions made and the [`Worker`] thread started, idle. A failure leaves the node
//!   unconfigured, the reason logged.
//! - activate: inputs are taken and outputs published (the latched `map` and `~/walls` again).
//! - deactivate: inputs are dropped and nothing is published (map -> odom included); the
//!   engine and its belief stay.
//! - cleanup: the worker, engine, publishers and subscriptions go; parameters may change.
//! - shutdown: cleanup from any state, then finalized (the process waits for SIGINT/SIGTERM).

use super::clock::{NodeClock, wall_clock_ns};
use super::dds;
use super::error::NodeError;
use super::lifecycle::{self, Outcome};
use super::logger::NodeLogger;
use super::param_services::SharedNode;
use super::parameters::ParamGate;
use super::queue::InputQueue;
use super::runner::{NodeSetup, Readers, Topics, lanes, make_publishers, subscribe_all};
use super::services::serve_sync;
use super::worker::{ControlLink, Received, Worker, WorkerFlags};
use fpl_engine::Input;
use fpl_engine::params::names::{NameError, NodeIdentity, RemapKind, RemapRule, resolve_name};
use fpl_msgs::lifecycle_msgs::{State, Transition, TransitionDescription, TransitionEvent};
use fpl_msgs::qos::TopicQos;
use ros2_client::{Context, Message, Publisher};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::Duration;

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    /// The transition asked for, by id or (when the label is not empty) by label.
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    /// Whether the node reached the transition's goal state.
    pub success: bool,
}

/// The request of `lifecycle_msgs/srv/GetState`, `GetAvailableStates` and
/// `GetAvailableTransitions`: empty, so rosidl gives it one placeholder byte on the wire.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct EmptyLifecycleRequest {
    /// Always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetStateResponse {
    /// The state now.
    pub current_state: State,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    /// Every state of the machine.
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` response (also `~/get_transition_graph`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    /// The transitions.
    pub available_transitions: Vec<TransitionDescription>,
}

impl Message for ChangeStateRequest {}
impl Message for ChangeStateResponse {}
impl Message for EmptyLifecycleRequest {}
impl Message for GetStateResponse {}
impl Message for GetAvailableStatesResponse {}
impl Message for GetAvailableTransitionsResponse {}

/// The unresolved name of the transition topic.
pub const TRANSITION_EVENT_TOPIC: &str = "~/transition_event";

/// How long cleanup and shutdown wait for the worker to finish its chunk.
pub const WORKER_GRACE: Duration = Duration::from_millis(1500);

/// The resolved names of the lifecycle services and topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LifecycleNames {
    /// `~/change_state`.
    pub change_state: String,
    /// `~/get_state`.
    pub get_state: String,
    /// `~/get_available_states`.
    pub get_available_states: String,
    /// `~/get_available_transitions`.
    pub get_available_transitions: String,
    /// `~/get_transition_graph`.
    pub get_transition_graph: String,
    /// `~/transition_event`.
    pub transition_event: String,
}

impl LifecycleNames {
    /// The names for `node` after the remap `rules`.
    pub fn resolve(node: &NodeIdentity, rules: &[RemapRule]) -> Result<Self, NameError> {
        let service = |n: &str| resolve_name(n, node, rules, RemapKind::Service);
        Ok(Self {
            change_state: service("~/change_state")?,
            get_state: service("~/get_state")?,
            get_available_states: service("~/get_available_states")?,
            get_available_transitions: service("~/get_available_transitions")?,
            get_transition_graph: service("~/get_transition_graph")?,
            transition_event: resolve_name(TRANSITION_EVENT_TOPIC, node, rules, RemapKind::Topic)?,
        })
    }
}

/// What a configuration made, dropped by cleanup.
struct Running {
    flags: WorkerFlags,
    queue: Arc<InputQueue<Received>>,
    readers: Vec<tokio::task::JoinHandle<()>>,
    done: mpsc::Receiver<()>,
}

impl Running {
    /// Stops the worker and the readers; whether the worker ended within `grace`.
    fn stop(self, grace: Duration) -> bool {
        self.flags.active.store(false, Ordering::SeqCst);
        self.flags.stop.store(true, Ordering::SeqCst);
        self.queue.close_and_clear();
        for reader in &self.readers {
            reader.abort();
        }
        self.done.recv_timeout(grace).is_ok()
    }
}

/// The node's lifecycle: its state and what the current configuration runs.
pub struct Managed {
    context: Context,
    node: SharedNode,
    setup: NodeSetup,
    gate: ParamGate,
    controls: ControlLink,
    logger: Arc<NodeLogger>,
    events: Publisher<TransitionEvent>,
    state: u8,
    running: Option<Running>,
    /// Set when a worker did not stop in time: the process should leave without tearing
    /// the DDS entities down under it.
    busy_worker: bool,
}

impl Managed {
    /// An unconfigured node, publishing its transitions on `names.transition_event`.
    pub fn new(
        context: Context,
        node: SharedNode,
        setup: NodeSetup,
        gate: ParamGate,
        controls: ControlLink,
        logger: Arc<NodeLogger>,
        names: &LifecycleNames,
    ) -> Result<Self, NodeError> {
        let qos = TopicQos {
            depth: 10,
            ..TopicQos::default()
        };
        let events = dds::publisher(
            &context,
            &mut node.borrow_mut(),
            &names.transition_event,
            &qos,
        )?;
        Ok(Self {
            context,
            node,
            setup,
            gate,
            controls,
            logger,
            events,
            state: State::PRIMARY_STATE_UNCONFIGURED,
            running: None,
            busy_worker: false,
        })
    }

    /// The state now.
    pub fn state(&self) -> u8 {
        self.state
    }

    /// Whether a worker was left running at a stop.
    pub fn busy_worker(&self) -> bool {
        self.busy_worker
    }

    /// Takes the edge: publishes the event and enters its goal state.
    fn take(&mut self, edge: &lifecycle::Edge) {
        let event = TransitionEvent {
            timestamp: u64::try_from(wall_clock_ns()).unwrap_or(0),
            transition: Transition {
                id: edge.id,
                label: edge.label.into(),
            },
            start_state: lifecycle::state(edge.start),
            goal_state: lifecycle::state(edge.goal),
        };
        if let Err(e) = self.events.publish(event) {
            self.logger
                .warn(&format!("~/transition_event: publish failed: {e:?}"));
        }
        self.state = edge.goal;
    }

    /// A `~/change_state` request: whether the node reached the transition's goal.
    pub fn change_state(&mut self, asked: &Transition) -> bool {
        self.try_change_state(asked).is_ok()
    }

    /// As [`Managed::change_state`], with the reason of a failure (logged too).
    pub fn try_change_state(&mut self, asked: &Transition) -> Result<(), String> {
        let edge = lifecycle::requested(self.state, asked).inspect_err(|reason| {
            self.logger
                .warn(&format!("~/change_state refused: {reason}"));
        })?;
        self.run(&edge).map_err(|e| {
            let reason = format!(
                "lifecycle: {} failed ({} -> {}): {e}",
                edge.label,
                lifecycle::state(edge.start).label,
                lifecycle::state(self.state).label
            );
            self.logger.error(&reason);
            reason
        })
    }

    /// Takes `edge` (from a primary state), runs its callback and takes the edge its outcome
    /// leads to; a success is logged, a failure returned.
    fn run(&mut self, edge: &lifecycle::Edge) -> Result<(), NodeError> {
        self.take(edge);
        let result = match edge.id {
            Transition::TRANSITION_CONFIGURE => self.on_configure(),
            Transition::TRANSITION_ACTIVATE => self.on_activate(),
            Transition::TRANSITION_DEACTIVATE => self.on_deactivate(),
            // Cleanup, and shutdown from any state.
            _ => {
                self.on_cleanup();
                Ok(())
            }
        };
        let outcome = if result.is_ok() {
            Outcome::Success
        } else {
            Outcome::Failure
        };
        if let Some(done) = lifecycle::outcome(self.state, outcome) {
            self.take(&done);
        }
        if result.is_ok() {
            self.logger.info(&format!(
                "lifecycle: {} ({} -> {})",
                edge.label,
                lifecycle::state(edge.start).label,
                lifecycle::state(self.state).label
            ));
        }
        result
    }

    /// Configure and activate, as a node without a lifecycle manager starts; the error of a
    /// failed configure (the process exits with it).
    pub fn autostart(&mut self) -> Result<(), NodeError> {
        for id in [
            Transition::TRANSITION_CONFIGURE,
            Transition::TRANSITION_ACTIVATE,
        ] {
            let edge = lifecycle::requested(self.state, &transition(id))
                .map_err(|e| NodeError::dds("lifecycle", e))?;
            self.run(&edge)?;
        }
        Ok(())
    }

    /// Loads everything from the parameters as they are now and starts the worker, idle.
    fn on_configure(&mut self) -> Result<(), NodeError> {
        let params = self.gate.current();
        params.validate()?;
        let topics = Topics::resolve(&params, &self.setup.identity, &self.setup.ros_args.remaps)?;
        let fpl_app::Setup {
            mut engine,
            floorplan,
            notes,
        } = fpl_app::setup::build(params.clone())?;
        let clock = NodeClock::new(params.use_sim_time);
        let publishers = make_publishers(&self.context, &mut self.node.borrow_mut(), &topics)?;
        let queue = Arc::new(InputQueue::new(&lanes(params.queue.depth)));
        let (control_tx, control_rx) = mpsc::channel();
        let flags = WorkerFlags::default();
        let readers = Readers {
            queue: Arc::clone(&queue),
            clock: clock.clone(),
            logger: Arc::clone(&self.logger),
            controls: control_tx.clone(),
            active: Arc::clone(&flags.active),
        };
        let handles = subscribe_all(
            &self.context,
            &mut self.node.borrow_mut(),
            &params,
            &topics,
            &readers,
        )?;
        for note in &notes {
            self.logger.info(note);
        }
        if let Some(file) = floorplan {
            for line in engine.feed(Input::FloorplanFile(file), clock.now_ns()) {
                if let fpl_engine::Output::Log { level, message } = line {
                    self.logger.log(level, &message);
                }
            }
        }
        self.logger.info(&format!(
            "configured: floorplan_pose on {}, tf_mode {}{}",
            topics.outputs.floorplan_pose,
            params.tf_mode,
            if engine.floorplan().is_none() {
                ", waiting for a floorplan"
            } else {
                ""
            }
        ));
        if params.tf_mode == fpl_engine::params::TfMode::MapBase {
            self.logger.warn(&format!(
                "tf_mode map_base: publishing map -> {} (REP-105 allows this only for robots without odometry)",
                params.frames.base
            ));
        }
        let worker = Worker::new(
            engine,
            publishers,
            Arc::clone(&queue),
            control_rx,
            Arc::clone(&self.logger),
            clock,
            flags.clone(),
        );
        let (done_tx, done_rx) = mpsc::channel::<()>();
        let spawned = std::thread::Builder::new()
            .name("floorplan_localizer-engine".into())
            .spawn(move || {
                worker.run();
                let _ = done_tx.send(());
            });
        if let Err(e) = spawned {
            for h in &handles {
                h.abort();
            }
            return Err(NodeError::Runtime(e));
        }
        self.controls.connect(Some(control_tx));
        self.gate.set_configured(true);
        self.running = Some(Running {
            flags,
            queue,
            readers: handles,
            done: done_rx,
        });
        Ok(())
    }

    fn on_activate(&mut self) -> Result<(), NodeError> {
        if let Some(r) = &self.running {
            r.flags.active.store(true, Ordering::SeqCst);
        }
        Ok(())
    }

    fn on_deactivate(&mut self) -> Result<(), NodeError> {
        if let Some(r) = &self.running {
            r.flags.active.store(false, Ordering::SeqCst);
            r.queue.clear();
        }
        Ok(())
    }

    /// Forgets the configuration (the worker is stopped first).
    fn on_cleanup(&mut self) {
        if let Some(running) = self.running.take() {
            self.controls.connect(None);
            if !running.stop(WORKER_GRACE) {
                self.logger
                    .warn("the engine is still busy with a chunk: left to finish on its own");
                self.busy_worker = true;
            }
        }
        self.gate.set_configured(false);
    }

    /// At SIGINT / SIGTERM: the worker stops; whether the process may tear DDS down.
    pub fn stop_for_exit(&mut self) -> bool {
        self.on_cleanup();
        !self.busy_worker
    }
}

/// A transition asked for by id.
fn transition(id: u8) -> Transition {
    Transition {
        id,
        label: String::new(),
    }
}

/// The lifecycle services on `node`, answered by `managed`.
pub fn serve(
    node: &SharedNode,
    managed: &Rc<RefCell<Managed>>,
    names: &LifecycleNames,
    logger: &Arc<NodeLogger>,
) -> Result<(), NodeError> {
    let ty = |t| ("lifecycle_msgs", t);
    let mut n = node.borrow_mut();
    let m = Rc::clone(managed);
    serve_sync(
        &mut n,
        &names.change_state,
        ty("ChangeState"),
        logger,
        move |req: ChangeStateRequest| ChangeStateResponse {
            success: m.borrow_mut().change_state(&req.transition),
        },
    )?;
    let m = Rc::clone(managed);
    serve_sync(
        &mut n,
        &names.get_state,
        ty("GetState"),
        logger,
        move |_: EmptyLifecycleRequest| GetStateResponse {
            current_state: lifecycle::state(m.borrow().state()),
        },
    )?;
    serve_sync(
        &mut n,
        &names.get_available_states,
        ty("GetAvailableStates"),
        logger,
        |_: EmptyLifecycleRequest| GetAvailableStatesResponse {
            available_states: lifecycle::all_states(),
        },
    )?;
    let m = Rc::clone(managed);
    serve_sync(
        &mut n,
        &names.get_available_transitions,
        ty("GetAvailableTransitions"),
        logger,
        move |_: EmptyLifecycleRequest| GetAvailableTransitionsResponse {
            available_transitions: lifecycle::available(m.borrow().state()),
        },
    )?;
    serve_sync(
        &mut n,
        &names.get_transition_graph,
        ty("GetAvailableTransitions"),
        logger,
        |_: EmptyLifecycleRequest| GetAvailableTransitionsResponse {
            available_transitions: lifecycle::graph(),
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lifecycle_names_are_under_the_node_and_follow_remaps() {
        let node = NodeIdentity::new("loc", "/robot1").unwrap();
        let names = LifecycleNames::resolve(&node, &[]).unwrap();
        assert_eq!(names.change_state, "/robot1/loc/change_state");
        assert_eq!(
            names.get_transition_graph,
            "/robot1/loc/get_transition_graph"
        );
        assert_eq!(names.transition_event, "/robot1/loc/transition_event");
    }
}
