//! The node's time: with `use_sim_time` the latest `/clock`
//! (rosgraph_msgs/Clock through our own subscription: ros2-client's built-in one listens with
//! the wrong type, method.md §5), else the system clock. The time is only the *receive* time the
//! engine uses for waiting and latency; published stamps come from sensor stamps.
//! [`JumpDetector`] notices time running back by more than [`JUMP_BACK_THRESHOLD_NS`] (a bag
//! played in a loop) so the node can reset the chunker and the TF buffer.

use std::sync::Arc;
use std::sync::atomic::{AtomicI64, Ordering};

/// A clock that goes back by more than this (1 s) is a jump, not jitter.
pub const JUMP_BACK_THRESHOLD_NS: i64 = 1_000_000_000;

/// The system clock in nanoseconds since the Unix epoch (0 if the clock is before it).
pub fn wall_clock_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
        .unwrap_or(0)
}

/// The node's clock, shared by the DDS readers (which stamp receipts) and the worker.
#[derive(Debug, Clone)]
pub struct NodeClock {
    use_sim_time: bool,
    sim_ns: Arc<AtomicI64>,
}

impl NodeClock {
    /// A clock on sim time (`/clock`) or on the system clock.
    pub fn new(use_sim_time: bool) -> Self {
        Self {
            use_sim_time,
            sim_ns: Arc::new(AtomicI64::new(0)),
        }
    }

    /// Whether the clock follows `/clock`.
    pub fn use_sim_time(&self) -> bool {
        self.use_sim_time
    }

    /// Records a `/clock` message.
    pub fn set_sim_ns(&self, ns: i64) {
        self.sim_ns.store(ns, Ordering::SeqCst);
    }

    /// Now: the latest `/clock` (0 before the first), or the system clock.
    pub fn now_ns(&self) -> i64 {
        if self.use_sim_time {
            self.sim_ns.load(Ordering::SeqCst)
        } else {
            wall_clock_ns()
        }
    }
}

/// What one clock reading means.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClockEvent {
    /// The first reading, forward, or back by less than the threshold.
    Normal,
    /// Back by more than [`JUMP_BACK_THRESHOLD_NS`].
    JumpedBack {
        /// The newest time before the jump.
        from_ns: i64,
        /// The time after it.
        to_ns: i64,
    },
}

/// Detects backward jumps of a clock.
#[derive(Debug, Clone, Default)]
pub struct JumpDetector {
    newest_ns: Option<i64>,
}

impl JumpDetector {
    /// Classifies a reading and remembers it (after a jump, the new time is the reference).
    pub fn observe(&mut self, ns: i64) -> ClockEvent {
        let event = match self.newest_ns {
            Some(newest) if newest.saturating_sub(ns) > JUMP_BACK_THRESHOLD_NS => {
                ClockEvent::JumpedBack {
                    from_ns: newest,
                    to_ns: ns,
                }
            }
            _ => ClockEvent::Normal,
        };
        self.newest_ns = Some(match (event, self.newest_ns) {
            (ClockEvent::Normal, Some(newest)) => newest.max(ns),
            _ => ns,
        });
        event
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: i64 = 1_000_000_000;

    #[test]
    fn jitter_is_not_a_jump_a_loop_is() {
        let mut d = JumpDetector::default();
        assert_eq!(d.observe(100 * S), ClockEvent::Normal);
        assert_eq!(d.observe(101 * S), ClockEvent::Normal);
        assert_eq!(d.observe(101 * S - S / 2), ClockEvent::Normal);
        assert_eq!(d.observe(100 * S + S / 2), ClockEvent::Normal); // exactly 0.5 s back of 101
        assert_eq!(
            d.observe(10 * S),
            ClockEvent::JumpedBack {
                from_ns: 101 * S,
                to_ns: 10 * S
            }
        );
        // After the jump the new time is the reference.
        assert_eq!(d.observe(11 * S), ClockEvent::Normal);
        assert_eq!(
            d.observe(9 * S),
            ClockEvent::JumpedBack {
                from_ns: 11 * S,
                to_ns: 9 * S
            }
        );
    }

    #[test]
    fn sim_clock_reads_clock_messages_wall_clock_does_not() {
        let sim = NodeClock::new(true);
        assert_eq!(sim.now_ns(), 0);
        sim.clone().set_sim_ns(42);
        assert_eq!(sim.now_ns(), 42);
        let wall = NodeClock::new(false);
        wall.set_sim_ns(42);
        assert!(wall.now_ns() > 1_600_000_000 * S);
    }
}
