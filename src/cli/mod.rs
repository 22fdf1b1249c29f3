//! Command-line interface: one subcommand per job, each in its own module.

mod align;
mod calibration_data;
mod demo;
mod density;
mod encode;
mod fit_sim2;
mod metrics;
mod node;
mod params;
mod replay;
mod simulate;
mod suite;
mod timing;
mod walls;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Localize camera views on a floorplan drawing (SceneAligner method).
#[derive(Debug, Parser)]
#[command(
    name = "floorplan_localizer",
    version,
    about,
    long_about = None,
    after_help = "Start the ROS 2 node: floorplan_localizer [--ros-args ...] (no subcommand), \
                  or floorplan_localizer node --ros-args ... Every parameter with its default and \
                  range: floorplan_localizer params"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Align a point cloud to a floorplan (classical or learned matcher): density, pose, overlay.
    Align(align::AlignArgs),
    /// Project a point cloud to the top-down density map of SceneAligner (method.md §1.3).
    Density(density::DensityArgs),
    /// Run the learned matcher's ONNX encoder on one image and write its patch tokens (.npy).
    Encode(encode::EncodeArgs),
    /// Estimate a Sim(2) from 2D correspondences with RANSAC (method.md §1.6).
    FitSim2(fit_sim2::FitSim2Args),
    /// Compute the evaluation metrics of method.md §4 from per-view poses.
    Metrics(metrics::MetricsArgs),
    /// Replay a rosbag2 through the engine and write what the node would publish (method.md §3.4).
    Replay(replay::ReplayArgs),
    /// Run the live ROS 2 node (also the default with no subcommand or with --ros-args).
    Node(node::NodeArgs),
    /// List every parameter of the node: type, default, range and what it does.
    Params(params::ParamsArgs),
    /// Write a synthetic rosbag2 with ground truth from a seeded building.
    Simulate(simulate::SimulateArgs),
    /// Simulate a building, replay it with the default pipeline and write the results.
    Demo(demo::DemoArgs),
    /// Generate, replay and score a named benchmark suite into one table.
    Suite(suite::SuiteArgs),
    /// Write per-candidate calibration data (score and truth) of simulated split scenes.
    CalibrationData(calibration_data::CalibrationDataArgs),
    /// Write the wall mask the localizer reads from a drawing, and an overlay on the drawing.
    Walls(walls::WallsArgs),
}

/// Parses the arguments, runs the subcommand and turns an error into one line on stderr.
pub fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let command = if node::is_bare_node_command_line(&args) {
        Command::Node(node::NodeArgs { ros_args: args })
    } else {
        match Cli::parse().command {
            Some(command) => command,
            None => Command::Node(node::NodeArgs {
                ros_args: Vec::new(),
            }),
        }
    };
    let result = match &command {
        Command::Node(args) => node::run(args),
        Command::Align(args) => align::run(args),
        Command::Density(args) => density::run(args),
        Command::Encode(args) => encode::run(args),
        Command::FitSim2(args) => fit_sim2::run(args),
        Command::Metrics(args) => metrics::run(args),
        Command::Replay(args) => replay::run(args),
        Command::Params(args) => params::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Suite(args) => suite::run(args),
        Command::CalibrationData(args) => calibration_data::run(args),
        Command::Walls(args) => walls::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
