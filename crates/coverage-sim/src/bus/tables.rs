//! The router's tables: who subscribed to what, who serves what, the
//! liveliness tokens and their watchers, and the queries in flight.

use std::collections::{BTreeMap, BTreeSet};

use coverage_core::{QueryId, Time};
use coverage_wire::{CellKey, Pattern, Topic};
use rustc_hash::FxHashMap;

use super::queues::NodeSet;
use super::NodeId;

/// A query in flight: who asked, and how many servers still owe an end.
#[derive(Debug)]
pub(super) struct OpenQuery {
    pub(super) asker: NodeId,
    pub(super) query: QueryId,
    pub(super) owed: usize,
    /// When the last reply reaches the asker: the end comes after it, as
    /// it does over one Zenoh link.
    pub(super) last_reply: Time,
}

/// The router's tables. Looked up on every put, so hashed with FxHash (no
/// lookup's result depends on the hasher; every walk that decides an order
/// is over a B-tree).
#[derive(Debug, Default)]
pub(crate) struct Tables {
    pub(super) subs: FxHashMap<Pattern, NodeSet>,
    /// Exact topics served (queryables), with their node.
    pub(super) served: FxHashMap<Topic, NodeId>,
    /// Robots' keys served in each neighbourhood cell.
    pub(super) served_cells: FxHashMap<CellKey, BTreeSet<(u32, NodeId)>>,
    pub(super) token_watchers: BTreeMap<Pattern, BTreeSet<NodeId>>,
    pub(super) tokens: BTreeMap<Topic, NodeId>,
    /// Bus query id → the asker's query.
    pub(super) open: BTreeMap<u64, OpenQuery>,
    pub(super) next_query: u64,
}

impl Tables {
    /// Removes every entry of a node.
    pub(super) fn forget(&mut self, id: NodeId) {
        for s in self.subs.values_mut() {
            s.remove(&id);
        }
        self.served.retain(|_, n| *n != id);
        for s in self.served_cells.values_mut() {
            s.retain(|(_, n)| *n != id);
        }
        for s in self.token_watchers.values_mut() {
            s.remove(&id);
        }
    }

    pub(super) fn token_watchers_of(&self, topic: &Topic) -> Vec<NodeId> {
        self.token_watchers
            .iter()
            .filter(|(p, _)| p.matches(topic))
            .flat_map(|(_, n)| n.iter().copied())
            .collect()
    }
}
