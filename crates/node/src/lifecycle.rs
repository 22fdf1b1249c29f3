//! The managed-node state machine of REP-2002, as rcl_lifecycle's default machine defines
//! it: the primary states (unconfigured, inactive, active, finalized), the transition states
//! between them, and every transition with its id and label. [`super::managed`] runs the
//! node's work for each transition; this module only says which transition goes where.

use fpl_msgs::lifecycle_msgs::{State, Transition, TransitionDescription};

/// Every state with its label, primary states first (the order `~/get_available_states`
/// answers in; rcl lists `unknown` too).
pub const STATES: &[(u8, &str)] = &[
    (State::PRIMARY_STATE_UNKNOWN, "unknown"),
    (State::PRIMARY_STATE_UNCONFIGURED, "unconfigured"),
    (State::PRIMARY_STATE_INACTIVE, "inactive"),
    (State::PRIMARY_STATE_ACTIVE, "active"),
    (State::PRIMARY_STATE_FINALIZED, "finalized"),
    (State::TRANSITION_STATE_CONFIGURING, "configuring"),
    (State::TRANSITION_STATE_CLEANINGUP, "cleaningup"),
    (State::TRANSITION_STATE_SHUTTINGDOWN, "shuttingdown"),
    (State::TRANSITION_STATE_ACTIVATING, "activating"),
    (State::TRANSITION_STATE_DEACTIVATING, "deactivating"),
    (State::TRANSITION_STATE_ERRORPROCESSING, "errorprocessing"),
];

/// One edge of the machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Edge {
    /// The transition's id (`lifecycle_msgs/msg/Transition`).
    pub id: u8,
    /// Its label.
    pub label: &'static str,
    /// The state it leaves.
    pub start: u8,
    /// The state it enters.
    pub goal: u8,
}

const fn edge(id: u8, label: &'static str, start: u8, goal: u8) -> Edge {
    Edge {
        id,
        label,
        start,
        goal,
    }
}

const SUCCESS: &str = "transition_success";
const FAILURE: &str = "transition_failure";
const ERROR: &str = "transition_error";

use State as S;
use Transition as T;

/// Every transition: the ones a client asks for (from primary states) and the ones the
/// node takes when a callback returns (from transition states).
pub const GRAPH: &[Edge] = &[
    edge(
        T::TRANSITION_CONFIGURE,
        "configure",
        S::PRIMARY_STATE_UNCONFIGURED,
        S::TRANSITION_STATE_CONFIGURING,
    ),
    edge(
        T::TRANSITION_ON_CONFIGURE_SUCCESS,
        SUCCESS,
        S::TRANSITION_STATE_CONFIGURING,
        S::PRIMARY_STATE_INACTIVE,
    ),
    edge(
        T::TRANSITION_ON_CONFIGURE_FAILURE,
        FAILURE,
        S::TRANSITION_STATE_CONFIGURING,
        S::PRIMARY_STATE_UNCONFIGURED,
    ),
    edge(
        T::TRANSITION_ON_CONFIGURE_ERROR,
        ERROR,
        S::TRANSITION_STATE_CONFIGURING,
        S::TRANSITION_STATE_ERRORPROCESSING,
    ),
    edge(
        T::TRANSITION_CLEANUP,
        "cleanup",
        S::PRIMARY_STATE_INACTIVE,
        S::TRANSITION_STATE_CLEANINGUP,
    ),
    edge(
        T::TRANSITION_ON_CLEANUP_SUCCESS,
        SUCCESS,
        S::TRANSITION_STATE_CLEANINGUP,
        S::PRIMARY_STATE_UNCONFIGURED,
    ),
    edge(
        T::TRANSITION_ON_CLEANUP_FAILURE,
        FAILURE,
        S::TRANSITION_STATE_CLEANINGUP,
        S::PRIMARY_STATE_INACTIVE,
    ),
    edge(
        T::TRANSITION_ON_CLEANUP_ERROR,
        ERROR,
        S::TRANSITION_STATE_CLEANINGUP,
        S::TRANSITION_STATE_ERRORPROCESSING,
    ),
    edge(
        T::TRANSITION_ACTIVATE,
        "activate",
        S::PRIMARY_STATE_INACTIVE,
        S::TRANSITION_STATE_ACTIVATING,
    ),
    edge(
        T::TRANSITION_ON_ACTIVATE_SUCCESS,
        SUCCESS,
        S::TRANSITION_STATE_ACTIVATING,
        S::PRIMARY_STATE_ACTIVE,
    ),
    edge(
        T::TRANSITION_ON_ACTIVATE_FAILURE,
        FAILURE,
        S::TRANSITION_STATE_ACTIVATING,
        S::PRIMARY_STATE_INACTIVE,
    ),
    edge(
        T::TRANSITION_ON_ACTIVATE_ERROR,
        ERROR,
        S::TRANSITION_STATE_ACTIVATING,
        S::TRANSITION_STATE_ERRORPROCESSING,
    ),
    edge(
        T::TRANSITION_DEACTIVATE,
        "deactivate",
        S::PRIMARY_STATE_ACTIVE,
        S::TRANSITION_STATE_DEACTIVATING,
    ),
    edge(
        T::TRANSITION_ON_DEACTIVATE_SUCCESS,
        SUCCESS,
        S::TRANSITION_STATE_DEACTIVATING,
        S::PRIMARY_STATE_INACTIVE,
    ),
    edge(
        T::TRANSITION_ON_DEACTIVATE_FAILURE,
        FAILURE,
        S::TRANSITION_STATE_DEACTIVATING,
        S::PRIMARY_STATE_ACTIVE,
    ),
    edge(
        T::TRANSITION_ON_DEACTIVATE_ERROR,
        ERROR,
        S::TRANSITION_STATE_DEACTIVATING,
        S::TRANSITION_STATE_ERRORPROCESSING,
    ),
    edge(
        T::TRANSITION_UNCONFIGURED_SHUTDOWN,
        "shutdown",
        S::PRIMARY_STATE_UNCONFIGURED,
        S::TRANSITION_STATE_SHUTTINGDOWN,
    ),
    edge(
        T::TRANSITION_INACTIVE_SHUTDOWN,
        "shutdown",
        S::PRIMARY_STATE_INACTIVE,
        S::TRANSITION_STATE_SHUTTINGDOWN,
    ),
    edge(
        T::TRANSITION_ACTIVE_SHUTDOWN,
        "shutdown",
        S::PRIMARY_STATE_ACTIVE,
        S::TRANSITION_STATE_SHUTTINGDOWN,
    ),
    edge(
        T::TRANSITION_ON_SHUTDOWN_SUCCESS,
        SUCCESS,
        S::TRANSITION_STATE_SHUTTINGDOWN,
        S::PRIMARY_STATE_FINALIZED,
    ),
    edge(
        T::TRANSITION_ON_SHUTDOWN_FAILURE,
        FAILURE,
        S::TRANSITION_STATE_SHUTTINGDOWN,
        S::PRIMARY_STATE_FINALIZED,
    ),
    edge(
        T::TRANSITION_ON_SHUTDOWN_ERROR,
        ERROR,
        S::TRANSITION_STATE_SHUTTINGDOWN,
        S::TRANSITION_STATE_ERRORPROCESSING,
    ),
    edge(
        T::TRANSITION_ON_ERROR_SUCCESS,
        SUCCESS,
        S::TRANSITION_STATE_ERRORPROCESSING,
        S::PRIMARY_STATE_UNCONFIGURED,
    ),
    edge(
        T::TRANSITION_ON_ERROR_FAILURE,
        FAILURE,
        S::TRANSITION_STATE_ERRORPROCESSING,
        S::PRIMARY_STATE_FINALIZED,
    ),
    edge(
        T::TRANSITION_ON_ERROR_ERROR,
        ERROR,
        S::TRANSITION_STATE_ERRORPROCESSING,
        S::PRIMARY_STATE_FINALIZED,
    ),
];

/// The state `id` as a message (label `unknown` for an id the machine does not have).
pub fn state(id: u8) -> State {
    let label = STATES
        .iter()
        .find(|(s, _)| *s == id)
        .map_or("unknown", |(_, l)| l);
    State {
        id,
        label: label.into(),
    }
}

/// Every state, as `~/get_available_states` lists them.
pub fn all_states() -> Vec<State> {
    STATES.iter().map(|&(id, _)| state(id)).collect()
}

/// An edge as a message.
pub fn describe(edge: &Edge) -> TransitionDescription {
    TransitionDescription {
        transition: Transition {
            id: edge.id,
            label: edge.label.into(),
        },
        start_state: state(edge.start),
        goal_state: state(edge.goal),
    }
}

/// The transitions that leave `current` (`~/get_available_transitions`).
pub fn available(current: u8) -> Vec<TransitionDescription> {
    GRAPH
        .iter()
        .filter(|e| e.start == current)
        .map(describe)
        .collect()
}

/// The whole graph (`~/get_transition_graph`).
pub fn graph() -> Vec<TransitionDescription> {
    GRAPH.iter().map(describe).collect()
}

/// The edge a `~/change_state` request asks for from `current`: by label when the label is
/// not empty (as rclcpp does), else by id; only the transitions a client may trigger (those
/// leaving a primary state).
pub fn requested(current: u8, asked: &Transition) -> Result<Edge, String> {
    let from_primary = |e: &&Edge| e.start == current && e.id < 10;
    let found = if asked.label.is_empty() {
        GRAPH.iter().filter(from_primary).find(|e| e.id == asked.id)
    } else {
        GRAPH
            .iter()
            .filter(from_primary)
            .find(|e| e.label == asked.label)
    };
    found.copied().ok_or_else(|| {
        let asked = if asked.label.is_empty() {
            format!("transition id {}", asked.id)
        } else {
            format!("transition `{}`", asked.label)
        };
        let options: Vec<String> = GRAPH
            .iter()
            .filter(from_primary)
            .map(|e| format!("{} ({})", e.label, e.id))
            .collect();
        format!(
            "{asked} is not available in state {}; available: {}",
            state(current).label,
            if options.is_empty() {
                "none".to_string()
            } else {
                options.join(", ")
            }
        )
    })
}

/// The edge a callback's outcome takes from the transition state `current`: 10 + the
/// primary transition's step for success, +1 failure, +2 error (rcl's numbering).
pub fn outcome(current: u8, result: Outcome) -> Option<Edge> {
    let offset = match result {
        Outcome::Success => 0,
        Outcome::Failure => 1,
        Outcome::Error => 2,
    };
    GRAPH
        .iter()
        .filter(|e| e.start == current && e.id >= 10)
        .find(|e| e.id % 10 == offset)
        .copied()
}

/// What a transition's callback returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Done: go to the goal state.
    Success,
    /// Refused: go back where it started.
    Failure,
    /// Broke: process the error.
    Error,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ask(id: u8, label: &str) -> Transition {
        Transition {
            id,
            label: label.into(),
        }
    }

    #[test]
    fn a_nav2_bringup_and_shutdown_walk_the_graph() {
        let mut s = S::PRIMARY_STATE_UNCONFIGURED;
        for (id, via, then) in [
            (
                T::TRANSITION_CONFIGURE,
                S::TRANSITION_STATE_CONFIGURING,
                S::PRIMARY_STATE_INACTIVE,
            ),
            (
                T::TRANSITION_ACTIVATE,
                S::TRANSITION_STATE_ACTIVATING,
                S::PRIMARY_STATE_ACTIVE,
            ),
            (
                T::TRANSITION_DEACTIVATE,
                S::TRANSITION_STATE_DEACTIVATING,
                S::PRIMARY_STATE_INACTIVE,
            ),
            (
                T::TRANSITION_CLEANUP,
                S::TRANSITION_STATE_CLEANINGUP,
                S::PRIMARY_STATE_UNCONFIGURED,
            ),
            (
                T::TRANSITION_UNCONFIGURED_SHUTDOWN,
                S::TRANSITION_STATE_SHUTTINGDOWN,
                S::PRIMARY_STATE_FINALIZED,
            ),
        ] {
            let e = requested(s, &ask(id, "")).unwrap();
            assert_eq!(e.goal, via);
            let done = outcome(e.goal, Outcome::Success).unwrap();
            assert_eq!(done.goal, then);
            s = done.goal;
        }
        assert!(available(s).is_empty());
        assert!(requested(s, &ask(T::TRANSITION_CONFIGURE, "")).is_err());
    }

    #[test]
    fn labels_win_over_ids_and_bad_requests_say_what_is_available() {
        let s = S::PRIMARY_STATE_ACTIVE;
        assert_eq!(requested(s, &ask(0, "shutdown")).unwrap().id, 7);
        assert_eq!(requested(s, &ask(1, "deactivate")).unwrap().id, 4);
        let err = requested(s, &ask(T::TRANSITION_CONFIGURE, "")).unwrap_err();
        assert!(err.contains("state active"), "{err}");
        assert!(
            err.contains("deactivate (4)") && err.contains("shutdown (7)"),
            "{err}"
        );
        // The callbacks' own transitions cannot be asked for.
        assert!(
            requested(
                S::TRANSITION_STATE_CONFIGURING,
                &ask(T::TRANSITION_ON_CONFIGURE_SUCCESS, "")
            )
            .is_err()
        );
    }

    #[test]
    fn failures_go_back_and_errors_are_processed() {
        let c = S::TRANSITION_STATE_CONFIGURING;
        assert_eq!(
            outcome(c, Outcome::Failure).unwrap().goal,
            S::PRIMARY_STATE_UNCONFIGURED
        );
        assert_eq!(
            outcome(c, Outcome::Error).unwrap().goal,
            S::TRANSITION_STATE_ERRORPROCESSING
        );
        let e = S::TRANSITION_STATE_ERRORPROCESSING;
        assert_eq!(
            outcome(e, Outcome::Success).unwrap().goal,
            S::PRIMARY_STATE_UNCONFIGURED
        );
        assert_eq!(outcome(S::PRIMARY_STATE_ACTIVE, Outcome::Success), None);
        assert_eq!(all_states().len(), 11);
        assert_eq!(graph().len(), 25);
        assert_eq!(available(S::PRIMARY_STATE_INACTIVE).len(), 3);
        assert_eq!(state(99).label, "unknown");
        assert_eq!(state(0).label, "unknown");
    }
}
