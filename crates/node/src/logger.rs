//! The node's log: every line goes to stderr as rcutils formats it
//! (`[WARN] [<stamp>] [<name>]: message`) and to `/rosout` (rcl_interfaces/Log, through
//! ros2-client's rosout writer), filtered by `--log-level` (rcl's default level is info).
//! `--disable-rosout-logs` / `--disable-stdout-logs` switch the outputs off, as in rcl.

use super::clock::wall_clock_ns;
use crate::ros_args::{LogLevel as RosLogLevel, LogOutput, RosArgs};
use fpl_engine::LogLevel;
use ros2_client::log::LogLevel as RosoutLevel;
use ros2_client::{NodeLoggingHandle, RosoutRaw};

/// Whether a line of `level` passes the `--log-level` threshold `threshold`.
pub fn passes(level: LogLevel, threshold: RosLogLevel) -> bool {
    let rank = |l: RosLogLevel| match l {
        RosLogLevel::Unset | RosLogLevel::Info => 20,
        RosLogLevel::Debug => 10,
        RosLogLevel::Warn => 30,
        RosLogLevel::Error => 40,
        RosLogLevel::Fatal => 50,
    };
    let own = match level {
        LogLevel::Debug => 10,
        LogLevel::Info => 20,
        LogLevel::Warn => 30,
        LogLevel::Error => 40,
    };
    own >= rank(threshold)
}

/// Which outputs are on: the last `--enable/--disable-<output>-logs` wins, on by default.
pub fn output_enabled(args: &RosArgs, output: LogOutput) -> bool {
    args.log_outputs
        .iter()
        .rev()
        .find(|(o, _)| *o == output)
        .is_none_or(|(_, on)| *on)
}

/// The logger of one node; cheap to share behind an `Arc`.
pub struct NodeLogger {
    name: String,
    threshold: RosLogLevel,
    stderr: bool,
    rosout: Option<NodeLoggingHandle>,
}

impl NodeLogger {
    /// A logger named `name` (the node's fully qualified name, rcl writes it without the
    /// leading `/` and with `.` for `/`).
    pub fn new(name: &str, args: &RosArgs) -> Self {
        Self {
            name: name.trim_start_matches('/').replace('/', "."),
            threshold: args.default_log_level().unwrap_or(RosLogLevel::Info),
            stderr: output_enabled(args, LogOutput::Stdout),
            rosout: None,
        }
    }

    /// Also writes to `/rosout` through `handle`.
    pub fn with_rosout(mut self, handle: NodeLoggingHandle) -> Self {
        self.rosout = Some(handle);
        self
    }

    /// Logs one line.
    pub fn log(&self, level: LogLevel, message: &str) {
        if !passes(level, self.threshold) {
            return;
        }
        let now_ns = wall_clock_ns();
        if self.stderr {
            eprintln!(
                "[{level}] [{}.{:09}] [{}]: {message}",
                now_ns.div_euclid(1_000_000_000),
                now_ns.rem_euclid(1_000_000_000),
                self.name
            );
        }
        if let Some(handle) = &self.rosout {
            let rosout_level = match level {
                LogLevel::Debug => RosoutLevel::Debug,
                LogLevel::Info => RosoutLevel::Info,
                LogLevel::Warn => RosoutLevel::Warn,
                LogLevel::Error => RosoutLevel::Error,
            };
            handle.rosout_raw(
                ros2_client::builtin_interfaces::Time::from_nanos(now_ns),
                rosout_level,
                &self.name,
                message,
                file!(),
                "fpl_node",
                line!(),
            );
        }
    }

    /// `info`.
    pub fn info(&self, message: &str) {
        self.log(LogLevel::Info, message);
    }

    /// `warn`.
    pub fn warn(&self, message: &str) {
        self.log(LogLevel::Warn, message);
    }

    /// `error`.
    pub fn error(&self, message: &str) {
        self.log(LogLevel::Error, message);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros_args::parse_command_line;

    #[test]
    fn thresholds_and_outputs_follow_the_ros_args() {
        assert!(passes(LogLevel::Info, RosLogLevel::Unset));
        assert!(!passes(LogLevel::Debug, RosLogLevel::Info));
        assert!(passes(LogLevel::Debug, RosLogLevel::Debug));
        assert!(!passes(LogLevel::Warn, RosLogLevel::Error));
        let cl =
            parse_command_line(&["--ros-args", "--log-level", "warn", "--disable-rosout-logs"])
                .unwrap();
        assert!(!output_enabled(&cl.ros_args, LogOutput::Rosout));
        assert!(output_enabled(&cl.ros_args, LogOutput::Stdout));
        let logger = NodeLogger::new("/robot1/loc", &cl.ros_args);
        assert_eq!(logger.name, "robot1.loc");
        assert_eq!(logger.threshold, RosLogLevel::Warn);
    }
}
