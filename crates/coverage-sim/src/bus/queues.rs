//! The bus's two hot containers: each node's one timer, and the nodes of a
//! subscription. Both are read or written for nearly every robot on every
//! tick, so they are flat arrays rather than trees.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use coverage_core::Time;

use super::NodeId;

/// Above this many entries per live timer, the heap is rebuilt without the
/// replaced ones.
const STALE_FACTOR: usize = 4;

/// Each node's one wake-up, earliest first, ties by node id (the order of a
/// B-tree of `(time, node)`). A replaced wake-up stays in the heap until it
/// comes to the top, where it is seen to be stale and dropped.
#[derive(Debug, Default)]
pub(crate) struct Timers {
    heap: BinaryHeap<Reverse<(Time, NodeId)>>,
    /// Each node's wake-up (`NEVER`: none).
    at: Vec<Time>,
    live: usize,
}

impl Timers {
    /// Sets node `id`'s wake-up (`NEVER`: none), replacing its last.
    pub(crate) fn set(&mut self, id: NodeId, at: Time) {
        if id >= self.at.len() {
            self.at.resize(id + 1, Time::NEVER);
        }
        let old = std::mem::replace(&mut self.at[id], at);
        if old == at {
            return;
        }
        if old != Time::NEVER {
            self.live -= 1;
        }
        if at != Time::NEVER {
            self.live += 1;
            self.heap.push(Reverse((at, id)));
        }
        self.prune();
        if self.heap.len() > STALE_FACTOR * self.live.max(16) {
            let at = &self.at;
            self.heap.retain(|Reverse((t, id))| at[*id] == *t);
        }
    }

    /// Drops replaced wake-ups from the top.
    fn prune(&mut self) {
        while let Some(&Reverse((t, id))) = self.heap.peek() {
            if self.at[id] == t {
                return;
            }
            self.heap.pop();
        }
    }

    /// The earliest wake-up.
    pub(crate) fn first(&self) -> Option<Time> {
        self.heap.peek().map(|Reverse((t, _))| *t)
    }

    /// Whether no wake-up is set.
    pub(crate) fn is_empty(&self) -> bool {
        self.live == 0
    }

    /// Takes the next node whose wake-up is `at`, lowest id first.
    pub(crate) fn pop_due(&mut self, at: Time) -> Option<NodeId> {
        let &Reverse((t, id)) = self.heap.peek()?;
        if t != at {
            return None;
        }
        self.heap.pop();
        self.at[id] = Time::NEVER;
        self.live -= 1;
        self.prune();
        Some(id)
    }
}

/// A set of node ids, ascending: a sorted array (a subscription has a few
/// dozen nodes at most, and is walked on every put).
#[derive(Debug, Default, Clone)]
pub(crate) struct NodeSet(Vec<NodeId>);

impl NodeSet {
    /// Adds `id`; whether it was not there yet.
    pub(crate) fn insert(&mut self, id: NodeId) -> bool {
        match self.0.binary_search(&id) {
            Err(i) => {
                self.0.insert(i, id);
                true
            }
            Ok(_) => false,
        }
    }

    pub(crate) fn remove(&mut self, id: &NodeId) {
        if let Ok(i) = self.0.binary_search(id) {
            self.0.remove(i);
        }
    }

    pub(crate) fn as_slice(&self) -> &[NodeId] {
        &self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeSet;
    use std::time::Duration;

    fn t(ms: u64) -> Time {
        Time::ZERO + Duration::from_millis(ms)
    }

    /// The heap fires what a B-tree of `(time, node)` would, in its order,
    /// through replaced, cleared and repeated wake-ups.
    #[test]
    fn timers_match_a_btree() {
        let mut timers = Timers::default();
        let mut tree: BTreeSet<(Time, NodeId)> = BTreeSet::new();
        let mut of: Vec<Option<Time>> = vec![None; 40];
        let mut x: u64 = 12345;
        for step in 0..20_000u64 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let id = (x >> 33) as usize % 40;
            let at = if (x >> 20) % 7 == 0 {
                Time::NEVER
            } else {
                t(step + (x >> 40) % 50)
            };
            if let Some(old) = of[id].take() {
                tree.remove(&(old, id));
            }
            if at != Time::NEVER {
                tree.insert((at, id));
                of[id] = Some(at);
            }
            timers.set(id, at);
            assert_eq!(timers.first(), tree.first().map(|e| e.0));
            if step % 5 == 0 {
                if let Some(&(now, _)) = tree.first() {
                    while let Some(&(tt, id)) = tree.first().filter(|e| e.0 == now) {
                        tree.remove(&(tt, id));
                        of[id] = None;
                        assert_eq!(timers.pop_due(now), Some(id));
                    }
                    assert_eq!(timers.pop_due(now), None);
                }
            }
            assert_eq!(timers.is_empty(), tree.is_empty());
        }
    }

    #[test]
    fn node_sets_stay_sorted_and_unique() {
        let mut s = NodeSet::default();
        for id in [5, 1, 9, 5, 3, 1] {
            s.insert(id);
        }
        s.remove(&9);
        s.remove(&7);
        assert_eq!(s.as_slice(), &[1, 3, 5]);
    }
}
