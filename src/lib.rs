//! floorplan_localizer: localize camera views, robots and photo collections on a floorplan
//! drawing, after "SceneAligner: 3D-Grounded Floorplan Localization in the Wild".
//!
//! - [`core`]: the method, pure and deterministic (no ROS, DDS, async or ONNX).
//! - [`io`]: file formats at the edge (PLY point clouds).
//! - [`messages`]: ROS 2 message types and their one CDR codec.
//! - [`bag`]: rosbag2 reading (MCAP, sqlite3) and MCAP writing.
//! - [`params`]: the node's typed parameters, params files and `--ros-args`.
//! - [`engine`]: the message-driven engine the node and the replayer share.
//! - [`reconstruction`]: reconstruction backends (`depth`: depth images + odometry -> cloud;
//!   `pi3`, `vggt`: photos through a network).
//! - [`matcher`]: density map -> floorplan correspondence backends (`classical`, `learned`,
//!   `ground_truth` test instrument).
//! - [`onnx`]: ONNX Runtime for the learned backends' networks (loaded only when asked for).
//! - [`report`]: the replay report (SPEC 4 metrics as JSON, Markdown and PNG plots).
//! - [`replay`]: `replay BAG`: a bag through the engine into an output bag (SPEC 3.4).
//! - [`node`]: the live ROS 2 node over ros2-client / rustdds (SPEC 3, 5).
//! - [`sim`]: the simulator: seeded buildings, drawings and depth recordings with ground truth.
//! - [`suite`]: named benchmark suites over simulated scenes, and the demo's scene run.
//! - [`named_enum`]: enums whose variants have fixed names (parameters, CLI choices).
#![deny(missing_docs)]

pub mod bag;
pub mod core;
pub mod engine;
pub mod io;
pub mod matcher;
pub mod messages;
pub mod named_enum;
pub mod node;
pub mod onnx;
pub mod params;
pub mod reconstruction;
pub mod replay;
pub mod report;
pub mod sim;
pub mod suite;
