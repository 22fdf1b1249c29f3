//! `lifecycle_msgs`: the managed-node state machine of REP-2002 (`~/transition_event` and the
//! parts of the lifecycle services' requests and responses).

use super::ros_message;
use serde::{Deserialize, Serialize};

/// `lifecycle_msgs/msg/State`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct State {
    /// One of the `PRIMARY_STATE_*` / `TRANSITION_STATE_*` ids.
    pub id: u8,
    /// Its label (`unconfigured`, `configuring`, ...).
    pub label: String,
}
ros_message!(State, "lifecycle_msgs", "State");

impl State {
    /// Not known.
    pub const PRIMARY_STATE_UNKNOWN: u8 = 0;
    /// Created, nothing loaded.
    pub const PRIMARY_STATE_UNCONFIGURED: u8 = 1;
    /// Configured, not publishing.
    pub const PRIMARY_STATE_INACTIVE: u8 = 2;
    /// Running.
    pub const PRIMARY_STATE_ACTIVE: u8 = 3;
    /// Shut down.
    pub const PRIMARY_STATE_FINALIZED: u8 = 4;
    /// Running `on_configure`.
    pub const TRANSITION_STATE_CONFIGURING: u8 = 10;
    /// Running `on_cleanup`.
    pub const TRANSITION_STATE_CLEANINGUP: u8 = 11;
    /// Running `on_shutdown`.
    pub const TRANSITION_STATE_SHUTTINGDOWN: u8 = 12;
    /// Running `on_activate`.
    pub const TRANSITION_STATE_ACTIVATING: u8 = 13;
    /// Running `on_deactivate`.
    pub const TRANSITION_STATE_DEACTIVATING: u8 = 14;
    /// Running `on_error`.
    pub const TRANSITION_STATE_ERRORPROCESSING: u8 = 15;
}

/// `lifecycle_msgs/msg/Transition`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Transition {
    /// One of the `TRANSITION_*` ids.
    pub id: u8,
    /// Its label (`configure`, `activate`, ...).
    pub label: String,
}
ros_message!(Transition, "lifecycle_msgs", "Transition");

impl Transition {
    /// Node created.
    pub const TRANSITION_CREATE: u8 = 0;
    /// unconfigured -> configuring.
    pub const TRANSITION_CONFIGURE: u8 = 1;
    /// inactive -> cleaningup.
    pub const TRANSITION_CLEANUP: u8 = 2;
    /// inactive -> activating.
    pub const TRANSITION_ACTIVATE: u8 = 3;
    /// active -> deactivating.
    pub const TRANSITION_DEACTIVATE: u8 = 4;
    /// unconfigured -> shuttingdown.
    pub const TRANSITION_UNCONFIGURED_SHUTDOWN: u8 = 5;
    /// inactive -> shuttingdown.
    pub const TRANSITION_INACTIVE_SHUTDOWN: u8 = 6;
    /// active -> shuttingdown.
    pub const TRANSITION_ACTIVE_SHUTDOWN: u8 = 7;
    /// finalized -> destroyed.
    pub const TRANSITION_DESTROY: u8 = 8;
    /// configuring -> inactive.
    pub const TRANSITION_ON_CONFIGURE_SUCCESS: u8 = 10;
    /// configuring -> unconfigured.
    pub const TRANSITION_ON_CONFIGURE_FAILURE: u8 = 11;
    /// configuring -> errorprocessing.
    pub const TRANSITION_ON_CONFIGURE_ERROR: u8 = 12;
    /// cleaningup -> unconfigured.
    pub const TRANSITION_ON_CLEANUP_SUCCESS: u8 = 20;
    /// cleaningup -> inactive.
    pub const TRANSITION_ON_CLEANUP_FAILURE: u8 = 21;
    /// cleaningup -> errorprocessing.
    pub const TRANSITION_ON_CLEANUP_ERROR: u8 = 22;
    /// activating -> active.
    pub const TRANSITION_ON_ACTIVATE_SUCCESS: u8 = 30;
    /// activating -> inactive.
    pub const TRANSITION_ON_ACTIVATE_FAILURE: u8 = 31;
    /// activating -> errorprocessing.
    pub const TRANSITION_ON_ACTIVATE_ERROR: u8 = 32;
    /// deactivating -> inactive.
    pub const TRANSITION_ON_DEACTIVATE_SUCCESS: u8 = 40;
    /// deactivating -> active.
    pub const TRANSITION_ON_DEACTIVATE_FAILURE: u8 = 41;
    /// deactivating -> errorprocessing.
    pub const TRANSITION_ON_DEACTIVATE_ERROR: u8 = 42;
    /// shuttingdown -> finalized.
    pub const TRANSITION_ON_SHUTDOWN_SUCCESS: u8 = 50;
    /// shuttingdown -> finalized.
    pub const TRANSITION_ON_SHUTDOWN_FAILURE: u8 = 51;
    /// shuttingdown -> errorprocessing.
    pub const TRANSITION_ON_SHUTDOWN_ERROR: u8 = 52;
    /// errorprocessing -> unconfigured.
    pub const TRANSITION_ON_ERROR_SUCCESS: u8 = 60;
    /// errorprocessing -> finalized.
    pub const TRANSITION_ON_ERROR_FAILURE: u8 = 61;
    /// errorprocessing -> finalized.
    pub const TRANSITION_ON_ERROR_ERROR: u8 = 62;
}

/// `lifecycle_msgs/msg/TransitionDescription`.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionDescription {
    /// The transition.
    pub transition: Transition,
    /// Where it starts.
    pub start_state: State,
    /// Where it goes.
    pub goal_state: State,
}
ros_message!(
    TransitionDescription,
    "lifecycle_msgs",
    "TransitionDescription"
);

/// `lifecycle_msgs/msg/TransitionEvent` (`~/transition_event`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TransitionEvent {
    /// Nanoseconds since the epoch.
    pub timestamp: u64,
    /// The transition taken.
    pub transition: Transition,
    /// The state left.
    pub start_state: State,
    /// The state entered.
    pub goal_state: State,
}
ros_message!(TransitionEvent, "lifecycle_msgs", "TransitionEvent");
