//! Prints every record of a bag as one JSON line, decoded when the type is known:
//! `{"topic", "type", "log_time_ns", "message"}` (`message` is null for unknown types).
//! After the good records, a read error goes to stderr and the exit status is 1.
//!
//! `cargo run --example bag_dump -- BAG` (a rosbag2 directory, .mcap or .db3). With
//! `--topics`, prints the topic list (one JSON line per topic) instead.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // a benchmark or example stops at its first failure

use fpl_io::bag::BagReader;
use fpl_msgs::AnyMessage;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let topics_only = args.iter().any(|a| a == "--topics");
    let Some(path) = args
        .iter()
        .find(|a| !a.starts_with("--"))
        .map(PathBuf::from)
    else {
        eprintln!("usage: bag_dump [--topics] BAG");
        return ExitCode::FAILURE;
    };
    match dump(&path, topics_only) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::FAILURE
        }
    }
}

fn dump(path: &std::path::Path, topics_only: bool) -> Result<(), Box<dyn std::error::Error>> {
    let reader = BagReader::open(path)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    if topics_only {
        for topic in reader.topics() {
            let line = serde_json::json!({
                "name": topic.name,
                "type": topic.type_name,
                "serialization_format": topic.serialization_format,
                "offered_qos_profiles": topic.offered_qos_profiles,
                "message_count": topic.message_count,
            });
            writeln!(out, "{line}")?;
        }
        return Ok(());
    }
    for record in reader {
        let record = match record {
            Ok(record) => record,
            Err(err) => {
                out.flush()?;
                return Err(err.into());
            }
        };
        let message = AnyMessage::decode(&record.type_name, &record.data)
            .map_err(|err| format!("{} at {} ns: {err}", record.topic, record.log_time_ns))?;
        let line = serde_json::json!({
            "topic": record.topic,
            "type": record.type_name,
            "log_time_ns": record.log_time_ns,
            "message": message,
        });
        writeln!(out, "{line}")?;
    }
    out.flush()?;
    Ok(())
}
