//! The live ROS 2 node (method.md §3, 5): ros2-client / rustdds I/O around the same
//! [`fpl_engine::Engine`] that `replay` drives.
//!
//! - [`runner`]: command line -> parameters, DDS entities, tasks, worker, shutdown;
//! - [`dds`]: one participant and Context per node, loopback-only when asked, topics;
//! - [`qos`]: the QoS of every subscription and publication;
//! - [`queue`]: the bounded, drop-oldest queue between the DDS readers and the engine;
//! - [`worker`]: the engine thread: publications, TF republish, diagnostics, updates;
//! - [`clock`]: sim time from `/clock` and backward-jump detection;
//! - [`tf_republish`]: map -> odom (or map -> base) future-dated and republished;
//! - [`services`]: `~/reinitialize_global_localization` (std_srvs/srv/Empty);
//! - [`lifecycle`], [`managed`]: the managed-node state machine (REP-2002) and what each
//!   transition does, `~/change_state` and the other lifecycle services, `~/transition_event`;
//! - [`parameters`], [`param_services`]: `ros2 param` get / set / list / describe, with each
//!   parameter's doc line, range and read-only flag;
//! - [`map`]: `map`, the drawing as nav_msgs/OccupancyGrid;
//! - [`markers`]: `~/hypotheses_markers`, the belief's places for RViz;
//! - [`logger`]: stderr and `/rosout`, filtered by `--log-level`;
//! - [`overlay`]: `~/overlay` (`publish.overlay`), the aligned chunk drawn on the floorplan.
#![deny(missing_docs)]

pub mod clock;
pub mod dds;
pub mod error;
pub mod lifecycle;
pub mod logger;
pub mod managed;
pub mod map;
pub mod markers;
pub mod overlay;
pub mod param_services;
pub mod parameters;
pub mod qos;
pub mod queue;
pub mod ros_args;
pub mod runner;
pub mod services;
pub mod tf_republish;
pub mod worker;

pub use error::NodeError;
pub use runner::{NodeSetup, run};
