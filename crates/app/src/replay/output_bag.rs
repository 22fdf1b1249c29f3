//! Writes the engine's publications to a rosbag2 (MCAP) the way a recorder would see them:
//! each on its method.md §3.2 topic, created on first use with its publisher QoS, at the log time
//! of the input that produced it. Log lines are not messages of method.md §3.2 and are not written.

use fpl_engine::{Output, OutputTopic, OutputTopics};
use fpl_io::bag::metadata::BagInfo;
use fpl_io::bag::{BagError, BagWriter, TopicId, WriterOptions};
use fpl_msgs::RosMessage;
use std::collections::HashMap;
use std::path::Path;

/// The output bag.
pub struct OutputBag {
    writer: BagWriter,
    topics: OutputTopics,
    ids: HashMap<OutputTopic, TopicId>,
    written: u64,
}

impl OutputBag {
    /// Creates the bag directory `dir` (must not exist or be empty).
    pub fn create(dir: &Path, topics: OutputTopics) -> Result<Self, BagError> {
        Ok(Self {
            writer: BagWriter::create(dir, WriterOptions::default())?,
            topics,
            ids: HashMap::new(),
            written: 0,
        })
    }

    /// Messages written.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Writes a publication at `log_time_ns`; a log line is ignored.
    pub fn write(&mut self, output: &Output, log_time_ns: i64) -> Result<(), BagError> {
        match output {
            Output::Alignment(m) => self.write_typed(OutputTopic::Alignment, log_time_ns, m),
            Output::FloorplanPose(m) => {
                self.write_typed(OutputTopic::FloorplanPose, log_time_ns, m)
            }
            Output::DensityMap(m) => self.write_typed(OutputTopic::DensityMap, log_time_ns, m),
            Output::Tf(m) => self.write_typed(OutputTopic::Tf, log_time_ns, m),
            Output::Diagnostics(m) => self.write_typed(OutputTopic::Diagnostics, log_time_ns, m),
            Output::Hypotheses(m, _) => self.write_typed(OutputTopic::Hypotheses, log_time_ns, m),
            Output::Log { .. } => Ok(()),
        }
    }

    fn write_typed<M: RosMessage>(
        &mut self,
        topic: OutputTopic,
        log_time_ns: i64,
        msg: &M,
    ) -> Result<(), BagError> {
        let id = match self.ids.get(&topic) {
            Some(id) => *id,
            None => {
                let id = self
                    .writer
                    .add_topic::<M>(self.topics.name(topic), topic.qos())?;
                self.ids.insert(topic, id);
                id
            }
        };
        self.writer.write(id, log_time_ns.max(0), msg)?;
        self.written += 1;
        Ok(())
    }

    /// Closes the bag (MCAP summary, metadata.yaml).
    pub fn finish(self) -> Result<BagInfo, BagError> {
        self.writer.finish()
    }
}
