//! The bounded queue between the DDS readers and the engine worker ("slow alignment
//! never grows memory"). One lane per input stream, each keeping at most its capacity; a push
//! onto a full lane drops that lane's oldest item and counts it. Items leave in arrival order
//! across lanes (a sequence number), so the engine sees what a replay of the same arrivals
//! would. A lane per stream means a burst of depth images never pushes out the floorplan or
//! a transform.

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One item with its arrival order.
#[derive(Debug)]
struct Entry<T> {
    seq: u64,
    item: T,
}

/// One input stream.
#[derive(Debug)]
struct Lane<T> {
    name: String,
    capacity: usize,
    items: VecDeque<Entry<T>>,
    dropped: u64,
}

#[derive(Debug)]
struct State<T> {
    lanes: Vec<Lane<T>>,
    next_seq: u64,
    closed: bool,
}

/// Drops per lane, as diagnostics report them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaneDrops {
    /// The lane (the topic's kind).
    pub name: String,
    /// Items dropped because the lane was full.
    pub dropped: u64,
    /// Items waiting now.
    pub queued: usize,
}

/// What [`InputQueue::pop_until`] returns.
#[derive(Debug, PartialEq)]
pub enum Pop<T> {
    /// The oldest item.
    Item(T),
    /// Nothing arrived before the deadline.
    Timeout,
    /// The queue is closed and empty.
    Closed,
}

/// A multi-lane, drop-oldest, blocking queue.
#[derive(Debug)]
pub struct InputQueue<T> {
    state: Mutex<State<T>>,
    ready: Condvar,
}

impl<T> InputQueue<T> {
    /// A queue with one lane per `(name, capacity)`; a capacity of 0 counts as 1.
    pub fn new(lanes: &[(&str, usize)]) -> Self {
        let lanes = lanes
            .iter()
            .map(|(name, capacity)| Lane {
                name: (*name).to_string(),
                capacity: (*capacity).max(1),
                items: VecDeque::new(),
                dropped: 0,
            })
            .collect();
        Self {
            state: Mutex::new(State {
                lanes,
                next_seq: 0,
                closed: false,
            }),
            ready: Condvar::new(),
        }
    }

    /// The state, even if another thread panicked while holding it.
    fn lock(&self) -> MutexGuard<'_, State<T>> {
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Adds `item` to lane `lane`; returns whether an old item was dropped for it. Pushing
    /// to an unknown lane or a closed queue drops the item.
    pub fn push(&self, lane: usize, item: T) -> bool {
        let mut state = self.lock();
        if state.closed {
            return false;
        }
        let seq = state.next_seq;
        state.next_seq += 1;
        let Some(l) = state.lanes.get_mut(lane) else {
            return false;
        };
        let mut dropped = false;
        while l.items.len() >= l.capacity {
            l.items.pop_front();
            l.dropped += 1;
            dropped = true;
        }
        l.items.push_back(Entry { seq, item });
        drop(state);
        self.ready.notify_one();
        dropped
    }

    /// Takes the oldest item (by arrival) of all lanes without waiting.
    fn take(state: &mut State<T>) -> Option<T> {
        let lane = state
            .lanes
            .iter()
            .enumerate()
            .filter_map(|(i, l)| l.items.front().map(|e| (e.seq, i)))
            .min()
            .map(|(_, i)| i)?;
        state
            .lanes
            .get_mut(lane)
            .and_then(|l| l.items.pop_front())
            .map(|e| e.item)
    }

    /// The oldest item, waiting until `deadline` at most.
    pub fn pop_until(&self, deadline: Instant) -> Pop<T> {
        let mut state = self.lock();
        loop {
            if let Some(item) = Self::take(&mut state) {
                return Pop::Item(item);
            }
            if state.closed {
                return Pop::Closed;
            }
            let now = Instant::now();
            if now >= deadline {
                return Pop::Timeout;
            }
            let wait = deadline
                .saturating_duration_since(now)
                .min(Duration::from_secs(1));
            state = match self.ready.wait_timeout(state, wait) {
                Ok((guard, _)) => guard,
                Err(e) => e.into_inner().0,
            };
        }
    }

    /// Refuses further pushes and wakes the consumer; queued items are still delivered
    /// unless [`InputQueue::close_and_clear`] is used.
    pub fn close(&self) {
        self.lock().closed = true;
        self.ready.notify_all();
    }

    /// Forgets what is queued and stays open (a deactivated node drops its backlog).
    pub fn clear(&self) {
        let mut state = self.lock();
        for lane in &mut state.lanes {
            lane.items.clear();
        }
    }

    /// Closes and forgets what is queued (shutdown: the node stops promptly).
    pub fn close_and_clear(&self) {
        let mut state = self.lock();
        state.closed = true;
        for lane in &mut state.lanes {
            lane.items.clear();
        }
        drop(state);
        self.ready.notify_all();
    }

    /// Drops and queue lengths per lane.
    pub fn drops(&self) -> Vec<LaneDrops> {
        self.lock()
            .lanes
            .iter()
            .map(|l| LaneDrops {
                name: l.name.clone(),
                dropped: l.dropped,
                queued: l.items.len(),
            })
            .collect()
    }

    /// Total items dropped.
    pub fn total_dropped(&self) -> u64 {
        self.lock().lanes.iter().map(|l| l.dropped).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    fn soon() -> Instant {
        Instant::now() + Duration::from_millis(20)
    }

    #[test]
    fn full_lane_drops_its_oldest_and_counts() {
        let q = InputQueue::new(&[("depth", 2), ("tf", 10)]);
        assert!(!q.push(0, 1));
        assert!(!q.push(1, 100));
        assert!(!q.push(0, 2));
        assert!(q.push(0, 3)); // drops 1
        assert_eq!(q.total_dropped(), 1);
        let drops = q.drops();
        assert_eq!(drops[0].dropped, 1);
        assert_eq!(drops[0].queued, 2);
        assert_eq!(drops[1].dropped, 0);
        // Arrival order across lanes: 100 (tf) came before 2 and 3.
        assert_eq!(q.pop_until(soon()), Pop::Item(100));
        assert_eq!(q.pop_until(soon()), Pop::Item(2));
        assert_eq!(q.pop_until(soon()), Pop::Item(3));
        assert_eq!(q.pop_until(soon()), Pop::Timeout);
    }

    #[test]
    fn memory_stays_bounded_under_a_flood() {
        let q = InputQueue::new(&[("depth", 3)]);
        for i in 0..10_000 {
            q.push(0, i);
        }
        assert_eq!(q.drops()[0].queued, 3);
        assert_eq!(q.total_dropped(), 9_997);
        assert_eq!(q.pop_until(soon()), Pop::Item(9_997));
    }

    #[test]
    fn close_wakes_a_waiting_consumer_and_refuses_pushes() {
        let q = Arc::new(InputQueue::<u32>::new(&[("a", 1)]));
        let consumer = {
            let q = Arc::clone(&q);
            std::thread::spawn(move || q.pop_until(Instant::now() + Duration::from_secs(30)))
        };
        std::thread::sleep(Duration::from_millis(20));
        q.close();
        assert_eq!(consumer.join().unwrap(), Pop::Closed);
        assert!(!q.push(0, 1));
        assert_eq!(q.pop_until(soon()), Pop::Closed);
    }

    #[test]
    fn close_and_clear_forgets_queued_items_and_unknown_lanes_drop() {
        let q = InputQueue::new(&[("a", 4)]);
        q.push(0, 1);
        assert!(!q.push(7, 2));
        q.close_and_clear();
        assert_eq!(q.pop_until(soon()), Pop::Closed);
    }
}
