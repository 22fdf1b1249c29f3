//! `floorplan_localizer [node] [--ros-args ...]`: the live ROS 2 node (method.md §3.4).
//! With no subcommand, or when the first argument is `--ros-args` (what `ros2 run` and
//! `ros2 launch` pass), the whole command line goes to the node unchanged.

use anyhow::Context;

/// Arguments of `node`: everything is ROS arguments.
#[derive(Debug, clap::Args)]
pub struct NodeArgs {
    /// ROS arguments: --ros-args [-r from:=to] [-r __ns:=/ns] [-r __node:=name]
    /// [-p name:=value] [--params-file FILE] [--log-level LEVEL] [--].
    #[arg(
        trailing_var_arg = true,
        allow_hyphen_values = true,
        value_name = "ROS_ARGS"
    )]
    pub ros_args: Vec<String>,
}

/// Whether a command line (without the program name) starts the node without a subcommand.
pub fn is_bare_node_command_line(args: &[String]) -> bool {
    args.first().is_none_or(|first| first == "--ros-args")
}

/// Runs the node until SIGINT / SIGTERM.
pub fn run(args: &NodeArgs) -> anyhow::Result<()> {
    fpl_node::run(&args.ros_args).context("node")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(args: &[&str]) -> Vec<String> {
        args.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn ros_args_and_nothing_start_the_node() {
        assert!(is_bare_node_command_line(&[]));
        assert!(is_bare_node_command_line(&strings(&[
            "--ros-args",
            "-r",
            "__node:=x"
        ])));
        assert!(!is_bare_node_command_line(&strings(&["replay", "bag"])));
        assert!(!is_bare_node_command_line(&strings(&["--help"])));
        assert!(!is_bare_node_command_line(&strings(&[
            "node",
            "--ros-args"
        ])));
    }
}
